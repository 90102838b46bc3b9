"""Stepped up- and down-sweeps of the physical model: hysteresis in time.

Beyond the paper. ``stepped_sweeps`` runs one sweep up and one down the
sweep range at each torque amplitude, each frequency from the state the
previous one ended in, dwelling until the gain has settled, and halving a
step that jumps until the jump lies within one fine step; ``start_state``
puts a sweep's first frequency on the DF balance's branch; ``drift_check``
continues the steps that ended drifting. pipeline.stages.hysteresis_sweeps
says what each file holds and why the sweep is built so.
"""

from dataclasses import dataclass

import numpy as np

from pipeline.model import describing_function
from pipeline.model.budget import DRIFT_CHECK_DWELLS
from pipeline.model.params import sweep_frequencies_hz
from pipeline.model.result_names import SWEEP_DIRECTIONS
from pipeline.solvers import first_harmonic
from pipeline.solvers.crossings import is_jump
from pipeline.solvers.simulate import case_status, simulate


@dataclass
class _Lane:
    amplitude_Nm: float
    direction: str
    j: int  # last accepted frequency, in fine steps above sweep_freq_min_Hz
    j_end: int
    sign: int
    theta: float
    v: float
    gain_dB: float = np.nan
    rejected: int = None  # while locating a jump: the nearest frequency that jumped
    steps: int = 0  # accepted so far

    def target(self, ratio):
        """The next frequency to try, in fine steps."""
        if np.isnan(self.gain_dB):
            return self.j
        if self.rejected is None:  # the next coarse grid point
            nxt = (self.j // ratio + 1) * ratio if self.sign > 0 else ((self.j - 1) // ratio) * ratio
            return min(nxt, self.j_end) if self.sign > 0 else max(nxt, self.j_end)
        return self.j + self.sign * max(1, abs(self.rejected - self.j) // 2)


# Samples per period of the drift check's trace (its length: budget.DRIFT_CHECK_DWELLS dwells).
DRIFT_SAMPLES_PER_PERIOD = 16

# The columns of stepped_sweeps' points (one row per accepted step) and jumps.
POINT_COLUMNS = (
    "amplitude_Nm",
    "direction",
    "step",
    "freq_Hz",
    "gain_dB",
    "settled",
    "steady_periods",
    "dwell_s",
    "locating",
    "start",
    "deflection_max_rad",
    "status",
)
JUMP_COLUMNS = ("amplitude_Nm", "direction", "from_Hz", "to_Hz", "from_dB", "to_dB")

START_STATES = {
    "df_balance": "the DF balance of the exact law at the first frequency",
    "rest": "rest: the DF balance's branch does not reach the first frequency inside the static range",
    "previous_step": "the previous step's final state",
}


def start_state(params, amplitude_Nm, freq_hz, direction):
    """(theta, theta', start) at t = 0 on the DF balance at freq_hz: a sweep's start.

    Where the balance is multi-valued, an up-sweep starts on the branch
    connected to omega -> 0 (smallest phase lag), a down-sweep on the one
    connected to omega -> inf (largest). Where that branch does not reach
    freq_hz inside the static range, at rest; ``start`` is the START_STATES
    key.
    """
    J, D = params.actuator.J_act, params.actuator.D_act
    law = describing_function.df_law(params.nsee, "exact")
    omega = 2 * np.pi * freq_hz
    try:
        A, phi = first_harmonic.point_at_frequency(
            law, J, D, amplitude_Nm, omega, "low" if direction == "up" else "high"
        )
    except ValueError:
        return 0.0, 0.0, "rest"
    # theta = A sin(omega t - phi)
    return -A * np.sin(phi), A * omega * np.cos(phi), "df_balance"


def stepped_sweeps(params, samples_per_period=None):
    """Run every up- and down-sweep of the params file.

    Parameters
    ----------
    params : pipeline.model.params.Params
    samples_per_period : int, optional
        Also record each lane's trace through the whole sweep.

    Returns
    -------
    points : dict of ndarray
        One entry per accepted step, in sweep order: amplitude_Nm,
        direction, step (1, 2, ... within its sweep), freq_Hz,
        gain_dB (steady state, over its settled P periods or the last one),
        settled, steady_periods, dwell_s, locating (taken while locating a
        jump), start (START_STATES), deflection_max_rad, status
        (pipeline.solvers.simulate.CASE_STATUSES).
    jumps : dict of ndarray
        amplitude_Nm, direction, from_Hz, to_Hz, from_dB, to_dB of every
        jump (is_jump over one fine step).
    ends : dict
        (amplitude_Nm, direction) -> (theta, theta') of the lane's final
        state (at forcing phase 0).
    traces : dict or None
        (amplitude_Nm, direction) -> arrays t_s, freq_Hz, tau_act_Nm,
        tau_hb_Nm, theta_rad, omega_rad_per_s.
    """
    exp = params.experiment
    fine = exp.stepped_sweep_refine_Hz
    ratio = round(exp.stepped_sweep_step_Hz / fine)
    j_max = round((exp.sweep_freq_max_Hz - exp.sweep_freq_min_Hz) / fine)
    # frequencies from integer fine-step counts: every grid point exact and shared by both directions
    freq = sweep_frequencies_hz(exp, fine)
    lanes, starts = [], []
    for a in exp.torque_amplitudes_Nm:
        for direction, j0, j1, sign, f0 in (("up", 0, j_max, +1, freq[0]), ("down", j_max, 0, -1, freq[-1])):
            theta0, v0, start = start_state(params, a, f0, direction)
            lanes.append(_Lane(a, direction, j0, j1, sign, theta0, v0))
            starts.append(start)
    points = {k: [] for k in POINT_COLUMNS}
    jumps = {k: [] for k in JUMP_COLUMNS}
    trying = [lane.j for lane in lanes]  # the frequency each lane is running, in fine steps

    def next_run(i, outcome):
        lane, target = lanes[i], trying[i]
        g = 20 * np.log10(outcome["gain_steady"])
        first = np.isnan(lane.gain_dB)
        jumped = not first and is_jump(lane.gain_dB, g)
        if jumped and abs(target - lane.j) > 1:
            # undo: halve the step towards where it jumped (bisection in fine steps)
            lane.rejected = target
            trying[i] = lane.target(ratio)
            return 2 * np.pi * freq[trying[i]], exp.stepped_sweep_dwell_max_s, lane.theta, lane.v, False
        if jumped:
            for key, value in zip(
                jumps, (lane.amplitude_Nm, lane.direction, freq[lane.j], freq[target], lane.gain_dB, g)
            ):
                jumps[key].append(value)
        lane.steps += 1
        start = starts[i] if lane.steps == 1 else "previous_step"
        row = _step_row(lane, freq[target], g, outcome, start, params.nsee.peak_deflection)
        for key, value in zip(points, row):
            points[key].append(value)
        lane.j, lane.gain_dB = target, g
        lane.theta, lane.v = outcome["theta"], outcome["v"]
        if lane.rejected is not None and (jumped or lane.j == lane.rejected):
            lane.rejected = None
        if lane.j == lane.j_end:
            return None
        trying[i] = lane.target(ratio)
        return 2 * np.pi * freq[trying[i]], exp.stepped_sweep_dwell_max_s, lane.theta, lane.v, True

    res = simulate(
        params.nsee,
        params.actuator,
        np.array([lane.amplitude_Nm for lane in lanes]),
        2 * np.pi * freq[np.array(trying)],
        None,
        exp.stepped_sweep_settle_rtol,
        exp.stepped_sweep_dwell_max_s,
        physical=True,
        samples_per_period=samples_per_period,
        initial_state=(np.array([lane.theta for lane in lanes]), np.array([lane.v for lane in lanes])),
        next_run=next_run,
        settle_on="gain",
    )
    traces = None if samples_per_period is None else _lane_traces(lanes, res.traces, points)
    points, jumps = _in_sweep_order(points, jumps)
    ends = {(lane.amplitude_Nm, lane.direction): (lane.theta, lane.v) for lane in lanes}
    return points, jumps, ends, traces


def _step_row(lane, freq_hz, gain_db, outcome, start, peak_deflection):
    """The POINT_COLUMNS row of a lane's accepted step at freq_hz."""
    status = case_status(
        outcome["settled"], outcome["steady_periods"], outcome["deflection_max"], peak_deflection, outcome["drifting"]
    )
    return (
        lane.amplitude_Nm,
        lane.direction,
        lane.steps,
        freq_hz,
        gain_db,
        bool(outcome["settled"]),
        int(outcome["steady_periods"]),
        outcome["periods"] / freq_hz,
        lane.rejected is not None,
        start,
        outcome["deflection_max"],
        str(status),
    )


def _lane_traces(lanes, traces, points):
    """{(amplitude_Nm, direction): a lane's trace, with each sample's input frequency from its steps' dwell times}."""
    out = {}
    for lane, trace in zip(lanes, traces):
        mine = [
            k
            for k in range(len(points["freq_Hz"]))
            if points["amplitude_Nm"][k] == lane.amplitude_Nm and points["direction"][k] == lane.direction
        ]
        ends = np.cumsum([points["dwell_s"][k] for k in mine])
        step = np.minimum(np.searchsorted(ends, trace["t_s"], side="left"), len(mine) - 1)
        out[(lane.amplitude_Nm, lane.direction)] = dict(
            trace, freq_Hz=np.array([points["freq_Hz"][k] for k in mine])[step]
        )
    return out


def _in_sweep_order(points, jumps):
    """The steps by amplitude, up before down, step; each sweep's jumps in the order it meets them.

    Lanes finish their runs in any order: the rows are sorted, not appended in order.
    """
    rank = np.lexsort(
        (points["step"], [SWEEP_DIRECTIONS.index(d) for d in points["direction"]], points["amplitude_Nm"])
    )
    points = {k: np.array(v)[rank] for k, v in points.items()}
    jumps = {k: np.array(v) for k, v in jumps.items()}
    met = np.where(jumps["direction"] == SWEEP_DIRECTIONS[0], 1, -1) * jumps["from_Hz"]
    rank = np.lexsort((met, [SWEEP_DIRECTIONS.index(d) for d in jumps["direction"]], jumps["amplitude_Nm"]))
    return points, {k: v[rank] for k, v in jumps.items()}


def drift_check(params, points, ends):
    """The smallest amplitude's up-sweep, if it ends drifting, continued at the top frequency.

    A drifting step carries a mean offset that the NSEE, stiffness-free at
    theta = 0, restores only weakly, and the mean torque it holds dominates
    the RMS of a small response. Continued from the sweep's own final state
    for budget.DRIFT_CHECK_DWELLS maximal dwells, nothing else changed, the
    run shows what the state tends to: per input period, the mean
    deflection and the gain (pipeline.stages.steady_state sets them against the harmonic
    balance's orbit there).

    Returns
    -------
    dict of ndarray
        amplitude_Nm, freq_Hz, t_s (period ends after the sweep), mean_rad,
        gain_dB; empty where no up-sweep ends drifting.
    """
    exp = params.experiment
    last = {}
    for a, d, st in zip(points["amplitude_Nm"], points["direction"], points["status"]):
        if d == "up":
            last[a] = st  # rows are in sweep order: the last one wins
    drifting = sorted(a for a, st in last.items() if st == "drifting")
    columns = {k: np.array([]) for k in ("amplitude_Nm", "freq_Hz", "t_s", "mean_rad", "gain_dB")}
    if not drifting:
        return columns
    a, f = drifting[0], exp.sweep_freq_max_Hz
    res = simulate(
        params.nsee,
        params.actuator,
        np.array([a]),
        np.array([2 * np.pi * f]),
        None,
        exp.settle_rtol,
        DRIFT_CHECK_DWELLS * exp.stepped_sweep_dwell_max_s,
        physical=True,
        samples_per_period=DRIFT_SAMPLES_PER_PERIOD,
        initial_state=(np.array([ends[a, "up"][0]]), np.array([ends[a, "up"][1]])),
    )
    trace = res.traces[0]
    n = (trace["t_s"].size - 1) // DRIFT_SAMPLES_PER_PERIOD  # whole periods after the start sample
    theta = trace["theta_rad"][1 : 1 + n * DRIFT_SAMPLES_PER_PERIOD].reshape(n, DRIFT_SAMPLES_PER_PERIOD)
    tau = trace["tau_hb_Nm"][1 : 1 + n * DRIFT_SAMPLES_PER_PERIOD].reshape(n, DRIFT_SAMPLES_PER_PERIOD)
    return dict(
        amplitude_Nm=np.full(n, a),
        freq_Hz=np.full(n, f),
        t_s=np.arange(1, n + 1) / f,
        mean_rad=theta.mean(axis=1),
        gain_dB=20 * np.log10(np.sqrt(np.mean(tau**2, axis=1)) / (a / np.sqrt(2))),
    )
