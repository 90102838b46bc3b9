"""Beyond the paper: the backbone curves of the undamped NSEE (issue 16, item 3).

The free orbit's frequency against its amplitude three ways
(pipeline.solvers.free_response), each held to an independent computation: the
energy integral's quadrature to the closed form of its small-amplitude
limit (the cubic oscillator, a complete elliptic integral) and to a
time-domain simulation; the harmonic balance to the quadrature; the DF to
its classical error in the cubic limit.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from pipeline.build.stage import read_columns
from pipeline.model.describing_function import describing_function
from pipeline.solvers import free_response as fr


@pytest.fixture(scope="module")
def nj(paper):
    return paper.nsee, paper.actuator.J_act


def _cubic_limit(nsee, J, A):
    # theta'' = -(c / J) theta^3 with c = n k_s beta / alpha (eq. mac as theta -> 0):
    # T = 4 sqrt(2 J / c) K(1/sqrt 2) / (sqrt 2 A), so omega = pi sqrt(c / J) A / (2 K)
    c = nsee.torque_scale / nsee.alpha
    return np.pi * np.sqrt(c / J) * A / (2 * ellipk(0.5))


def test_quadrature_tends_to_the_cubic_oscillator(nj):
    nsee, J = nj
    A = np.array([1e-4, 1e-3]) * np.sqrt(nsee.alpha)
    # the next term of the law is O(theta^2 / alpha) relative
    np.testing.assert_allclose(
        fr.exact_frequency(nsee, J, A), _cubic_limit(nsee, J, A), rtol=3 * (A / np.sqrt(nsee.alpha)).max() ** 2
    )


def test_quadrature_is_the_simulated_period(nj):
    # from theta = A at rest, the first return to theta' = 0 at theta = -A is half a period
    nsee, J = nj
    for A in (0.05, 0.5, 0.99 * nsee.peak_deflection):
        omega = float(fr.exact_frequency(nsee, J, np.array([A]))[0])

        def turn(t, y):
            return y[1]

        turn.direction = 1.0  # theta' rising through 0: at theta = -A
        sol = solve_ivp(
            lambda t, y: [y[1], -nsee.torque(y[0]) / J],
            (0, 2 * np.pi / omega),
            [A, 0.0],
            method="DOP853",
            rtol=1e-12,
            atol=1e-14,
            events=turn,
        )
        half = sol.t_events[0][0]
        assert half == pytest.approx(np.pi / omega, rel=1e-9)
        assert sol.y_events[0][0][0] == pytest.approx(-A, rel=1e-9)


def test_harmonic_balance_backbone_is_the_quadrature(nj):
    nsee, J = nj
    A = np.geomspace(1e-3, 1, 12) * nsee.peak_deflection
    hb = fr.harmonic_balance_backbone(nsee, J, A)
    assert set(hb["status"]) == {"ok"}
    # H is chosen for omitted harmonics below HB_RTOL: the frequency is far closer
    np.testing.assert_allclose(hb["omega"], fr.exact_frequency(nsee, J, A), rtol=1e-8)


def test_df_backbone_has_the_classical_cubic_error(nj):
    # the one-harmonic balance of theta'' + c theta^3 = 0: omega^2 = (3/4) c A^2 / J,
    # above the exact by sqrt(3/4) 2 K(1/sqrt 2) / pi - 1 = 2.2 %
    nsee, J = nj
    A = np.array([1e-3]) * np.sqrt(nsee.alpha)
    df = np.sqrt(describing_function(nsee, A, "exact") / J)
    expected = np.sqrt(0.75) * 2 * ellipk(0.5) / np.pi
    assert df[0] / fr.exact_frequency(nsee, J, A)[0] == pytest.approx(expected, rel=1e-5)


def test_backbones_csv_is_consistent(reference, paper):
    c = read_columns(reference / "results" / "backbones.csv")
    assert set(c["status"]) == {"ok"}
    assert c["deflection_rad"][-1] == pytest.approx(paper.nsee.peak_deflection, rel=1e-12)
    np.testing.assert_allclose(c["freq_hb_Hz"], c["freq_exact_Hz"], rtol=1e-8)
    # hardening, then the softening before the peak
    assert np.all(np.diff(c["freq_exact_Hz"][: c["freq_exact_Hz"].argmax() + 1]) > 0)
