"""Load and validate a params file; convert Table I's units to SI once.

The file's keys carry Table I's units (mm, N/mm); everything returned here
is SI (m, N/m). Any problem raises ParamsError whose message is one line
naming the file, the key and the offending value.

A file is also priced before anything runs (pipeline.model.budget): one whose
worst-case cost exceeds a budget is rejected the same way. The optional
table [continuation] sets the caps of the harmonic-balance work, whose
defaults pipeline.model.budget holds. The optional table [motor] gives the
drive's limits (pipeline.model.motor); without it the drive is unlimited, as
in the paper, and the results say what it would have to deliver.

``python -m pipeline.tools.check_params FILE`` checks a file, prints it in SI and the
frequencies that matter for it (pipeline/tools/check_params.py).
"""

import math
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.model import budget
from pipeline.model.elastic_element import NSEE
from pipeline.model.motor import RPM, Motor

MM = 1e-3  # m per mm
N_PER_MM = 1e3  # (N/m) per (N/mm)
CONTROL_BANDWIDTH_SPAN = 10  # control_bandwidth_Hz at most this times sweep_freq_max_Hz


class ParamsError(ValueError):
    """A params file that cannot describe an actuator; one-line message."""


@dataclass(frozen=True)
class Actuator:
    """Equivalent actuator dynamics of Fig. sea / eq. (seadyn), SI.

    Attributes
    ----------
    J_act : float
        Inertia [kg m^2].
    D_act : float
        Viscous damping [N m s/rad].
    """

    J_act: float
    D_act: float


@dataclass(frozen=True)
class Experiment:
    """Settings of the paper's Sec. IV experiments.

    Attributes
    ----------
    torque_amplitudes_Nm : tuple of float
        Input torque amplitudes A_tau [N m], increasing.
    sweep_freq_min_Hz, sweep_freq_max_Hz : float
        Inclusive ends of every frequency sweep [Hz].
    sweep_freq_steps_Hz : tuple of float
        One sweep grid per step [Hz].
    settle_rtol : float
        Relative tolerance of the steady-state (settling) test.
    settle_max_time_s : float
        Simulated time after which an unsettled case is stopped [s].
    trace_cases_Nm_Hz : tuple of (float, float)
        (amplitude [N m], frequency [Hz]) of each time-trace case.
    stepped_sweep_step_Hz, stepped_sweep_refine_Hz : float
        Frequency step of the stepped up/down sweeps [Hz], and the finer
        step a jump found between two steps is swept again at [Hz].
    stepped_sweep_settle_rtol : float
        Relative tolerance of a stepped sweep's settled gain.
    stepped_sweep_dwell_max_s : float
        Longest dwell at one frequency of a stepped sweep [s].
    control_bandwidth_Hz, control_damping : float
        Closed-loop pole frequency [Hz] and damping ratio of the torque
        controllers (pipeline.stages.controller).
    control_fixed_design_Nm : float
        Torque amplitude [N m] at whose DF amplitude the fixed-gain
        controller is designed.
    control_tracking_freq_Hz : float
        Frequency [Hz] of the tracking-error test.
    """

    torque_amplitudes_Nm: tuple
    sweep_freq_min_Hz: float
    sweep_freq_max_Hz: float
    sweep_freq_steps_Hz: tuple
    settle_rtol: float
    settle_max_time_s: float
    trace_cases_Nm_Hz: tuple
    stepped_sweep_step_Hz: float
    stepped_sweep_refine_Hz: float
    stepped_sweep_settle_rtol: float
    stepped_sweep_dwell_max_s: float
    control_bandwidth_Hz: float
    control_damping: float
    control_fixed_design_Nm: float
    control_tracking_freq_Hz: float


@dataclass(frozen=True)
class Continuation:
    """Caps of the harmonic-balance work (the optional table [continuation]).

    Attributes
    ----------
    max_families_per_amplitude : int
        Orbit families continued per torque amplitude from the bifurcation
        points of each kind (asymmetric families from symmetry breaking,
        1:2 families from period doubling); the points beyond it are
        recorded with status ``capped`` in the families' ranges tables.
    """

    max_families_per_amplitude: int = budget.FAMILIES_PER_AMPLITUDE


@dataclass(frozen=True)
class Params:
    """A validated params file, in SI units."""

    source: str
    actuator: Actuator
    nsee: NSEE
    experiment: Experiment
    continuation: Continuation = Continuation()
    motor: Motor | None = None


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _positive(v):
    return _is_number(v) and math.isfinite(v) and v > 0


def _check_positive(key, v):
    if not _is_number(v):
        raise ParamsError(f"{key} = {v!r} must be a number")
    if not _positive(v):
        raise ParamsError(f"{key} = {v!r} must be finite and > 0")
    return float(v)


def is_count(key):
    """Whether the params key ``table.key`` takes a whole number (a count)."""
    table, name = key.split(".")
    return {**SCHEMA, **OPTIONAL}.get(table, {}).get(name) is _check_count


def _check_count(key, v):
    if not isinstance(v, int) or isinstance(v, bool) or v < 1:
        raise ParamsError(f"{key} = {v!r} must be a positive integer")
    return v


def _check_positive_list(key, v):
    if not isinstance(v, list) or not v:
        raise ParamsError(f"{key} = {v!r} must be a non-empty list of numbers")
    values = tuple(_check_positive(f"{key}[{i}]", x) for i, x in enumerate(v))
    dupes = sorted({x for x in values if values.count(x) > 1})
    if dupes:
        raise ParamsError(f"{key} = {v!r} repeats the value {dupes[0]!r}")
    return values


def _check_cases(key, v):
    if not isinstance(v, list) or not v:
        raise ParamsError(f"{key} = {v!r} must be a non-empty list of [amplitude_Nm, freq_Hz]")
    cases = []
    for i, case in enumerate(v):
        if not isinstance(case, list) or len(case) != 2:
            raise ParamsError(f"{key}[{i}] = {case!r} must be a pair [amplitude_Nm, freq_Hz]")
        cases.append((_check_positive(f"{key}[{i}][0]", case[0]), _check_positive(f"{key}[{i}][1]", case[1])))
    return tuple(cases)


# Every key a params file must have, and how it is checked.
SCHEMA = {
    "actuator": {
        "J_act_kgm2": _check_positive,
        "D_act_Nm_s_per_rad": _check_positive,
    },
    "nsee": {
        "n_springs": _check_count,
        "k_s_N_per_mm": _check_positive,
        "R_mm": _check_positive,
        "r_mm": _check_positive,
    },
    "experiment": {
        "torque_amplitudes_Nm": _check_positive_list,
        "sweep_freq_min_Hz": _check_positive,
        "sweep_freq_max_Hz": _check_positive,
        "sweep_freq_steps_Hz": _check_positive_list,
        "settle_rtol": _check_positive,
        "settle_max_time_s": _check_positive,
        "trace_cases_Nm_Hz": _check_cases,
        "stepped_sweep_step_Hz": _check_positive,
        "stepped_sweep_refine_Hz": _check_positive,
        "stepped_sweep_settle_rtol": _check_positive,
        "stepped_sweep_dwell_max_s": _check_positive,
        "control_bandwidth_Hz": _check_positive,
        "control_damping": _check_positive,
        "control_fixed_design_Nm": _check_positive,
        "control_tracking_freq_Hz": _check_positive,
    },
}


# Tables a params file may leave out, and how each key is checked; a missing key takes its Continuation default.
OPTIONAL = {
    "continuation": {
        "max_families_per_amplitude": _check_count,
    },
    "motor": {
        "peak_torque_Nm": _check_positive,
        "continuous_torque_Nm": _check_positive,
        "stall_torque_Nm": _check_positive,
        "no_load_speed_rpm": _check_positive,
        "max_speed_rpm": _check_positive,
    },
}
MOTOR_SPEED_FORMS = (("stall_torque_Nm", "no_load_speed_rpm"), ("max_speed_rpm",))


def _check_tables(raw):
    """Check the key set against SCHEMA and OPTIONAL; return the checked values."""
    for table in raw:
        if table not in SCHEMA and table not in OPTIONAL:
            raise ParamsError(
                f"unknown table [{table}]; expected {', '.join(f'[{t}]' for t in SCHEMA)} and optionally {', '.join(f'[{t}]' for t in OPTIONAL)}"
            )
    values = {}
    for table, keys in OPTIONAL.items():
        given = raw.get(table, {})
        if not isinstance(given, dict):
            raise ParamsError(f"{table} = {given!r} must be a table [{table}]")
        for key in given:
            if key not in keys:
                raise ParamsError(f"unknown key {table}.{key} = {given[key]!r}")
            values[f"{table}.{key}"] = keys[key](f"{table}.{key}", given[key])
    for table, keys in SCHEMA.items():
        if table not in raw:
            raise ParamsError(f"missing table [{table}]")
        if not isinstance(raw[table], dict):
            raise ParamsError(f"{table} = {raw[table]!r} must be a table [{table}]")
        for key in raw[table]:
            if key not in keys:
                raise ParamsError(f"unknown key {table}.{key} = {raw[table][key]!r}")
        for key, check in keys.items():
            if key not in raw[table]:
                raise ParamsError(f"missing key {table}.{key}")
            values[f"{table}.{key}"] = check(f"{table}.{key}", raw[table][key])
    return values


def sweep_frequencies_hz(experiment, step_hz):
    """The sweep grid [Hz] from min to max inclusive at ``step_hz``.

    Grid points are min + k step, computed from the integer k so that every
    grid is exact to rounding and identical from run to run.
    """
    count = round((experiment.sweep_freq_max_Hz - experiment.sweep_freq_min_Hz) / step_hz)
    return experiment.sweep_freq_min_Hz + step_hz * np.arange(count + 1)


def all_sweep_frequencies_hz(experiment):
    """Every distinct frequency [Hz] of the sweep grids, increasing.

    Returns
    -------
    unique : ndarray
    members : dict
        step [Hz] -> indices of that grid's frequencies into ``unique``.
    """
    grids = {step: sweep_frequencies_hz(experiment, step) for step in experiment.sweep_freq_steps_Hz}
    keys = np.concatenate([np.round(f, 9) for f in grids.values()])
    unique, inverse = np.unique(keys, return_inverse=True)
    bounds = np.cumsum([0] + [len(f) for f in grids.values()])
    return unique, {step: inverse[bounds[i] : bounds[i + 1]] for i, step in enumerate(grids)}


def _check_physics(v):
    R, r = v["nsee.R_mm"], v["nsee.r_mm"]
    if not r < R:
        raise ParamsError(f"nsee.r_mm = {r!r} must be smaller than nsee.R_mm = {R!r}")
    f_min, f_max = v["experiment.sweep_freq_min_Hz"], v["experiment.sweep_freq_max_Hz"]
    if not f_min < f_max:
        raise ParamsError(
            f"experiment.sweep_freq_max_Hz = {f_max!r} must exceed experiment.sweep_freq_min_Hz = {f_min!r}"
        )
    steps = [
        (f"experiment.sweep_freq_steps_Hz[{i}]", step) for i, step in enumerate(v["experiment.sweep_freq_steps_Hz"])
    ]
    steps.append(("experiment.stepped_sweep_step_Hz", v["experiment.stepped_sweep_step_Hz"]))
    for key, step in steps:
        if not _divides(step, f_max - f_min):
            raise ParamsError(f"{key} = {step!r} does not divide the sweep range {f_min!r}..{f_max!r} Hz")
    # the controller's closed loop is simulated around these: keep them near the analysed band (build budget)
    track = v["experiment.control_tracking_freq_Hz"]
    if not f_min <= track <= f_max:
        raise ParamsError(
            f"experiment.control_tracking_freq_Hz = {track!r} must lie in the sweep range {f_min!r}..{f_max!r} Hz"
        )
    bw = v["experiment.control_bandwidth_Hz"]
    if not f_min <= bw <= CONTROL_BANDWIDTH_SPAN * f_max:
        raise ParamsError(
            f"experiment.control_bandwidth_Hz = {bw!r} must lie in {f_min!r}..{CONTROL_BANDWIDTH_SPAN * f_max:g} Hz (sweep_freq_min_Hz to {CONTROL_BANDWIDTH_SPAN:g} x sweep_freq_max_Hz)"
        )
    refine, step = v["experiment.stepped_sweep_refine_Hz"], v["experiment.stepped_sweep_step_Hz"]
    if not (refine < step and _divides(refine, step)):
        raise ParamsError(
            f"experiment.stepped_sweep_refine_Hz = {refine!r} must be smaller than and divide experiment.stepped_sweep_step_Hz = {step!r}"
        )


def _motor(v):
    """The [motor] table's Motor, or None without one; its keys checked together."""
    given = {key for key in OPTIONAL["motor"] if f"motor.{key}" in v}
    if not given:
        return None
    for key in ("peak_torque_Nm", "continuous_torque_Nm"):
        if key not in given:
            raise ParamsError(f"missing key motor.{key} (the [motor] table needs it)")
    peak, continuous = v["motor.peak_torque_Nm"], v["motor.continuous_torque_Nm"]
    if continuous > peak:
        raise ParamsError(
            f"motor.continuous_torque_Nm = {continuous!r} must not exceed motor.peak_torque_Nm = {peak!r}"
        )
    forms = [form for form in MOTOR_SPEED_FORMS if given & set(form)]
    if len(forms) != 1 or not set(forms[0]) <= given:
        keys = ", or ".join(" with ".join(f"motor.{k}" for k in form) for form in MOTOR_SPEED_FORMS)
        named = ", ".join(
            f"motor.{k} = {v[f'motor.{k}']!r}" for k in sorted(given - {"peak_torque_Nm", "continuous_torque_Nm"})
        )
        raise ParamsError(f"[motor] needs one speed limit: {keys} alone; it has {named or 'neither'}")
    if forms[0] == ("max_speed_rpm",):
        return Motor(peak_torque=peak, continuous_torque=continuous, max_speed=v["motor.max_speed_rpm"] * RPM)
    return Motor(
        peak_torque=peak,
        continuous_torque=continuous,
        stall_torque=v["motor.stall_torque_Nm"],
        no_load_speed=v["motor.no_load_speed_rpm"] * RPM,
    )


def _divides(step, length):
    count = length / step
    return abs(count - round(count)) <= 1e-9 * max(1.0, count)


def parse(text, source="<params>"):
    """Validate the TOML text of a params file and return it in SI.

    Parameters
    ----------
    text : str
        TOML source.
    source : str
        Name used in error messages.

    Returns
    -------
    Params

    Raises
    ------
    ParamsError
        With a one-line message naming ``source``, the key and the value.
    """
    try:
        raw = tomllib.loads(text)
        v = _check_tables(raw)
        _check_physics(v)
        motor = _motor(v)
    except tomllib.TOMLDecodeError as err:
        raise ParamsError(f"{source}: not valid TOML: {err}") from None
    except ParamsError as err:
        raise ParamsError(f"{source}: {err}") from None

    nsee = NSEE(
        n_springs=v["nsee.n_springs"],
        k_s=v["nsee.k_s_N_per_mm"] * N_PER_MM,
        R=v["nsee.R_mm"] * MM,
        r=v["nsee.r_mm"] * MM,
    )
    amplitudes = tuple(sorted(v["experiment.torque_amplitudes_Nm"]))
    tau_peak = nsee.max_static_torque
    for key, values in (
        ("experiment.torque_amplitudes_Nm", amplitudes),
        ("experiment.trace_cases_Nm_Hz", [a for a, _ in v["experiment.trace_cases_Nm_Hz"]]),
        ("experiment.control_fixed_design_Nm", [v["experiment.control_fixed_design_Nm"]]),
    ):
        too_big = [a for a in values if a >= tau_peak]
        if too_big:
            raise ParamsError(
                f"{source}: {key} has {too_big[0]!r} N m, at or above the NSEE's largest static torque {tau_peak:.6g} N m (at {nsee.peak_deflection:.4g} rad)"
            )
    # the experiment's keys are its fields, in SI already: SCHEMA lists them once
    experiment = Experiment(
        **{key: v[f"experiment.{key}"] for key in SCHEMA["experiment"]} | {"torque_amplitudes_Nm": amplitudes}
    )
    actuator = Actuator(J_act=v["actuator.J_act_kgm2"], D_act=v["actuator.D_act_Nm_s_per_rad"])
    continuation = Continuation(
        **{key: v[f"continuation.{key}"] for key in OPTIONAL["continuation"] if f"continuation.{key}" in v}
    )
    try:
        budget.check(
            nsee,
            actuator.J_act,
            experiment,
            all_sweep_frequencies_hz(experiment)[0],
            sweep_frequencies_hz(experiment, experiment.stepped_sweep_step_Hz),
            continuation,
        )
    except budget.OverBudget as err:
        raise ParamsError(f"{source}: {err}") from None
    return Params(
        source=source, actuator=actuator, nsee=nsee, experiment=experiment, continuation=continuation, motor=motor
    )


def load(path):
    """Read, validate and convert the params file at ``path``.

    Returns
    -------
    Params
        The file's parameters in SI units (``parse``).

    Raises
    ------
    ParamsError
        If the file is missing, unreadable or invalid.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ParamsError(f"{path}: cannot read params file: {err.__class__.__name__}: {err}") from None
    return parse(text, source=str(path))


def load_or_exit(path):
    """``load(path)``, or exit with status 2 and the error on one stderr line."""
    try:
        return load(path)
    except ParamsError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
