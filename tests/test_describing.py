"""Sec. III and IV-B: the describing function (eq. df) and the inversion (eq. nr).

Oracles: scipy's adaptive quadrature of the Fourier integral (eq. b1) and
python-control's own describing_function, both independent of our code.
"""

import control as ct
import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from test_nsee import geometries, printed_mac, printed_tns

from pipeline.build.stage import read_csv
from pipeline.model.describing_function import (
    amplitude_from_torque,
    describing_function,
    describing_function_maclaurin,
    describing_function_numeric,
    df_law,
    secant_stiffness,
)
from pipeline.model.elastic_element import NSEE
from pipeline.model.increasing_root import increasing_root

AMPLITUDES = np.logspace(-6, 0, 25)


def quad_df(torque, A):
    # b_1 / A, eq. (b1): (1/(pi A)) int_{-pi}^{pi} tau(A sin phi) sin phi dphi
    f = lambda phi: float(torque(A * np.sin(phi))) * np.sin(phi)  # noqa: E731
    return quad(f, -np.pi, np.pi, epsabs=0, epsrel=1e-13, limit=200)[0] / (np.pi * A)


def test_closed_form_against_quadrature(paper):
    N = describing_function_maclaurin(paper.nsee, AMPLITUDES)
    expected = [quad_df(paper.nsee.torque_maclaurin, A) for A in AMPLITUDES]
    np.testing.assert_allclose(N, expected, rtol=1e-9, atol=0)


def test_closed_form_against_python_control(paper):
    law = lambda x: float(paper.nsee.torque_maclaurin(x))  # noqa: E731  plain callable: python-control integrates it
    expected = ct.describing_function(law, AMPLITUDES, num_points=200)
    assert np.max(np.abs(expected.imag)) < 1e-12 * np.max(np.abs(expected.real))
    np.testing.assert_allclose(describing_function_maclaurin(paper.nsee, AMPLITUDES), expected.real, rtol=1e-9, atol=0)


def test_small_amplitude_is_stable(paper):
    # Series of eq. (df) about A = 0: N = c (3 u/4 - 5 u^2/8 + ...), u = A^2/alpha.
    nsee = paper.nsee
    for A in [1e-8, 1e-6, 1e-4]:
        u = A**2 / nsee.alpha
        series = nsee.torque_scale * (3 * u / 4 - 5 * u**2 / 8 + 35 * u**3 / 64)
        assert describing_function_maclaurin(nsee, A) == pytest.approx(series, rel=1e-14)
    # The printed form loses every digit there; the stable form does not.
    A = 1e-8
    u = A**2 / nsee.alpha
    printed = nsee.torque_scale * (1 + 2 / u * (1 / np.sqrt(1 + u) - 1))
    assert abs(printed / describing_function_maclaurin(nsee, A) - 1) > 1e-3


def test_small_amplitude_series_coefficients():
    # The coefficients used above are the Maclaurin series of eq. (df) in u.
    u = sp.symbols("u", positive=True)
    printed = 1 + 2 / u * (1 / sp.sqrt(1 + u) - 1)
    expected = sp.Rational(3, 4) * u - sp.Rational(5, 8) * u**2 + sp.Rational(35, 64) * u**3
    assert sp.expand(sp.series(printed, u, 0, 4).removeO() - expected) == 0


def test_numeric_df_reproduces_closed_form(paper):
    A = np.concatenate([AMPLITUDES, np.linspace(1, np.pi, 9)])
    N = describing_function_numeric(paper.nsee.torque_maclaurin, A)
    np.testing.assert_allclose(N, describing_function_maclaurin(paper.nsee, A), rtol=1e-12, atol=0)


def test_numeric_df_of_exact_law_against_quadrature(paper):
    A = np.concatenate([AMPLITUDES, np.linspace(1, np.pi, 5)])
    N = describing_function(paper.nsee, A, "exact")
    expected = [quad_df(paper.nsee.torque, a) for a in A]
    np.testing.assert_allclose(N, expected, rtol=1e-9, atol=0)


@settings(max_examples=40, deadline=None)
@given(nsee=geometries, frac=st.floats(1e-4, 1.0))
def test_compiled_df_and_slope_are_numpys_trapezoid(nsee, frac):
    # pipeline.model.describing_function.df_trapezoid: the same rule as
    # describing_function_numeric, node for node, summed in another order;
    # the slope dT/dA is the DF of k(theta) theta (df_law)
    A = frac * nsee.peak_deflection * np.array([1e-3, 0.1, 0.5, 1.0])
    for name in ("exact", "maclaurin"):
        law, torque_law = df_law(nsee, name), nsee.law(name)
        np.testing.assert_allclose(
            law.slope(A), describing_function_numeric(lambda th: torque_law.stiffness(th) * th, A), rtol=1e-13, atol=0
        )
    np.testing.assert_allclose(
        df_law(nsee, "exact").N(A), describing_function_numeric(nsee.torque, A), rtol=1e-13, atol=0
    )


def test_compiled_slope_is_the_derivative_of_the_first_harmonic(paper):
    # dT/dA with T = N(A) A, against quadrature of eq. (b1) differentiated
    # under the integral: T'(A) = (4/pi) int_0^{pi/2} k(A sin p) sin^2 p dp
    law = df_law(paper.nsee, "exact")
    A = np.array([0.01, 0.2, 0.5, 0.9]) * paper.nsee.peak_deflection
    expected = [
        4
        / np.pi
        * quad(
            lambda p, a=a: paper.nsee.stiffness(a * np.sin(p)) * np.sin(p) ** 2, 0, np.pi / 2, epsabs=0, epsrel=1e-13
        )[0]
        for a in A
    ]
    np.testing.assert_allclose(law.slope(A), expected, rtol=1e-11)


def test_numeric_df_near_singular_geometry():
    # R close to r puts the law's complex singularity near the real axis;
    # the doubling must still converge. Oracle: 30-digit mpmath quadrature.
    nsee = NSEE(4, 32e3, 0.070, 0.0699)
    A = [1e-4, 1e-2, 0.5, 2.0]
    with mp.workdps(30):
        expected = [
            mp.quad(lambda p: printed_tns(nsee, a * mp.sin(p)) * mp.sin(p), mp.linspace(-mp.pi, mp.pi, 9)) / (mp.pi * a)
            for a in A
        ]
    np.testing.assert_allclose(
        describing_function_numeric(nsee.torque, np.array(A)), np.array(expected, dtype=float), rtol=1e-10
    )


def test_numeric_df_rejects_non_positive_amplitude(paper):
    with pytest.raises(ValueError, match="A > 0"):
        describing_function_numeric(paper.nsee.torque, [0.1, 0.0])


@pytest.mark.parametrize("name", ["exact", "maclaurin"])
def test_secant_stiffness_is_the_mean_tangent_stiffness(paper, name):
    # a second route: (1/A) times the integral of eq. (kns)'s stiffness over [0, A] (quadrature), for both laws;
    # and as A -> 0 it vanishes as the law's theta^3 onset does, 3 times slower than the stiffness itself
    law = paper.nsee.law(name)
    for A in (1e-3, 0.05, 0.3, 0.8):
        mean, _ = quad(lambda t: float(law.stiffness(np.array([t]))[0]), 0.0, A, epsabs=0.0, epsrel=1e-13)
        assert secant_stiffness(law, A) == pytest.approx(mean / A, rel=1e-10), A
    small = 1e-4
    assert secant_stiffness(law, small) == pytest.approx(float(law.stiffness(np.array([small]))[0]) / 3, rel=1e-6)


@settings(max_examples=60, deadline=None)
@given(nsee=geometries, a=st.floats(1e-6, 1e3), ratio=st.floats(1 + 1e-6, 10))
def test_df_increases_with_amplitude(nsee, a, ratio):
    A = a * np.sqrt(nsee.alpha)
    assert describing_function_maclaurin(nsee, A) < describing_function_maclaurin(nsee, A * ratio)


@settings(max_examples=40, deadline=None)
@given(nsee=geometries)
def test_df_limits(nsee):
    c, root_alpha = nsee.torque_scale, np.sqrt(nsee.alpha)
    assert describing_function_maclaurin(nsee, 0.0) == 0
    # N -> 0 like (3/4) c A^2 / alpha, N -> c like c (1 - 2 sqrt(alpha) / A)
    assert describing_function_maclaurin(nsee, 1e-9 * root_alpha) <= c * 1e-18
    assert describing_function_maclaurin(nsee, 1e9 * root_alpha) == pytest.approx(c, rel=3e-9)


@settings(max_examples=60, deadline=None)
@given(nsee=geometries, law_name=st.sampled_from(["exact", "maclaurin"]), frac=st.floats(0, 1))
def test_inversion_round_trip(nsee, law_name, frac):
    law = nsee.law(law_name)
    A_tau = frac * float(law.torque(law.theta_max))
    A = amplitude_from_torque(law, A_tau)
    assert 0 <= A <= law.theta_max
    assert law.torque(A) == pytest.approx(A_tau, rel=1e-12, abs=1e-300)


def test_inversion_vectorised_and_tiny(paper):
    law = paper.nsee.law("maclaurin")
    A_tau = np.array([[0.0, 1e-20, 1e-9], [1.0, 15.0, 100.0]])
    A = amplitude_from_torque(law, A_tau)
    assert A.shape == A_tau.shape
    np.testing.assert_allclose(law.torque(A), A_tau, rtol=1e-13, atol=0)


@settings(max_examples=60, deadline=None)
@given(c=st.floats(1e-200, 1e200), p=st.sampled_from([1, 3, 5]), start=st.sampled_from(["root", "bracket"]))
def test_increasing_root_against_the_closed_form(c, p, start):
    # x^p = c over 400 decades (the root correctly rounded by mpmath); from that root
    # itself, Newton's step is below its last bit, which is convergence: at most two
    # evaluations, not a bisection away
    with mp.workdps(40):
        root = float(mp.root(mp.mpf(c), p))
    calls = []

    def f(x, i):
        calls.append(x.size)
        return x**p - c

    lo, hi = np.array([root / 4]), np.array([root * 3])
    x = increasing_root(
        f, lambda x, i: p * x ** (p - 1), lo, hi, np.array([root]) if start == "root" else np.sqrt(lo) * np.sqrt(hi)
    )
    assert x[0] == pytest.approx(root, rel=4 * np.finfo(float).eps)
    if start == "root":
        assert len(calls) <= 2


def test_inversion_rejects_unreachable_torque(paper):
    law = paper.nsee.law("exact")
    with pytest.raises(ValueError, match="outside"):
        amplitude_from_torque(law, [1.0, 1e4])
    with pytest.raises(ValueError, match="outside"):
        amplitude_from_torque(law, -1.0)


# -- piecewise-smooth odd laws: end stops, preloads, saturations ------------


def _saturation(k, d):
    return lambda x: k * np.clip(x, -d, d)


def _saturation_df(k, d, A):
    # the classical DF of a saturation, A > d: (2k/pi)(asin(d/A) + (d/A) sqrt(1 - (d/A)^2))
    r = np.minimum(d / A, 1.0)
    return np.where(A <= d, k, 2 * k / np.pi * (np.arcsin(r) + r * np.sqrt(1 - r**2)))


KINKED_A = np.array([0.1, 0.5, 0.9, 1.5, 4.0, 20.0])


def test_saturation_against_python_control():
    # python-control's saturation_nonlinearity has the closed form; declared kinks give it to rounding
    k, d = 3.0, 0.4
    sat = ct.saturation_nonlinearity(d)
    expected = np.array([k * sat.describing_function(a) for a in KINKED_A])
    np.testing.assert_allclose(
        describing_function_numeric(_saturation(k, d), KINKED_A, kinks=[d]), expected, rtol=1e-13
    )
    np.testing.assert_allclose(expected, _saturation_df(k, d, KINKED_A), rtol=1e-14)


def test_undeclared_kink_falls_back_to_adaptive_quadrature():
    # no kinks given: the trapezoid cannot converge past the kink, the adaptive rule takes over (about 1e-9)
    k, d = 3.0, 0.4
    N = describing_function_numeric(_saturation(k, d), KINKED_A)
    np.testing.assert_allclose(N, _saturation_df(k, d, KINKED_A), rtol=1e-8)


def test_dead_zone_end_stop_and_preload():
    k, d = 2.0, 0.3
    dead_zone = lambda x: k * (x - np.clip(x, -d, d))  # noqa: E731
    np.testing.assert_allclose(
        describing_function_numeric(dead_zone, KINKED_A, kinks=[d]),
        k - _saturation_df(k, d, KINKED_A),
        rtol=1e-12,
        atol=1e-15,
    )
    # an end stop: a stiffer spring k2 engages beyond theta_s
    k1, k2, theta_s = 5.0, 40.0, 0.6
    end_stop = lambda x: k1 * x + k2 * (x - np.clip(x, -theta_s, theta_s))  # noqa: E731
    expected = k1 + k2 - _saturation_df(k2, theta_s, KINKED_A)
    np.testing.assert_allclose(describing_function_numeric(end_stop, KINKED_A, kinks=[theta_s]), expected, rtol=1e-12)
    np.testing.assert_allclose(describing_function_numeric(end_stop, KINKED_A), expected, rtol=1e-8)
    # a preloaded spring, a jump at theta = 0: N = k + 4 F0 / (pi A)
    F0 = 0.25
    preload = lambda x: k * x + F0 * np.sign(x)  # noqa: E731
    np.testing.assert_allclose(
        describing_function_numeric(preload, KINKED_A), k + 4 * F0 / (np.pi * KINKED_A), rtol=1e-8
    )


def test_numeric_df_names_a_law_it_cannot_integrate():
    with pytest.raises(ValueError, match="not finite on \\[-A, A\\] for A = 2.0 rad"):
        describing_function_numeric(lambda x: np.where(np.abs(x) > 1.5, np.inf, x), np.array([1.0, 2.0]))


def test_dfaccuracy_csv_against_quadrature_of_the_printed_laws(paper, reference):
    # beyond:dfaccuracy's data: both laws from eqs. (tns) and (mac) as printed
    # (mpmath), both DFs by adaptive quadrature of eq. (b1) over those laws
    # (scipy), the errors from those, and the design range from eq. (tns)
    nsee = paper.nsee
    c = read_csv(reference / "results" / "dfaccuracy.csv")
    end = float(mp.findroot(lambda x: printed_tns(nsee, x) - max(paper.experiment.torque_amplitudes_Nm), 0.3))
    x_all = np.array(c["x_rad"], dtype=float)
    assert np.array_equal(np.array(c["in_design_range"]) == "true", x_all <= end * (1 + 1e-12))
    for i in range(0, x_all.size, 20):
        x = x_all[i]
        tau, tau_m = float(printed_tns(nsee, x)), float(printed_mac(nsee, x))
        N = quad(
            lambda p: float(printed_tns(nsee, x * np.sin(p))) * np.sin(p),
            -np.pi,
            np.pi,
            epsabs=0,
            epsrel=1e-12,
            limit=200,
        )[0] / (np.pi * x)
        N_m = quad(
            lambda p: float(printed_mac(nsee, x * np.sin(p))) * np.sin(p),
            -np.pi,
            np.pi,
            epsabs=0,
            epsrel=1e-12,
            limit=200,
        )[0] / (np.pi * x)
        assert float(c["tau_exact_Nm"][i]) == pytest.approx(tau, rel=1e-12)
        assert float(c["tau_maclaurin_Nm"][i]) == pytest.approx(tau_m, rel=1e-12)
        assert float(c["N_exact_Nm_per_rad"][i]) == pytest.approx(N, rel=1e-9)
        assert float(c["N_maclaurin_Nm_per_rad"][i]) == pytest.approx(N_m, rel=1e-9)
        assert float(c["law_rel_error"][i]) == pytest.approx(tau_m / tau - 1, rel=1e-6, abs=1e-12)
        assert float(c["df_rel_error"][i]) == pytest.approx(N_m / N - 1, rel=1e-6, abs=1e-12)
