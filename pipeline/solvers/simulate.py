"""The batched time-domain integrator for the physical and DF models.

Sec. IV: J_act theta'' + D_act theta' + tau_hb(theta) = A_tau sin(omega t),
from rest, with tau_hb = tau_ns(theta) (eq. tns, Fig. phs) for the physical
model, or tau_hb = N theta (eq. df, Fig. fbs) for a describing-function
model of stiffness N.

Every case (amplitude x frequency x model) is integrated with classical
RK4 by the compiled loop of pipeline.solvers.simulation_kernel, the cases split across the
cores; a DF-model case, linear, is solved in closed form instead
(pipeline.solvers.linear_response) unless traces are recorded or runs restarted.
Each case has its own step h = T/M, M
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
With ``shoot``, a case near a period-one steady state solves for it by
Newton on the period map instead of waiting (pipeline.solvers.simulation_kernel).
"""

from dataclasses import dataclass

import numba
import numpy as np

from pipeline.model import elastic_element
from pipeline.model.describing_function import df_stiffness
from pipeline.model.result_names import PAPER_DF
from pipeline.solvers import linear_response, simulation_kernel

RAD_PER_STEP = 0.05  # omega_ref * h; accuracy against solve_ivp in tests/test_simulate.py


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
    shooting_periods : ndarray of int
        Periods integrated by the shooting's Newton steps (``shoot``),
        beside the run's own ``periods``; 0 without shooting.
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
    shooting_periods: np.ndarray = None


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
    nsee : pipeline.model.elastic_element.NSEE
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


def simulate(
    nsee,
    actuator,
    torque_amplitude_Nm,
    omega,
    stiffness,
    settle_rtol,
    max_time_s,
    *,
    physical,
    samples_per_period=None,
    initial_state=None,
    next_run=None,
    settle_on="state",
    shoot=False,
):
    """Integrate every case until it settles. Implements Sec. IV-A/B.

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE
    actuator : pipeline.model.params.Actuator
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
        (theta, v) with the same amplitude, in the next round of runs
        (each round runs every pending case at once); ``keep`` False drops the stopped run's trace samples (a
        trial undone). The Result then describes each case's last run.
    settle_on : {"state", "gain"}
        What must repeat for a case to have settled: the state after P
        periods (the default), or the energy of tau_hb over three successive
        windows of P periods, to ``settle_rtol``. The second ignores a slow
        drift that leaves the gain unchanged, and still waits for a state
        that is leaving a branch.
    shoot : bool or array_like of bool, shape (n,), optional
        Solve for a period-one steady state rather than wait for it: once a
        case's state moves by at most simulation_kernel.SHOOT_FROM of its range in a
        period, Newton on the period map (with the map's own Jacobian)
        finds its fixed point, which settles the case where it is stable
        and the run's last states close in on it (pipeline.solvers.simulation_kernel). A trace
        is the run's own up to there. The fixed point meets the settling
        test's criterion, so the gains agree with waiting's to
        ``settle_rtol``; a case that would have drifted or not settled by
        ``max_time_s`` may settle.

    Returns
    -------
    Result
    """
    A_tau = np.asarray(torque_amplitude_Nm, dtype=float)
    omega = np.asarray(omega, dtype=float).copy()
    n = A_tau.size
    physical = np.broadcast_to(np.asarray(physical, dtype=bool), (n,))
    shoot = np.broadcast_to(np.asarray(shoot, dtype=bool), (n,))
    N = np.zeros(n) if stiffness is None else np.broadcast_to(np.asarray(stiffness, dtype=float), (n,))
    if np.any(~physical & ~np.isfinite(N)):
        raise ValueError("simulate: a describing-function case needs a finite stiffness N")
    N = np.where(physical, 0.0, N)
    J, D = actuator.J_act, actuator.D_act
    omega_nat = np.where(physical, fastest_natural_frequency(nsee, J), np.sqrt(N / J))
    record = samples_per_period is not None
    spp = np.broadcast_to(np.asarray(1 if samples_per_period is None else samples_per_period, dtype=int), (n,))
    M = steps_per_period(omega, omega_nat, spp)
    t_max = np.broadcast_to(np.asarray(max_time_s, dtype=float), (n,)).copy()
    theta, v = np.zeros(n), np.zeros(n)
    if initial_state is not None:
        theta = np.broadcast_to(np.asarray(initial_state[0], dtype=float), (n,)).copy()
        v = np.broadcast_to(np.asarray(initial_state[1], dtype=float), (n,)).copy()
    law = elastic_element.law_constants(nsee)

    out = np.full((n, len(simulation_kernel.OUTCOME_COLUMNS)), np.nan)
    flags = np.zeros((n, len(simulation_kernel.FLAG_COLUMNS)), dtype=int)
    t_start = np.zeros(n)  # time at which each case's current run began, on its trace
    if record:
        tau0 = np.where(physical, nsee.torque(theta), N * theta)
        samples = [[np.array([[0.0, 0.0, tau0[i], theta[i], v[i]]])] for i in range(n)]  # t = 0
        run_from = [1] * n  # where each case's current run starts in its sample blocks
    pending = np.arange(n)
    if not record and next_run is None and not physical.all():
        # the DF cases are linear: their whole run in closed form
        df = np.flatnonzero(~physical)
        cf = linear_response.from_state(
            J, D, N[df], A_tau[df], omega[df], theta[df], v[df], M[df], t_max[df], settle_rtol
        )
        out[df] = np.column_stack([cf[k] for k in simulation_kernel.OUTCOME_COLUMNS])
        flags[df, 0], flags[df, 1] = cf["steady_periods"], cf["periods"]
        pending = np.flatnonzero(physical)
    # Rounds: every pending run goes to the kernel at once; a case that
    # next_run restarts runs in the next round (its own runs stay in order).
    while pending.size:
        cases = _Cases(physical, N, A_tau, omega, omega_nat, spp, t_max, theta, v, shoot, t_start)
        Mc, hc, buffer, out_c, flags_c = _run_round(cases, pending, J, D, law, settle_on == "gain", settle_rtol, record)
        out[pending], flags[pending] = out_c, flags_c
        again = []
        for c, i in enumerate(pending):
            if record:
                samples[i].append(buffer[c, : flags_c[c, 3]])
            if next_run is None:
                continue
            nxt = next_run(i, _outcome(out_c[c], flags_c[c]))
            if nxt is None:
                continue
            omega[i], t_max[i], theta[i], v[i], keep = nxt
            if keep:
                t_start[i] += flags_c[c, 1] * Mc[c] * hc[c]
                if record:
                    run_from[i] = len(samples[i])
            elif record:
                del samples[i][run_from[i] :]
            again.append(i)
        pending = np.array(again, dtype=int)
    traces = None
    if record:
        traces = [dict(zip(simulation_kernel.SAMPLE_COLUMNS, np.concatenate(blocks).T)) for blocks in samples]
    gain_window, gain_steady, theta_end, v_end, deflection_max = out.T
    steady_periods, periods_done, drifting = flags[:, 0], flags[:, 1], flags[:, 2].astype(bool)
    return Result(
        gain_window,
        gain_steady,
        steady_periods > 0,
        steady_periods,
        periods_done,
        M,
        traces,
        theta_end,
        v_end,
        deflection_max,
        drifting,
        flags[:, 4],
    )


def run_both_models(params, torque_amplitude_Nm, freq_hz, samples_per_period, shoot=False):
    """Traces of the physical and the paper's DF model for every (A_tau, f) pair.

    Returns
    -------
    pipeline.solvers.simulate.Result
        Physical cases first, then DF ones, each in the order given.

    Parameters
    ----------
    params : pipeline.model.params.Params
    torque_amplitude_Nm, freq_hz : array_like, shape (n,)
        The cases [N m], [Hz].
    samples_per_period : int or array_like
        Trace samples per input period (per case, both models in turn).
    shoot : bool or array_like of bool, shape (n,), optional
        ``simulate``'s, per (A_tau, f) pair: its physical run solves for its
        steady state once near it, its trace ending there (the DF runs wait
        for theirs, as the sweep's closed form does).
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
        shoot=np.concatenate(
            [np.broadcast_to(np.asarray(shoot, dtype=bool), A_tau.shape), np.zeros(A_tau.size, dtype=bool)]
        ),  # the DF runs wait, as the sweep's closed form does
    )


@dataclass(frozen=True)
class _Cases:
    """The per-case arrays of a batch, shape (n,) each, as simulate holds them (the round's runs index them)."""

    physical: np.ndarray
    N: np.ndarray
    A_tau: np.ndarray
    omega: np.ndarray
    omega_nat: np.ndarray
    samples_per_period: np.ndarray
    t_max: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    shoot: np.ndarray
    t_start: np.ndarray


def _run_round(cases, pending, J, D, law, on_gain, settle_rtol, record):
    """One round of runs: the cases ``pending`` through the compiled loop at once.

    Returns (M, h, trace buffer, outcomes, flags) of the round's runs, in
    ``pending``'s order (simulation_kernel's OUTCOME_COLUMNS, FLAG_COLUMNS).
    """
    spp = cases.samples_per_period[pending]
    Mc = steps_per_period(cases.omega[pending], cases.omega_nat[pending], spp)
    hc = 2 * np.pi / cases.omega[pending] / Mc
    every = Mc // spp if record else np.zeros(pending.size, dtype=int)
    periods_max = np.maximum(2, np.ceil(cases.t_max[pending] / (Mc * hc)).astype(int) + 1)
    rows = int(np.max(periods_max * spp)) if record else 0
    buffer = np.zeros((pending.size, rows, len(simulation_kernel.SAMPLE_COLUMNS)))
    out_c = np.full((pending.size, len(simulation_kernel.OUTCOME_COLUMNS)), np.nan)
    flags_c = np.zeros((pending.size, len(simulation_kernel.FLAG_COLUMNS)), dtype=np.int64)
    simulation_kernel.run_cases(
        cases.physical[pending],
        cases.N[pending],
        cases.A_tau[pending],
        Mc,
        hc,
        cases.t_max[pending],
        cases.theta[pending],
        cases.v[pending],
        J,
        D,
        law,
        on_gain,
        float(settle_rtol),
        cases.shoot[pending],
        every,
        cases.t_start[pending],
        buffer,
        out_c,
        flags_c,
        numba.get_num_threads(),
    )
    return Mc, hc, buffer, out_c, flags_c


def _outcome(out, flags):
    """What next_run is told of a stopped run: its row of outcomes and flags, by name."""
    return dict(
        gain_steady=out[1],
        settled=flags[0] > 0,
        steady_periods=flags[0],
        periods=flags[1],
        theta=out[2],
        v=out[3],
        deflection_max=out[4],
        drifting=bool(flags[2]),
    )
