"""Beyond the paper: the DF-scheduled torque controller (issue 8)."""

import numpy as np
import pytest
from conftest import PAPER_TOML
from scipy.integrate import solve_ivp

from pipeline.build.stage import read_csv
from pipeline.model import params as params_mod
from pipeline.model.motor import Motor
from pipeline.solvers import torque_control
from pipeline.stages import controller

control = pytest.importorskip("control")


def read_csv_text(text):
    """{header: list of str} of CSV text."""
    lines = [line.split(",") for line in text.strip().split("\n")]
    return {name: [row[i] for row in lines[1:]] for i, name in enumerate(lines[0])}


def test_pole_placement_puts_every_frozen_loop_at_the_design_poles(paper):
    J, D = paper.actuator.J_act, paper.actuator.D_act
    w, zeta = 2 * np.pi * 30, 0.7
    for N in (6.0, 36.6, 200.0):
        Kp, Ki, Kd = torque_control.pid_gains(N, J, D, w, zeta)
        C = control.tf([Kd, Kp, Ki], [1, 0])
        P = control.tf([N], [J, D, N])
        poles = control.feedback(C * P, 1).poles()
        expected = np.roots(np.polymul([1, w], [1, 2 * zeta * w, w**2]))
        np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(expected), rtol=1e-8)


def _control_margins(N, J, D, gains):
    """python-control's (gain margin [dB], phase margin [deg]) of the loop C P: the oracle."""
    Kp, Ki, Kd = gains
    gm, pm, *_ = control.stability_margins(control.tf([Kd, Kp, Ki], [1, 0]) * control.tf([N], [J, D, N]))
    return (20 * np.log10(gm) if np.isfinite(gm) else np.inf), (pm if np.isfinite(pm) else np.inf)


def _check_margins(paper, N, gains):
    J, D = paper.actuator.J_act, paper.actuator.D_act
    gm, pm = _control_margins(N, J, D, gains)
    ours = torque_control.stability_margins(N, J, D, gains)
    assert ours[1] == (np.inf if not np.isfinite(pm) else pytest.approx(pm, rel=1e-6, abs=1e-9))
    assert ours[0] == (np.inf if not np.isfinite(gm) else pytest.approx(gm, abs=1e-6))


@pytest.mark.parametrize(
    "N, gains",
    [
        (6.14897, (68.3395, 5445.91, 0.351595)),
        (36.6, (10.638, 914.08, 0.059014)),
        (6.14897, (10.638, 914.08, 0.059014)),
        (6.0, (-0.5, 400.0, 0.0)),
    ],
)
def test_margins_match_python_control(paper, N, gains):
    _check_margins(paper, N, gains)


def test_margins_match_python_control_over_designs_and_their_detuning(paper):
    # loops designed at one stiffness and run at another (the fixed-gain controller's case), over bandwidths and damping
    J, D = paper.actuator.J_act, paper.actuator.D_act
    for f_c in (5.0, 30.0, 120.0):
        for zeta in (0.4, 0.7, 1.2):
            for N_design in (2.0, 20.0, 300.0):
                gains = torque_control.pid_gains(N_design, J, D, 2 * np.pi * f_c, zeta)
                for N in (1.0, 6.0, 36.6, 400.0):
                    _check_margins(paper, N, gains)


def test_closed_loop_on_the_exact_model_matches_solve_ivp(paper):
    # the batched RK4 against DOP853 at tight tolerance, same duration and window
    nsee, J, D = paper.nsee, paper.actuator.J_act, paper.actuator.D_act
    amp, f = np.array([15.0, 1.0]), np.array([10.0, 20.0])
    gains = [np.array([10.6384, 68.3395]), np.array([914.08, 5445.91]), np.array([0.0590141, 0.351595])]
    run = torque_control.closed_loop(nsee, J, D, amp, 2 * np.pi * f, gains)
    g, err = run["gain"], run["rms_error_rel"]
    for i in range(2):
        Kp, Ki, Kd = (k[i] for k in gains)
        w, T = 2 * np.pi * f[i], 1 / f[i]
        periods = max(torque_control.CONTROL_PERIODS, int(np.ceil(torque_control.CONTROL_MIN_TIME_S / T)))

        def rhs(t, y):
            th, v, z = y
            ref, dref = amp[i] * np.sin(w * t), amp[i] * w * np.cos(w * t)
            tau = nsee.torque(th)
            u = Kp * (ref - tau) + Ki * z + Kd * (dref - nsee.stiffness(th) * v)
            return [v, (u - D * v - tau) / J, ref - tau]

        t = np.linspace((periods - 1) * T, periods * T, 4001)
        sol = solve_ivp(rhs, (0, periods * T), [0.0, 0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-13, t_eval=t)
        tau = nsee.torque(sol.y[0])[:-1]
        tt = t[:-1]
        a1, b1 = 2 * np.mean(tau * np.cos(w * tt)), 2 * np.mean(tau * np.sin(w * tt))
        assert g[i] == pytest.approx(np.hypot(a1, b1) / amp[i], rel=1e-4)
        e = amp[i] * np.sin(w * tt) - tau
        assert err[i] == pytest.approx(np.sqrt(np.mean(e**2) / np.mean((amp[i] * np.sin(w * tt)) ** 2)), rel=1e-3)


def test_controller_csv_compares_both_at_every_amplitude(reference, paper):
    c = read_csv(reference / "results" / "controller.csv")
    amps = list(paper.experiment.torque_amplitudes_Nm)
    for ctrl in controller.CONTROLLERS:
        rows = [i for i, x in enumerate(c["controller"]) if x == ctrl]
        assert [float(c["amplitude_Nm"][i]) for i in rows] == amps
        for i in rows:
            assert np.isfinite(float(c["bandwidth_3dB_Hz"][i])) and float(c["phase_margin_deg"][i]) > 0
    # at the fixed design's own amplitude both controllers are the same controller
    design = paper.experiment.control_fixed_design_Nm
    same = [i for i, a in enumerate(c["amplitude_Nm"]) if float(a) == design]
    assert len(same) == 2 and c["bandwidth_3dB_Hz"][same[0]] == c["bandwidth_3dB_Hz"][same[1]]


def _saturated_loop(nsee, J, D, motor, A, f, gains, samples=4001):
    """tau_hb, u and theta' over the last period of the loop within ``motor``'s limits, by DOP853.

    Written from the stage's stated rules, not from the kernel: u clipped to the peak torque and the
    torque-speed line |u / stall + v / no_load| <= 1; the integrator held while u is clipped the
    way integrating would push it.
    """
    Kp, Ki, Kd = gains
    w, T = 2 * np.pi * f, 1 / f
    periods = max(torque_control.CONTROL_PERIODS, int(np.ceil(torque_control.CONTROL_MIN_TIME_S / T)))

    def command(t, y):
        th, v, z = y
        e = A * np.sin(w * t) - nsee.torque(th)
        u = Kp * e + Ki * z + Kd * (A * w * np.cos(w * t) - nsee.stiffness(th) * v)
        hi = min(motor.peak_torque, motor.stall_torque * (1 - v / motor.no_load_speed))
        lo = max(-motor.peak_torque, -motor.stall_torque * (1 + v / motor.no_load_speed))
        return e, u, float(np.clip(u, lo, hi))

    def rhs(t, y):
        th, v, _ = y
        e, u, u_sat = command(t, y)
        held = u_sat != u and Ki * e * (u - u_sat) > 0
        return [v, (u_sat - D * v - nsee.torque(th)) / J, 0.0 if held else e]

    t = np.linspace((periods - 1) * T, periods * T, samples)
    sol = solve_ivp(
        rhs,
        (0, periods * T),
        [0.0, 0.0, 0.0],
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        t_eval=t,
        max_step=T / 400 if np.isfinite(motor.peak_torque) else np.inf,
    )
    u = np.array([command(ti, yi)[2] for ti, yi in zip(t, sol.y.T)])
    return t, nsee.torque(sol.y[0]), u, sol.y[1]


def test_within_a_drives_limits_the_reported_bandwidth_is_one_the_drive_delivers(tmp_path, paper):
    # a drive with a torque-speed line that binds: the bandwidth is read under its limits, and a
    # direct simulation with saturation at that frequency has the -3 dB gain and the drive's torque
    toml = tmp_path / "driven.toml"
    toml.write_text(
        PAPER_TOML.read_text()
        + "\n[motor]\npeak_torque_Nm = 20\ncontinuous_torque_Nm = 10\nstall_torque_Nm = 30\nno_load_speed_rpm = 600\n"
    )
    params = params_mod.load(toml)
    out = controller.build(params)
    rows = read_csv_text(out["controller.csv"])
    i = next(
        k for k, (a, c) in enumerate(zip(rows["amplitude_Nm"], rows["controller"])) if a == "9.0" and c == "scheduled"
    )
    assert rows["motor"][i] == "limited" and rows["bandwidth_status"][i] == "found"
    f = float(rows["bandwidth_3dB_Hz"][i])
    gains = tuple(float(rows[k][i]) for k in ("Kp", "Ki_per_s", "Kd_s"))
    t, tau, u, v = _saturated_loop(
        params.nsee, params.actuator.J_act, params.actuator.D_act, params.motor, 9.0, f, gains
    )
    w = 2 * np.pi * f
    a1, b1 = 2 * np.mean(tau[:-1] * np.cos(w * t[:-1])), 2 * np.mean(tau[:-1] * np.sin(w * t[:-1]))
    assert 20 * np.log10(np.hypot(a1, b1) / 9.0) == pytest.approx(-3.0, abs=0.02)
    assert float(rows["bandwidth_peak_torque_Nm"][i]) == pytest.approx(np.max(np.abs(u)), rel=1e-3)
    assert float(rows["bandwidth_peak_speed_rad_s"][i]) == pytest.approx(np.max(np.abs(v)), rel=1e-3)
    assert 0 < float(rows["bandwidth_saturated_share"][i]) < 1


def test_without_a_drive_each_bandwidth_states_the_torque_it_needs(reference, paper):
    # the unlimited loop's peak torque at its bandwidth, against DOP853 without limits
    rows = read_csv(reference / "results" / "controller.csv")
    assert set(rows["motor"]) == {"unlimited"}
    i = rows["amplitude_Nm"].index("15.0")
    f = float(rows["bandwidth_3dB_Hz"][i])
    unlimited = Motor(peak_torque=np.inf, continuous_torque=np.inf, stall_torque=np.inf, no_load_speed=np.inf)
    gains = tuple(float(rows[k][i]) for k in ("Kp", "Ki_per_s", "Kd_s"))
    _, _, u, v = _saturated_loop(paper.nsee, paper.actuator.J_act, paper.actuator.D_act, unlimited, 15.0, f, gains)
    assert float(rows["bandwidth_peak_torque_Nm"][i]) == pytest.approx(np.max(np.abs(u)), rel=1e-3)
    assert float(rows["bandwidth_peak_torque_Nm"][i]) > 15.0  # far above what the paper ever applies
