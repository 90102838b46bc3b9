"""What a build may cost, priced from the params before anything runs.

Every simulation of the pipeline steps in proportion to the fastest motion
of its case: the forcing frequency f or the NSEE's stiffest natural
frequency f_n = sqrt(k_max / J) / (2 pi), whichever is faster
(pipeline.solvers.simulate's step rule). So, whatever the actuator, a simulation
of duration t costs in proportion to the cycles of that motion it covers,
max(t, 2/f) max(f, f_n) (two input periods at least: eq. (gain)'s window).
The budgets below bound the worst case, in which no case settles before
its time limit; pipeline.model.params rejects a file over any of them with one
line naming the key to change. docs/actuator.md ("Build budget") states the rule.

The harmonic balance finds its work as it goes: every bifurcation point
of the symmetric orbit and of the families born there can start another
family. Its price is capped rather than predicted: at most
``max_families_per_amplitude`` families of each kind per amplitude (the
params file's [continuation] table, FAMILIES_PER_AMPLITUDE by default),
each of at most FAMILY_POINTS continuation points, and the points of all
of them together are held to a budget like the time domain's. The
families through runs from rest (pipeline.stages.subharmonic_families, at most its
MAX_FAMILIES per amplitude and period count) are bounded there, not here.
"""

import numpy as np

from pipeline.model.result_names import DF_STIFFNESS, INVERSIONS

BUDGETS = {
    "sweep_cases": 2e5,  # amplitudes x frequencies x models of the frequency sweeps
    "sweep_cycles": 5e7,  # cycles of the fastest motion, all sweep cases together
    "stepped_cycles": 2e5,  # the same, along one stepped sweep (the lanes run side by side)
    "stepped_trace_periods": 1e6,  # input periods of all stepped sweeps, kept as traces
    "trace_periods": 5e4,  # input periods of one trace case
    "slowest_ratio": 2e3,  # fastest motion / lowest sweep frequency: harmonics and Floquet steps there
    "family_points": 6e5,  # continuation points of every family born at a bifurcation, all amplitudes
    "deliverable_points": 1e6,  # continuation points of the deliverable-torque arcs, all frequencies
}
# Families continued per amplitude and kind of bifurcation, unless [continuation] says otherwise.
FAMILIES_PER_AMPLITUDE = 4
# Continuation points per family (pipeline.solvers.branch_switching, and each direction of pipeline.solvers.subharmonic_orbits).
FAMILY_POINTS = 3000
# Continuation points per piece of a deliverable-torque arc (pipeline.solvers.deliverable_torque),
# two pieces per frequency.
ARC_POINTS = 2000
ARC_PIECES = 2
# Kinds of bifurcation that start families: symmetry breaking (asymmetric), period doubling (1:2).
FAMILY_KINDS = 2
# The stated bound: no accepted file's build should take more than this times the paper's.
# Not provable from the params (the primary branches' work is found as it goes): the widened
# survey checks it (tests/actuator_space.py build).
BUILD_MULTIPLE = 3.0
# Dwells a stepped sweep may add while it locates its jumps (bisection to the fine step).
LOCATED_JUMPS = 4
# An up-sweep that ends drifting is continued at the top frequency for this many
# maximal dwells (pipeline.solvers.stepped_sweep.drift_check); priced with the stepped sweep.
DRIFT_CHECK_DWELLS = 2


class OverBudget(ValueError):
    """A params file whose worst-case cost exceeds a budget; one-line message."""


def sweep_models():
    """Models of the frequency sweeps: the physical one and every DF variant."""
    return 1 + len(DF_STIFFNESS) * len(INVERSIONS)


def costs(nsee, J_act, experiment, sweep_freqs_hz, stepped_freqs_hz, continuation):
    """Worst-case costs of a build, keyed as BUDGETS.

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE
    J_act : float
        Inertia [kg m^2].
    experiment : pipeline.model.params.Experiment
    sweep_freqs_hz : ndarray
        Every distinct frequency of the sweep grids [Hz].
    stepped_freqs_hz : ndarray
        The stepped sweeps' coarse frequencies [Hz].
    continuation : pipeline.model.params.Continuation
    """
    exp = experiment
    f_n = np.sqrt(nsee.max_stiffness / J_act) / (2 * np.pi)

    def cycles(t, f):
        return np.maximum(t, 2 / f) * np.maximum(f, f_n)

    amps = len(exp.torque_amplitudes_Nm)
    refine_dwells = LOCATED_JUMPS * (np.log2(exp.stepped_sweep_step_Hz / exp.stepped_sweep_refine_Hz) + 1)
    dwell = exp.stepped_sweep_dwell_max_s
    # a located jump dwells near the top of the range, at the costliest frequency
    stepped = cycles(dwell, stepped_freqs_hz).sum() + (refine_dwells + DRIFT_CHECK_DWELLS) * cycles(
        dwell, stepped_freqs_hz[-1]
    )
    stepped_periods = np.maximum(dwell * stepped_freqs_hz, 2).sum() + refine_dwells * max(
        dwell * stepped_freqs_hz[-1], 2
    )
    return {
        "sweep_cases": amps * sweep_freqs_hz.size * sweep_models(),
        "sweep_cycles": amps * sweep_models() * cycles(exp.settle_max_time_s, sweep_freqs_hz).sum(),
        "stepped_cycles": float(stepped),
        "stepped_trace_periods": 2 * amps * float(stepped_periods),
        "trace_periods": max(max(exp.settle_max_time_s * f, 2.0) for _, f in exp.trace_cases_Nm_Hz),
        "slowest_ratio": float(max(f_n, exp.sweep_freq_max_Hz) / exp.sweep_freq_min_Hz),
        "family_points": amps * FAMILY_KINDS * continuation.max_families_per_amplitude * FAMILY_POINTS,
        "deliverable_points": stepped_freqs_hz.size * ARC_PIECES * ARC_POINTS,
    }


def check(nsee, J_act, experiment, sweep_freqs_hz, stepped_freqs_hz, continuation):
    """Raise OverBudget, naming the key to change, if a cost exceeds BUDGETS."""
    exp = experiment
    c = costs(nsee, J_act, exp, sweep_freqs_hz, stepped_freqs_hz, continuation)
    over = {k: v for k, v in c.items() if v > BUDGETS[k]}
    if not over:
        return c
    k = next(iter(over))
    over_by = f"above the build budget of {BUDGETS[k]:.3g}"
    if k == "sweep_cases":
        raise OverBudget(
            f"experiment.sweep_freq_steps_Hz = {list(exp.sweep_freq_steps_Hz)!r} over {exp.sweep_freq_min_Hz:g}..{exp.sweep_freq_max_Hz:g} Hz"
            f" gives {sweep_freqs_hz.size} frequencies per amplitude and model, {c[k]:.3g} sweep cases, {over_by} (coarsen the grid or narrow the range)"
        )
    if k == "sweep_cycles":
        raise OverBudget(
            f"experiment.settle_max_time_s = {exp.settle_max_time_s!r}: the frequency sweeps could simulate {c[k]:.3g} cycles of their fastest motion, {over_by} (lower it, or sweep fewer frequencies)"
        )
    if k in ("stepped_cycles", "stepped_trace_periods"):
        what = (
            "cycles of its fastest motion along one stepped sweep"
            if k == "stepped_cycles"
            else "input periods of stepped-sweep traces"
        )
        raise OverBudget(
            f"experiment.stepped_sweep_dwell_max_s = {exp.stepped_sweep_dwell_max_s!r}: up to {c[k]:.3g} {what}, {over_by} (lower it, or raise experiment.stepped_sweep_step_Hz)"
        )
    if k == "family_points":
        raise OverBudget(
            f"continuation.max_families_per_amplitude = {continuation.max_families_per_amplitude!r}: with {len(exp.torque_amplitudes_Nm)} torque amplitudes the orbit families could take"
            f" {c[k]:.3g} continuation points, {over_by} (lower it, or sweep fewer amplitudes)"
        )
    if k == "deliverable_points":
        raise OverBudget(
            f"experiment.stepped_sweep_step_Hz = {exp.stepped_sweep_step_Hz!r}: the deliverable-torque arcs at its {stepped_freqs_hz.size} frequencies could take"
            f" {c[k]:.3g} continuation points, {over_by} (raise it, or narrow the sweep range)"
        )
    if k == "trace_periods":
        i = int(np.argmax([f for _, f in exp.trace_cases_Nm_Hz]))
        raise OverBudget(
            f"experiment.trace_cases_Nm_Hz[{i}] = {list(exp.trace_cases_Nm_Hz[i])!r}: with settle_max_time_s = {exp.settle_max_time_s!r} it could record {c[k]:.3g} input periods, {over_by} (lower settle_max_time_s)"
        )
    raise OverBudget(
        f"experiment.sweep_freq_min_Hz = {exp.sweep_freq_min_Hz!r}: the fastest motion is {c[k]:.3g} times faster, {over_by};"
        " the harmonic balance and its Floquet multipliers resolve it at every period of the lowest frequency (raise sweep_freq_min_Hz)"
    )
