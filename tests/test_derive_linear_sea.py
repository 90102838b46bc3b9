"""Sec. II-A, symbolically: eqs. ksea, seadyn, seatf, wsat, kdes."""

import sympy as sp

from derivations import linear_sea
from derivations.finding import DISCREPANCY, EXACT, is_zero
from derivations.symbols import paper_symbols
from pipeline.model import linear_sea_relations as numeric

S = paper_symbols()
k, J, D = S.k_sea, S.J_act, S.D_act


def test_seadyn_from_lagrange():
    # eq. (seadyn): J theta'' + D theta' + k theta = tau_act
    theta, tau = sp.Function("theta")(S.t), sp.Function("tau_act")(S.t)
    printed = J * theta.diff(S.t, 2) + D * theta.diff(S.t) + k * theta - tau
    assert is_zero(linear_sea.equation_of_motion(S, k) - printed)


def test_seatf_by_laplace():
    # eq. (seatf): tau_hb/tau_act = k / (J s^2 + D s + k)
    assert is_zero(linear_sea.transfer_function(S, k) - k / (J * S.s**2 + D * S.s + k))


def test_wsat_is_natural_frequency_with_J_act():
    # eq. (wsat) with J_sea read as J_act: sqrt(k/J) is omega_n
    omega_n, omega_peak, omega_0 = linear_sea.characteristic_frequencies(S, k)
    assert is_zero(omega_n - sp.sqrt(k / J))
    zeta = D / (2 * sp.sqrt(k * J))
    assert is_zero(omega_peak**2 - (k / J) * (1 - 2 * zeta**2))
    assert is_zero(omega_0**2 - (2 * k / J - D**2 / J**2))


def test_erratum_wsat_kdes_J_sea(findings):
    # J_sea is undefined: the printed form equals omega_n only with J_sea = J_act
    printed = sp.sqrt(k / S.J_sea)
    assert not is_zero(printed - sp.sqrt(k / J))
    assert is_zero(printed.subs(S.J_sea, J) - sp.sqrt(k / J))
    assert findings["wsat"].verdict == DISCREPANCY and findings["wsat"].kind == "notation"
    assert findings["kdes"].verdict == DISCREPANCY and findings["kdes"].kind == "notation"


def test_verdicts(findings):
    assert [findings[x].verdict for x in ("ksea", "seadyn", "seatf")] == [EXACT] * 3


def test_pipeline_transfer_function_is_eq_seatf():
    assert is_zero(numeric.transfer_function(S.s, J, D, k) - linear_sea.transfer_function(S, k))


def test_pipeline_saturation_frequency_is_eq_wsat():
    w = sp.Symbol("w", positive=True)
    assert is_zero(numeric.design_stiffness_for_bandwidth(w, J) - w**2 * J)
    assert is_zero(numeric.design_stiffness(S.k_sea, 1) - S.k_sea)


def test_ksea_linear_spring_is_its_own_describing_function():
    # eq. (ksea): for tau = k theta the first harmonic of k A sin(phi) is k A, so N(A) = k
    phi, A = S.phi, S.A
    b1 = sp.integrate(k * A * sp.sin(phi) * sp.sin(phi), (phi, -sp.pi, sp.pi)) / sp.pi
    assert is_zero(b1 / A - k)


def test_kdes_forces_the_maximum_deflection():
    # eq. (kdes): omega_sat^2 J = tau_max / theta_max fixes theta_max = tau_max / (J omega_sat^2)
    tau_max, theta_max, w = sp.symbols("tau_max theta_max omega_sat", positive=True)
    omega_n, _, _ = linear_sea.characteristic_frequencies(S, k)
    k_bandwidth = sp.solve(sp.Eq(w, omega_n), k)[0]
    assert is_zero(k_bandwidth - w**2 * J)
    assert sp.solve(sp.Eq(k_bandwidth, tau_max / theta_max), theta_max) == [tau_max / (J * w**2)]
