"""Claims whose verdict rests on a reading of the paper's words (claims 2, 4, 6, 11, 12 of REPORT.md).

Each is checked twice: on the paper's build, against numbers computed here
from the results files the claim reads; and on inputs made so that the
opposite verdict is the right one, which the rule must then give.
"""

import json

import numpy as np
import pandas as pd
import pytest
from conftest import PAPER_TOML

from pipeline.model.params import load
from pipeline.model.published import PAPER
from pipeline.model.result_names import PAPER_DF
from pipeline.solvers import crossings
from pipeline.stages import claims


@pytest.fixture(scope="module")
def doc(reference):
    return json.loads((reference / "results" / "claims.json").read_text())


def the(doc, quote_part):
    (c,) = [c for c in doc["claims"] if quote_part in c["claim"]]
    return c


# -- claim 2: eq. (mac) "by Maclaurin expansion" --------------------------------------------------------------------


def test_eq_mac_is_partly_a_maclaurin_expansion_exact_to_leading_order(doc, reference):
    findings = json.loads((reference / "results" / "derivations.json").read_text())["findings"]
    (mac,) = [f for f in findings if f["label"] == "mac"]
    assert (mac["verdict"], mac["kind"]) == ("discrepancy", "misnomer")
    c = the(doc, "Maclaurin expansion")
    assert c["verdict"] == "partly" and "theta^3" in c["evidence"] and "theta^5" in c["evidence"]
    # the opposite cases: the series itself, and an erratum that is not a misnomer
    assert claims.maclaurin_claim({"verdict": "exact", "kind": ""})["verdict"] == "reproduced"
    assert claims.maclaurin_claim({"verdict": "discrepancy", "kind": "sign"})["verdict"] == "not reproduced"
    assert claims.maclaurin_claim({"verdict": "not proven", "kind": ""})["verdict"] == "not reproduced"


# -- claim 4: the design for omega_sat > 15 Hz at +-15 N m ----------------------------------------------------------


def _operating_point(secant, df, tangent, amplitude=15.0):
    return {
        "amplitude_Nm": np.array([amplitude]),
        "secant_sat_freq_Hz": np.array([secant]),
        "df_maclaurin_sat_freq_Hz": np.array([df]),
        "tangent_sat_freq_Hz": np.array([tangent]),
    }


def test_the_design_claim_is_judged_by_the_equations_it_cites(doc, reference):
    op = pd.read_csv(reference / "results" / "operating_points.csv")
    limit = PAPER["design_claim"]["saturation_freq_more_than_Hz"]
    at = op[op["amplitude_Nm"] == PAPER["design_claim"]["torque_amplitude_Nm"]].iloc[0]
    c = the(doc, "saturation frequency of more than")
    assert at["secant_sat_freq_Hz"] > limit and c["verdict"] == "reproduced"
    assert f"{at['secant_sat_freq_Hz']:.2f} Hz" in c["evidence"]
    # the paper's own DF falls short of the limit there: said in the condition, not in the verdict's word
    assert at["df_maclaurin_sat_freq_Hz"] < limit and "fails with the paper's own DF" in c["condition"]
    # the cited equations short of the limit: not reproduced, whatever the other stiffnesses give
    short = claims.design_claim(_operating_point(limit - 0.1, limit + 5, limit + 5), PAPER, {})
    assert short["verdict"] == "not reproduced"


# -- claim 6: "a delay ... but still catches up at the peak" --------------------------------------------------------


def _traces(out_amplitude, lag_deg, amplitude=15.0, freq=12.0, periods=2, per_period=400):
    t = np.arange(periods * per_period + 2) / (freq * per_period)
    w = 2 * np.pi * freq
    return {
        "t_s": t,
        "freq_Hz": np.full(t.size, freq),
        "steady_periods": np.full(t.size, periods),
        "tau_act_Nm": amplitude * np.sin(w * t),
        "tau_hb_Nm": out_amplitude * np.sin(w * t - np.radians(lag_deg)),
    }


def test_catching_up_is_meeting_the_input_peak_not_overshooting_it(doc, reference):
    cases = load(PAPER_TOML).experiment.trace_cases_Nm_Hz
    hi, f = max(a for a, _ in cases), max(f for _, f in cases)
    phs = pd.read_csv(reference / "results" / "phsresult.csv")
    case = phs[(phs["amplitude_Nm"] == hi) & np.isclose(phs["freq_Hz"], f)]
    P = int(case["steady_periods"].iloc[0])
    n = P * int(round(1 / (f * (case["t_s"].iloc[-1] - case["t_s"].iloc[-2]))))
    peak = float(np.max(np.abs(case["tau_hb_Nm"].to_numpy()[-n - 1 : -1]))) / hi
    # panel (c): the steady output swings well past the input's peak, so it does not "catch up"
    c = the(doc, "catches up at the peak")
    assert peak > 1 + claims.CATCH_UP_TOLERANCE and c["verdict"] == "partly" and "overshoots" in c["evidence"]
    assert f"its own peak is {peak:.2f} x" in c["evidence"]
    # a lagging output that meets the input at its peak: reproduced; a 2.4 x resonant swing: partly
    for out, lag, verdict in ((1.0, 10.0, "reproduced"), (2.4, 30.0, "partly")):
        traces = {(15.0, 12.0): _traces(15.0 * out, lag), (1.0, 12.0): _traces(0.5, 60.0, amplitude=1.0)}
        judged, _ = claims._catch_up_claims(traces, 15.0, 1.0, 12.0)
        assert judged["verdict"] == verdict, (out, judged["evidence"])


# -- claim 11: "follows the center of the oscillation" --------------------------------------------------------------


def test_the_centre_claim_counts_every_panel_it_judged(doc):
    cases = load(PAPER_TOML).experiment.trace_cases_Nm_Hz
    c = the(doc, "center of the oscillation")
    ratios = [float(x.split(" at ")[0]) for x in c["evidence"].split(": ", 1)[1].split(", ")]
    held = sum(abs(r - 1) <= claims.CENTRE_TOLERANCE for r in ratios)
    assert len(ratios) == len(cases)
    assert f"holds in {held} of {len(cases)} panels judged" in c["condition"]
    assert c["verdict"] == ("reproduced" if held == len(cases) else "partly" if held else "not reproduced")


# -- claim 12: Table II's +-1 Hz agreement -----------------------------------------------------------------------------


def test_table2_names_its_own_choices_and_the_two_definitions_that_reproduce_the_paper(doc, reference):
    c = the(doc, "zero crossing frequencies is within")
    assert "the reproduction's choice" in c["condition"] and "the paper gives neither" in c["condition"]
    inter = pd.read_csv(reference / "results" / "table2_interpretations.csv")
    grid = inter["grid_step_Hz"].max()
    on = inter[(inter["grid_step_Hz"] == grid) & (inter["crossing_rule"] == "first_below_after_peak")]
    phys = on[(on["model"] == "physical") & (on["gain_definition"] == "steady_state")].sort_values("amplitude_Nm")
    df = on[
        (on["model"] == "describing_function")
        & (on["gain_definition"] == "eq_gain_window")
        & (on["stiffness"] == PAPER_DF[0])
        & (on["inversion"] == PAPER_DF[1])
    ].sort_values("amplitude_Nm")
    off = max(
        np.max(np.abs(phys["reproduced_Hz"].to_numpy() - PAPER["table2"]["physical_Hz"])),
        np.max(np.abs(df["reproduced_Hz"].to_numpy() - PAPER["table2"]["describing_function_Hz"])),
    )
    gap = np.abs(phys["reproduced_Hz"].to_numpy() - df["reproduced_Hz"].to_numpy())
    # the pairing is within one grid step of both printed rows and within the paper's +-1 Hz of itself
    assert off <= grid and gap.max() <= 1
    sentence = doc["table2_mixed"]
    assert "come within one grid step of both of the paper's rows" in sentence
    assert "may come from comparing two different definitions" in sentence
    assert sentence in c["evidence"] and sentence in (reference / "results" / "table2.md").read_text()
    assert ", ".join(f"{x:.0f}" for x in phys["reproduced_Hz"]) in sentence
    # the largest gap under one definition is named at every amplitude it occurs
    t2 = pd.read_csv(reference / "results" / "table2.csv")
    g = (
        t2[t2["model"] == "physical"].set_index("amplitude_Nm")["reproduced_Hz"]
        - t2[t2["model"] == "describing_function"].set_index("amplitude_Nm")["reproduced_Hz"]
    ).abs()
    worst = ", ".join(f"+-{a:g}" for a in g.index[g == g.max()])
    assert f"(largest, {g.max():.1f} Hz, at {worst} N m)" in c["evidence"]


def test_two_definitions_that_do_not_reproduce_the_paper_are_said_not_to():
    amps = [1.0, 3.0]
    rows = []
    for model, gain, values, paper in (
        ("physical", "steady_state", [9.0, 14.0], [9.0, 13.0]),
        ("describing_function", "eq_gain_window", [8.0, 11.0], [8.0, 13.0]),
    ):
        physical = model == "physical"
        for a, v, p in zip(amps, values, paper):
            rows.append(
                dict(
                    model=model,
                    stiffness="exact_law" if physical else PAPER_DF[0],
                    inversion="none" if physical else PAPER_DF[1],
                    gain_definition=gain,
                    grid_step_Hz=1.0,
                    crossing_rule="first_below_after_peak",
                    amplitude_Nm=a,
                    paper_Hz=p,
                    reproduced_Hz=v,
                )
            )
    inter = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    sentence = crossings.mixed_definitions(inter, amps)
    assert "are 1.0 and 2.0 Hz from the paper's two rows at worst" in sentence
    assert "within +-1 Hz at 1 of 2 amplitudes: this pairing does not explain the paper's agreement" in sentence
    # without the paper's amplitudes there is no row to compare with
    inter["paper_Hz"] = np.full(len(rows), np.nan)
    assert crossings.mixed_definitions(inter, amps) == ""


# -- the reports open with their abstract ----------------------------------------------------------------------------


def test_nfr_and_table2_open_with_an_abstract_of_their_numbers(reference):
    results = reference / "results"
    bw = pd.read_csv(results / "bandwidth.csv")
    folds = pd.read_csv(results / "folds.csv")
    top = bw["amplitude_Nm"].max()
    hb = bw[(bw["method"] == "multiharmonic") & (bw["amplitude_Nm"] == top)].iloc[0]
    fold = folds[(folds["method"] == "multiharmonic") & (folds["amplitude_Nm"] == top)].iloc[0]
    nfr = (results / "nfr.md").read_text().split("\n## ", 1)[0]
    (abstract,) = [p for p in nfr.split("\n\n") if p.startswith("**In short")]
    assert 3 <= abstract.count(". ") + 1 <= 6
    for x in (hb["guaranteed_Hz"], hb["best_case_Hz"], fold["jump_up_Hz"], fold["jump_down_Hz"]):
        assert f"{x:.2f}" in abstract
    t2 = pd.read_csv(results / "table2.csv")
    head = (results / "table2.md").read_text().split("\n## ", 1)[0]
    (abstract,) = [p for p in head.split("\n\n") if p.startswith("**In short")]
    for model in ("physical", "describing_function"):
        rows = t2[t2["model"] == model].sort_values("amplitude_Nm")["reproduced_Hz"]
        assert ", ".join(f"{x:.0f}" for x in rows) in abstract
    assert "this reproduction's choice" in abstract
