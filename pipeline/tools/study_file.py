"""A study file: many actuators around one params file (pipeline.tools.study).

A study file is TOML. ``[study]`` names the base params file (relative to
the study file) and the kind of study; ``[set]`` replaces keys of the base
file for every actuator of the study (the same tables and keys as a params
file, in its units); ``[vary]`` says how each varied key is drawn, by the
key's params-file path::

    [study]
    base = "../params/paper.toml"
    kind = "tolerance"            # or "grid", "latin_hypercube"
    samples = 1000                # tolerance and latin_hypercube
    seed = 1                      # tolerance and latin_hypercube
    time_limit_s = 120            # per actuator; an overrun is a status row
    target_amplitude_Nm = 15      # optional: the requirement the study is judged on,
    target_freq_Hz = 15           # a guaranteed bandwidth of at least target_freq_Hz there

    [set.experiment]
    torque_amplitudes_Nm = [15]

    [vary.nsee]
    k_s_N_per_mm = { dist = "normal", rel_sd = 0.025 }   # mean: the base value
    R_mm = { dist = "uniform", half_width = 0.2 }        # or low/high, rel_half_width

A tolerance study draws ``dist = "normal"`` (``sd`` or ``rel_sd``, ``mean``
defaulting to the base value) or ``"uniform"`` (``low``/``high``,
``half_width`` or ``rel_half_width`` about the base value) independently per
key. A design-space study takes ``low`` and ``high`` per key, and for a grid
``points`` (every combination), for a Latin hypercube (scipy.stats.qmc)
``samples``. A count (``n_springs``) takes whole numbers: a normal draw
rounded, a uniform or Latin-hypercube draw spread evenly over the whole
numbers of its range. Draws are fixed by the file alone (seed and order of the keys), so a
resumed study draws the same actuators. Actuator 0 is the base file with
``[set]`` applied (the nominal design); the draws are 1..N.

Any problem raises StudyError with one line naming the key and the value.
"""

import itertools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.stats import qmc

from pipeline.model.params import ParamsError, is_count, parse

KINDS = ("tolerance", "grid", "latin_hypercube")
DISTRIBUTIONS = ("normal", "uniform")
STUDY_KEYS = {
    "base": str,
    "kind": str,
    "samples": int,
    "seed": int,
    "time_limit_s": float,
    "target_amplitude_Nm": float,
    "target_freq_Hz": float,
    "max_deflection_rad": float,
}
REQUIRED = {
    "tolerance": ("base", "kind", "samples", "seed"),
    "grid": ("base", "kind"),
    "latin_hypercube": ("base", "kind", "samples", "seed"),
}
VARY_KEYS = {
    "tolerance": ("dist", "mean", "sd", "rel_sd", "low", "high", "half_width", "rel_half_width"),
    "grid": ("low", "high", "points"),
    "latin_hypercube": ("low", "high"),
}
TIME_LIMIT_S = 300.0  # per actuator, unless [study] says otherwise
MAX_ACTUATORS = 10**6  # a grid's combinations or the samples: more is a typo, not a study


class StudyError(ValueError):
    """A study file that cannot describe a study; one-line message."""


@dataclass(frozen=True)
class Study:
    """A parsed study file.

    Attributes
    ----------
    source : str
        The study file's path, for messages.
    kind : str
        One of KINDS.
    base : dict
        The base params file's tables with ``[set]`` applied (params-file units).
    keys : tuple
        The varied keys, ``"table.key"``, in the file's order.
    values : numpy.ndarray
        (actuators, keys): row 0 the base, rows 1..N the draws, params-file units.
    integer : tuple
        Per key, whether its values are integers.
    time_limit_s : float
        Per actuator.
    target : tuple or None
        (amplitude [N m], frequency [Hz]) of the requirement, or None.
    laws : tuple
        Per key, how it is drawn, in words.
    ranges : tuple
        Per key, the (low, high) it is drawn within, or None for a normal draw.
    max_deflection_rad : float or None
        A design-space study's deflection limit at the largest amplitude, for
        its DF-only optimum (pipeline.tools.inverse_design), or None.
    """

    source: str
    kind: str
    base: dict
    keys: tuple
    values: np.ndarray
    integer: tuple
    time_limit_s: float
    target: tuple | None
    laws: tuple = ()
    ranges: tuple = ()
    max_deflection_rad: float | None = None

    def params_text(self, i):
        """The params file (TOML text) of actuator ``i``."""
        raw = {table: dict(entries) for table, entries in self.base.items()}
        for key, value, integer in zip(self.keys, self.values[i], self.integer):
            table, name = key.split(".")
            raw[table][name] = int(value) if integer else float(value)
        return toml_text(raw)


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"no TOML for {v!r}")


def toml_text(raw):
    """TOML text of ``{table: {key: value}}`` (numbers, strings, booleans and lists of them)."""
    lines = []
    for table, entries in raw.items():
        lines += [f"[{table}]", *(f"{key} = {_value(value)}" for key, value in entries.items()), ""]
    return "\n".join(lines)


def _number(key, v):
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise StudyError(f"{key} = {v!r} must be a finite number")
    return float(v)


def _study_table(source, raw):
    given = raw.get("study")
    if not isinstance(given, dict):
        raise StudyError(f"{source}: missing table [study]")
    for key, value in given.items():
        if key not in STUDY_KEYS:
            raise StudyError(f"{source}: unknown key study.{key} = {value!r}; expected one of {', '.join(STUDY_KEYS)}")
        kind = STUDY_KEYS[key]
        if kind is str and not isinstance(value, str):
            raise StudyError(f"{source}: study.{key} = {value!r} must be a string")
        if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
            raise StudyError(f"{source}: study.{key} = {value!r} must be an integer")
    kind = given.get("kind")
    if kind not in KINDS:
        raise StudyError(f"{source}: study.kind = {kind!r} must be one of {', '.join(map(repr, KINDS))}")
    for key in REQUIRED[kind]:
        if key not in given:
            raise StudyError(f"{source}: missing key study.{key} (a {kind} study needs it)")
    if "samples" in given and not 1 <= given["samples"] <= MAX_ACTUATORS:
        raise StudyError(f"{source}: study.samples = {given['samples']!r} must be 1 to {MAX_ACTUATORS}")
    limit = _number(f"{source}: study.time_limit_s", given.get("time_limit_s", TIME_LIMIT_S))
    if limit <= 0:
        raise StudyError(f"{source}: study.time_limit_s = {limit!r} must be positive")
    target = None
    if ("target_amplitude_Nm" in given) != ("target_freq_Hz" in given):
        missing = "target_freq_Hz" if "target_amplitude_Nm" in given else "target_amplitude_Nm"
        raise StudyError(f"{source}: missing key study.{missing} (a target takes both)")
    if (
        "max_deflection_rad" in given
        and not _number(f"{source}: study.max_deflection_rad", given["max_deflection_rad"]) > 0
    ):
        raise StudyError(f"{source}: study.max_deflection_rad = {given['max_deflection_rad']!r} must be positive")
    if "target_amplitude_Nm" in given:
        target = tuple(_number(f"{source}: study.{k}", given[k]) for k in ("target_amplitude_Nm", "target_freq_Hz"))
        if min(target) <= 0:
            raise StudyError(f"{source}: study.target_* = {target!r} must be positive")
    return given, kind, limit, target


def _base(source, path, given):
    base_path = (Path(path).parent / given["base"]).resolve()
    try:
        raw = tomllib.loads(base_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise StudyError(f"{source}: study.base = {given['base']!r}: cannot read it: {err}") from None
    # a params file is tables of numbers, strings, booleans and lists: anything else is no base to draw from
    for table, entries in raw.items():
        if not isinstance(entries, dict):
            raise StudyError(f"{source}: study.base = {given['base']!r}: {table} = {entries!r} is not a table")
        for key, value in entries.items():
            try:
                _value(value)
            except TypeError:
                raise StudyError(
                    f"{source}: study.base = {given['base']!r}: {table}.{key} = {value!r} is not a params value"
                ) from None
    return raw


def _apply_set(source, raw, overrides):
    if not isinstance(overrides, dict):
        raise StudyError(f"{source}: set = {overrides!r} must be a table [set.<table>]")
    for table, entries in overrides.items():
        if not isinstance(entries, dict):
            raise StudyError(f"{source}: set.{table} = {entries!r} must be a table [set.{table}]")
        raw.setdefault(table, {}).update(entries)
    return raw


def _varied(source, raw, vary, kind):
    if not isinstance(vary, dict) or not vary:
        raise StudyError(f"{source}: missing table [vary.<table>] (at least one key to vary)")
    specs = []
    for table, entries in vary.items():
        if not isinstance(entries, dict) or table not in raw:
            raise StudyError(f"{source}: vary.{table}: the base file has no table [{table}] to vary")
        for name, spec in entries.items():
            key = f"vary.{table}.{name}"
            base = raw[table].get(name)
            if isinstance(base, bool) or not isinstance(base, int | float):
                raise StudyError(f"{source}: {key}: the base file's {table}.{name} = {base!r} is not a number to vary")
            if not isinstance(spec, dict):
                raise StudyError(f"{source}: {key} = {spec!r} must be a table such as {{ low = 1, high = 2 }}")
            for k in spec:
                if k not in VARY_KEYS[kind]:
                    raise StudyError(
                        f"{source}: unknown key {key}.{k} = {spec[k]!r} for a {kind} study; expected {', '.join(sorted(VARY_KEYS[kind]))}"
                    )
            specs.append((f"{table}.{name}", base, spec))
    return specs


def _whole_numbers(where, lo, hi):
    """(first, last) whole number in [lo, hi]; StudyError where there is none."""
    first, last = math.ceil(lo), math.floor(hi)
    if first > last:
        raise StudyError(f"{where}: [{lo:g}, {hi:g}] holds no whole number, and this key is a count")
    return first, last


def _spread(where, lo, hi, u, count):
    """``u`` in [0, 1) onto [lo, hi]; for a count, onto the whole numbers in it, each as likely."""
    if count:
        first, last = _whole_numbers(where, lo, hi)
        return np.minimum(np.floor(first + (last - first + 1) * u), last)
    return lo + (hi - lo) * u


def _tolerance(source, specs, samples, seed):
    rng = np.random.default_rng(seed)
    z, u = rng.standard_normal((samples, len(specs))), rng.random((samples, len(specs)))
    columns, laws, ranges = [], [], []
    for j, (key, base, spec) in enumerate(specs):
        where = f"{source}: vary.{key}"
        dist = spec.get("dist")
        if dist not in DISTRIBUTIONS:
            raise StudyError(f"{where}.dist = {dist!r} must be one of {', '.join(map(repr, DISTRIBUTIONS))}")
        if dist == "normal":
            mean = _number(f"{where}.mean", spec.get("mean", base))
            given = [k for k in ("sd", "rel_sd") if k in spec]
            if len(given) != 1:
                raise StudyError(f"{where}: a normal draw takes one of sd, rel_sd (given: {given or 'none'})")
            sd = _number(f"{where}.{given[0]}", spec[given[0]]) * (abs(mean) if given[0] == "rel_sd" else 1.0)
            if sd < 0:
                raise StudyError(f"{where}.{given[0]} = {spec[given[0]]!r} must not be negative")
            columns.append(mean + sd * z[:, j])
            laws.append(f"normal, mean {mean:g}, sd {sd:g}")
            ranges.append(None)
        else:
            forms = [f for f in (("low", "high"), ("half_width",), ("rel_half_width",)) if all(k in spec for k in f)]
            if len(forms) != 1 or any(k in spec for k in ("mean", "sd", "rel_sd")):
                raise StudyError(f"{where}: a uniform draw takes low and high, or half_width, or rel_half_width")
            if forms[0] == ("low", "high"):
                lo, hi = _number(f"{where}.low", spec["low"]), _number(f"{where}.high", spec["high"])
            else:
                name = forms[0][0]
                w = _number(f"{where}.{name}", spec[name]) * (abs(base) if name == "rel_half_width" else 1.0)
                lo, hi = base - w, base + w
            if hi < lo:
                raise StudyError(f"{where}: low {lo!r} is above high {hi!r}")
            columns.append(_spread(where, lo, hi, u[:, j], is_count(key)))
            laws.append(f"uniform on [{lo:g}, {hi:g}]")
            ranges.append((lo, hi))
    return np.column_stack(columns), tuple(laws), tuple(ranges)


def _bounds(source, key, spec):
    where = f"{source}: vary.{key}"
    for k in ("low", "high"):
        if k not in spec:
            raise StudyError(f"{where}: missing key {k}")
    lo, hi = _number(f"{where}.low", spec["low"]), _number(f"{where}.high", spec["high"])
    if hi < lo:
        raise StudyError(f"{where}: low {lo!r} is above high {hi!r}")
    return lo, hi


def _grid(source, specs):
    axes, laws, ranges = [], [], []
    for key, base, spec in specs:
        lo, hi = _bounds(source, key, spec)
        points = spec.get("points")
        if isinstance(points, bool) or not isinstance(points, int) or points < 1:
            raise StudyError(f"{source}: vary.{key}.points = {points!r} must be a positive integer")
        if is_count(key):
            first, last = _whole_numbers(f"{source}: vary.{key}", lo, hi)
            if points > last - first + 1:
                raise StudyError(
                    f"{source}: vary.{key}.points = {points!r}: [{lo:g}, {hi:g}] holds {last - first + 1} whole numbers, and this key is a count"
                )
            lo, hi = first, last
        axes.append(np.linspace(lo, hi, points))
        laws.append(f"grid of {points} on [{lo:g}, {hi:g}]")
        ranges.append((lo, hi))
    if math.prod(len(a) for a in axes) > MAX_ACTUATORS:
        raise StudyError(f"{source}: vary: {math.prod(len(a) for a in axes)} grid points, more than {MAX_ACTUATORS}")
    return np.array(list(itertools.product(*axes)), dtype=float), tuple(laws), tuple(ranges)


def _latin_hypercube(source, specs, samples, seed):
    bounds = np.array([_bounds(source, key, spec) for key, _, spec in specs])
    unit = qmc.LatinHypercube(d=len(specs), seed=np.random.default_rng(seed)).random(samples)
    laws = tuple(f"Latin hypercube on [{lo:g}, {hi:g}]" for lo, hi in bounds)
    draws = np.column_stack(
        [
            _spread(f"{source}: vary.{key}", lo, hi, unit[:, j], is_count(key))
            for j, ((lo, hi), (key, _, _)) in enumerate(zip(bounds, specs))
        ]
    )
    return draws, laws, tuple(map(tuple, bounds))


def load(path):
    """The Study of the study file at ``path``; StudyError naming the key on any problem."""
    source = str(path)
    try:
        raw = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise StudyError(f"{source}: cannot read study file: {err.__class__.__name__}: {err}") from None
    except tomllib.TOMLDecodeError as err:
        raise StudyError(f"{source}: not valid TOML: {err}") from None
    for table in raw:
        if table not in ("study", "set", "vary"):
            raise StudyError(f"{source}: unknown table [{table}]; expected [study], [set.<table>], [vary.<table>]")
    given, kind, limit, target = _study_table(source, raw)
    base = _base(source, path, given)
    base = _apply_set(source, base, raw.get("set", {}))
    specs = _varied(source, base, raw.get("vary"), kind)
    if kind == "tolerance":
        draws, laws, ranges = _tolerance(source, specs, given["samples"], given["seed"])
    elif kind == "grid":
        draws, laws, ranges = _grid(source, specs)
    else:
        draws, laws, ranges = _latin_hypercube(source, specs, given["samples"], given["seed"])
    integer = tuple(is_count(key) for key, _, _ in specs)
    draws = np.where(integer, np.round(draws), draws)
    nominal = np.array([float(base_value) for _, base_value, _ in specs])
    study = Study(
        source=source,
        kind=kind,
        base=base,
        keys=tuple(key for key, _, _ in specs),
        values=np.vstack([nominal, draws]),
        integer=integer,
        time_limit_s=limit,
        target=target,
        laws=laws,
        ranges=ranges,
        max_deflection_rad=given.get("max_deflection_rad"),
    )
    try:
        amplitudes = parse(
            study.params_text(0), source=f"{source}: the base file with [set]"
        ).experiment.torque_amplitudes_Nm
    except ParamsError as err:
        raise StudyError(str(err)) from None
    if target is not None and not np.any(np.isclose(amplitudes, target[0], rtol=1e-12, atol=0)):
        raise StudyError(
            f"{source}: study.target_amplitude_Nm = {target[0]!r} is not one of the torque amplitudes {list(amplitudes)} (set experiment.torque_amplitudes_Nm)"
        )
    return study
