"""Stepped up- and down-sweeps of the physical model: hysteresis in time.

Beyond the paper. At each torque amplitude, one sweep goes up the sweep
range and one comes down it, at ``stepped_sweep_step_Hz``; each frequency
starts from the state the previous one ended in (at forcing phase 0), and
dwells until its gain has settled: the energy of tau_hb and the mean
deflection over three successive windows of P input periods agree to
``stepped_sweep_settle_rtol`` (pipeline.solvers.simulate's settle_on="gain"), or for
at most ``stepped_sweep_dwell_max_s``. A step whose energy repeats while its
mean still moves is stopped as ``drifting``: not a steady state (nfr.md
shows it is a transient offset that the NSEE, stiffness-free at theta = 0,
restores only slowly). The gain and the mean, not the whole state: a state
just past a fold leaves the old branch slowly (the saddle-node's ghost) and
moves the gain a lot, which the test waits for.

The first frequency starts on the first-harmonic balance of the exact law's
DF there (pipeline.solvers.first_harmonic; on the branch a slow sweep from beyond
the range would be on), not from rest: from rest, a small fast oscillation
carries a mean offset that the NSEE, stiffness-free at theta = 0, restores
only algebraically slowly, and the sweep would begin with a drift. Where
that branch does not reach the first frequency inside the NSEE's static
range, the sweep starts from rest, and ``start`` says so.

When one step jumps (is_jump), the step is undone and
tried again at half the distance, until the jump happens within one
``stepped_sweep_refine_Hz`` step: every accepted step still starts from the
steady state before it, and the jump's frequency is known to the fine step.

As a stage, writes ``stepped_sweeps.csv`` (every accepted step),
``stepped_jumps.csv`` (every jump), ``stepped_drift.csv`` (drift_check) and
``stepped_sweep_traces.npy``: float32
rows (lane, t_s, freq_Hz, tau_act_Nm, tau_hb_Nm, theta_rad,
omega_rad_per_s) at TRACE_SAMPLES_PER_PERIOD per input period, lane = 2 i +
(0 up, 1 down) for the i-th torque amplitude, for the rerun recording.

Every lane (amplitude x direction) is one case of a single batch of
pipeline.solvers.simulate, which restarts a lane at its next frequency as soon as
its dwell ends (``next_run``), so lanes never wait for each other.
"""

import io
from dataclasses import dataclass

import numpy as np

from pipeline.build import stage
from pipeline.model import describing_function
from pipeline.model.budget import DRIFT_CHECK_DWELLS
from pipeline.model.params import sweep_frequencies_hz
from pipeline.model.result_names import SWEEP_DIRECTIONS, SWEEP_TRACE_COLUMNS
from pipeline.solvers import first_harmonic
from pipeline.solvers.crossings import is_jump
from pipeline.solvers.simulate import case_status, simulate

WRITES = {
    (
        "stepped_sweeps.csv",
        "stepped_jumps.csv",
    ): "every accepted step of the stepped up/down sweeps (gain, settled, dwell, whether it was locating a jump, `start`: `df_balance`, `rest` or `previous_step`, `deflection_max_rad`, `status` as in `fa_phs.csv`) and every jump found",
    "stepped_drift.csv": "the smallest amplitude's up-sweep, where it ends drifting, continued at the top frequency with nothing changed: per input period the mean deflection and the gain, for nfr.md's comparison with the harmonic balance",
    "stepped_sweep_traces.npy": "the sweeps' time traces, float32 rows (lane, t_s, freq_Hz, tau_act_Nm, tau_hb_Nm, theta_rad, omega_rad_per_s), lane = 2 i + (0 up, 1 down) for the i-th amplitude; for the recording",
}
READS = ()

TRACE_SAMPLES_PER_PERIOD = 8
# The sweeps run with traces at this many samples per period (their step
# grid is a multiple of it), every RUN_SAMPLES_PER_PERIOD // TRACE_SAMPLES_PER_PERIOD-th kept.
RUN_SAMPLES_PER_PERIOD = 16
# Samples per period of the drift check's trace (its length: budget.DRIFT_CHECK_DWELLS dwells).
DRIFT_SAMPLES_PER_PERIOD = 16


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
    points = {
        k: []
        for k in (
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
    }
    jumps = {k: [] for k in ("amplitude_Nm", "direction", "from_Hz", "to_Hz", "from_dB", "to_dB")}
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
        dwell = outcome["periods"] / freq[target]
        lane.steps += 1
        status = str(
            case_status(
                outcome["settled"],
                outcome["steady_periods"],
                outcome["deflection_max"],
                params.nsee.peak_deflection,
                outcome["drifting"],
            )
        )
        start = starts[i] if lane.steps == 1 else "previous_step"
        row = (
            lane.amplitude_Nm,
            lane.direction,
            lane.steps,
            freq[target],
            g,
            bool(outcome["settled"]),
            int(outcome["steady_periods"]),
            dwell,
            lane.rejected is not None,
            start,
            outcome["deflection_max"],
            status,
        )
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
    traces = None
    if samples_per_period is not None:
        traces = {}
        for lane, trace in zip(lanes, res.traces):
            # each sample's input frequency, from the accepted steps' dwell times
            mine = [
                k
                for k in range(len(points["freq_Hz"]))
                if points["amplitude_Nm"][k] == lane.amplitude_Nm and points["direction"][k] == lane.direction
            ]
            ends = np.cumsum([points["dwell_s"][k] for k in mine])
            step = np.minimum(np.searchsorted(ends, trace["t_s"], side="left"), len(mine) - 1)
            traces[(lane.amplitude_Nm, lane.direction)] = dict(
                trace, freq_Hz=np.array([points["freq_Hz"][k] for k in mine])[step]
            )
    # in sweep order: by amplitude, up before down, step
    rank = np.lexsort(
        (points["step"], [SWEEP_DIRECTIONS.index(d) for d in points["direction"]], points["amplitude_Nm"])
    )
    points = {k: np.array(v)[rank] for k, v in points.items()}
    jumps = {k: np.array(v) for k, v in jumps.items()}
    # likewise, each sweep's jumps in the order it meets them (lanes finish their runs in any order)
    met = np.where(jumps["direction"] == SWEEP_DIRECTIONS[0], 1, -1) * jumps["from_Hz"]
    rank = np.lexsort((met, [SWEEP_DIRECTIONS.index(d) for d in jumps["direction"]], jumps["amplitude_Nm"]))
    jumps = {k: v[rank] for k, v in jumps.items()}
    ends = {(lane.amplitude_Nm, lane.direction): (lane.theta, lane.v) for lane in lanes}
    return points, jumps, ends, traces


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


def traces_array(params, traces):
    """The traces as one float32 array, rows (lane, t_s, freq_Hz, ...)."""
    blocks = []
    for i, a in enumerate(params.experiment.torque_amplitudes_Nm):
        for d, direction in enumerate(SWEEP_DIRECTIONS):
            tr = traces[(a, direction)]
            # each run starts on a period end: the kept samples stay evenly spaced
            keep = slice(None, None, RUN_SAMPLES_PER_PERIOD // TRACE_SAMPLES_PER_PERIOD)
            blocks.append(
                np.column_stack([np.full(tr["t_s"][keep].size, 2 * i + d)] + [tr[k][keep] for k in SWEEP_TRACE_COLUMNS])
            )
    return np.concatenate(blocks).astype(np.float32)


def build(params):
    points, jumps, ends, traces = stepped_sweeps(params, RUN_SAMPLES_PER_PERIOD)
    drift = drift_check(params, points, ends)
    points["settled"] = np.where(points["settled"], "true", "false")
    points["locating"] = np.where(points["locating"], "true", "false")
    buffer = io.BytesIO()
    np.save(buffer, traces_array(params, traces), allow_pickle=False)
    return {
        "stepped_sweeps.csv": stage.csv_text(points),
        "stepped_jumps.csv": stage.csv_text(jumps),
        "stepped_sweep_traces.npy": buffer.getvalue(),
        "stepped_drift.csv": stage.csv_text(drift),
    }


if __name__ == "__main__":
    stage.main(build)
