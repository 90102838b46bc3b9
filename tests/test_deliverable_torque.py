"""What the actuator delivers within its drive's limits, against independent computations.

Oracles: solve_ivp at tight tolerance from rest with the input at the
limit (the steady state the drive settles into), and the linear spring's
closed form, which the continuation never uses.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pipeline.model.describing_function import df_law
from pipeline.model.motor import RPM, Motor
from pipeline.solvers import deliverable_torque as dt

AK80_6 = Motor(peak_torque=12.0, continuous_torque=6.0, max_speed=365 * RPM)
LINE = Motor(peak_torque=14.0, continuous_torque=9.0, stall_torque=20.0, no_load_speed=30.0)


SETTLE_S = 3.0  # the paper's damping decays a transient by exp(-D t / 2 J) = exp(-30) in this time


def _steady_from_rest(nsee, J, D, A, omega, periods=None, samples=4096, start=(0.0, 0.0)):
    """tau_act, theta' and tau_ns over the last period of a run from ``start`` (DOP853, rtol 1e-11).

    ``periods`` defaults to those of SETTLE_S, at least 8.
    """
    T = 2 * np.pi / omega
    periods = periods or max(8, int(np.ceil(SETTLE_S / T)))

    def rhs(t, y):
        return [y[1], (A * np.sin(omega * t) - D * y[1] - float(nsee.torque(np.array([y[0]]))[0])) / J]

    t_last = (periods - 1) * T + T * np.arange(samples) / samples
    sol = solve_ivp(rhs, (0.0, periods * T), list(start), method="DOP853", rtol=1e-11, atol=1e-13, t_eval=t_last)
    theta, speed = sol.y
    return A * np.sin(omega * t_last), speed, nsee.torque(theta)


def _orbit_start(arc, i):
    """(theta(0), theta'(0)) of the arc's orbit i: a_k and k omega b_k summed."""
    k = np.repeat(2 * np.arange(arc.harmonics) + 1, 2)
    return arc.X[i, 0::2].sum(), (arc.omega * k[1::2] * arc.X[i, 1::2]).sum()


@pytest.mark.parametrize("freq_hz, motor", [(1.0, AK80_6), (40.0, LINE), (30.0, AK80_6)])
def test_where_the_steady_state_is_unique_a_run_from_rest_at_the_limit_delivers_it(paper, freq_hz, motor):
    nsee, J, D = paper.nsee, paper.actuator.J_act, paper.actuator.D_act
    omega = 2 * np.pi * freq_hz
    arc = dt.amplitude_arc(nsee, J, D, omega, motor.peak_torque, nsee.peak_deflection, df_law(nsee, "exact"))
    assert arc.folds.size == 0 and arc.stable.all() and arc.ends == ("amplitude_end",)
    d = dt.deliverable(nsee, J, D, arc, motor)
    assert d.guaranteed_Nm == d.best_case_Nm
    tau_act, speed, tau_out = _steady_from_rest(nsee, J, D, d.guaranteed_input_Nm, omega)
    # the balance holds to HB_RTOL of the input amplitude
    assert np.max(np.abs(tau_out)) == pytest.approx(d.guaranteed_Nm, rel=1e-5, abs=1e-5 * d.guaranteed_input_Nm)
    use = motor.usage(tau_act, speed)
    assert np.max(use) == pytest.approx(1.0, abs=1e-5)  # read at the limit itself
    assert d.guaranteed_limit == ("peak_torque", "rms_torque", "speed")[int(np.argmax(use))]


@pytest.mark.parametrize("freq_hz, motor", [(5.0, AK80_6), (12.0, AK80_6), (9.0, LINE)])
def test_each_figure_is_an_orbit_of_the_exact_model_within_the_limits(paper, freq_hz, motor):
    # the time domain from the orbit's own state stays on it: an orbit of the exact model, not only of its balance
    nsee, J, D = paper.nsee, paper.actuator.J_act, paper.actuator.D_act
    omega = 2 * np.pi * freq_hz
    arc = dt.amplitude_arc(nsee, J, D, omega, motor.peak_torque, nsee.peak_deflection, df_law(nsee, "exact"))
    d = dt.deliverable(nsee, J, D, arc, motor)
    for i, value in ((d.guaranteed_index, d.guaranteed_Nm), (d.best_case_index, d.best_case_Nm)):
        A = d.arc.A_tau[i]
        tau_act, speed, tau_out = _steady_from_rest(nsee, J, D, A, omega, periods=8, start=_orbit_start(d.arc, i))
        assert np.max(np.abs(tau_out)) == pytest.approx(value, rel=1e-5, abs=1e-5 * A)
        assert np.max(motor.usage(tau_act, speed)) <= 1.0 + 1e-5


def test_a_limit_that_binds_is_where_the_time_domain_uses_all_of_it(paper):
    # a slow drive: the speed limit binds before the torque limits at 20 Hz
    slow = Motor(peak_torque=12.0, continuous_torque=8.0, max_speed=6.0)
    nsee, J, D = paper.nsee, paper.actuator.J_act, paper.actuator.D_act
    omega = 2 * np.pi * 20.0
    arc = dt.amplitude_arc(nsee, J, D, omega, slow.peak_torque, nsee.peak_deflection, df_law(nsee, "exact"))
    d = dt.deliverable(nsee, J, D, arc, slow)
    assert d.guaranteed_limit == "speed"
    _, speed, _ = _steady_from_rest(nsee, J, D, d.guaranteed_input_Nm, omega)
    assert np.max(np.abs(speed)) == pytest.approx(6.0, rel=1e-5)


class _Linear:
    """The linear spring tau = k theta, given to the harmonic balance as a law."""

    def __init__(self, k):
        self.k = k

    def torque(self, theta):
        return self.k * np.asarray(theta)

    def stiffness(self, theta):
        return np.full(np.shape(theta), self.k)

    @property
    def max_stiffness(self):
        return self.k


@pytest.mark.parametrize("motor", [AK80_6, LINE])
@pytest.mark.parametrize("freq_hz", [2.0, 15.0, 35.0])
def test_for_a_linear_spring_the_continuation_gives_the_closed_form(freq_hz, motor):
    k, J, D = 60.0, 0.005, 0.1
    omega = 2 * np.pi * freq_hz
    law = _Linear(k)
    d = dt.deliverable(law, J, D, dt.amplitude_arc(law, J, D, omega, motor.peak_torque, np.inf), motor)
    out, A, limit = dt.linear_deliverable(k, J, D, omega, motor, motor.peak_torque)
    assert d.best_case_Nm == pytest.approx(out, rel=1e-9)
    assert d.guaranteed_Nm == pytest.approx(out, rel=1e-9)
    assert d.guaranteed_input_Nm == pytest.approx(A, rel=1e-9)
    assert d.guaranteed_limit == limit


def test_in_the_bistable_band_both_branches_are_found_and_the_guaranteed_output_is_the_lower(paper):
    # 12 Hz: the response folds twice in A_tau; a cap inside the band stops the arc from rest
    # short of its fold, so the upper branch comes from the resonant seed
    nsee, J, D = paper.nsee, paper.actuator.J_act, paper.actuator.D_act
    omega, law = 2 * np.pi * 12.0, df_law(nsee, "exact")
    folds = dt.amplitude_arc(nsee, J, D, omega, 12.0, nsee.peak_deflection, law).folds
    assert folds.size == 2
    cap_Nm = folds.mean()
    cap = Motor(peak_torque=cap_Nm, continuous_torque=cap_Nm / np.sqrt(2), max_speed=1e3)
    arc = dt.amplitude_arc(nsee, J, D, omega, cap_Nm, nsee.peak_deflection, law)
    assert arc.ends == ("amplitude_end", "amplitude_end")
    d = dt.deliverable(nsee, J, D, arc, cap)
    assert d.guaranteed_Nm < d.best_case_Nm
    assert d.guaranteed_input_Nm == pytest.approx(cap_Nm) and d.best_case_input_Nm == pytest.approx(cap_Nm)
    # each is a steady state of the exact model at the cap, and a run from rest settles on one of them
    for i, value in ((d.guaranteed_index, d.guaranteed_Nm), (d.best_case_index, d.best_case_Nm)):
        _, _, tau_out = _steady_from_rest(nsee, J, D, cap_Nm, omega, periods=8, start=_orbit_start(d.arc, i))
        assert np.max(np.abs(tau_out)) == pytest.approx(value, rel=1e-5)
    _, _, tau_out = _steady_from_rest(nsee, J, D, cap_Nm, omega)
    assert np.max(np.abs(tau_out)) == pytest.approx(d.guaranteed_Nm, rel=1e-4) or np.max(
        np.abs(tau_out)
    ) == pytest.approx(d.best_case_Nm, rel=1e-4)


@pytest.mark.parametrize("freq_hz", [6.0, 12.0, 17.0, 21.0])
def test_the_figures_do_not_depend_on_how_finely_the_arc_is_sampled(paper, monkeypatch, freq_hz):
    # every figure is read at an orbit solved where it is bounded (a fold, a stability change,
    # a limit, another state's start, an interior peak), so steps a third as long move none
    nsee, J, D = paper.nsee, paper.actuator.J_act, paper.actuator.D_act
    omega, law = 2 * np.pi * freq_hz, df_law(nsee, "exact")
    figures, limits, points = [], [], []
    for fine in (1, 3):
        monkeypatch.setattr(dt, "MAX_TURN", dt.MAX_TURN / fine)
        monkeypatch.setattr(dt, "STEP_MAX", dt.STEP_MAX / fine)
        arc = dt.amplitude_arc(nsee, J, D, omega, 15.0, nsee.peak_deflection, law)
        d = dt.deliverable(nsee, J, D, arc, AK80_6 if freq_hz in (12.0, 17.0) else None)
        figures.append((d.guaranteed_Nm, d.guaranteed_input_Nm, d.best_case_Nm, d.best_case_input_Nm))
        limits.append((d.guaranteed_limit, d.best_case_limit))
        points.append(arc.A_tau.size)
    assert points[1] > points[0]  # sampled more finely
    assert limits[0] == limits[1]
    if freq_hz == 17.0:  # a coexisting state that breaks the speed limit bounds it: read where that state appears
        assert limits[0][0] == "coexisting" and figures[0][1] == pytest.approx(min(d.arc.folds), rel=1e-9)
    np.testing.assert_allclose(figures[0], figures[1], rtol=1e-7)
