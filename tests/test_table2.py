"""Sec. IV-B, Table II: zero-crossing rules and the interpretation study."""

import math

import numpy as np
import pytest
from conftest import small_toml
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.build import stage
from pipeline.model.params import all_sweep_frequencies_hz, parse
from pipeline.model.result_names import GAIN_DEFINITIONS
from pipeline.solvers import crossings
from pipeline.stages import from_rest_sweeps, table2

F = np.arange(1.0, 11.0)


def test_rules_on_a_monotone_gain():
    g = np.array([6, 5, 4, 3, 2, 1, 0.5, -1, -2, -3], dtype=float)
    assert crossings.zero_crossing_frequency(F, g, "first_below_after_peak") == 8
    assert crossings.zero_crossing_frequency(F, g, "last_at_or_above") == 7
    assert crossings.zero_crossing_frequency(F, g, "interpolated") == pytest.approx(7 + 0.5 / 1.5)


def test_rules_on_a_jump_and_a_later_bump():
    # a resonance peak, the jump down past it, then a small bump back above 0 dB
    g = np.array([1, 2, 4, 8, -20, -15, 0.5, -10, -12, -14], dtype=float)
    assert crossings.zero_crossing_frequency(F, g, "first_below_after_peak") == 5
    assert crossings.zero_crossing_frequency(F, g, "last_at_or_above") == 7
    assert crossings.zero_crossing_frequency(F, g, "interpolated") == pytest.approx(7 + 0.5 / 10.5)


def test_rules_say_why_there_is_no_crossing():
    # gain above 0 dB at the top of the range: every rule says so, none
    # calls the last grid point a crossing
    rising = np.linspace(-1.0, 9.0, 10) + np.where(F > 1, 2.0, 0.0)
    for rule in crossings.RULES:
        x, status = crossings.zero_crossing(F, rising, rule)
        assert math.isnan(x) and status == "above_range", rule
        x, status = crossings.zero_crossing(F, -np.ones(10), rule)
        assert math.isnan(x) and status == "below_throughout", rule
    x, status = crossings.zero_crossing(F, np.array([6, 5, 4, 3, 2, 1, 0.5, -1, -2, -3.0]), "interpolated")
    assert status == "found" and 7 < x < 8


def test_rules_without_a_crossing_are_nan():
    assert math.isnan(crossings.zero_crossing_frequency(F, np.ones(10), "first_below_after_peak"))
    assert math.isnan(crossings.zero_crossing_frequency(F, np.ones(10), "interpolated"))
    assert math.isnan(crossings.zero_crossing_frequency(F, -np.ones(10), "last_at_or_above"))
    with pytest.raises(ValueError, match="rule"):
        crossings.zero_crossing_frequency(F, np.ones(10), "middle")


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-40, 40), min_size=2, max_size=30))
def test_interpolated_lies_after_the_last_point_at_or_above(gains):
    g = np.array(gains)
    f = np.arange(g.size, dtype=float)
    last = crossings.zero_crossing_frequency(f, g, "last_at_or_above")
    x = crossings.zero_crossing_frequency(f, g, "interpolated")
    if not math.isnan(x):
        assert last <= x <= last + 1
    first = crossings.zero_crossing_frequency(f, g, "first_below_after_peak")
    if not math.isnan(first):
        assert g[int(first)] < 0 and first > np.argmax(g)


def test_deviations():
    assert crossings.deviations([8, 13], [9, 13]) == (1.0, pytest.approx(math.sqrt(0.5)))
    assert crossings.deviations([math.nan, 13], [9, 13]) == (math.inf, math.inf)


@pytest.fixture(scope="module")
def small_results(tmp_path_factory):
    params = parse(small_toml(), "small.toml")
    out = tmp_path_factory.mktemp("results")
    for name, text in from_rest_sweeps.build(params).items():
        (out / name).write_text(text)
    return params, out, table2.build(params, out)


def test_sweep_has_every_case_of_every_grid(small_results):
    params, out, _ = small_results
    phs, dfs = stage.read_csv(out / "fa_phs.csv"), stage.read_csv(out / "fa_dfs.csv")
    n = len(params.experiment.torque_amplitudes_Nm) * 30
    assert len(phs["freq_Hz"]) == n
    assert len(dfs["freq_Hz"]) == n * len(from_rest_sweeps.variants()[1:])
    assert set(zip(dfs["stiffness"], dfs["inversion"])) == {(s, i) for _, s, i in from_rest_sweeps.variants()[1:]}
    assert set(phs["settled"]) <= {"true", "false"}


def test_interpretations_are_every_combination_the_sweeps_hold(small_results):
    # the combinations, read from the sweep files themselves (their models, DF variants, grids, the gain columns, the
    # rules), each once; and each first_below_after_peak crossing found again by a direct scan of its sweep
    import csv
    from itertools import product

    params, out, built = small_results
    rows = list(csv.DictReader(built["table2_interpretations.csv"].splitlines()))
    cases = {
        "physical": list(csv.DictReader((out / "fa_phs.csv").open())),
        "describing_function": list(csv.DictReader((out / "fa_dfs.csv").open())),
    }
    variants = [("physical", "exact_law", "none")] + sorted(
        {("describing_function", r["stiffness"], r["inversion"]) for r in cases["describing_function"]}
    )
    expected = {
        (m, s_, i, g, float(grid), rule, float(a))
        for (m, s_, i), g, rule in product(variants, GAIN_DEFINITIONS, crossings.RULES)
        for grid in {r["grid_step_Hz"] for r in cases[m]}
        for a in params.experiment.torque_amplitudes_Nm
    }
    keys = [
        (
            r["model"],
            r["stiffness"],
            r["inversion"],
            r["gain_definition"],
            float(r["grid_step_Hz"]),
            r["crossing_rule"],
            float(r["amplitude_Nm"]),
        )
        for r in rows
    ]
    assert len(keys) == len(set(keys)) and set(keys) == expected
    from pipeline.model.result_names import GAIN_COLUMNS as column

    for r in rows:
        if r["crossing_rule"] != "first_below_after_peak":
            continue
        sweep_rows = sorted(
            (float(c["freq_Hz"]), float(c[column[r["gain_definition"]]]))
            for c in cases[r["model"]]
            if float(c["amplitude_Nm"]) == float(r["amplitude_Nm"])
            and c["grid_step_Hz"] == r["grid_step_Hz"]
            and (r["model"] == "physical" or (c["stiffness"], c["inversion"]) == (r["stiffness"], r["inversion"]))
        )
        gains = [g for _, g in sweep_rows]
        peak = gains.index(max(gains))
        below = [f for k, (f, g) in enumerate(sweep_rows) if k > peak and g < 0]
        assert float(r["reproduced_Hz"]) == below[0] if below else r["status"] != "found", r


def test_without_the_papers_amplitudes_no_fit_is_made(small_results):
    # The paper's column is NaN and each model uses the paper's stated method.
    _, _, built = small_results
    rows = built["table2.csv"].strip().splitlines()[1:]
    assert all(",nan," in row for row in rows)
    assert all(",eq_gain_window,1.0,first_below_after_peak" in row for row in rows)
    assert "the paper's rows do not apply" in built["table2.md"] and "Best fit" not in built["table2.md"]


def test_the_headline_is_the_stated_method_and_the_verdict_follows_it():
    # the verdict sentence is computed from the two headline rows, the same definition for both
    verdict, sentence = crossings.agreement_verdict(
        [9.0, 13.0, math.nan], [8.5, 15.0, 20.0], np.array([1.0, 3.0, 5.0]), crossings.stated_method(1.0)
    )
    assert verdict == "partly"
    assert (
        "by 0.5-2.0 Hz (largest, 2.0 Hz, at +-3 N m), within +-1 Hz at 1 of 2 amplitudes (at 1 more, a crossing lies outside the sweep range)"
        in sentence
    )
    # a largest gap reached at several amplitudes is named at each
    _, sentence = crossings.agreement_verdict(
        [9.0, 13.0, 16.0], [6.0, 12.0, 13.0], np.array([1.0, 3.0, 5.0]), "one way"
    )
    assert "(largest, 3.0 Hz, at +-1, +-5 N m)" in sentence


def test_frequency_grids_share_frequencies():
    params = parse(small_toml().replace("sweep_freq_steps_Hz = [1]", "sweep_freq_steps_Hz = [1, 0.5]"), "x")
    freqs, members = all_sweep_frequencies_hz(params.experiment)
    assert freqs.size == 59  # 1..30 by 0.5
    assert np.array_equal(freqs[members[1.0]], np.arange(1.0, 31.0))


def test_the_readme_reads_table2_into_pandas(reference, monkeypatch, capsys):
    # the README's three lines, run as written from a build's folder: one row per amplitude, the two models' crossings
    import csv
    import re

    from conftest import REPO

    block = re.search(r"^(    import pandas as pd\n(?:    .*\n)+)", (REPO / "README.md").read_text(), re.M).group(1)
    code = "\n".join(line[4:] for line in block.splitlines())
    monkeypatch.chdir(reference)
    scope = {}
    exec(code, scope)
    rows = list(csv.DictReader((reference / "results" / "table2.csv").open()))
    table = scope["t2"].pivot(index="amplitude_Nm", columns="model", values="reproduced_Hz")
    for r in rows:
        assert table.loc[float(r["amplitude_Nm"]), r["model"]] == float(r["reproduced_Hz"])
    assert len(table) == len({r["amplitude_Nm"] for r in rows}) and "physical" in capsys.readouterr().out
