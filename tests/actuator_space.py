"""Actuators drawn over the space a user may describe (issue 12).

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
"""

import csv
import re
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
PAPER_TOML = REPO / "params" / "paper.toml"
LIST = Path(__file__).resolve().parent / "data" / "actuator_space.csv"
SEED = 12
COUNT = 20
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
# Actuators that broke the build before issue 12 (drawn from seed 1 as above),
# each with what made it hard; tests/test_actuator_space.py builds them all.
REGRESSION = {
    "torque_peak": (
        "the resonance at the top amplitude drives the deflection past the torque peak: the DF balance's root left the static range and the fold search crashed",
        dict(J_act_kgm2=0.01061, D_act_Nm_s_per_rad=0.04546, n_springs=2, k_s_N_per_mm=12.37, R_mm=72.25, r_mm=29.76, torque_amplitudes_Nm=[0.364, 1.457, 3.644]),
        {},
    ),
    "no_low_start": (
        "close bars (r = 0.83 R) and light damping: the harmonic balance did not converge at the bottom of the range (1 Hz), under superharmonic folds",
        dict(J_act_kgm2=0.009468, D_act_Nm_s_per_rad=0.04274, n_springs=5, k_s_N_per_mm=31.69, R_mm=118.5, r_mm=98.19, torque_amplitudes_Nm=[4.0]),
        dict(sweep_freq_min_Hz="1", sweep_freq_max_Hz="9", stepped_sweep_step_Hz="2", control_tracking_freq_Hz="5"),
    ),
    "no_fold": (
        "stiff and light (f_n 125 Hz): no fold and no 0 dB crossing inside 1-40 Hz at the larger amplitudes, so every fold and crossing search met an empty range",
        dict(J_act_kgm2=0.001205, D_act_Nm_s_per_rad=0.1136, n_springs=7, k_s_N_per_mm=37.61, R_mm=60.81, r_mm=46.33, torque_amplitudes_Nm=[4.0, 16.0, 40.0]),
        {},
    ),
    "overdamped": (
        "heavily damped (survey a00): the gain is below 0 dB from the first frequency at every amplitude",
        dict(J_act_kgm2=0.00212, D_act_Nm_s_per_rad=0.2597, n_springs=2, k_s_N_per_mm=14.86, R_mm=67.99, r_mm=29.02, torque_amplitudes_Nm=[0.8322, 3.329, 8.322]),
        {},
    ),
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


def _log_uniform(rng, lo, hi):
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def draw(rng):
    """One actuator: {params key: value}, rounded as a user would write it."""
    from pipeline.nsee import NSEE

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
        text = set_key(text, key, repr(actuator[key]) if key != "torque_amplitudes_Nm" else "[" + ", ".join(repr(x) for x in amps) + "]")
    text = set_key(text, "trace_cases_Nm_Hz", f"[[{amps[-1]!r}, 2], [{amps[0]!r}, 2], [{amps[-1]!r}, 12], [{amps[0]!r}, 12]]")
    text = set_key(text, "control_fixed_design_Nm", repr(amps[-1]))
    for key, value in experiment.items():
        text = set_key(text, key, value)
    return text


def main(argv):
    if len(argv) != 1:
        print("usage: tests/actuator_space.py DIR", file=sys.stderr)
        return 2
    out = Path(argv[0])
    out.mkdir(parents=True, exist_ok=True)
    for i, a in enumerate(stored()):
        (out / f"a{i:02d}.toml").write_text(toml_text(a))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main(sys.argv[1:]))
