"""The params file: Table I in its own units, validated, converted once.

Every rejection is one line naming the key and the value (issue 2).
"""

import math
import subprocess
import sys

import pytest
from conftest import PAPER_TOML, REPO, edit_toml

from pipeline.model.params import ParamsError, load, parse, sweep_frequencies_hz

TEXT = PAPER_TOML.read_text()


def test_table_one_converts_to_si(paper):
    # Table I: mm -> m and N/mm -> N/m, nothing else changes.
    assert paper.actuator.J_act == 0.005
    assert paper.actuator.D_act == 0.1
    assert paper.nsee.n_springs == 4
    assert paper.nsee.k_s == pytest.approx(32e3, rel=1e-15)
    assert paper.nsee.R == pytest.approx(0.070, rel=1e-15)
    assert paper.nsee.r == pytest.approx(0.040, rel=1e-15)
    assert paper.experiment.torque_amplitudes_Nm == (1, 3, 5, 7, 9, 11, 13, 15)


def test_sweep_grids_are_exact(paper):
    coarse = sweep_frequencies_hz(paper.experiment, 1.0)
    fine = sweep_frequencies_hz(paper.experiment, 0.1)
    assert len(coarse) == 40 and coarse[0] == 1 and coarse[-1] == 40
    assert len(fine) == 391 and fine[-1] == pytest.approx(40, abs=1e-12)
    assert fine[10] == pytest.approx(2.0, abs=1e-15)


BAD = [
    # (key edited, TOML value or None to delete, text the message must hold)
    ("r_mm", "80", "nsee.r_mm = 80"),
    ("r_mm", "70", "nsee.r_mm = 70"),
    ("R_mm", "-70", "nsee.R_mm = -70"),
    ("R_mm", "0", "nsee.R_mm = 0"),
    ("k_s_N_per_mm", "nan", "nsee.k_s_N_per_mm = nan"),
    ("k_s_N_per_mm", "inf", "nsee.k_s_N_per_mm = inf"),
    ("k_s_N_per_mm", '"32"', "nsee.k_s_N_per_mm = '32'"),
    ("J_act_kgm2", "true", "actuator.J_act_kgm2 = True"),
    ("D_act_Nm_s_per_rad", "0", "actuator.D_act_Nm_s_per_rad = 0"),
    ("n_springs", "4.5", "nsee.n_springs = 4.5"),
    ("n_springs", "4.0", "nsee.n_springs = 4.0"),
    ("n_springs", "0", "nsee.n_springs = 0"),
    ("n_springs", None, "missing key nsee.n_springs"),
    ("J_act_kgm2", None, "missing key actuator.J_act_kgm2"),
    ("torque_amplitudes_Nm", "[]", "experiment.torque_amplitudes_Nm = []"),
    ("torque_amplitudes_Nm", "[1, -3]", "experiment.torque_amplitudes_Nm[1] = -3"),
    ("torque_amplitudes_Nm", "[1, 3, 3]", "repeats the value 3.0"),
    ("torque_amplitudes_Nm", "5", "experiment.torque_amplitudes_Nm = 5"),
    ("torque_amplitudes_Nm", "[1, 500]", "experiment.torque_amplitudes_Nm has 500.0 N m"),
    ("sweep_freq_max_Hz", "0.5", "experiment.sweep_freq_max_Hz = 0.5"),
    ("sweep_freq_steps_Hz", "[0.7]", "experiment.sweep_freq_steps_Hz[0] = 0.7"),
    ("settle_rtol", "0", "experiment.settle_rtol = 0"),
    ("settle_max_time_s", "-1", "experiment.settle_max_time_s = -1"),
    ("trace_cases_Nm_Hz", "[[15, 2], [1]]", "experiment.trace_cases_Nm_Hz[1] = [1]"),
    ("trace_cases_Nm_Hz", "[[15, 0]]", "experiment.trace_cases_Nm_Hz[0][1] = 0"),
    ("stepped_sweep_step_Hz", "0.7", "experiment.stepped_sweep_step_Hz = 0.7 does not divide"),
    ("stepped_sweep_refine_Hz", "0.3", "experiment.stepped_sweep_refine_Hz = 0.3 must be smaller than and divide"),
    ("stepped_sweep_refine_Hz", "1", "experiment.stepped_sweep_refine_Hz = 1.0 must be smaller"),
    ("stepped_sweep_dwell_max_s", "0", "experiment.stepped_sweep_dwell_max_s = 0"),
    ("stepped_sweep_settle_rtol", "-1e-4", "experiment.stepped_sweep_settle_rtol = -0.0001"),
    ("control_damping", "0", "experiment.control_damping = 0"),
    ("control_fixed_design_Nm", "500", "experiment.control_fixed_design_Nm has 500.0 N m"),
    ("control_tracking_freq_Hz", "1e-4", "experiment.control_tracking_freq_Hz = 0.0001 must lie in the sweep range"),
    ("control_bandwidth_Hz", "1e6", "experiment.control_bandwidth_Hz = 1000000.0 must lie in"),
    # the build budget (pipeline.model.budget): a runaway file names the key to change
    ("settle_max_time_s", "1e9", "experiment.settle_max_time_s = 1000000000.0: the frequency sweeps could simulate"),
    (
        "sweep_freq_max_Hz",
        "4000",
        "experiment.sweep_freq_steps_Hz = [1.0, 0.1] over 1..4000 Hz gives 39991 frequencies",
    ),
    ("stepped_sweep_dwell_max_s", "1e5", "experiment.stepped_sweep_dwell_max_s = 100000.0: up to"),
    (
        "trace_cases_Nm_Hz",
        "[[15, 39999]]",
        "experiment.trace_cases_Nm_Hz[0] = [15.0, 39999.0]: with settle_max_time_s = 5",
    ),
]


@pytest.mark.parametrize("key, value, message", BAD, ids=[f"{k}={v}" for k, v, _ in BAD])
def test_bad_value_is_named(key, value, message):
    with pytest.raises(ParamsError) as err:
        parse(edit_toml(TEXT, key, value), source="bad.toml")
    text = str(err.value)
    assert message in text
    assert text.startswith("bad.toml: ")
    assert "\n" not in text


def test_unknown_key_is_named():
    with pytest.raises(ParamsError, match=r"unknown key nsee\.L_mm = 12"):
        parse(TEXT.replace("[nsee]\n", "[nsee]\nL_mm = 12\n"))


def test_unknown_table_is_named():
    with pytest.raises(ParamsError, match=r"unknown table \[gearbox\]"):
        parse(TEXT + "\n[gearbox]\nratio = 9\n")


MOTOR = "peak_torque_Nm = 12\ncontinuous_torque_Nm = 6\n"


@pytest.mark.parametrize(
    "table, message",
    [
        (MOTOR.replace("12", "0") + "max_speed_rpm = 365", r"motor\.peak_torque_Nm = 0 must be finite and > 0"),
        (MOTOR + "max_speed_rpm = -365", r"motor\.max_speed_rpm = -365 must be finite and > 0"),
        (
            MOTOR.replace("= 6", "= 13") + "max_speed_rpm = 365",
            r"motor\.continuous_torque_Nm = 13\.0 must not exceed motor\.peak_torque_Nm = 12\.0",
        ),
        ("continuous_torque_Nm = 6\nmax_speed_rpm = 365", r"missing key motor\.peak_torque_Nm"),
        (MOTOR, r"needs one speed limit: .* alone; it has neither"),
        (MOTOR + "stall_torque_Nm = 30", r"needs one speed limit: .* alone; it has motor\.stall_torque_Nm = 30\.0$"),
        (
            MOTOR + "max_speed_rpm = 365\nno_load_speed_rpm = 400",
            r"it has motor\.max_speed_rpm = 365\.0, motor\.no_load",
        ),
        (MOTOR + "Kt = 0.1", r"unknown key motor\.Kt = 0\.1"),
    ],
)
def test_bad_motor_values_are_named(table, message):
    with pytest.raises(ParamsError, match=r"^bad\.toml: [^\n]*" + message):
        parse(TEXT + f"\n[motor]\n{table}\n", source="bad.toml")


def test_a_motor_is_converted_to_si_and_none_is_unlimited(paper):
    assert paper.motor is None
    line = parse(TEXT + "\n[motor]\n" + MOTOR + "stall_torque_Nm = 30\nno_load_speed_rpm = 600\n").motor
    assert (line.peak_torque, line.continuous_torque, line.stall_torque) == (12.0, 6.0, 30.0)
    assert line.no_load_speed == pytest.approx(600 * 2 * math.pi / 60) and line.max_speed is None
    assert parse(TEXT + "\n[motor]\n" + MOTOR + "max_speed_rpm = 60\n").motor.max_speed == pytest.approx(2 * math.pi)


@pytest.mark.parametrize(
    "table, message",
    [
        ("max_families_per_amplitude = 0", r"continuation\.max_families_per_amplitude = 0 must be a positive integer"),
        (
            "max_families_per_amplitude = 2.5",
            r"continuation\.max_families_per_amplitude = 2\.5 must be a positive integer",
        ),
        ("max_points = 9", r"unknown key continuation\.max_points = 9"),
        # 8 amplitudes x 2 kinds x 100 families x 3000 points: over the continuation's budget, and the key named
        (
            "max_families_per_amplitude = 100",
            r"continuation\.max_families_per_amplitude = 100: with 8 torque amplitudes the orbit families could take 4\.8e\+06 continuation points, above the build budget of 6e\+05",
        ),
    ],
)
def test_bad_continuation_cap_is_named(table, message):
    # the optional [continuation] table is checked like every other (issue 32)
    with pytest.raises(ParamsError, match=message):
        parse(TEXT + f"\n[continuation]\n{table}\n", source="bad.toml")


def test_continuation_caps_default_and_can_be_raised():
    from pipeline.model import budget

    assert parse(TEXT).continuation.max_families_per_amplitude == budget.FAMILIES_PER_AMPLITUDE
    assert (
        parse(TEXT + "\n[continuation]\nmax_families_per_amplitude = 9\n").continuation.max_families_per_amplitude == 9
    )


def test_missing_table_is_named():
    head, rest = TEXT.split("[actuator]")
    _, tail = rest.split("[nsee]")
    with pytest.raises(ParamsError, match=r"missing table \[actuator\]"):
        parse(head + "[nsee]" + tail)


def test_malformed_toml_is_one_line():
    with pytest.raises(ParamsError, match=r"^x\.toml: not valid TOML: [^\n]*$"):
        parse("[nsee\nn_springs = 4\n", source="x.toml")


def test_missing_file_is_one_line(tmp_path):
    with pytest.raises(ParamsError, match=r"no_such\.toml: cannot read params file"):
        load(tmp_path / "no_such.toml")


@pytest.mark.parametrize(
    "module", ["pipeline.stages.operating_points", "pipeline.stages.torque_laws", "pipeline.tools.check_params"]
)
def test_cli_exits_2_and_writes_nothing(tmp_path, module):
    bad = tmp_path / "bad.toml"
    bad.write_text(edit_toml(TEXT, "r_mm", "75"))
    out = tmp_path / "out"
    out.mkdir()
    args = [str(bad)] if module == "pipeline.tools.check_params" else [str(bad), str(out)]
    proc = subprocess.run([sys.executable, "-m", module, *args], cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1
    assert "nsee.r_mm = 75" in proc.stderr
    assert list(out.iterdir()) == []


def test_a_slow_bottom_of_the_range_is_over_budget():
    # 0.01 Hz under a 42 Hz natural frequency: 4e3 periods of the fastest motion per input period
    text = edit_toml(edit_toml(TEXT, "sweep_freq_min_Hz", "0.01"), "sweep_freq_max_Hz", "40.01")
    with pytest.raises(
        ParamsError, match=r"experiment\.sweep_freq_min_Hz = 0\.01: the fastest motion is 4e\+03 times faster"
    ):
        parse(text, source="slow.toml")


def test_budget_prices_the_worst_case(paper):
    # the sweep's cycles by hand: every case runs to the time limit at max(f, f_n) cycles per second
    from pipeline.model import budget
    from pipeline.model.params import all_sweep_frequencies_hz

    exp = paper.experiment
    f = all_sweep_frequencies_hz(exp)[0]
    f_n = (paper.nsee.max_stiffness / paper.actuator.J_act) ** 0.5 / (2 * 3.141592653589793)
    c = budget.costs(
        paper.nsee,
        paper.actuator.J_act,
        exp,
        f,
        sweep_frequencies_hz(exp, exp.stepped_sweep_step_Hz),
        paper.continuation,
    )
    assert c["sweep_cases"] == 8 * 391 * 7
    assert c["sweep_cycles"] == pytest.approx(8 * 7 * sum(exp.settle_max_time_s * max(x, f_n) for x in f), rel=1e-12)
    assert c["trace_periods"] == 5 * 12
    assert c["slowest_ratio"] == pytest.approx(max(f_n, 40.0), rel=1e-12)


def test_the_docs_state_the_budget_as_the_code_has_it(paper):
    # docs/actuator.md's budget table: each limit as in pipeline.model.budget, the paper's column as priced
    import re

    from pipeline.model import budget
    from pipeline.model.params import all_sweep_frequencies_hz

    exp = paper.experiment
    costs = budget.costs(
        paper.nsee,
        paper.actuator.J_act,
        exp,
        all_sweep_frequencies_hz(exp)[0],
        sweep_frequencies_hz(exp, exp.stepped_sweep_step_Hz),
        paper.continuation,
    )
    section = (REPO / "docs" / "actuator.md").read_text().split("## Build budget", 1)[1]
    rows = re.findall(r"^\| [^|]+ \| ([0-9.e+]+) \| ([0-9.e+]+) \| `(\w+)` \|$", section, re.M)
    assert [float(r[0]) for r in rows] == [budget.BUDGETS[k] for k in budget.BUDGETS]
    for (_, paper_cost, _), k in zip(rows, budget.BUDGETS):
        assert float(paper_cost) == pytest.approx(costs[k], rel=0.05), k
    example = re.search(r"^    (error: my_actuator\.toml: experiment\.settle_max_time_s = .*)$", section, re.M).group(1)
    with pytest.raises(ParamsError) as err:
        parse(edit_toml(TEXT, "settle_max_time_s", "1e9"), source="my_actuator.toml")
    assert example == f"error: {err.value}"


def test_cli_prints_the_frequencies_that_matter(tmp_path):
    # Table I: both folds and the 0 dB point inside 1-40 Hz at +-1 and +-15 N m, no warning
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.tools.check_params", str(PAPER_TOML)], cwd=REPO, capture_output=True, text=True
    )
    assert proc.returncode == 0 and proc.stderr == ""
    assert "+-1 N m: jump-down fold 8.494 Hz, jump-up fold 7.955 Hz, 0 dB point 8.041 Hz" in proc.stdout
    assert "+-15 N m: jump-down fold 25.57 Hz" in proc.stdout
    # a range that stops below the largest amplitude's resonance: warned, with the value to set, still exit 0
    short = tmp_path / "short.toml"
    short.write_text(edit_toml(edit_toml(TEXT, "sweep_freq_max_Hz", "20"), "control_tracking_freq_Hz", "5"))
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.tools.check_params", str(short)], cwd=REPO, capture_output=True, text=True
    )
    assert proc.returncode == 0
    warned = proc.stderr.splitlines()
    assert warned and all(w.startswith(f"warning: {short}: ") for w in warned)
    assert any(
        "+-15 N m the jump-down fold, 25.57 Hz, lies above the sweep range: raise experiment.sweep_freq_max_Hz to at least 29"
        in w
        for w in warned
    )
