"""Stage: a DF-scheduled torque controller against a fixed-gain one.

Beyond the paper. The plant at frozen DF amplitude A is eq. (lpv),
P(s, A) = N / (J s^2 + D s + N), N = N_tau(A). A PID torque controller,
u = tau_act = Kp e + Ki int e + Kd de/dt on e = tau_ref - tau_hb, is
designed at each A by pole placement: the closed-loop characteristic
polynomial J s^3 + (D + N Kd) s^2 + N (1 + Kp) s + N Ki is made
J (s + w)(s^2 + 2 zeta w s + w^2), w = 2 pi control_bandwidth_Hz, so

    Kd = (J (1 + 2 zeta) w - D) / N,  Kp = J (1 + 2 zeta) w^2 / N - 1,
    Ki = J w^3 / N.

Why pole placement: the plant is second order and known in closed form at
every A, so the gains that put the closed loop at the same poles for every
A follow exactly, and scheduling on A undoes the stiffness change of the
NSEE (in the DF model) instead of trading margins for it, as a loop shape
would. The scheduled controller interpolates the gains linearly over the A
grid of results/lpv.json's construction (pipeline.model.describing_function.scheduling_grid), scheduled by
the reference amplitude through eq. (nr); the fixed-gain one keeps the
gains designed at control_fixed_design_Nm.

Both are simulated in closed loop on the exact nonlinear physical model
(eq. tns), not on the DF model: J theta'' + D theta' + tau_ns(theta) = u,
with de/dt = dtau_ref/dt - k_ns(theta) theta' (eq. kns), from rest, for
CONTROL_PERIODS periods of tau_ref = A_ref sin(omega t) (at least
CONTROL_MIN_TIME_S), by RK4 (pipeline.solvers.torque_control). Over the last period: the closed-loop
gain and phase of the first harmonic of tau_hb, and the RMS tracking error
relative to RMS(tau_ref). The -3 dB bandwidth is where the gain first falls
below -3 dB (bracketed on the sampled response, then found on the simulated gain by the Illinois regula falsi); the stability margins are
those of the loop C P at the frozen A of each amplitude, from the roots of
its crossover polynomials (``stability_margins``; python-control's
margins are the tests' oracle).

With a [motor] table the loop runs within the drive's limits
(pipeline.model.motor): tau_act is clipped to the peak torque and the
torque-speed line (or held from pushing past a plain maximum speed), and
the integrator is held while the command is saturated the way integrating
would push it (conditional integration: the simplest anti-windup that
needs no tuning of its own). The bandwidth is then the one under the
limits. Either way each row says what the drive delivers at that
bandwidth, from one more run there: peak and RMS torque, peak speed, peak
mechanical power and the share of the period at a bound (0 without limits:
then these are what a drive would need).

Writes ``controller.csv`` (per amplitude and controller) and
``controller_response.csv`` (the closed-loop frequency responses).
"""

import numpy as np

from pipeline.build import stage
from pipeline.model.describing_function import amplitude_from_torque, describing_function_maclaurin, scheduling_grid
from pipeline.model.result_names import PAPER_DF
from pipeline.solvers.torque_control import (
    bandwidth_3db,
    closed_loop,
    pid_gains,
    refine_bandwidth,
    stability_margins,
)

DRIVE_MEASURES = ("peak_torque_Nm", "rms_torque_Nm", "peak_speed_rad_s", "peak_power_W", "saturated_share")

WRITES = {
    "controller.csv": "per amplitude and controller (`scheduled` on A, `fixed` at one A): the PID gains, the closed-loop -3 dB bandwidth with its `bandwidth_status` (`found`, `above_range`, `below_range` of the simulated frequencies) and RMS tracking error on the exact nonlinear model, within the drive's limits where the params file has a [motor] table (`motor`: `limited` or `unlimited`), the gain and phase margins at frozen A (`inf`: no crossover; a negative gain margin is a conditionally stable loop's gain-reduction margin), `closed_loop` (`bounded` or `diverged`), the largest closed-loop gain below that bandwidth (`peak_gain_dB`: the loop's resonant peaking), and what the drive delivers at that bandwidth (`bandwidth_peak_torque_Nm`, `bandwidth_rms_torque_Nm`, `bandwidth_peak_speed_rad_s`, `bandwidth_peak_power_W`, `bandwidth_saturated_share` of the period at a bound; NaN where no bandwidth was found)",
    "controller_response.csv": "the closed-loop frequency responses behind it: gain, phase, RMS error, and the drive's peak and RMS torque, peak speed, peak power and saturated share, per amplitude, controller and frequency",
}
READS = ()

RESPONSE_POINTS = 21  # log-spaced closed-loop frequencies, w/5 .. 3 w
CONTROLLERS = ("scheduled", "fixed")


def build(params):
    exp, nsee = params.experiment, params.nsee
    J, D = params.actuator.J_act, params.actuator.D_act
    w_c = 2 * np.pi * exp.control_bandwidth_Hz
    zeta = exp.control_damping
    A_grid, N_grid = scheduling_grid(params.nsee, params.experiment.torque_amplitudes_Nm)
    K_grid = pid_gains(N_grid, J, D, w_c, zeta)
    amps = np.array(exp.torque_amplitudes_Nm)
    law = nsee.law(PAPER_DF[1])
    A_amp = amplitude_from_torque(law, amps)
    scheduled = [np.interp(A_amp, A_grid, k) for k in K_grid]
    A_fix = amplitude_from_torque(law, np.array([exp.control_fixed_design_Nm]))
    fixed = [
        np.full(amps.size, float(k[0])) for k in pid_gains(describing_function_maclaurin(nsee, A_fix), J, D, w_c, zeta)
    ]
    f = np.geomspace(0.2 * exp.control_bandwidth_Hz, 3 * exp.control_bandwidth_Hz, RESPONSE_POINTS)
    f = np.unique(np.concatenate([f, [exp.control_tracking_freq_Hz]]))
    cases_a = np.tile(np.repeat(amps, f.size), 2)
    cases_f = np.tile(np.tile(f, amps.size), 2)
    gains = [np.concatenate([np.repeat(s, f.size), np.repeat(x, f.size)]) for s, x in zip(scheduled, fixed)]
    run = closed_loop(nsee, J, D, cases_a, 2 * np.pi * cases_f, gains, params.motor)
    g, err = run["gain"], run["rms_error_rel"]
    ctrl = np.repeat(np.array(CONTROLLERS), amps.size * f.size)
    response = {
        "amplitude_Nm": cases_a,
        "controller": ctrl,
        "freq_Hz": cases_f,
        "gain_dB": 20 * np.log10(g),
        "phase_deg": np.degrees(run["phase_rad"]),
        "rms_error_rel": err,
    } | {key: run[key] for key in DRIVE_MEASURES}
    N_amp = describing_function_maclaurin(nsee, A_amp)
    summary = {
        k: []
        for k in (
            "amplitude_Nm",
            "controller",
            "A_rad",
            "Kp",
            "Ki_per_s",
            "Kd_s",
            "bandwidth_3dB_Hz",
            "bandwidth_status",
            "rms_error_rel",
            "tracking_freq_Hz",
            "gain_margin_dB",
            "phase_margin_deg",
            "closed_loop",
            "motor",
        )
    }
    brackets = []
    for c, K in zip(CONTROLLERS, (scheduled, fixed)):
        for i, a in enumerate(amps):
            sel = (ctrl == c) & (cases_a == a)
            at = sel & np.isclose(cases_f, exp.control_tracking_freq_Hz)
            gm, pm = stability_margins(N_amp[i], J, D, tuple(k[i] for k in K))
            finite = bool(np.all(np.isfinite(g[sel]) & np.isfinite(err[sel])))
            bracket, status = bandwidth_3db(cases_f[sel], g[sel])
            brackets.append(bracket)
            row = (
                a,
                c,
                A_amp[i],
                K[0][i],
                K[1][i],
                K[2][i],
                np.nan,  # refined below, all rows at once
                status,
                float(err[at][0]),
                exp.control_tracking_freq_Hz,
                gm,
                pm,
                "bounded" if finite else "diverged",
                "unlimited" if params.motor is None else "limited",
            )
            for key, value in zip(summary, row):
                summary[key].append(value)
    summary["bandwidth_3dB_Hz"] = _refined(params, summary, np.array(brackets), scheduled, fixed)
    summary["peak_gain_dB"] = _peak_gains(response, summary)
    summary |= _at_bandwidth(params, summary, scheduled, fixed)
    return {
        "controller.csv": stage.csv_text({k: np.array(v) for k, v in summary.items()}),
        "controller_response.csv": stage.csv_text(response),
    }


def _peak_gains(response, summary):
    """Each row's largest closed-loop gain [dB] over the simulated frequencies up to its bandwidth (all where none was found)."""
    out = []
    for a, c, bw in zip(summary["amplitude_Nm"], summary["controller"], summary["bandwidth_3dB_Hz"]):
        sel = (response["amplitude_Nm"] == a) & (response["controller"] == c)
        sel &= response["freq_Hz"] <= bw if np.isfinite(bw) else True
        gain = response["gain_dB"][sel]
        out.append(float(np.nanmax(gain)) if np.isfinite(gain).any() else np.nan)
    return np.array(out)


def _refined(params, summary, brackets, scheduled, fixed):
    """Each row's -3 dB frequency [Hz] inside its bracket of the sampled response (NaN where none)."""
    found = np.isfinite(brackets[:, 0])
    gains = [np.concatenate([s, x])[found] for s, x in zip(scheduled, fixed)]
    bw = np.full(found.size, np.nan)
    bw[found] = refine_bandwidth(
        params.nsee,
        params.actuator.J_act,
        params.actuator.D_act,
        np.array(summary["amplitude_Nm"])[found],
        brackets[found, 0],
        brackets[found, 1],
        gains,
        params.motor,
    )
    return bw


def _at_bandwidth(params, summary, scheduled, fixed):
    """What the drive delivers at each row's bandwidth: one more closed-loop run there (DRIVE_MEASURES)."""
    bw = np.array(summary["bandwidth_3dB_Hz"])
    found = np.isfinite(bw)
    gains = [np.concatenate([s, x])[found] for s, x in zip(scheduled, fixed)]
    amplitude = np.array(summary["amplitude_Nm"])[found]
    run = closed_loop(
        params.nsee, params.actuator.J_act, params.actuator.D_act, amplitude, 2 * np.pi * bw[found], gains, params.motor
    )
    out = {}
    for key in DRIVE_MEASURES:
        column = np.full(bw.size, np.nan)
        column[found] = run[key]
        out[f"bandwidth_{key}"] = column
    return out


if __name__ == "__main__":
    stage.main(build)
