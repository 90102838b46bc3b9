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

import numpy as np

from pipeline.build import stage
from pipeline.model.result_names import SWEEP_DIRECTIONS, SWEEP_TRACE_COLUMNS
from pipeline.solvers.stepped_sweep import drift_check, stepped_sweeps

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
