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
CONTROL_MIN_TIME_S), by RK4 (pipeline.solvers.simulation_kernel). Over the last period: the closed-loop
gain and phase of the first harmonic of tau_hb, and the RMS tracking error
relative to RMS(tau_ref). The -3 dB bandwidth is where the gain first falls
below -3 dB (interpolated in log frequency); the stability margins are
those of the loop C P at the frozen A of each amplitude, from the roots of
its crossover polynomials (``stability_margins``; python-control's
margins are the tests' oracle).

Writes ``controller.csv`` (per amplitude and controller) and
``controller_response.csv`` (the closed-loop frequency responses).
"""

import numba
import numpy as np

from pipeline.build import stage
from pipeline.model import elastic_element
from pipeline.model.describing_function import amplitude_from_torque, describing_function_maclaurin, scheduling_grid
from pipeline.model.result_names import PAPER_DF
from pipeline.solvers import simulation_kernel
from pipeline.solvers.simulate import RAD_PER_STEP, fastest_natural_frequency

WRITES = {
    "controller.csv": "per amplitude and controller (`scheduled` on A, `fixed` at one A): the PID gains, the closed-loop -3 dB bandwidth with its `bandwidth_status` (`found`, `above_range`, `below_range` of the simulated frequencies) and RMS tracking error on the exact nonlinear model, the gain and phase margins at frozen A (`inf`: no crossover), and `closed_loop` (`bounded` or `diverged`)",
    "controller_response.csv": "the closed-loop frequency responses behind it: gain, phase, RMS error per amplitude, controller and frequency",
}
READS = ()

CONTROL_PERIODS = 2
CONTROL_MIN_TIME_S = 0.3  # the designed poles decay by exp(-56) in this time
RESPONSE_POINTS = 21  # log-spaced closed-loop frequencies, w/5 .. 3 w
DEFLECTION_MARGIN = 1.5
CONTROLLERS = ("scheduled", "fixed")


def pid_gains(N, J, D, omega_c, zeta):
    """(Kp, Ki, Kd) placing the closed loop at (s + w)(s^2 + 2 zeta w s + w^2)."""
    N = np.asarray(N, dtype=float)
    w = omega_c
    return J * (1 + 2 * zeta) * w**2 / N - 1, J * w**3 / N, (J * (1 + 2 * zeta) * w - D) / N


def stability_margins(N, J, D, gains):
    """(gain margin [dB], phase margin [deg]) of the frozen loop L(s) = C(s) P(s, A); inf if none.

    L(i w) = num / den with num = N (Ki - Kd w^2 + i Kp w) and den =
    i w (N - J w^2 + i D w). In x = w^2, |L| = 1 where the cubic
    |num|^2 - |den|^2 vanishes, and L is real (w > 0) where the quadratic
    Im(num conj(den)) / (-N w) does; a positive real root x is a crossover
    at w = sqrt(x). Over its crossings, as python-control's
    stability_margins picks them (the tests' oracle): the gain margin
    nearest instability (smallest |log|L||, over the phase crossovers
    where L < 0) and the phase margin of smallest magnitude.
    """
    Kp, Ki, Kd = (float(g) for g in gains)
    gain_crossovers = np.sqrt(
        _positive_real_roots(
            [-(J**2), (N * Kd) ** 2 - D**2 + 2 * N * J, N**2 * (Kp**2 - 2 * Ki * Kd - 1), (N * Ki) ** 2]
        )
    )
    phase_crossovers = np.sqrt(_positive_real_roots([Kd * J, Kp * D - Ki * J - Kd * N, Ki * N]))

    def loop(w):
        return N * (Ki - Kd * w**2 + 1j * Kp * w) / (1j * w * (N - J * w**2 + 1j * D * w))

    L = loop(phase_crossovers)
    gm = -20 * np.log10(np.abs(L[L.real < 0]))
    pm = np.remainder(np.degrees(np.angle(loop(gain_crossovers))), 360.0) - 180.0
    return (float(gm[np.argmin(np.abs(gm))]) if gm.size else np.inf), (
        float(pm[np.argmin(np.abs(pm))]) if pm.size else np.inf
    )


def _positive_real_roots(coefficients):
    """The positive real roots of the polynomial (highest power first; leading zeros dropped)."""
    c = np.trim_zeros(np.asarray(coefficients, dtype=float), "f")
    r = np.roots(c) if c.size > 1 else np.zeros(0)
    return np.sort(r.real[(np.abs(r.imag) <= 1e-9 * np.maximum(np.abs(r), 1.0)) & (r.real > 0)])


def closed_loop(nsee, J, D, amplitude, omega, gains):
    """Simulate every case; (gain, phase [rad], rms error) over the last period.

    Parameters
    ----------
    amplitude, omega : ndarray (n,)
        Reference amplitude [N m] and frequency [rad/s].
    gains : tuple of ndarray (n,)
        Kp, Ki, Kd of each case.
    """
    Kp, Ki, Kd = (np.asarray(g, dtype=float) for g in gains)
    n = amplitude.size
    T = 2 * np.pi / omega
    periods = np.maximum(CONTROL_PERIODS, np.ceil(CONTROL_MIN_TIME_S / T)).astype(int)
    # the fastest closed-loop pole at the stiffest spring the case can reach
    # (deflection up to DEFLECTION_MARGIN x the static one)
    theta_s = amplitude_from_torque(nsee.law("exact"), amplitude)
    omega_ref = np.maximum(omega, fastest_natural_frequency(nsee, J))
    for i in range(n):
        k = np.max(nsee.stiffness(np.linspace(0.0, min(DEFLECTION_MARGIN * theta_s[i], nsee.peak_deflection), 257)))
        poles = np.roots([J, D + k * Kd[i], k * (1 + Kp[i]), k * Ki[i]])
        omega_ref[i] = max(omega_ref[i], np.max(np.abs(poles)))
    M = np.ceil(omega_ref * T / RAD_PER_STEP).astype(int)
    sums = np.empty(
        (n, 4)
    )  # the RK4 loop (pipeline.solvers.simulation_kernel): last period's sums of each case's M * periods steps
    simulation_kernel.closed_loop_cases(
        amplitude,
        omega,
        Kp,
        Ki,
        Kd,
        M,
        T / M,
        M * periods,
        J,
        D,
        elastic_element.law_constants(nsee),
        sums,
        numba.get_num_threads(),
    )
    c_acc, s_acc, e_acc, r_acc = sums.T
    # rectangle sums over the last period: exact for the periodic steady state's harmonics;
    # a closed loop that diverged is NaN there: recorded by build(), not warned about
    with np.errstate(over="ignore", invalid="ignore"):
        a1, b1 = 2 * c_acc / M, 2 * s_acc / M  # tau_hb ~ b1 sin + a1 cos
        return np.hypot(a1, b1) / amplitude, np.arctan2(a1, b1), np.sqrt(e_acc / r_acc)


def bandwidth_3db(freq_hz, gain):
    """(frequency [Hz], status): where the gain first falls below -3 dB, log-interpolated.

    Status "found"; "above_range" if the gain stays at or above -3 dB over
    every simulated frequency; "below_range" if it is below -3 dB at the
    lowest one (NaN for both).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        g = 20 * np.log10(gain)
    below = np.flatnonzero(~(g >= -3.0))  # a diverged case (NaN) counts as below
    if not below.size:
        return np.nan, "above_range"
    if below[0] == 0:
        return np.nan, "below_range"
    i = below[0]
    x = np.log(freq_hz[i - 1 : i + 1])
    return float(np.exp(np.interp(-3.0, g[i - 1 : i + 1][::-1], x[::-1]))), "found"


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
    g, ph, err = closed_loop(nsee, J, D, cases_a, 2 * np.pi * cases_f, gains)
    ctrl = np.repeat(np.array(CONTROLLERS), amps.size * f.size)
    response = {
        "amplitude_Nm": cases_a,
        "controller": ctrl,
        "freq_Hz": cases_f,
        "gain_dB": 20 * np.log10(g),
        "phase_deg": np.degrees(ph),
        "rms_error_rel": err,
    }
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
        )
    }
    for c, K in zip(CONTROLLERS, (scheduled, fixed)):
        for i, a in enumerate(amps):
            sel = (ctrl == c) & (cases_a == a)
            at = sel & np.isclose(cases_f, exp.control_tracking_freq_Hz)
            gm, pm = stability_margins(N_amp[i], J, D, tuple(k[i] for k in K))
            finite = bool(np.all(np.isfinite(g[sel]) & np.isfinite(err[sel])))
            row = (
                a,
                c,
                A_amp[i],
                K[0][i],
                K[1][i],
                K[2][i],
                *bandwidth_3db(cases_f[sel], g[sel]),
                float(err[at][0]),
                exp.control_tracking_freq_Hz,
                gm,
                pm,
                "bounded" if finite else "diverged",
            )
            for key, value in zip(summary, row):
                summary[key].append(value)
    return {
        "controller.csv": stage.csv_text({k: np.array(v) for k, v in summary.items()}),
        "controller_response.csv": stage.csv_text(response),
    }


if __name__ == "__main__":
    stage.main(build)
