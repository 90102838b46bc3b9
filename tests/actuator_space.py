"""Actuators and experiments drawn over the space a user may describe (issues 12 and 32).

The draws: J_act 1e-3 to 2e-2 kg m^2 and D_act 0.02 to 0.3 N m s/rad
(log-uniform), n 2 to 8 springs, k_s 5 to 60 N/mm, R 40 to 120 mm, r 0.3 R
to 0.85 R (uniform), three torque amplitudes 0.1, 0.4 and 1 times a top
amplitude of 5-40 % of the NSEE's torque peak (at most 40 N m), the trace
cases and the fixed controller design at those amplitudes; every other key
as in params/paper.toml.

``SEED`` and ``COUNT`` fix the survey; tests/data/actuator_space.csv holds
the drawn list (a test checks that it is what the generator draws), and

    .venv/bin/python tests/actuator_space.py DIR

writes one params file per actuator into DIR, for
``make all PARAMS=DIR/a00.toml OUT=DIR/a00`` and so on.

The params survey (``params_survey``, ``PARAMS_SEED``, ``PARAMS_COUNT``)
draws the experiment block too, over what the loader accepts: 1 to 9
torque amplitudes between 2 % of a top amplitude and the top one, sweep
ranges from 1-2 Hz up to 20-80 Hz on grids of 0.5, 1 or 2 Hz, half of them
with a 0.1 Hz grid besides, 1 to 4 trace cases anywhere in the range, the
settling, stepped-sweep and controller settings each over a span around
the paper's (``draw_experiment``); a draw the loader rejects (the build
budget) is drawn again, and counted. tests/data/params_space/ holds the
drawn files (a test checks that they are what the generator draws), and

    .venv/bin/python tests/actuator_space.py build DIR

builds the paper's file, issue 32's two (ISSUE_FILES) and every drawn one
into DIR with make, and prints each build's time and the slowest as a
multiple of the paper's.
"""

import csv
import re
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
PAPER_TOML = REPO / "params" / "paper.toml"
LIST = Path(__file__).resolve().parent / "data" / "actuator_space.csv"
SEED = 12
COUNT = 20
PARAMS_DIR = Path(__file__).resolve().parent / "data" / "params_space"
PARAMS_SEED = 32
PARAMS_COUNT = 16
FIELDS = ("J_act_kgm2", "D_act_Nm_s_per_rad", "n_springs", "k_s_N_per_mm", "R_mm", "r_mm", "torque_amplitudes_Nm")
AMPLITUDE_SHARES = (0.1, 0.4, 1.0)
TOP_SHARE = (0.05, 0.4)  # of the torque peak
TOP_MAX_NM = 40.0


# A small experiment for the tests: few amplitudes, a coarse grid, short dwells.
SMALL_EXPERIMENT = dict(
    sweep_freq_min_Hz="2",
    sweep_freq_max_Hz="22",
    sweep_freq_steps_Hz="[1]",
    settle_max_time_s="1",
    stepped_sweep_step_Hz="4",
    stepped_sweep_refine_Hz="0.5",
    stepped_sweep_settle_rtol="1e-3",
    stepped_sweep_dwell_max_s="0.3",
    control_bandwidth_Hz="10",
)
# The two accepted files of issue 32 as written there, actuator and experiment ("the rest as
# params/paper.toml"): fold_gap stopped make all in fold_curves, many_families built in 180 s.
ISSUE_FILES = {
    "fold_gap": dict(
        J_act_kgm2="0.048205",
        D_act_Nm_s_per_rad="0.0097",
        n_springs="10",
        k_s_N_per_mm="2.3",
        R_mm="195.7",
        r_mm="119.5",
        torque_amplitudes_Nm="[0.88, 1.77, 2.65, 3.54, 4.42]",
        sweep_freq_min_Hz="2",
        sweep_freq_max_Hz="30",
        sweep_freq_steps_Hz="[1]",
        trace_cases_Nm_Hz="[[4.42, 12.8], [0.88, 20.3], [4.42, 15.9], [0.88, 13.4]]",
        control_bandwidth_Hz="32.2",
        control_fixed_design_Nm="4.42",
        control_tracking_freq_Hz="13.2",
    ),
    "many_families": dict(
        J_act_kgm2="0.002901",
        D_act_Nm_s_per_rad="0.0068",
        n_springs="3",
        k_s_N_per_mm="30",
        R_mm="90.8",
        r_mm="55.6",
        torque_amplitudes_Nm="[2.14, 4.28, 6.41, 8.55, 10.69]",
        sweep_freq_min_Hz="1",
        sweep_freq_max_Hz="60",
        sweep_freq_steps_Hz="[0.5]",
    ),
}


def _issue_actuator(name, amplitudes_Nm):
    """The actuator of an ISSUE_FILES file as a REGRESSION case's dict, with its own torque amplitudes."""
    keys = ISSUE_FILES[name]
    return {k: tomllib.loads(f"v = {keys[k]}")["v"] for k in FIELDS[:-1]} | {"torque_amplitudes_Nm": amplitudes_Nm}


# Actuators that broke the build before issue 12 (drawn from seed 1 as above),
# each with what made it hard; tests/test_actuator_space.py builds them all.
REGRESSION = {
    "torque_peak": (
        "the resonance at the top amplitude drives the deflection past the torque peak: the DF balance's root left the static range and the fold search crashed",
        dict(
            J_act_kgm2=0.01061,
            D_act_Nm_s_per_rad=0.04546,
            n_springs=2,
            k_s_N_per_mm=12.37,
            R_mm=72.25,
            r_mm=29.76,
            torque_amplitudes_Nm=[0.364, 1.457, 3.644],
        ),
        {},
    ),
    "no_low_start": (
        "close bars (r = 0.83 R) and light damping: the harmonic balance did not converge at the bottom of the range (1 Hz), under superharmonic folds",
        dict(
            J_act_kgm2=0.009468,
            D_act_Nm_s_per_rad=0.04274,
            n_springs=5,
            k_s_N_per_mm=31.69,
            R_mm=118.5,
            r_mm=98.19,
            torque_amplitudes_Nm=[4.0],
        ),
        dict(sweep_freq_min_Hz="1", sweep_freq_max_Hz="9", stepped_sweep_step_Hz="2", control_tracking_freq_Hz="5"),
    ),
    "no_fold": (
        "stiff and light (f_n 125 Hz): no fold and no 0 dB crossing inside 1-40 Hz at the larger amplitudes, so every fold and crossing search met an empty range",
        dict(
            J_act_kgm2=0.001205,
            D_act_Nm_s_per_rad=0.1136,
            n_springs=7,
            k_s_N_per_mm=37.61,
            R_mm=60.81,
            r_mm=46.33,
            torque_amplitudes_Nm=[4.0, 16.0, 40.0],
        ),
        {},
    ),
    "overdamped": (
        "heavily damped (survey a00): the gain is below 0 dB from the first frequency at every amplitude",
        dict(
            J_act_kgm2=0.00212,
            D_act_Nm_s_per_rad=0.2597,
            n_springs=2,
            k_s_N_per_mm=14.86,
            R_mm=67.99,
            r_mm=29.02,
            torque_amplitudes_Nm=[0.8322, 3.329, 8.322],
        ),
        {},
    ),
    # issue 32's two files (ISSUE_FILES), each on a smaller experiment that still meets what broke
    "fold_gap": (
        "long bars, soft springs (issue 32): the exact DF balance's fold roots have a gap narrower than the fold curve's sampling, and the fold search met a NaN inside its bracket",
        _issue_actuator("fold_gap", [4.42]),
        dict(sweep_freq_max_Hz="10"),
    ),
    "many_families": (
        "light damping down to 1 Hz (issue 32): dozens of symmetry-breaking and period-doubling points under the resonance, each a family to continue, until the continuation was capped",
        _issue_actuator("many_families", [10.69]),
        dict(sweep_freq_min_Hz="1", sweep_freq_max_Hz="13"),
    ),
}


# Optional tables a REGRESSION case's params file carries besides (TOML source):
# many_families sets its own continuation cap, as a user may; no_fold has a drive
# whose torque-speed line binds inside the range and whose peak is below its top
# amplitude (the other speed form, a plain maximum speed, is params/ak80_6.toml's).
REGRESSION_TABLES = {
    "many_families": "\n[continuation]\nmax_families_per_amplitude = 2\n",
    "no_fold": "\n[motor]\npeak_torque_Nm = 25\ncontinuous_torque_Nm = 12\nstall_torque_Nm = 30\nno_load_speed_rpm = 400\n",
}

# The regression actuator that conftest's make-built `small` fixture uses.
SMALL_BUILD = "torque_peak"
# Survey actuators built in the tests too, beside the regression ones (none:
# the regression actuators are drawn from the same space, and make test's
# time budget holds four builds besides the paper's; add indices here).
DRAWN_IN_TESTS = ()


def small_toml_text(actuator, **experiment):
    """A params file for ``actuator`` with SMALL_EXPERIMENT: its lowest and top amplitude, one trace case."""
    amps = actuator["torque_amplitudes_Nm"]
    small = dict(actuator, torque_amplitudes_Nm=sorted({amps[0], amps[-1]}))
    text = toml_text(small, **{**SMALL_EXPERIMENT, **experiment})
    return set_key(text, "trace_cases_Nm_Hz", f"[[{amps[-1]!r}, 4]]")


def issue_toml_text(name):
    """An ISSUE_FILES file: params/paper.toml with the issue's keys."""
    text = PAPER_TOML.read_text()
    for key, value in ISSUE_FILES[name].items():
        text = set_key(text, key, value)
    return text


def _log_uniform(rng, lo, hi):
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def draw(rng):
    """One actuator: {params key: value}, rounded as a user would write it."""
    from pipeline.model.elastic_element import NSEE

    J = float(f"{_log_uniform(rng, 1e-3, 2e-2):.4g}")
    D = float(f"{_log_uniform(rng, 0.02, 0.3):.4g}")
    n = int(rng.integers(2, 9))
    k_s = float(f"{rng.uniform(5, 60):.4g}")
    R = float(f"{rng.uniform(40, 120):.4g}")
    r = float(f"{rng.uniform(0.3, 0.85) * R:.4g}")
    peak = NSEE(n, k_s * 1e3, R * 1e-3, r * 1e-3).max_static_torque
    top = min(rng.uniform(*TOP_SHARE) * peak, TOP_MAX_NM)
    amplitudes = [float(f"{share * top:.4g}") for share in AMPLITUDE_SHARES]
    return dict(zip(FIELDS, (J, D, n, k_s, R, r, amplitudes)))


def survey(seed=SEED, count=COUNT):
    """The surveyed actuators, drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    return [draw(rng) for _ in range(count)]


def _sig(x, digits=3):
    return float(f"{x:.{digits}g}")


def _toml_list(values):
    return "[" + ", ".join(repr(v) for v in values) + "]"


def draw_experiment(rng, amplitudes):
    """An experiment block over what the loader accepts: {key: TOML source}.

    ``amplitudes`` are the torque amplitudes [N m] drawn for the actuator;
    its trace cases and fixed controller design use them.
    """
    f_min = int(rng.integers(1, 21))
    step = float(rng.choice([0.5, 1.0, 2.0]))
    span = int(rng.integers(1, 81 - f_min))
    span += span % 2 if step == 2.0 else 0
    f_max = f_min + span
    steps = [step, 0.1] if rng.random() < 0.5 else [step]
    stepped = float(rng.choice([s for s in (1.0, 2.0) if span % s == 0]))
    cases = [[float(rng.choice(amplitudes)), _sig(rng.uniform(f_min, f_max))] for _ in range(int(rng.integers(1, 5)))]
    return dict(
        torque_amplitudes_Nm=_toml_list(amplitudes),
        sweep_freq_min_Hz=repr(f_min),
        sweep_freq_max_Hz=repr(f_max),
        sweep_freq_steps_Hz=_toml_list(steps),
        settle_rtol=repr(float(rng.choice([1e-6, 1e-5]))),
        settle_max_time_s=repr(float(rng.choice([1.0, 2.0, 5.0]))),
        trace_cases_Nm_Hz="[" + ", ".join(_toml_list(c) for c in cases) + "]",
        stepped_sweep_step_Hz=repr(stepped),
        stepped_sweep_refine_Hz=repr(float(rng.choice([0.01, 0.05, 0.25]))),
        stepped_sweep_settle_rtol=repr(float(rng.choice([1e-4, 1e-3]))),
        stepped_sweep_dwell_max_s=repr(float(rng.choice([1.0, 2.0, 5.0]))),
        control_bandwidth_Hz=repr(_sig(rng.uniform(f_min, min(10 * f_max, 100)))),
        control_damping=repr(_sig(rng.uniform(0.4, 1.0), 2)),
        control_fixed_design_Nm=repr(float(rng.choice(amplitudes))),
        control_tracking_freq_Hz=repr(_sig(rng.uniform(f_min, f_max))),
    )


def params_survey(seed=PARAMS_SEED, count=PARAMS_COUNT):
    """(params files as TOML text, rejected draws): actuators and experiments drawn from ``seed``, each accepted by the loader."""
    from pipeline.model import params

    rng = np.random.default_rng(seed)
    texts, rejected = [], 0
    while len(texts) < count:
        actuator = draw(rng)
        top = actuator["torque_amplitudes_Nm"][-1]
        shares = np.sort(rng.uniform(0.02, 1.0, int(rng.integers(1, 10))))
        shares[-1] = 1.0
        actuator["torque_amplitudes_Nm"] = sorted({_sig(share * top, 4) for share in shares})
        text = toml_text(actuator, **draw_experiment(rng, actuator["torque_amplitudes_Nm"]))
        try:
            params.parse(text)
        except params.ParamsError:
            rejected += 1
            continue
        texts.append(text)
    return texts, rejected


def stored_params():
    """The params files of tests/data/params_space/, in order."""
    return [p.read_text() for p in sorted(PARAMS_DIR.glob("p*.toml"))]


def write_params(texts, folder=PARAMS_DIR):
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for i, text in enumerate(texts):
        (folder / f"p{i:02d}.toml").write_text(text)


def build_survey(out):
    """Build the paper's file and every stored params file into ``out`` with make; print each time and the slowest multiple.

    Returns
    -------
    int
        0 if every build succeeded, else 1.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for name in ISSUE_FILES:
        (out / f"{name}.toml").write_text(issue_toml_text(name))
    builds = (
        [("paper", PAPER_TOML)]
        + [(name, out / f"{name}.toml") for name in ISSUE_FILES]
        + [(p.stem, p) for p in sorted(PARAMS_DIR.glob("p*.toml"))]
    )
    times, failed = {}, []
    for name, path in builds:
        t0 = time.perf_counter()
        proc = subprocess.run(
            ["make", "-k", "all", f"PARAMS={path}", f"OUT={out / name}"], cwd=REPO, capture_output=True, text=True
        )
        times[name] = time.perf_counter() - t0
        (out / f"{name}.log").write_text(proc.stdout + proc.stderr)
        if proc.returncode:
            failed.append(name)
        print(
            f"{name}: {'failed' if proc.returncode else 'built'} in {times[name]:.1f} s ({times[name] / times['paper']:.2f} x the paper's)",
            flush=True,
        )
    from pipeline.model.budget import BUILD_MULTIPLE

    slowest = max((n for n in times if n != "paper"), key=times.get)
    multiple = times[slowest] / times["paper"]
    print(
        f"{len(builds) - 1} files (issue 32's and the drawn ones), {len(failed)} failed{': ' + ', '.join(failed) if failed else ''};"
        f" the slowest, {slowest}, {times[slowest]:.1f} s: {multiple:.2f} x the paper's {times['paper']:.1f} s (the budget's bound: {BUILD_MULTIPLE:g} x)"
    )
    return 1 if failed or multiple > BUILD_MULTIPLE else 0


def stored():
    """The actuators of tests/data/actuator_space.csv."""
    with LIST.open(newline="") as f:
        rows = list(csv.DictReader(f))
    out = []
    for row in rows:
        a = {k: float(row[k]) for k in FIELDS[:-1]}
        a["n_springs"] = int(row["n_springs"])
        a["torque_amplitudes_Nm"] = [float(x) for x in row["torque_amplitudes_Nm"].split(";")]
        out.append(a)
    return out


def write_list(actuators, path=LIST):
    with Path(path).open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(FIELDS)
        for a in actuators:
            w.writerow([repr(a[k]) for k in FIELDS[:-1]] + [";".join(repr(x) for x in a["torque_amplitudes_Nm"])])


def set_key(text, key, value):
    """``key = value`` (TOML source) in place of the first ``key = ...`` line."""
    pattern = re.compile(rf"^{re.escape(key)}\s*=.*$", re.M)
    if not pattern.search(text):
        raise KeyError(key)
    return pattern.sub(f"{key} = {value}", text, count=1)


def toml_text(actuator, **experiment):
    """A params file for ``actuator``: paper.toml with its keys, plus ``experiment`` overrides (TOML source)."""
    text = PAPER_TOML.read_text()
    amps = actuator["torque_amplitudes_Nm"]
    for key in FIELDS:
        text = set_key(
            text,
            key,
            repr(actuator[key]) if key != "torque_amplitudes_Nm" else "[" + ", ".join(repr(x) for x in amps) + "]",
        )
    text = set_key(
        text, "trace_cases_Nm_Hz", f"[[{amps[-1]!r}, 2], [{amps[0]!r}, 2], [{amps[-1]!r}, 12], [{amps[0]!r}, 12]]"
    )
    text = set_key(text, "control_fixed_design_Nm", repr(amps[-1]))
    for key, value in experiment.items():
        text = set_key(text, key, value)
    return text


def main(argv):
    if len(argv) == 2 and argv[0] == "build":
        return build_survey(argv[1])
    if len(argv) != 1:
        print("usage: tests/actuator_space.py DIR | build DIR", file=sys.stderr)
        return 2
    out = Path(argv[0])
    out.mkdir(parents=True, exist_ok=True)
    for i, a in enumerate(stored()):
        (out / f"a{i:02d}.toml").write_text(toml_text(a))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main(sys.argv[1:]))
