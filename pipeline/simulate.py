"""The batched time-domain integrator for the physical and DF models.

Sec. IV: J_act theta'' + D_act theta' + tau_hb(theta) = A_tau sin(omega t),
from rest, with tau_hb = tau_ns(theta) (eq. tns, Fig. phs) for the physical
model, or tau_hb = N theta (eq. df, Fig. fbs) for a describing-function
model of stiffness N.

Every case (amplitude x frequency x model) advances together as one set of
numpy arrays with classical RK4. Each case has its own step h = T/M, M
steps per input period T, so that every period ends exactly on a step and
the forcing phase is exact; M is set so that omega_ref h <= RAD_PER_STEP,
omega_ref the larger of the forcing frequency and the fastest natural
frequency of the case (sqrt(k_max/J) with k_max the largest tangent
stiffness of the law). The energy integral q = int tau_hb^2 dt rides along
as a third state, so the RMS of eq. (gain) over any period is exact to the
integrator's order.

A case stops when its state at the end of a period differs from that P
periods earlier (P = 1 .. MAX_SUBHARMONIC, smallest first) by less than
``settle_rtol`` of the state's range over those periods: a fixed point of
the P-period map, so the transient has decayed. P > 1 happens: the
hardening spring can settle on a period-doubled response. The steady-state
gain is then taken over those P periods. A case that has not settled by
``max_time_s`` (or two periods, if longer: eq. (gain)'s window) stops
unsettled and is flagged (the slowest transient is the
mean offset of a small, fast oscillation, restored only by the spring's
cubic stiffness, which decays algebraically rather than exponentially).
"""

from dataclasses import dataclass

import numpy as np

from pipeline.describing import df_stiffness
from pipeline.rk4 import rk4_step
from pipeline.vocabulary import PAPER_DF

RAD_PER_STEP = 0.05  # omega_ref * h; accuracy against solve_ivp in tests/test_simulate.py
MIN_PERIODS = 3  # the window [T, 2T] of eq. (gain) and one period to compare with
MAX_SUBHARMONIC = 4  # steady states repeating after up to this many input periods
SUBHARMONIC_MIN_CHANGE = 1e-3  # a P > 1 state differs after one period by this much of its range
_COMPACT_BELOW = 0.8  # drop finished cases once fewer than this share are running


@dataclass(frozen=True)
class Result:
    """Per-case outcome of ``simulate``; arrays of shape (n,).

    Attributes
    ----------
    gain_window : ndarray
        Eq. (gain) literally: RMS(tau_hb)/RMS(tau_act) over [T, 2T] from rest.
    gain_steady : ndarray
        The same ratio over the settled steady state: the last P periods,
        P its period in input periods (over the last period if unsettled).
    settled : ndarray of bool
        Whether the settling criterion was met before ``max_time_s``.
    steady_periods : ndarray of int
        P: 1 for a steady state at the input period, 2 for a period-doubled
        one (a subharmonic at half the input frequency), ...; 0 if unsettled.
    periods : ndarray of int
        Input periods simulated.
    steps_per_period : ndarray of int
        M of each case.
    traces : list of dict or None
        With ``samples_per_period``: per case, arrays t_s, tau_act_Nm,
        tau_hb_Nm, theta_rad, omega_rad_per_s from the start to the end.
    theta_end, v_end : ndarray
        The state [rad, rad/s] at the end of the last period simulated
        (forcing phase 0): where a stepped sweep starts its next frequency.
    deflection_max : ndarray
        max |theta| [rad] over the steady state's P periods (the last
        period if unsettled): compared with the NSEE's torque-peak
        deflection by ``case_status``.
    drifting : ndarray of bool
        Not settled, and the energy of tau_hb over one-period windows
        repeats while the mean deflection still moves: a transient offset
        that the NSEE, stiffness-free at theta = 0, restores only
        algebraically. With settle_on="gain" such a case stops at once.
    """

    gain_window: np.ndarray
    gain_steady: np.ndarray
    settled: np.ndarray
    steady_periods: np.ndarray
    periods: np.ndarray
    steps_per_period: np.ndarray
    traces: list = None
    theta_end: np.ndarray = None
    v_end: np.ndarray = None
    deflection_max: np.ndarray = None
    drifting: np.ndarray = None


# What became of a time-domain case, most serious first (case_status).
CASE_STATUSES = {
    "beyond_torque_peak": "its steady deflection passes the NSEE's torque-peak deflection, where the static range ends",
    "drifting": "its gain repeats but its mean deflection still moves: a transient offset, restored only algebraically (no stiffness at theta = 0), so not a steady state",
    "unsettled": "it had not settled by the time limit",
    "subharmonic": "it settled on a response repeating after 2 or more input periods",
    "settled": "it settled at the input period",
}


def case_status(settled, steady_periods, deflection_max, peak_deflection, drifting):
    """CASE_STATUSES key of each case (arrays of equal shape).

    Parameters
    ----------
    settled : ndarray of bool
    steady_periods : ndarray of int
        P of each settled case.
    deflection_max : ndarray
        Largest |theta| [rad] over the steady state.
    peak_deflection : float
        The NSEE's torque-peak deflection [rad].
    drifting : ndarray of bool

    Returns
    -------
    ndarray of str
    """
    settled = np.asarray(settled, dtype=bool)
    unsettled = np.where(np.asarray(drifting, dtype=bool), "drifting", "unsettled")
    return np.where(
        np.asarray(deflection_max) > peak_deflection,
        "beyond_torque_peak",
        np.where(~settled, unsettled, np.where(np.asarray(steady_periods) > 1, "subharmonic", "settled")),
    )


def fastest_natural_frequency(nsee, J_act):
    """sqrt(k_max / J) [rad/s], k_max the largest tangent stiffness on [0, peak].

    Parameters
    ----------
    nsee : pipeline.nsee.NSEE
    J_act : float
        Inertia [kg m^2].

    Returns
    -------
    float
        [rad/s].
    """
    return float(np.sqrt(nsee.max_stiffness / J_act))


def steps_per_period(omega, omega_natural, multiple_of=1):
    """M = steps per period so that max(omega, omega_natural) h <= RAD_PER_STEP.

    Parameters
    ----------
    omega, omega_natural : array_like
        Input and natural frequency [rad/s] of each case.
    multiple_of : int or array_like, optional
        M is rounded up to a multiple of it (the trace's samples per period).

    Returns
    -------
    ndarray of int
    """
    omega_ref = np.maximum(omega, omega_natural)
    M = np.ceil(omega_ref * (2 * np.pi / omega) / RAD_PER_STEP / multiple_of).astype(int) * multiple_of
    return np.maximum(M, 4 * multiple_of)


def _settle_test(periods, history, Tj, A_tau, M, h, t_max, settle_on, settle_rtol):
    """Which cases at a period end have settled, are drifting, or stop: (P found, drifting, stop), each (m,).

    ``periods`` completed periods of the m cases at a period end, ``history``
    their (theta, v, q, q_m) at the last period ends (column k: k periods
    ago) and their ranges of theta and v per period; ``Tj`` [s] their input
    period, ``M`` steps per period of ``h`` [s], ``t_max`` [s] their time
    limits. P found is the smallest P <= MAX_SUBHARMONIC after which what
    must repeat (``settle_on``) repeats to ``settle_rtol``, 0 for none.
    """
    h_theta, h_v, h_q, h_m, r_theta, r_v = history
    # settled with period P: the state repeats after P input periods
    P_found = np.zeros(periods.size, dtype=int)
    changes = []
    for P in range(1, MAX_SUBHARMONIC + 1):
        with np.errstate(invalid="ignore", divide="ignore"):
            changes.append(
                np.maximum(
                    np.abs(h_theta[:, 0] - h_theta[:, P]) / r_theta[:, :P].max(axis=1),
                    np.abs(h_v[:, 0] - h_v[:, P]) / r_v[:, :P].max(axis=1),
                )
            )
    one_period = changes[0]  # how much the state changes over one period
    # energy of tau_hb over the last three windows of P periods relative to
    # itself, or to the input's energy where it is smaller (a -60 dB response
    # need not be known better than the input); and the mean deflection over
    # the same windows, relative to the range of theta. The state test needs
    # them only for the one-period windows of the cases at their time limit.
    timed_out = (periods >= 2) & (periods * Tj >= t_max)
    energy_change, drift = [], []
    needed = np.ones(periods.size, dtype=bool) if settle_on == "gain" else timed_out
    for P in range(1, MAX_SUBHARMONIC + 1 if settle_on == "gain" else 2):
        e = [h_q[needed, k * P] - h_q[needed, (k + 1) * P] for k in range(3)]
        m = [h_m[needed, k * P] - h_m[needed, (k + 1) * P] for k in range(3)]  # P T times the window's mean
        e_in = 0.5 * A_tau[needed] ** 2 * P * M[needed] * h[needed]
        change, moved = np.zeros(periods.size), np.zeros(periods.size)
        with np.errstate(invalid="ignore", divide="ignore"):
            change[needed] = np.maximum(np.abs(e[0] - e[1]), np.abs(e[1] - e[2])) / np.maximum(e[0], e_in)
            moved[needed] = np.maximum(np.abs(m[0] - m[1]), np.abs(m[1] - m[2])) / (P * M[needed] * h[needed] * r_theta[needed, :P].max(axis=1))
        energy_change.append(change)
        drift.append(moved)
    if settle_on == "gain":
        # the gain must repeat, and the mean deflection with it: a slowly
        # decaying offset (no stiffness at theta = 0) moves the mean, not the energy
        changes = [np.maximum(ec, dr) for ec, dr in zip(energy_change, drift)]
    for P in range(MAX_SUBHARMONIC, 0, -1):
        # P > 1 only for a response that genuinely differs after one period,
        # not for a last trace of transient ringing near omega/P
        # three windows of P periods for the gain; for the state, eq. (gain)'s window and P more
        least = 3 * P if settle_on == "gain" else MIN_PERIODS + P - 1
        ok = (periods >= least) & (changes[P - 1] <= settle_rtol)
        if P > 1:
            ok &= one_period > SUBHARMONIC_MIN_CHANGE
        P_found = np.where(ok, P, P_found)  # the smallest P that repeats wins
    # drifting: the energy over one-period windows repeats while the mean deflection moves
    drifts = (periods >= 3) & (energy_change[0] <= settle_rtol) & (drift[0] > settle_rtol) & (P_found == 0)
    # eq. (gain)'s window [T, 2T] belongs to every case: at least two periods, whatever the limit (timed_out above)
    # a drifting case stops at once when the gain is what decides; otherwise at its time limit
    stop = (P_found > 0) | timed_out | (drifts if settle_on == "gain" else False)
    return P_found, drifts, stop


def simulate(nsee, actuator, torque_amplitude_Nm, omega, stiffness, settle_rtol, max_time_s, *, physical, samples_per_period=None, initial_state=None, next_run=None, settle_on="state"):
    """Integrate every case until it settles. Implements Sec. IV-A/B.

    Parameters
    ----------
    nsee : pipeline.nsee.NSEE
    actuator : pipeline.params.Actuator
    torque_amplitude_Nm : array_like, shape (n,)
        Input torque amplitude A_tau [N m].
    omega : array_like, shape (n,)
        Input frequency [rad/s].
    stiffness : array_like, shape (n,), or None
        N [N m/rad] of each DF-model case (eq. df's static-A model);
        ignored for a physical-model case, None when every case is one.
    settle_rtol : float
        Settling tolerance of the period map, relative.
    max_time_s : float or array_like, shape (n,)
        Simulated time [s] after which an unsettled case stops.
    physical : bool or array_like of bool, shape (n,)
        Which cases are the physical model (the exact law of eq. tns);
        the others are the DF model with their ``stiffness``.
    samples_per_period : int or array_like of int, shape (n,), optional
        Record traces at this many samples per period (small batches only),
        one number for all cases or one per case.
    initial_state : (array_like, array_like), optional
        (theta [rad], theta' [rad/s]) of each case at t = 0; at rest if
        omitted (the paper's experiments). eq. (gain)'s window [T, 2T] is
        then counted from this start.
    next_run : callable, optional
        Called as next_run(i, outcome) whenever case i stops, outcome a
        dict of its gain_steady, settled, steady_periods, periods, theta,
        v, deflection_max. It may return None (the case ends) or (omega, max_time_s,
        theta, v, keep): run case i again at omega [rad/s] from the state
        (theta, v) with the same amplitude, at once, while the other cases
        run on; ``keep`` False drops the stopped run's trace samples (a
        trial undone). The Result then describes each case's last run.
    settle_on : {"state", "gain"}
        What must repeat for a case to have settled: the state after P
        periods (the default), or the energy of tau_hb over three successive
        windows of P periods, to ``settle_rtol``. The second ignores a slow
        drift that leaves the gain unchanged, and still waits for a state
        that is leaving a branch.

    Returns
    -------
    Result
    """
    A_tau = np.asarray(torque_amplitude_Nm, dtype=float)
    omega = np.asarray(omega, dtype=float)
    n = A_tau.size
    physical = np.broadcast_to(np.asarray(physical, dtype=bool), (n,))
    N = np.zeros(n) if stiffness is None else np.broadcast_to(np.asarray(stiffness, dtype=float), (n,))
    if np.any(~physical & ~np.isfinite(N)):
        raise ValueError("simulate: a describing-function case needs a finite stiffness N")
    J, D = actuator.J_act, actuator.D_act
    omega_nat = np.where(physical, fastest_natural_frequency(nsee, J), np.sqrt(np.where(physical, 0.0, N) / J))
    spp = np.broadcast_to(np.asarray(1 if samples_per_period is None else samples_per_period, dtype=int), A_tau.shape)
    M = steps_per_period(omega, omega_nat, spp)
    T = 2 * np.pi / omega

    # Physical cases first, so each stage evaluates the exact law on one slice.
    order = np.argsort(~physical, kind="stable")
    idx = order.copy()  # original index of each running case
    A_tau_, N_, M_, h = A_tau[order], N[order], M[order], T[order] / M[order]
    spp_ = spp[order]
    t_max = np.broadcast_to(np.asarray(max_time_s, dtype=float), (n,))[order].copy()
    wn_ = omega_nat[order]
    t_start = np.zeros(n)  # simulated time at which each case's current run began
    n_phys = int(physical.sum())
    dphi = 2 * np.pi / M_
    theta, v, q, qm = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    if initial_state is not None:
        theta = np.broadcast_to(np.asarray(initial_state[0], dtype=float), (n,))[order].copy()
        v = np.broadcast_to(np.asarray(initial_state[1], dtype=float), (n,))[order].copy()
    theta_end, v_end = np.full(n, np.nan), np.full(n, np.nan)
    theta_range, v_range = np.zeros(n), np.zeros(n)  # max |theta|, |v| in the current period
    h_theta, h_v = (np.full((n, MAX_SUBHARMONIC + 1), np.nan) for _ in range(2))
    h_q = np.full((n, 3 * MAX_SUBHARMONIC + 1), np.nan)  # three windows of P periods, for settle_on="gain"
    h_m = np.full((n, 3 * MAX_SUBHARMONIC + 1), np.nan)  # the same for int theta dt: the mean deflection's drift
    r_theta, r_v = (np.full((n, MAX_SUBHARMONIC), np.nan) for _ in range(2))
    h_theta[:, 0], h_v[:, 0], h_q[:, 0], h_m[:, 0] = theta, v, 0.0, 0.0  # the start
    count = np.zeros(n, dtype=int)  # steps into the current period
    period = np.zeros(n, dtype=int)  # completed periods
    live = np.ones(n, dtype=bool)  # finished cases ride along until the next compaction

    gain_window, gain_steady = np.full(n, np.nan), np.full(n, np.nan)
    settled, periods_done = np.zeros(n, dtype=bool), np.zeros(n, dtype=int)
    drifting = np.zeros(n, dtype=bool)
    steady_periods = np.zeros(n, dtype=int)
    deflection_max = np.full(n, np.nan)

    def torque(th, p):
        # the first p cases are physical (the exact law), the rest DF (N theta)
        if p == th.size:
            return nsee.torque(th)
        if p == 0:
            return N_ * th
        tau = np.empty_like(th)
        tau[:p] = nsee.torque(th[:p])
        tau[p:] = N_[p:] * th[p:]
        return tau

    record = samples_per_period is not None
    if record:
        every = M_ // spp_
        tau0 = torque(theta, n_phys)
        samples = [None] * n
        for j in range(n):
            samples[idx[j]] = [(0.0, 0.0, tau0[j], theta[j], v[j])]  # t = 0
        run_from = [1] * n  # where each case's current run starts in its samples

    def motion(s, th, vv):
        # eq. of motion J theta'' = tau_act - D theta' - tau_hb, with this step's forcing and
        # the cases running now (n_phys physical first); integrands tau_hb^2 (the gain) and theta (the mean)
        tau = torque(th, n_phys)
        return vv, (forcing[s] - D * vv - tau) / J, tau * tau, th

    steps_left = int(M_.min())  # steps to the nearest period end: no end check before it
    sample_left = int(every.min()) if record else 0  # likewise, to the next trace sample
    while idx.size:
        phase = dphi * count
        forcing = {0.0: A_tau_ * np.sin(phase), 0.5: A_tau_ * np.sin(phase + 0.5 * dphi), 1.0: A_tau_ * np.sin(phase + dphi)}  # motion() reads it
        (theta, v), (dq, dqm) = rk4_step(motion, (theta, v), h)
        q, qm = q + dq, qm + dqm
        count += 1
        np.maximum(theta_range, np.abs(theta), out=theta_range)
        np.maximum(v_range, np.abs(v), out=v_range)
        if record:
            sample_left -= 1
        if record and sample_left == 0:
            tau_now = torque(theta, n_phys)
            sample_left = int(np.min(np.where(live, every - count % every, np.iinfo(int).max)))
            for j in np.flatnonzero(live & (count % every == 0)):
                t = t_start[j] + (period[j] * M_[j] + count[j]) * h[j]
                f_now = A_tau_[j] * np.sin(dphi[j] * count[j])
                samples[idx[j]].append((t, f_now, tau_now[j], theta[j], v[j]))

        steps_left -= 1
        if steps_left > 0:
            continue
        ends = np.flatnonzero(live & (count == M_))
        if ends.size == 0:
            steps_left = int(np.min(np.where(live, M_ - count, np.iinfo(int).max)))
            continue
        period[ends] += 1
        count[ends] = 0
        # the period map's history: column 0 is now, column k is k periods ago
        for hist, now in ((h_theta, theta), (h_v, v), (h_q, q), (h_m, qm)):
            hist[ends, 1:] = hist[ends, :-1]
            hist[ends, 0] = now[ends]
        for hist, now in ((r_theta, theta_range), (r_v, v_range)):
            hist[ends, 1:] = hist[ends, :-1]
            hist[ends, 0] = now[ends]
        Tj = M_[ends] * h[ends]
        first_window = period[ends] == 2
        window = np.sqrt(2 * (h_q[ends, 0] - h_q[ends, 1]) / Tj) / A_tau_[ends]  # RMS(tau_hb) / (A_tau/sqrt 2)
        gain_window[idx[ends[first_window]]] = window[first_window]
        history = (h_theta[ends], h_v[ends], h_q[ends], h_m[ends], r_theta[ends], r_v[ends])
        P_found, drifts, stop = _settle_test(period[ends], history, Tj, A_tau_[ends], M_[ends], h[ends], t_max[ends], settle_on, settle_rtol)
        finished = ends[stop]
        P_stop = np.maximum(P_found[stop], 1)
        energy = h_q[finished, 0] - h_q[finished, P_stop]
        gain_steady[idx[finished]] = np.sqrt(2 * energy / (P_stop * Tj[stop])) / A_tau_[finished]
        settled[idx[finished]] = P_found[stop] > 0
        drifting[idx[finished]] = drifts[stop]
        steady_periods[idx[finished]] = P_found[stop]
        periods_done[idx[finished]] = period[finished]
        theta_end[idx[finished]], v_end[idx[finished]] = theta[finished], v[finished]
        last_P = np.arange(MAX_SUBHARMONIC)[None, :] < P_stop[:, None]  # the steady state's P periods
        deflection_max[idx[finished]] = np.where(last_P, r_theta[finished], 0.0).max(axis=1)
        theta_range[ends], v_range[ends] = 0.0, 0.0
        live[finished] = False
        if next_run is not None:
            for j in finished:
                i = idx[j]
                outcome = dict(gain_steady=gain_steady[i], settled=settled[i], steady_periods=steady_periods[i], periods=periods_done[i], theta=theta[j], v=v[j], deflection_max=deflection_max[i], drifting=drifting[i])
                again = next_run(i, outcome)
                if again is None:
                    continue
                w, t_max[j], theta[j], v[j], keep = again
                if keep:
                    t_start[j] += period[j] * M_[j] * h[j]
                    if record:
                        run_from[i] = len(samples[i])
                elif record:
                    del samples[i][run_from[i] :]
                M_[j] = steps_per_period(w, wn_[j], spp_[j])
                h[j], dphi[j] = 2 * np.pi / w / M_[j], 2 * np.pi / M_[j]
                count[j] = period[j] = 0
                q[j] = qm[j] = 0.0
                h_theta[j], h_v[j], h_q[j], h_m[j], r_theta[j], r_v[j] = np.nan, np.nan, np.nan, np.nan, np.nan, np.nan
                h_theta[j, 0], h_v[j, 0], h_q[j, 0], h_m[j, 0] = theta[j], v[j], 0.0, 0.0
                live[j] = True
                if record:
                    every[j] = M_[j] // spp_[j]
        if np.count_nonzero(live) < _COMPACT_BELOW * idx.size:
            keep = np.flatnonzero(live)
            n_phys = int(np.count_nonzero(keep < n_phys))
            idx, A_tau_, N_, M_, h, dphi, t_max = idx[keep], A_tau_[keep], N_[keep], M_[keep], h[keep], dphi[keep], t_max[keep]
            wn_, t_start, spp_ = wn_[keep], t_start[keep], spp_[keep]
            theta, v, q, qm = theta[keep], v[keep], q[keep], qm[keep]
            theta_range, v_range = theta_range[keep], v_range[keep]
            h_theta, h_v, h_q, h_m, r_theta, r_v = h_theta[keep], h_v[keep], h_q[keep], h_m[keep], r_theta[keep], r_v[keep]
            count, period, live = count[keep], period[keep], live[keep]
            if record:
                every = every[keep]
        if live.any():
            steps_left = int(np.min((M_ - count)[live]))
            if record:
                sample_left = int(np.min((every - count % every)[live]))
    traces = None
    if record:
        names = ("t_s", "tau_act_Nm", "tau_hb_Nm", "theta_rad", "omega_rad_per_s")
        traces = [dict(zip(names, np.array(rows).T)) for rows in samples]
    return Result(gain_window, gain_steady, settled, steady_periods, periods_done, M, traces, theta_end, v_end, deflection_max, drifting)


def run_both_models(params, torque_amplitude_Nm, freq_hz, samples_per_period):
    """Traces of the physical and the paper's DF model for every (A_tau, f) pair.

    Returns
    -------
    pipeline.simulate.Result
        Physical cases first, then DF ones, each in the order given.

    Parameters
    ----------
    params : pipeline.params.Params
    torque_amplitude_Nm, freq_hz : array_like, shape (n,)
        The cases [N m], [Hz].
    samples_per_period : int or array_like
        Trace samples per input period (per case, both models in turn).
    """
    A_tau, f = np.asarray(torque_amplitude_Nm, dtype=float), np.asarray(freq_hz, dtype=float)
    exp = params.experiment
    return simulate(
        params.nsee,
        params.actuator,
        np.concatenate([A_tau, A_tau]),
        2 * np.pi * np.concatenate([f, f]),
        np.concatenate([np.zeros(A_tau.size), df_stiffness(params.nsee, A_tau, *PAPER_DF)]),
        exp.settle_rtol,
        exp.settle_max_time_s,
        physical=np.arange(2 * A_tau.size) < A_tau.size,
        samples_per_period=samples_per_period,
    )
