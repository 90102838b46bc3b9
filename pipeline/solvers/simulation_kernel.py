"""The compiled inner loop of pipeline.solvers.simulate: each case run until it stops.

Sec. IV: J_act theta'' + D_act theta' + tau_hb(theta) = A_tau sin(omega t),
tau_hb the exact law of eq. (tns) for a physical case or N theta (eq. df)
for a describing-function one, integrated by classical RK4 at M steps per
input period, the energy integral q = int tau_hb^2 dt and the mean integral
int theta dt riding along. At every period end the case's settling test
(``_settle``: the period-P map's fixed point, or the gain over three windows
of P periods, P = 1 .. MAX_SUBHARMONIC) decides whether it stops.

With ``shoot``, a case whose state moves by at most SHOOT_FROM of its range
in a period is not left to wait: its next period carries the period map's
Jacobian, and Newton on that map (``_shoot``) solves for the fixed point
x*. The run stops there, settled, where x* is asymptotically stable and
the run's last period-end states close in on it (``_approaches``);
otherwise it goes on, and tries again later.

numba compiles it once per machine (cached beside this file): the cases are
independent, each a scalar loop of a few million steps at most, so a
compiled loop over cases, split across the cores, replaces numpy's
per-operation overhead on arrays that shrink as cases finish. The
arithmetic is pipeline.solvers.simulate's numpy version's, operation for operation
(tests/test_simulate.py holds both to solve_ivp).
"""

import math

import numpy as np
from numba import njit, prange

from pipeline.model.elastic_element import compiled_stiffness, compiled_torque

MAX_SUBHARMONIC = 4  # steady states repeating after up to this many input periods
MIN_PERIODS = 3  # the window [T, 2T] of eq. (gain) and one period to compare with
SUBHARMONIC_MIN_CHANGE = 1e-3  # a P > 1 state differs after one period by this much of its range
# Shooting (settle by Newton on the period map, simulate(shoot=True)):
SHOOT_FROM = 0.3  # tried once the state moves by at most this much of its range in one period
SHOOT_REACH = 1.0  # the fixed point at most this far (of its range) from the run's state
SHOOT_ITERATIONS = 6
SHOOT_WAIT = 4  # periods before a failed try is tried again (or half the periods run, if more)

# Columns of a trace sample.
SAMPLE_COLUMNS = ("t_s", "tau_act_Nm", "tau_hb_Nm", "theta_rad", "omega_rad_per_s")
# Per-case outcome columns of run_cases.
OUTCOME_COLUMNS = ("gain_window", "gain_steady", "theta_end", "v_end", "deflection_max")
FLAG_COLUMNS = ("steady_periods", "periods", "drifting", "samples", "shooting_periods")


@njit(cache=True, inline="always")
def _nan_max(a, b):
    # numpy's maximum: NaN wins
    if a != a or b != b:
        return math.nan
    return a if a > b else b


@njit(cache=True, inline="always")
def _range_max(r, P):
    # max of r[:P], NaN if any is NaN
    out = r[0]
    for k in range(1, P):
        out = _nan_max(out, r[k])
    return out


@njit(cache=True, inline="always")
def _torque(theta, physical, N, law):
    return compiled_torque(theta, law) if physical else N * theta


@njit(cache=True)
def _settle(p, h_theta, h_v, h_q, h_m, r_theta, r_v, Tj, A_tau, Mh, t_max, on_gain, rtol):
    """(P found, drifting, stop) of one case at the end of its p-th period (simulate._settle_test)."""
    changes = np.empty(MAX_SUBHARMONIC)
    for P in range(1, MAX_SUBHARMONIC + 1):
        changes[P - 1] = _nan_max(
            abs(h_theta[0] - h_theta[P]) / _range_max(r_theta, P), abs(h_v[0] - h_v[P]) / _range_max(r_v, P)
        )
    one_period = changes[0]
    timed_out = p >= 2 and p * Tj >= t_max
    energy_change0, drift0 = 0.0, 0.0
    needed = on_gain or timed_out
    for P in range(1, (MAX_SUBHARMONIC if on_gain else 1) + 1):
        change, moved = 0.0, 0.0
        if needed:
            e0, e1, e2 = h_q[0] - h_q[P], h_q[P] - h_q[2 * P], h_q[2 * P] - h_q[3 * P]
            m0, m1, m2 = h_m[0] - h_m[P], h_m[P] - h_m[2 * P], h_m[2 * P] - h_m[3 * P]
            e_in = 0.5 * A_tau * A_tau * P * Mh
            change = _nan_max(abs(e0 - e1), abs(e1 - e2)) / _nan_max(e0, e_in)
            moved = _nan_max(abs(m0 - m1), abs(m1 - m2)) / (P * Mh * _range_max(r_theta, P))
        if P == 1:
            energy_change0, drift0 = change, moved
        if on_gain:
            changes[P - 1] = _nan_max(change, moved)
    P_found = 0
    for P in range(MAX_SUBHARMONIC, 0, -1):
        least = 3 * P if on_gain else MIN_PERIODS + P - 1
        ok = p >= least and changes[P - 1] <= rtol
        if P > 1:
            ok = ok and one_period > SUBHARMONIC_MIN_CHANGE
        if ok:
            P_found = P
    drifts = p >= 3 and energy_change0 <= rtol and drift0 > rtol and P_found == 0
    stop = P_found > 0 or timed_out or (on_gain and drifts)
    return P_found, drifts, stop


@njit(cache=True, inline="always")
def _torque_stiffness(theta, physical, N, law):
    # (tau, d tau / d theta): eq. (tns) and eq. (kns) of the physical model, N theta and N of the DF model
    if not physical:
        return N * theta, N
    return compiled_torque(theta, law), compiled_stiffness(theta, law)


@njit(cache=True, inline="always")
def hill_step(d, w, k1, k2, k3, k4, h, J, D):
    """One RK4 step (rk4.rk4_step's stages) of Hill's equation J d'' + D d' + k d = 0.

    Parameters
    ----------
    d, w : float
        The variation d and its rate d' at the step's start.
    k1, k2, k3, k4 : float
        The stiffness k_ns(theta(t)) [N m/rad] at the four stages.
    h : float
        The step [s].
    J, D : float
        Inertia [kg m^2] and damping [N m s/rad].

    Returns
    -------
    (float, float)
        d and d' at the step's end.
    """
    h2, h6 = 0.5 * h, h / 6.0
    b1 = -(D * w + k1 * d) / J
    d2, w2 = d + h2 * w, w + h2 * b1
    b2 = -(D * w2 + k2 * d2) / J
    d3, w3 = d + h2 * w2, w + h2 * b2
    b3 = -(D * w3 + k3 * d3) / J
    d4, w4 = d + h * w3, w + h * b3
    b4 = -(D * w4 + k4 * d4) / J
    return d + h6 * (w + 2 * w2 + 2 * w3 + w4), w + h6 * (b1 + 2 * b2 + 2 * b3 + b4)


@njit(cache=True, inline="always")
def _stage_torque(theta, physical, N, law, jac):
    # (tau, d tau / d theta where the Jacobian rides along, else 0)
    if jac:
        return _torque_stiffness(theta, physical, N, law)
    return _torque(theta, physical, N, law), 0.0


@njit(cache=True)
def _forcing(A_tau, M):
    """A_tau sin at each step's start, midpoint and end (M, 3): the same every period, so taken once per case."""
    dphi = 2 * np.pi / M
    force = np.empty((M, 3))
    for count in range(M):
        phase = dphi * count
        force[count, 0] = A_tau * math.sin(phase)
        force[count, 1] = A_tau * math.sin(phase + 0.5 * dphi)
        force[count, 2] = A_tau * math.sin(phase + dphi)
    return force


@njit(cache=True)
def _period(
    theta,
    v,
    q,
    qm,
    physical,
    N,
    law,
    A_tau,
    force,
    M,
    h,
    J,
    D,
    jac,
    every,
    c,
    samples,
    n_samples,
    t_offset,
    steps_before,
):
    """One input period of RK4 from (theta, v) at forcing phase 0 (pipeline.solvers.rk4.rk4_step's stages).

    With ``jac``, the same steps linearised alongside: the period map's
    Jacobian (monodromy) of the discrete map itself, for the shooting's
    Newton steps. Returns (theta, v, q, qm, max |theta|, max |v|, samples
    written, m00, m01, m10, m11).
    """
    dphi = 2 * np.pi / M
    h2, h6 = 0.5 * h, h / 6.0
    theta_range, v_range = 0.0, 0.0
    # the perturbations of the two unit starts (d theta, d v), as columns
    p00, p01, p10, p11 = 1.0, 0.0, 0.0, 1.0
    for count in range(M):
        f0, f5, f1 = force[count, 0], force[count, 1], force[count, 2]
        # rk4.rk4_step's stages: the state (theta, v) and the integrands tau^2, theta
        t1, k1 = _stage_torque(theta, physical, N, law, jac)
        a1 = (f0 - D * v - t1) / J
        th2, v2 = theta + h2 * v, v + h2 * a1
        t2, k2 = _stage_torque(th2, physical, N, law, jac)
        a2 = (f5 - D * v2 - t2) / J
        th3, v3 = theta + h2 * v2, v + h2 * a2
        t3, k3 = _stage_torque(th3, physical, N, law, jac)
        a3 = (f5 - D * v3 - t3) / J
        th4, v4 = theta + h * v3, v + h * a3
        t4, k4 = _stage_torque(th4, physical, N, law, jac)
        a4 = (f1 - D * v4 - t4) / J
        if jac:
            # the stages linearised (Hill's equation along them), each column (d theta, d v)
            p00, p10 = hill_step(p00, p10, k1, k2, k3, k4, h, J, D)
            p01, p11 = hill_step(p01, p11, k1, k2, k3, k4, h, J, D)
        q = q + h6 * (t1 * t1 + 2 * (t2 * t2) + 2 * (t3 * t3) + t4 * t4)
        qm = qm + h6 * (theta + 2 * th2 + 2 * th3 + th4)
        theta = theta + h6 * (v + 2 * v2 + 2 * v3 + v4)
        v = v + h6 * (a1 + 2 * a2 + 2 * a3 + a4)
        theta_range = _nan_max(theta_range, abs(theta))
        v_range = _nan_max(v_range, abs(v))
        if every > 0 and (count + 1) % every == 0 and n_samples < samples.shape[1]:
            k = n_samples
            samples[c, k, 0] = t_offset + (steps_before + count + 1) * h
            samples[c, k, 1] = A_tau * math.sin(dphi * (count + 1))
            samples[c, k, 2] = _torque(theta, physical, N, law)
            samples[c, k, 3] = theta
            samples[c, k, 4] = v
            n_samples += 1
    return theta, v, q, qm, theta_range, v_range, n_samples, p00, p01, p10, p11


@njit(cache=True, inline="always")
def _scaled(a, b, r_a, r_b):
    # a state difference against the orbit's ranges, as the settling test measures it
    return _nan_max(abs(a) / r_a, abs(b) / r_b)


@njit(cache=True)
def _shoot(
    theta0, v0, F0, G0, m00, m01, m10, m11, r_theta, r_v, physical, N, law, A_tau, force, M, h, J, D, rtol, samples
):
    """Newton on the period map from the run's state x0 = (theta0, v0), given phi_T(x0) - x0 = (F0, G0) and its monodromy.

    Sec. IV's steady state solved, not waited for: x* with phi_T(x*) = x*,
    each step solving (dphi_T/dx - I) dx = -(phi_T(x) - x) with the
    discrete map's own Jacobian (_period's ``jac``). Gives up where an
    iterate lies farther than SHOOT_REACH of the orbit's range from x0, a
    step does not shrink the residual, or SHOOT_ITERATIONS do not bring it
    to ``rtol`` of the range (the settling test's own criterion, met by
    Newton).

    Returns (x* found and asymptotically stable, both multipliers inside
    the unit circle; periods integrated; theta*, v*; q over x*'s period;
    max |theta| and |v| over it; x*'s monodromy m00, m01, m10, m11).
    """
    theta, v, F, G = theta0, v0, F0, G0
    residual = _scaled(F, G, r_theta, r_v)
    for it in range(SHOOT_ITERATIONS):
        a00, a01, a10, a11 = m00 - 1.0, m01, m10, m11 - 1.0
        det = a00 * a11 - a01 * a10
        if not (det != 0.0 and math.isfinite(det)):
            return False, it, theta, v, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        d_theta = -(a11 * F - a01 * G) / det
        d_v = -(a00 * G - a10 * F) / det
        if _scaled(theta + d_theta - theta0, v + d_v - v0, r_theta, r_v) > SHOOT_REACH:
            return False, it, theta, v, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        theta, v = theta + d_theta, v + d_v
        th1, v1, q, qm, r_theta, r_v, _, m00, m01, m10, m11 = _period(
            theta, v, 0.0, 0.0, physical, N, law, A_tau, force, M, h, J, D, True, 0, 0, samples, 0, 0.0, 0
        )
        F, G = th1 - theta, v1 - v
        new = _scaled(F, G, r_theta, r_v)
        if not new < residual:
            return False, it + 1, theta, v, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        residual = new
        if residual <= rtol:
            trace, det = m00 + m11, m00 * m11 - m01 * m10
            disc = trace * trace - 4 * det
            radius = math.sqrt(abs(det)) if disc < 0 else 0.5 * (abs(trace) + math.sqrt(disc))
            return radius < 1.0, it + 1, theta, v, q, r_theta, r_v, m00, m01, m10, m11
    return False, SHOOT_ITERATIONS, theta, v, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0


@njit(cache=True, inline="always")
def _left_eigenvector(a, b, c, d, lam_re, lam_im):
    # (w0, w1) real parts, (u0, u1) imaginary parts, of w^T (A - lam I) = 0, the larger of its two forms, unit length
    w0, w1, u0, u1 = c, lam_re - a, 0.0, lam_im
    x0, x1, y0, y1 = d - lam_re, -b, -lam_im, 0.0
    if x0 * x0 + x1 * x1 + y0 * y0 > w0 * w0 + w1 * w1 + u1 * u1:
        w0, w1, u0, u1 = x0, x1, y0, y1
    size = math.sqrt(w0 * w0 + w1 * w1 + u0 * u0 + u1 * u1)
    return w0 / size, w1 / size, u0 / size, u1 / size


@njit(cache=True)
def _approaches(h_theta, h_v, theta_s, v_s, m00, m01, m10, m11, r_theta, r_v):
    """Whether the run's last period-end states close in on x*, each nearer than the one before.

    Nearer in the coordinates of x*'s multipliers (the left eigenvectors of
    its monodromy, the state scaled by its ranges): there, near x*, each
    period shrinks the distance by the multipliers' moduli, with no
    transient growth a plain norm would show. A run cycling around another
    attractor of up to MAX_SUBHARMONIC periods, or moving away, fails.
    """
    a, b, c, d = m00, m01 * r_v / r_theta, m10 * r_theta / r_v, m11
    trace, det = a + d, a * d - b * c
    disc = trace * trace - 4 * det
    if disc < 0:
        w = _left_eigenvector(a, b, c, d, 0.5 * trace, 0.5 * math.sqrt(-disc))
        w2 = w
    else:
        w = _left_eigenvector(a, b, c, d, 0.5 * (trace + math.sqrt(disc)), 0.0)
        w2 = _left_eigenvector(a, b, c, d, 0.5 * (trace - math.sqrt(disc)), 0.0)
    before = math.inf
    for k in range(MAX_SUBHARMONIC, -1, -1):  # the oldest first
        x0, x1 = (h_theta[k] - theta_s) / r_theta, (h_v[k] - v_s) / r_v
        if not (math.isfinite(x0) and math.isfinite(x1)):
            continue
        e = 0.0
        for wk in (w, w2):
            e = max(e, math.hypot(wk[0] * x0 + wk[1] * x1, wk[2] * x0 + wk[3] * x1))
        if not e < before:
            return False
        before = e
    return math.isfinite(before)


@njit(cache=True)
def _run_case(
    c,
    physical,
    N,
    A_tau,
    M,
    h,
    t_max,
    theta0,
    v0,
    J,
    D,
    law,
    on_gain,
    rtol,
    shoot,
    every,
    t_offset,
    samples,
    out,
    flags,
):
    """Case c from (theta0, v0) until its settling test (or, with ``shoot``, its shooting) stops it; outcomes into out[c], flags[c]."""
    H = MAX_SUBHARMONIC
    h_theta = np.full(H + 1, np.nan)
    h_v = np.full(H + 1, np.nan)
    h_q = np.full(3 * H + 1, np.nan)
    h_m = np.full(3 * H + 1, np.nan)
    r_theta = np.full(H, np.nan)
    r_v = np.full(H, np.nan)
    theta, v, q, qm = theta0, v0, 0.0, 0.0
    h_theta[0], h_v[0], h_q[0], h_m[0] = theta, v, 0.0, 0.0
    n_samples = 0
    period = 0
    Tj = M * h
    next_try = MIN_PERIODS - 1  # the window [T, 2T] first
    force = _forcing(A_tau, M)
    shot = 0  # periods integrated by the shooting's Newton steps
    while True:
        jac = (
            shoot
            and period >= next_try
            and _scaled(h_theta[0] - h_theta[1], h_v[0] - h_v[1], r_theta[0], r_v[0]) <= SHOOT_FROM
        )
        theta, v, q, qm, theta_range, v_range, n_samples, m00, m01, m10, m11 = _period(
            theta,
            v,
            q,
            qm,
            physical,
            N,
            law,
            A_tau,
            force,
            M,
            h,
            J,
            D,
            jac,
            every,
            c,
            samples,
            n_samples,
            t_offset,
            period * M,
        )
        period += 1
        for k in range(H, 0, -1):
            h_theta[k], h_v[k] = h_theta[k - 1], h_v[k - 1]
        for k in range(3 * H, 0, -1):
            h_q[k], h_m[k] = h_q[k - 1], h_m[k - 1]
        for k in range(H - 1, 0, -1):
            r_theta[k], r_v[k] = r_theta[k - 1], r_v[k - 1]
        h_theta[0], h_v[0], h_q[0], h_m[0], r_theta[0], r_v[0] = theta, v, q, qm, theta_range, v_range
        if period == 2:
            out[c, 0] = math.sqrt(2 * (h_q[0] - h_q[1]) / Tj) / A_tau
        P_found, drifts, stop = _settle(
            period, h_theta, h_v, h_q, h_m, r_theta, r_v, Tj, A_tau, M * h, t_max, on_gain, rtol
        )
        if jac and not stop:
            found, extra, th_s, v_s, q_s, r_s, rv_s, s00, s01, s10, s11 = _shoot(
                h_theta[1],
                h_v[1],
                theta - h_theta[1],
                v - h_v[1],
                m00,
                m01,
                m10,
                m11,
                theta_range,
                v_range,
                physical,
                N,
                law,
                A_tau,
                force,
                M,
                h,
                J,
                D,
                rtol,
                samples,
            )
            if found and _approaches(h_theta, h_v, th_s, v_s, s00, s01, s10, s11, r_s, rv_s):
                out[c, 1] = math.sqrt(2 * q_s / Tj) / A_tau
                out[c, 2], out[c, 3], out[c, 4] = th_s, v_s, r_s
                flags[c, 0], flags[c, 1], flags[c, 2], flags[c, 3], flags[c, 4] = (
                    1,
                    period,
                    False,
                    n_samples,
                    shot + extra,
                )
                return
            shot += extra
            next_try = period + max(SHOOT_WAIT, period // 2)
        if stop:
            P_stop = max(P_found, 1)
            out[c, 1] = math.sqrt(2 * (h_q[0] - h_q[P_stop]) / (P_stop * Tj)) / A_tau
            out[c, 2], out[c, 3] = theta, v
            out[c, 4] = _range_max(r_theta, P_stop)
            flags[c, 0], flags[c, 1], flags[c, 2], flags[c, 3], flags[c, 4] = P_found, period, drifts, n_samples, shot
            return


@njit(cache=True, parallel=True)
def run_cases(
    physical,
    N,
    A_tau,
    M,
    h,
    t_max,
    theta0,
    v0,
    J,
    D,
    law,
    on_gain,
    rtol,
    shoot,
    every,
    t_offset,
    samples,
    out,
    flags,
    threads,
):
    """Run every case until it stops; the cases split across the cores.

    Parameters
    ----------
    physical : ndarray of bool, shape (n,)
        The exact law of eq. (tns) (True) or N theta (False).
    N, A_tau, h, t_max, theta0, v0 : ndarray of float, shape (n,)
        DF stiffness [N m/rad], torque amplitude [N m], step [s], time
        limit [s], initial state [rad], [rad/s].
    M : ndarray of int, shape (n,)
        Steps per input period.
    J, D : float
        Inertia [kg m^2] and damping [N m s/rad].
    law : ndarray, shape (6,)
        law_constants of the NSEE.
    on_gain : bool
        settle_on="gain" of pipeline.solvers.simulate.simulate (else the state).
    rtol : float
        Settling tolerance.
    shoot : ndarray of bool, shape (n,)
        Solve for a period-one steady state by Newton once the run is near
        one (``_shoot``), rather than wait for it; the trace samples are the
        run's own, up to where it was shot.
    every : ndarray of int, shape (n,)
        A trace sample every this many steps (0: none).
    t_offset : ndarray, shape (n,)
        Time [s] of each run's start on its trace.
    samples : ndarray, shape (n, capacity, 5)
        Filled with the SAMPLE_COLUMNS rows of each case.
    out : ndarray, shape (n, 5)
        Filled with the OUTCOME_COLUMNS of each case.
    flags : ndarray of int64, shape (n, 5)
        Filled with the FLAG_COLUMNS of each case.
    threads : int
        Threads to split the cases over (numba.get_num_threads()).

    Returns
    -------
    None
        The outcomes are in ``out``, ``flags`` and ``samples``.
    """
    n = A_tau.size
    for t in prange(threads):
        # case c on thread c mod threads: neighbouring cases (similar frequencies, similar cost) spread over the threads
        for c in range(t, n, threads):
            _run_case(
                c,
                physical[c],
                N[c],
                A_tau[c],
                M[c],
                h[c],
                t_max[c],
                theta0[c],
                v0[c],
                J,
                D,
                law,
                on_gain,
                rtol,
                shoot[c],
                every[c],
                t_offset[c],
                samples,
                out,
                flags,
            )
    return out, flags
