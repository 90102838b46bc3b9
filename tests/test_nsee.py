"""Sec. II-B: the NSEE's geometry, torque and stiffness (eqs. ls, Fs, tns, kns, mac).

The numeric laws are checked against the paper's printed formulas evaluated
independently in 50-digit mpmath, so the cancellation-free forms used in
pipeline/model/elastic_element.py are shown to be the same functions.
"""

import math

import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.build.stage import read_csv
from pipeline.model.elastic_element import NSEE

DIGITS = 50  # mpmath working precision of the oracles below
THETAS = [1e-8, 1e-5, 1e-3, 0.05, 0.2, 0.35, 1.0, 1.7, 2.5, 3.1]


def printed_tns(nsee, theta):
    """Eq. (tns) as printed, in mpmath."""
    with mp.workdps(max(DIGITS, mp.mp.dps)):  # never below what a caller (mp.diff) asks
        R, r = mp.mpf(nsee.R), mp.mpf(nsee.r)
        l_s = mp.sqrt(R**2 + r**2 - 2 * R * r * mp.cos(theta))  # eq. (ls)
        return nsee.n_springs * mp.mpf(nsee.k_s) * R * r * (1 - (R - r) / l_s) * mp.sin(theta)


def printed_mac(nsee, theta):
    """Eq. (mac) as printed, in mpmath."""
    with mp.workdps(max(DIGITS, mp.mp.dps)):  # never below what a caller (mp.diff) asks
        R, r = mp.mpf(nsee.R), mp.mpf(nsee.r)
        alpha, beta = 2 * (R - r) ** 2 / (R * r), R * r
        return nsee.n_springs * mp.mpf(nsee.k_s) * beta * theta**3 / (alpha + theta**2)


geometries = st.builds(
    lambda n, k, R, frac: NSEE(n, k, R, R * frac),
    st.integers(1, 12),
    st.floats(1e2, 1e6),
    st.floats(0.005, 0.5),
    st.floats(0.05, 0.95),
)


def test_alpha_beta_table_one(paper):
    # alpha = 2 (R - r)^2 / (R r), beta = R r, above eq. (mac)
    assert paper.nsee.alpha == pytest.approx(2 * 0.03**2 / (0.07 * 0.04), rel=1e-14)
    assert paper.nsee.beta == pytest.approx(0.07 * 0.04, rel=1e-14)


@pytest.mark.parametrize("theta", THETAS)
def test_spring_length_eq_ls(paper, theta):
    # eq. (ls): l_s = sqrt(R^2 + r^2 - 2 R r cos theta)
    with mp.workdps(DIGITS):
        R, r = mp.mpf(paper.nsee.R), mp.mpf(paper.nsee.r)
        expected = mp.sqrt(R**2 + r**2 - 2 * R * r * mp.cos(theta))
    assert paper.nsee.spring_length(theta) == pytest.approx(float(expected), rel=1e-15)


@pytest.mark.parametrize("theta", THETAS)
def test_spring_force_eq_Fs(paper, theta):
    # eq. (Fs): F_s = k_s (l_s - (R - r)), accurate even where l_s ~ R - r
    with mp.workdps(DIGITS):
        R, r = mp.mpf(paper.nsee.R), mp.mpf(paper.nsee.r)
        l_s = mp.sqrt(R**2 + r**2 - 2 * R * r * mp.cos(theta))
        expected = mp.mpf(paper.nsee.k_s) * (l_s - (R - r))
    assert paper.nsee.spring_force(theta) == pytest.approx(float(expected), rel=1e-14)


@pytest.mark.parametrize("theta", THETAS)
def test_torque_eq_tns(paper, theta):
    # eq. (tns): tau_ns = n k_s R r (1 - (R - r)/l_s) sin theta
    assert paper.nsee.torque(theta) == pytest.approx(float(printed_tns(paper.nsee, theta)), rel=1e-14)


@pytest.mark.parametrize("theta", THETAS)
def test_stiffness_eq_kns(paper, theta):
    # eq. (kns): k_ns = d tau_ns / d theta, against mpmath's high-order derivative
    with mp.workdps(DIGITS):
        expected = mp.diff(lambda x: printed_tns(paper.nsee, x), mp.mpf(theta))
    assert paper.nsee.stiffness(theta) == pytest.approx(float(expected), rel=1e-13, abs=1e-300)


@pytest.mark.parametrize("theta", THETAS)
def test_maclaurin_torque_and_stiffness(paper, theta):
    # eq. (mac) and its derivative, the tau' of eq. (nr)
    assert paper.nsee.torque_maclaurin(theta) == pytest.approx(float(printed_mac(paper.nsee, theta)), rel=1e-14)
    with mp.workdps(DIGITS):
        expected = mp.diff(lambda x: printed_mac(paper.nsee, x), mp.mpf(theta))
    assert paper.nsee.stiffness_maclaurin(theta) == pytest.approx(float(expected), rel=1e-13)


def test_maclaurin_stiffness_is_printed_nr_denominator():
    # eq. (nr): tau_ns' = n k_s beta (3 alpha + theta^2) theta^2 / (alpha + theta^2)^2
    theta = sp.symbols("theta", real=True)
    n, k_s, R, r = sp.symbols("n k_s R r", positive=True)
    sym = NSEE(n, k_s, R, r)
    a, b = sym.alpha, sym.beta
    printed = n * k_s * b * (3 * a + theta**2) * theta**2 / (a + theta**2) ** 2
    assert sp.cancel(sym.stiffness_maclaurin(theta, xp=sp) - printed) == 0
    assert sp.cancel(sp.diff(sym.torque_maclaurin(theta, xp=sp), theta) - printed) == 0


def test_potential_energy_is_the_torques_integral():
    # tau_ns = dV/dtheta (eq. tns) with V = n k_s (l_s - (R - r))^2 / 2, and V(0) = 0
    theta = sp.symbols("theta", real=True)
    n, k_s, R, r = sp.symbols("n k_s R r", positive=True)
    sym = NSEE(n, k_s, R, r)
    V = sym.potential_energy(theta, xp=sp)
    assert sp.simplify(sp.diff(V, theta) - sym.torque(theta, xp=sp)) == 0
    assert V.subs(theta, 0) == 0


def test_small_deflection_limit_is_the_maclaurin_cubic(paper):
    # As theta -> 0 both laws are n k_s beta theta^3 / alpha to leading order.
    theta = 1e-6
    cubic = paper.nsee.torque_scale * theta**3 / paper.nsee.alpha
    assert paper.nsee.torque(theta) / cubic == pytest.approx(1, abs=1e-10)
    assert paper.nsee.torque_maclaurin(theta) / cubic == pytest.approx(1, abs=1e-10)


def test_peak_deflection_is_the_torque_maximum(paper):
    nsee = paper.nsee
    peak = nsee.peak_deflection
    assert abs(nsee.stiffness(peak)) <= 1e-10 * nsee.torque_scale
    assert nsee.max_static_torque > nsee.torque(peak - 1e-3)
    assert nsee.max_static_torque > nsee.torque(peak + 1e-3)
    theta = np.linspace(1e-6, peak, 2000)[:-1]
    assert np.all(nsee.stiffness(theta) > 0)


@settings(max_examples=60, deadline=None)
@given(nsee=geometries, theta=st.floats(-math.pi, math.pi))
def test_torque_is_odd(nsee, theta):
    assert nsee.torque(-theta) == pytest.approx(-nsee.torque(theta), rel=1e-15, abs=0)
    assert nsee.torque_maclaurin(-theta) == pytest.approx(-nsee.torque_maclaurin(theta), rel=1e-15, abs=0)


@settings(max_examples=40, deadline=None)
@given(nsee=geometries)
def test_stiffness_positive_below_peak(nsee):
    theta = np.linspace(0, nsee.peak_deflection, 500)[1:-1]
    assert np.all(nsee.stiffness(theta) > 0)
    assert np.all(np.diff(nsee.torque(theta)) > 0)


def _sampled(path, every):
    c = read_csv(path)
    return {k: np.array(v[::every]) for k, v in c.items()}


def test_nseechara_csv_is_eq_tns_and_eq_mac_over_the_design_range(paper, reference):
    # Fig. 5's data against eqs. (ls), (Fs), (tns) and (mac) as printed, evaluated
    # here in mpmath, their derivatives by mpmath's numerical differentiation (eq. kns)
    nsee = paper.nsee
    c = _sampled(reference / "results" / "nseechara.csv", 10)
    theta = c["theta_rad"].astype(float)
    # the design range ends at the deflection the exact law needs for the largest torque amplitude
    end = float(mp.findroot(lambda x: printed_tns(nsee, x) - max(paper.experiment.torque_amplitudes_Nm), 0.3))
    assert float(read_csv(reference / "results" / "nseechara.csv")["theta_rad"][-1]) == pytest.approx(end, rel=1e-9)
    assert theta[0] == 0.0 and np.all(np.diff(theta) > 0)
    for x, tau, tau_m, k, k_m in zip(
        theta,
        *(
            c[n].astype(float)
            for n in ("tau_exact_Nm", "tau_maclaurin_Nm", "k_exact_Nm_per_rad", "k_maclaurin_Nm_per_rad")
        ),
    ):
        assert tau == pytest.approx(float(printed_tns(nsee, x)), rel=1e-12, abs=1e-15)
        assert tau_m == pytest.approx(float(printed_mac(nsee, x)), rel=1e-12, abs=1e-15)
        assert k == pytest.approx(float(mp.diff(lambda y: printed_tns(nsee, y), x)), rel=1e-9, abs=1e-12)
        assert k_m == pytest.approx(float(mp.diff(lambda y: printed_mac(nsee, y), x)), rel=1e-9, abs=1e-12)
