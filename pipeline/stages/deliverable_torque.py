"""Stage: the output torque the actuator can deliver at each frequency, open loop (beyond the paper).

At each frequency of the stepped sweeps' grid (experiment.stepped_sweep_step_Hz
over the sweep range), the exact model's steady states against the input
amplitude (pipeline.solvers.deliverable_torque.amplitude_arc), up to the
drive's peak torque with a [motor] table, or up to the largest torque
amplitude of the experiment without one. From them the guaranteed and the
best-case peak output torque within the drive's limits
(``deliverable``): an output that exists only on a branch that coexists
with a lower one is best-case, not guaranteed. Beside them the linear
spring of eq. (kdes) that reaches the largest torque amplitude at the same
deflection, under the same limits, in closed form. At each figure, what
the drive must deliver: peak and RMS torque, peak speed, peak mechanical
power (pipeline.model.motor.needs).

Writes ``deliverable_torque.csv``.
"""

from dataclasses import replace

import numpy as np

from pipeline.build import stage
from pipeline.model import motor as motor_mod
from pipeline.model.describing_function import amplitude_from_torque, df_law
from pipeline.model.linear_sea_relations import design_stiffness
from pipeline.model.params import sweep_frequencies_hz
from pipeline.solvers import deliverable_torque as dt
from pipeline.solvers.harmonic_balance import RESIDUAL_TOL, residual

WRITES = {
    "deliverable_torque.csv": "beyond the paper: per frequency `freq_Hz`, the largest steady peak output torque within the drive's limits (`motor`: `limited` by the [motor] table, or `unlimited` with inputs up to the experiment's largest torque amplitude `input_max_Nm`), `guaranteed_Nm` (at an input where every stable steady state is within the limits, the least of them) and `best_case_Nm` (any stable steady state within them), each with its input amplitude `*_input_Nm`, what bounds it `*_limit` (docs/motor.md lists the words) and what the drive delivers there (`*_peak_torque_Nm`, `*_rms_torque_Nm`, `*_peak_speed_rad_s`, `*_peak_power_W`); the folds of the steady states in input amplitude (`folds`, `fold_min_Nm`, `fold_max_Nm`, NaN where `folds` is 0); the linear spring of eq. (kdes) under the same limits (`linear_Nm`, `linear_input_Nm`, `linear_limit`); and the arc's `harmonics`, `points`, `ends` (per piece), largest balance residual over the input amplitude `residual` and `status` (`ok`, `residual`, or a piece's end that leaves the arc incomplete)",
}
READS = ()

READINGS = ("guaranteed", "best_case")  # the two figures of Deliverable
INCOMPLETE = ("stalled", "max_points", "not_started")  # piece ends that leave the arc short of its inputs


def build(params):
    nsee, J, D = params.nsee, params.actuator.J_act, params.actuator.D_act
    exp, motor = params.experiment, params.motor
    freqs = sweep_frequencies_hz(exp, exp.stepped_sweep_step_Hz)
    A_max = motor.peak_torque if motor is not None else max(exp.torque_amplitudes_Nm)
    tau_max = max(exp.torque_amplitudes_Nm)
    k_linear = design_stiffness(tau_max, float(amplitude_from_torque(nsee.law("exact"), np.array([tau_max]))[0]))
    law = df_law(nsee, "exact")
    rows = []
    for f in freqs:
        omega = 2 * np.pi * f
        arc = dt.amplitude_arc(nsee, J, D, omega, A_max, nsee.peak_deflection, law)
        rows.append(_row(nsee, J, D, f, dt.deliverable(nsee, J, D, arc, motor), motor, A_max, k_linear))
    columns = {key: np.array([row[key] for row in rows]) for key in rows[0]}
    return {"deliverable_torque.csv": stage.csv_text(columns)}


def _row(nsee, J, D, f, d, motor, A_max, k_linear):
    arc = d.arc
    row = {"freq_Hz": f, "motor": "unlimited" if motor is None else "limited", "input_max_Nm": A_max}
    rows = [getattr(d, f"{name}_index") for name in READINGS]
    read = [i for i in rows if i >= 0]  # the drive's samples of the two figures' orbits only
    tau_act, speed, _ = dt.orbit_samples(nsee, J, D, replace(arc, A_tau=arc.A_tau[read], X=arc.X[read]))
    for name, i in zip(READINGS, rows):
        row[f"{name}_Nm"] = getattr(d, f"{name}_Nm")
        row[f"{name}_input_Nm"] = getattr(d, f"{name}_input_Nm")
        row[f"{name}_limit"] = getattr(d, f"{name}_limit")
        k = read.index(i) if i >= 0 else -1
        needs = motor_mod.needs(tau_act[k], speed[k]) if i >= 0 else dict.fromkeys(motor_mod.NEEDS, np.nan)
        row |= {f"{name}_{key}": float(value) for key, value in needs.items()}
    row["folds"] = arc.folds.size
    row["fold_min_Nm"] = float(arc.folds.min()) if arc.folds.size else np.nan
    row["fold_max_Nm"] = float(arc.folds.max()) if arc.folds.size else np.nan
    row["linear_Nm"], row["linear_input_Nm"], row["linear_limit"] = dt.linear_deliverable(
        k_linear, J, D, 2 * np.pi * f, motor, A_max
    )
    row["harmonics"], row["points"], row["ends"] = arc.harmonics, arc.A_tau.size, "/".join(arc.ends)
    row["residual"] = _largest_residual(nsee, J, D, arc)
    incomplete = [end for end in arc.ends if end in INCOMPLETE]
    row["status"] = incomplete[0] if incomplete else ("residual" if row["residual"] > RESIDUAL_TOL else "ok")
    return row


def _largest_residual(nsee, J, D, arc):
    """The largest balance residual over A_tau of the arc's orbits (0 for an empty arc)."""
    worst = 0.0
    for A, x in zip(arc.A_tau, arc.X):
        p = dt.problem(nsee, J, D, A, arc.harmonics, arc.omega)
        worst = max(worst, float(np.max(np.abs(residual(p, x, arc.omega)[0]))) / A)
    return worst


if __name__ == "__main__":
    stage.main(build)
