"""A PID torque loop around the NSEA: its design, its margins and its closed-loop response.

Beyond the paper. The plant at frozen DF amplitude A is eq. (lpv),
P(s, A) = N / (J s^2 + D s + N). ``pid_gains`` places the closed loop's
poles at J (s + w)(s^2 + 2 zeta w s + w^2) for u = Kp e + Ki int e + Kd de/dt
on e = tau_ref - tau_hb; ``stability_margins`` are those of the loop C P at
the frozen A, from the roots of its crossover polynomials. ``closed_loop``
runs the loop on the exact nonlinear model (eq. tns) from rest, by the
compiled RK4 of ``closed_loop_cases``, and measures the last period's first
harmonic and tracking error; ``bandwidth_3db`` reads the -3 dB frequency off
a sampled response. pipeline.stages.controller compares a scheduled and a
fixed-gain design with them.

Shared parameters
-----------------
N : float or ndarray
    The DF stiffness N_tau(A) [N m/rad] the loop is designed or judged at.
J, D : float
    Inertia [kg m^2] and damping [N m s/rad].
nsee : pipeline.model.elastic_element.NSEE
    The element whose exact law the loop runs on.
gains : tuple
    (Kp, Ki, Kd).
motor : pipeline.model.motor.Motor or None
    The drive whose limits bound tau_act; None: unlimited.
"""

import math

import numba
import numpy as np
from numba import njit, prange

from pipeline.model import elastic_element
from pipeline.model.describing_function import amplitude_from_torque
from pipeline.model.elastic_element import compiled_stiffness, compiled_torque
from pipeline.solvers.simulate import RAD_PER_STEP, fastest_natural_frequency

BANDWIDTH_ITERATIONS = 6  # regula falsi steps inside a bracket of the sampled response
FREE_DRIVE = np.full(4, np.inf)  # closed_loop_cases' drive without limits
CONTROL_PERIODS = 2  # simulated periods of the reference (at least CONTROL_MIN_TIME_S)
CONTROL_MIN_TIME_S = 0.3  # the designed poles decay by exp(-56) in this time
# the step rule's stiffest spring: at up to this many times the static deflection
DEFLECTION_MARGIN = 1.5


def pid_gains(N, J, D, omega_c, zeta):
    """(Kp, Ki, Kd) placing the closed loop at (s + w)(s^2 + 2 zeta w s + w^2).

    Parameters
    ----------
    omega_c : float
        w [rad/s], the placed poles' natural frequency.
    zeta : float
        Damping ratio of the complex pair.

    Returns
    -------
    tuple of float or ndarray
        Kp, Ki, Kd, each of N's shape.
    """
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

    Returns
    -------
    (float, float)
        Gain margin [dB] and phase margin [deg]; inf where there is no crossover.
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


LOOP_MEASURES = (
    "gain",
    "phase_rad",
    "rms_error_rel",
    "peak_torque_Nm",
    "rms_torque_Nm",
    "peak_speed_rad_s",
    "peak_power_W",
    "saturated_share",
)


def drive_limits(motor):
    """closed_loop_cases' drive array of a pipeline.model.motor.Motor (None: no limits).

    Returns
    -------
    ndarray, shape (4,)
        Peak torque, stall torque, no-load speed, maximum speed; inf where absent.
    """
    if motor is None:
        return FREE_DRIVE.copy()
    line = motor.max_speed is None
    return np.array(
        [
            motor.peak_torque,
            motor.stall_torque if line else np.inf,
            motor.no_load_speed if line else np.inf,
            np.inf if line else motor.max_speed,
        ]
    )


def closed_loop(nsee, J, D, amplitude, omega, gains, motor=None):
    """Simulate every case within the drive's limits; the last period's measures (LOOP_MEASURES).

    Parameters
    ----------
    amplitude, omega : ndarray (n,)
        Reference amplitude [N m] and frequency [rad/s].
    gains : tuple of ndarray (n,)
        Kp, Ki, Kd of each case.

    Returns
    -------
    dict of ndarray, each shape (n,)
        ``gain`` and ``phase_rad``: the first harmonic of tau_hb against
        tau_ref; ``rms_error_rel``: the RMS tracking error relative to
        RMS(tau_ref) (these three NaN where the loop diverged); the drive's
        peak and RMS torque [N m], peak speed [rad/s] and peak mechanical
        power [W]; and the share of the period the command was at a bound.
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
    sums = np.empty((n, 9))  # the RK4 loop (closed_loop_cases): last period's sums of each case's M * periods steps
    closed_loop_cases(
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
        drive_limits(motor),
        sums,
        numba.get_num_threads(),
    )
    c_acc, s_acc, e_acc, r_acc, u_peak, u_sq, v_peak, at_bound, p_peak = sums.T
    # rectangle sums over the last period: exact for the periodic steady state's harmonics;
    # a closed loop that diverged is NaN there: recorded by build(), not warned about
    with np.errstate(over="ignore", invalid="ignore"):
        a1, b1 = 2 * c_acc / M, 2 * s_acc / M  # tau_hb ~ b1 sin + a1 cos
        values = (
            np.hypot(a1, b1) / amplitude,
            np.arctan2(a1, b1),
            np.sqrt(e_acc / r_acc),
            u_peak,
            np.sqrt(u_sq / M),
            v_peak,
            p_peak,
            at_bound / M,
        )
    return dict(zip(LOOP_MEASURES, values))


def bandwidth_3db(freq_hz, gain):
    """(bracket (f_lo, f_hi) [Hz], status): where the gain first falls below -3 dB.

    Status "found"; "above_range" if the gain stays at or above -3 dB over
    every simulated frequency; "below_range" if it is below -3 dB at the
    lowest one (a NaN bracket for both). ``refine_bandwidth`` finds the
    frequency inside the bracket.

    Parameters
    ----------
    freq_hz : ndarray
        Increasing frequencies [Hz].
    gain : ndarray
        Closed-loop gain (ratio) at each; NaN for a loop that diverged.

    Returns
    -------
    ((float, float), str)
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        g = 20 * np.log10(gain)
    below = np.flatnonzero(~(g >= -3.0))  # a diverged case (NaN) counts as below
    if not below.size:
        return (np.nan, np.nan), "above_range"
    if below[0] == 0:
        return (np.nan, np.nan), "below_range"
    i = below[0]
    return (float(freq_hz[i - 1]), float(freq_hz[i])), "found"


def refine_bandwidth(nsee, J, D, amplitude, freq_lo, freq_hi, gains, motor=None):
    """The -3 dB frequencies [Hz] inside brackets [freq_lo, freq_hi], on the simulated gain.

    The Illinois variant of regula falsi on gain [dB] + 3 against log
    frequency, every case at once (one ``closed_loop`` run per iteration),
    BANDWIDTH_ITERATIONS times: it keeps the bracket, so a gain that falls
    steeply or jumps (where the drive saturates) is still bracketed, where
    interpolating the sampled response is off.

    Parameters
    ----------
    amplitude, freq_lo, freq_hi : ndarray (n,)
        Reference amplitude [N m], and frequencies [Hz] at which the gain is
        at or above, and below, -3 dB.
    gains : tuple of ndarray (n,)
        Kp, Ki, Kd of each case.

    Returns
    -------
    ndarray (n,)
    """

    def excess(log_f):
        gain = closed_loop(nsee, J, D, amplitude, 2 * np.pi * np.exp(log_f), gains, motor)["gain"]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.nan_to_num(20 * np.log10(gain) + 3.0, nan=-np.inf, neginf=-np.inf)  # diverged: below

    a, b = np.log(freq_lo), np.log(freq_hi)
    fa, fb = excess(a), excess(b)
    side = np.zeros(a.size)
    for _ in range(BANDWIDTH_ITERATIONS):
        with np.errstate(invalid="ignore", divide="ignore"):
            c = np.where(np.isfinite(fa) & np.isfinite(fb), (a * fb - b * fa) / (fb - fa), 0.5 * (a + b))
        c = np.where((c > np.minimum(a, b)) & (c < np.maximum(a, b)), c, 0.5 * (a + b))
        fc = excess(c)
        above = fc >= 0
        # Illinois: halve the end that stays, so that a one-sided approach still converges
        fb = np.where(above & (side == 1), 0.5 * fb, fb)
        fa = np.where(~above & (side == -1), 0.5 * fa, fa)
        a, fa = np.where(above, c, a), np.where(above, fc, fa)
        b, fb = np.where(above, b, c), np.where(above, fb, fc)
        side = np.where(above, 1, -1)
    return np.exp(np.where(np.abs(fa) <= np.abs(fb), a, b))


@njit(cache=True, inline="always")
def _pid_rhs(theta, v, z, t, A, w, kp, ki, kd, J, D, law, drive):
    # (z', theta'', u, the unbounded command): u = Kp e + Ki z + Kd de/dt within the drive's bounds at speed v, de/dt =
    # dtau_ref/dt - k_ns(theta) theta'; z' = e but held while the command is saturated the way
    # integrating would push it (conditional integration, the anti-windup)
    tau = compiled_torque(theta, law)
    e = A * math.sin(w * t) - tau
    u_cmd = kp * e + ki * z + kd * (A * w * math.cos(w * t) - compiled_stiffness(theta, law) * v)
    peak, stall, no_load, max_speed = drive[0], drive[1], drive[2], drive[3]
    hi, lo = peak, -peak
    if stall < math.inf:  # the torque-speed line: |u / stall + v / no_load| <= 1
        hi = min(hi, stall * (1.0 - v / no_load))
        lo = max(lo, -stall * (1.0 + v / no_load))
    if v >= max_speed:  # a plain speed limit: no torque along the motion past it
        hi = min(hi, 0.0)
    if v <= -max_speed:
        lo = max(lo, 0.0)
    u = min(max(u_cmd, lo), hi)
    dz = e
    if (u_cmd > hi and ki * e > 0) or (u_cmd < lo and ki * e < 0):
        dz = 0.0
    return dz, (u - D * v - tau) / J, u, u_cmd


@njit(cache=True, parallel=True)
def closed_loop_cases(amplitude, omega, Kp, Ki, Kd, M, h, steps, J, D, law, drive, out, threads):
    """PID torque loops on the exact model from rest, within a drive's limits: the last period's sums.

    J theta'' + D theta' + tau_ns(theta) = u, u = Kp e + Ki z + Kd (dtau_ref/dt
    - k_ns(theta) theta') within the drive's bounds (``_pid_rhs``), z' = e =
    tau_ref - tau_ns(theta) unless held by the anti-windup, tau_ref =
    amplitude sin(omega t); classical RK4 (rk4.rk4_step's stages) for
    ``steps`` steps of ``h``, the last ``M`` of them (one period) summed.

    Parameters
    ----------
    amplitude, omega, Kp, Ki, Kd, h : ndarray, shape (n,)
        Reference amplitude [N m], frequency [rad/s], PID gains, step [s].
    M, steps : ndarray of int, shape (n,)
        Steps per period, and in all.
    J, D : float
        Inertia [kg m^2] and damping [N m s/rad].
    law : ndarray, shape (6,)
        law_constants of the NSEE.
    drive : ndarray, shape (4,)
        Peak torque [N m], stall torque [N m], no-load speed [rad/s] and
        maximum speed [rad/s]; inf where the drive has no such limit.
    out : ndarray, shape (n, 9)
        Filled with the last period's sums at the step ends: tau_hb cos(omega
        t), tau_hb sin(omega t), (tau_ref - tau_hb)^2, tau_ref^2, then the
        largest |u|, the sum of u^2, the largest |theta'|, the steps at a
        bound, and the largest |u theta'| (the first three NaN where the loop
        has overflowed).
    threads : int
        Threads to split the cases over.

    Returns
    -------
    None
        The sums are in ``out``.
    """
    n = amplitude.size
    for t in prange(threads):
        for i in range(t, n, threads):
            A, w, kp, ki, kd, hi = amplitude[i], omega[i], Kp[i], Ki[i], Kd[i], h[i]
            h2, h6 = 0.5 * hi, hi / 6.0
            last = steps[i] - M[i]
            theta, v, z = 0.0, 0.0, 0.0
            c_acc, s_acc, e_acc, r_acc, tau_k = 0.0, 0.0, 0.0, 0.0, 0.0
            u_peak, u_sq, v_peak, at_bound, p_peak = 0.0, 0.0, 0.0, 0.0, 0.0
            for k in range(steps[i]):
                tk = k * hi
                # the four stages at t, t + h/2 (twice) and t + h
                t1, t5, t9 = tk + 0.0 * hi, tk + 0.5 * hi, tk + 1.0 * hi
                e1, a1, _, _ = _pid_rhs(theta, v, z, t1, A, w, kp, ki, kd, J, D, law, drive)
                th2, v2, z2 = theta + h2 * v, v + h2 * a1, z + h2 * e1
                e2, a2, _, _ = _pid_rhs(th2, v2, z2, t5, A, w, kp, ki, kd, J, D, law, drive)
                th3, v3, z3 = theta + h2 * v2, v + h2 * a2, z + h2 * e2
                e3, a3, _, _ = _pid_rhs(th3, v3, z3, t5, A, w, kp, ki, kd, J, D, law, drive)
                th4, v4, z4 = theta + hi * v3, v + hi * a3, z + hi * e3
                e4, a4, _, _ = _pid_rhs(th4, v4, z4, t9, A, w, kp, ki, kd, J, D, law, drive)
                theta = theta + h6 * (v + 2 * v2 + 2 * v3 + v4)
                v = v + h6 * (a1 + 2 * a2 + 2 * a3 + a4)
                z = z + h6 * (e1 + 2 * e2 + 2 * e3 + e4)
                tk1 = tk + hi
                tau_k = compiled_torque(theta, law)
                if k >= last:
                    ref_k = A * math.sin(w * tk1)
                    c_acc += tau_k * math.cos(w * tk1)
                    s_acc += tau_k * math.sin(w * tk1)
                    e_acc += (ref_k - tau_k) * (ref_k - tau_k)
                    r_acc += ref_k * ref_k
                    _, _, u_k, u_free = _pid_rhs(theta, v, z, tk1, A, w, kp, ki, kd, J, D, law, drive)
                    u_peak = max(u_peak, abs(u_k))
                    u_sq += u_k * u_k
                    v_peak = max(v_peak, abs(v))
                    p_peak = max(p_peak, abs(u_k * v))
                    if u_k != u_free:
                        at_bound += 1.0
                elif not math.isfinite(tau_k):
                    break
            if not (math.isfinite(tau_k) and math.isfinite(c_acc) and math.isfinite(s_acc) and math.isfinite(e_acc)):
                c_acc, s_acc, e_acc = math.nan, math.nan, math.nan  # an overflowed loop
            out[i, 0], out[i, 1], out[i, 2], out[i, 3] = c_acc, s_acc, e_acc, r_acc
            out[i, 4], out[i, 5], out[i, 6], out[i, 7], out[i, 8] = u_peak, u_sq, v_peak, at_bound, p_peak
