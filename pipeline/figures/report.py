"""paper_figs/manifest.json and paper_figs/REPORT.md: the paper, item by item.

For each figure and table label of the paper, in paper order: its caption,
our figure, what the paper's text claims about it and whether our results
show it (each check computed here from results/, with its numbers and the
threshold it uses), then Table II side by side and the errata of the
derivations. Reads results/ and the figure files' names only.
"""

import json
import tomllib
from pathlib import Path

import numpy as np

from pipeline.describing import PAPER_DF
from pipeline.figures import style
from pipeline.figures.frequency_response import COLUMN, LABELS
from pipeline.crossings import CROSSING_STATUSES, zero_crossing

PAPER_VALUES = Path(__file__).resolve().parents[2] / "data" / "paper.toml"
PANEL_LABELS = ["15Nm2Hz", "1Nm2Hz", "15Nm12Hz", "1Nm12Hz"]  # the paper's subfigure labels, panels (a)-(d)

# label -> (figure stem or table stem, results it is drawn from, kind)
ITEMS = {
    "fig:sea": ("sea", ["operating_points.csv"], "figure"),
    "fig:nsee": ("nsee", ["operating_points.csv"], "figure"),
    "fig:fbs": ("fbs", [], "figure"),
    "fig:phs": ("phs", [], "figure"),
    "tab:phypara": ("phypara", [], "table"),
    "fig:nseechara": ("nseechara", ["nseechara.csv"], "figure"),
    "fig:phsresult": ("phsresult", ["phsresult.csv", "dfsresult.csv", "table2.csv"], "figure"),
    "fig:fa_phs": ("fa_phs", ["fa_phs.csv", "table2.csv"], "figure"),
    "fig:dfsresult": ("dfsresult", ["phsresult.csv", "dfsresult.csv", "table2.csv"], "figure"),
    "fig:fa_dfs": ("fa_dfs", ["fa_dfs.csv", "table2.csv"], "figure"),
    "tab:zcf": ("zcf", ["table2.csv"], "table"),
}
# Beyond the paper: label -> (figure stem, results it is drawn from, caption)
BEYOND = {
    "beyond:nfr": (
        "nfr",
        ["nfr_branches.csv", "nfr_pieces.csv", "stepped_sweeps.csv", "fa_phs.csv", "fa_dfs.csv"],
        "Steady-state frequency response: harmonic balance of the exact model and the DF balances with their stable and unstable branches and folds, stepped up/down sweeps, the from-rest steady state and the paper's static-A DF.",
    ),
    "beyond:dfaccuracy": (
        "dfaccuracy",
        ["dfaccuracy.csv", "nfr_branches.csv"],
        "The Maclaurin law (eq. mac) and its DF (eq. df) against the exact law and its numerical DF, with their relative errors.",
    ),
    "beyond:design": (
        "design",
        ["design_chart.csv", "bandwidth.csv", "table2.csv"],
        "Saturation frequency against torque amplitude: DF model, exact law's DF, secant of eq. (tns) and the equivalent linear spring, beside the physical model's bandwidths.",
    ),
    "beyond:control": (
        "control",
        ["controller.csv", "controller_response.csv"],
        "A PID torque controller scheduled on the DF amplitude against a fixed-gain one, both in closed loop on the exact nonlinear model: response, -3 dB bandwidth and tracking error.",
    ),
    "beyond:lpvbode": (
        "lpvbode",
        ["lpv_bode.csv", "lpv.json"],
        "Bode family of the LPV model of eq. (lpv) over the DF amplitude A (exported as state-space models in results/lpv.json).",
    ),
}
MODEL = {"fig:phsresult": "physical", "fig:fa_phs": "physical", "fig:dfsresult": "describing_function", "fig:fa_dfs": "describing_function"}


def files_of(label, results):
    """Every file in paper_figs/ that ``label`` maps to (headline first)."""
    stem, _, kind = ITEMS[label]
    if kind == "table":
        return [f"{stem}.csv", f"{stem}.md", f"{stem}.tex"]
    stems = [stem]
    if label in MODEL:
        headline = style.headline_gain(results, MODEL[label])
        stems += [f"{stem}_{headline}", f"{stem}_{next(g for g in LABELS if g != headline)}"]
    return [f"{s}.{ext}" for s in stems for ext in ("pdf", "png")]


def manifest(results):
    out = {}
    for label, (stem, inputs, _) in ITEMS.items():
        out[label] = {"files": files_of(label, results), "results": inputs}
        if label in ("fig:phsresult", "fig:dfsresult"):
            suffix = "phs" if label == "fig:phsresult" else "dfs"
            for panel, sub in zip("abcd", PANEL_LABELS):
                out[f"fig:{sub}_{suffix}"] = {"files": out[label]["files"], "results": inputs, "panel": panel}
    for label, (stem, inputs, _) in BEYOND.items():
        out[label] = {"files": [f"{stem}.pdf", f"{stem}.png"], "results": inputs}
    return out


# -- the paper's claims, checked ------------------------------------------


def _case(traces, amplitude, freq):
    sel = (traces["amplitude_Nm"] == amplitude) & (np.isclose(traces["freq_Hz"], freq))
    return {k: v[sel] for k, v in traces.items()} if sel.any() else None


def _steady(c):
    """The settled part of a trace: its last P input periods."""
    P = max(int(c["steady_periods"][0]), 1)
    n = int(round(P * 100))  # pipeline.traces samples 100 per period
    return {k: v[-n - 1 : -1] for k, v in c.items()}


def _harmonics(x):
    """Amplitudes of the DFT harmonics of a whole number of periods."""
    return 2 * np.abs(np.fft.rfft(x)) / x.size


def _largest_gap(a, b):
    """max |a - b| over the entries where both are finite; NaN if there is none."""
    d = np.abs(np.asarray(a) - np.asarray(b))
    d = d[np.isfinite(d)]
    return float(d.max()) if d.size else np.nan


def _hz(x, digits=1):
    """A number for the report's prose; "none" where there is none (see the sentence that follows)."""
    return f"{x:.{digits}f}" if np.isfinite(x) else "none"


def claims(params, results):
    """{label: [(claim quoted from the paper, shown?, measured)]}."""
    op = style.columns(results / "operating_points.csv")
    chara = style.columns(results / "nseechara.csv")
    phys = style.columns(results / "phsresult.csv")
    dfs = style.columns(results / "dfsresult.csv")
    t2 = style.columns(results / "table2.csv")
    fa_p = style.columns(results / "fa_phs.csv")
    fa_d = style.columns(results / "fa_dfs.csv")
    paper = tomllib.loads(PAPER_VALUES.read_text())
    out = {label: [] for label in ITEMS}

    dk = np.diff(chara["k_exact_Nm_per_rad"])
    out["fig:nseechara"].append(
        ("The stiffness gradually increases with respect to the deflection angle.", bool(np.all(dk > 0)),
         f"k_ns rises from {chara['k_exact_Nm_per_rad'][0]:.3g} to {chara['k_exact_Nm_per_rad'][-1]:.3g} N m/rad over 0-{chara['theta_rad'][-1]:.3f} rad, "
         f"{'monotonically' if np.all(dk > 0) else 'not monotonically'}.")
    )
    claim = paper["design_claim"]
    at = op["amplitude_Nm"] == claim["torque_amplitude_Nm"]
    if at.any():
        f_sat = float(op["secant_sat_freq_Hz"][at][0])
        out["tab:phypara"].append(
            (f"It was designed to achieve a saturation frequency of more than {claim['saturation_freq_more_than_Hz']} Hz at torque amplitude of +-{claim['torque_amplitude_Nm']} Nm.",
             f_sat > claim["saturation_freq_more_than_Hz"],
             f"secant stiffness {op['secant_stiffness_Nm_per_rad'][at][0]:.4g} N m/rad at +-{claim['torque_amplitude_Nm']} N m gives {f_sat:.3f} Hz by eq. (wsat) "
             f"(tangent stiffness: {op['tangent_sat_freq_Hz'][at][0]:.3f} Hz; DF stiffness eq. (df): {op['df_maclaurin_sat_freq_Hz'][at][0]:.3f} Hz).")
        )

    big, small = max(params.experiment.torque_amplitudes_Nm), min(params.experiment.torque_amplitudes_Nm)
    cases = {(a, f): _case(phys, a, f) for a, f in params.experiment.trace_cases_Nm_Hz}
    low_f = min(f for _, f in params.experiment.trace_cases_Nm_Hz)
    high_f = max(f for _, f in params.experiment.trace_cases_Nm_Hz)
    hi_amp = max(a for a, _ in params.experiment.trace_cases_Nm_Hz)
    lo_amp = min(a for a, _ in params.experiment.trace_cases_Nm_Hz)
    a_case, b_case = cases.get((hi_amp, low_f)), cases.get((lo_amp, low_f))
    if a_case is not None and b_case is not None:
        def ringing(c):
            s = _steady(c)
            P = max(int(c["steady_periods"][0]), 1)
            h = _harmonics(s["tau_hb_Nm"])
            k = int(np.argmax(h[2 * P :]) + 2 * P)  # strongest component above the fundamental's neighbourhood
            return k / P * c["freq_Hz"][0], h[k] / h[P]
        (fa, ra), (fb, rb) = ringing(a_case), ringing(b_case)
        out["fig:phsresult"].append(
            ("Comparing (a) and (b), higher frequency oscillation occurred with larger torque amplitude.", fa > fb,
             f"strongest steady-state component of tau_hb above the fundamental: {fa:.1f} Hz ({100 * ra:.0f} % of the fundamental) at +-{hi_amp:g} N m, "
             f"{fb:.1f} Hz ({100 * rb:.0f} %) at +-{lo_amp:g} N m, both at {low_f:g} Hz.")
        )
    c_case, d_case = cases.get((hi_amp, high_f)), cases.get((lo_amp, high_f))
    if c_case is not None and d_case is not None:
        pc = np.max(np.abs(_steady(c_case)["tau_hb_Nm"])) / hi_amp
        pd = np.max(np.abs(_steady(d_case)["tau_hb_Nm"])) / lo_amp
        out["fig:phsresult"].append(
            ("In (c), the output torque has a delay at the beginning of the period but still catches up at the peak of input torque.", pc >= 1.0,
             f"steady-state peak of tau_hb is {pc:.2f} x the input peak at +-{hi_amp:g} N m, {high_f:g} Hz.")
        )
        out["fig:phsresult"].append(
            (f"The actuator couldn't keep up with +-{lo_amp:g} Nm input torque amplitude at the same frequency (d).", pd < 1.0,
             f"steady-state peak of tau_hb is {pd:.3f} x the input peak at +-{lo_amp:g} N m, {high_f:g} Hz.")
        )

    for label, table, model, name in (("fig:fa_phs", fa_p, "physical", "physical"), ("fig:fa_dfs", fa_d, "describing_function", "DF")):
        gain = style.headline_gain(results, model)
        sel = table["grid_step_Hz"] == np.min(table["grid_step_Hz"])
        if model == "describing_function":
            sel &= (table["stiffness"] == PAPER_DF[0]) & (table["inversion"] == PAPER_DF[1])
        drops, crossings, outside = [], [], []
        for a in params.experiment.torque_amplitudes_Nm:
            s = sel & (table["amplitude_Nm"] == a)
            order = np.argsort(table["freq_Hz"][s])
            f, g = table["freq_Hz"][s][order], table[COLUMN[gain]][s][order]
            fc, status = zero_crossing(f, g, "interpolated")
            crossings.append(fc)
            if status != "found":
                outside.append(f"+-{a:g} N m: {CROSSING_STATUSES[status]}")
            j = np.searchsorted(f, fc) if np.isfinite(fc) else None
            drops.append(float(g[j - 1] - g[j]) if j is not None and 0 < j < f.size else np.nan)
        crossings, drops = np.array(crossings), np.array(drops)
        beyond = (" No crossing in the sweep range at " + "; ".join(outside) + ".") if outside else ""
        if model == "physical":
            out[label].append(
                ("The saturation frequency varies through the torque amplitude.", bool(np.all(np.diff(crossings) > 0)),
                 f"0 dB crossing ({LABELS[gain]}): " + ", ".join(_hz(x) for x in crossings) + f" Hz for +-{small:g} ... +-{big:g} N m." + beyond)
            )
            out[label].append(
                ("The gains are immediately dropped below 0 dB after the natural frequencies, unlike linear stiffness.", bool(np.all(drops > 10)),
                 "drop across the 0 dB crossing within one grid step: " + ", ".join(_hz(x) for x in drops) + " dB (shown if all > 10 dB)." + beyond)
            )
        else:
            out[label].append(
                ("Compared to Fig. fa_phs, the gain has no sudden drop after natural frequency because of approximation.", bool(np.all(drops < 1)),
                 "drop across the 0 dB crossing within one grid step: " + ", ".join(_hz(x, 2) for x in drops) + " dB (shown if all < 1 dB)." + beyond)
            )

    errs = []
    for (a, f), pc in cases.items():
        dc = _case(dfs, a, f)
        if pc is None or dc is None:
            continue
        sp, sd = _steady(pc), _steady(dc)
        P = max(int(pc["steady_periods"][0]), 1)
        first = _harmonics(sp["tau_hb_Nm"])[P]
        amp_df = np.max(np.abs(sd["tau_hb_Nm"]))
        errs.append((a, f, amp_df / first))
    if errs:
        center = [abs(r - 1) < 0.2 for a, f, r in errs if f == low_f]
        out["fig:dfsresult"].append(
            ("The simulation results are not completely matched especially when high-frequency oscillations occur, but still, the output of the describing function changes with following the center of the oscillation.",
             bool(center) and all(center),
             "DF output amplitude / first harmonic of the physical output (steady state): "
             + ", ".join(f"{r:.2f} at +-{a:g} N m {f:g} Hz" for a, f, r in errs)
             + f" (shown if within 20 % at {low_f:g} Hz, where the physical output rings around a slow sinusoid).")
        )

    phys_row = t2["reproduced_Hz"][t2["model"] == "physical"]
    df_row = t2["reproduced_Hz"][t2["model"] == "describing_function"]
    # the same comparison under one definition for both models, the paper's DF, on the coarsest grid
    it = style.columns(results / "table2_interpretations.csv")
    grid = float(np.max(it["grid_step_Hz"]))
    common = (it["gain_definition"] == "eq_gain_window") & (it["grid_step_Hz"] == grid) & (it["crossing_rule"] == "first_below_after_peak")
    p_row = it["reproduced_Hz"][common & (it["model"] == "physical")]
    d_row = it["reproduced_Hz"][common & (it["stiffness"] == PAPER_DF[0]) & (it["inversion"] == PAPER_DF[1])]
    gap, gap_common = _largest_gap(phys_row, df_row), _largest_gap(p_row, d_row)
    out["tab:zcf"].append(
        ("Since the difference between these zero crossing frequencies is within +-1 Hz, the describing function derived in this paper is considered to capture the dynamic behaviors.",
         bool(gap <= 1.0),
         f"largest |physical - DF| of the reproduced rows, each under its closest definition: {_hz(gap, 2)} Hz; under one "
         f"definition for both (eq. gain window, {grid:g} Hz grid, first frequency below 0 dB, the paper's DF): {_hz(gap_common, 2)} Hz"
         + ("" if np.all(np.isfinite(np.concatenate([phys_row, df_row]))) else " (over the amplitudes whose crossings both lie in the sweep range; see Table II)")
         + ".")
    )
    return out


def report(params, results):
    paper = tomllib.loads(PAPER_VALUES.read_text())
    found = claims(params, results)
    lines = [
        "# Report: the paper's figures and tables, regenerated",
        "",
        f"Written by `make` from `results/` (params: `{params.source}`). For each figure and table of the paper, in "
        "its order: the paper's caption, our version, and each claim the paper's text makes about it with the "
        "measured evidence. `manifest.json` maps every label to its files and the results they were drawn from.",
        "",
    ]
    for label, (stem, inputs, kind) in ITEMS.items():
        files = files_of(label, results)
        lines += [f"## {label}: {paper['captions'][label]}", ""]
        if kind == "figure":
            lines.append(f"![{label}]({files[1]})")
            if len(files) > 2:
                lines += ["", f"Headline: the gain definition closest to the paper for this model (`{files[2][:-4]}`); "
                          f"the other one, for comparison: [{files[4]}]({files[4]}) / [{files[5]}]({files[5]}).", "",
                          f"![{label}, other gain definition]({files[5]})"]
        else:
            lines.append(f"See [{stem}.md]({stem}.md) ([csv]({stem}.csv), [tex]({stem}.tex)).")
        if inputs:
            lines += ["", "Drawn from: " + ", ".join(f"`results/{i}`" for i in inputs) + "."]
        for text, shown, measured in found[label]:
            lines += ["", f"- Paper: \"{text}\"", f"  - {'Shown' if shown else 'NOT shown'}: {measured}"]
        lines.append("")
    lines += ["## Table II, side by side", "", (results / "table2.md").read_text().split("## Table II\n", 1)[1].split("## How much")[0].strip(), ""]
    deriv = (results / "derivations.md").read_text()
    count, errata = deriv.split("## Errata ", 1)[1].split("## Summary")[0].split("\n", 1)
    lines += [f"## Errata of the paper's mathematics {count}, from results/derivations.md", "", errata.strip(), ""]
    nfr = (results / "nfr.md").read_text()
    lines += ["# Beyond the paper", ""]
    for label, (stem, inputs, caption) in BEYOND.items():
        lines += [f"## {label}: {caption}", "", f"![{label}]({stem}.png)", "", "Drawn from: " + ", ".join(f"`results/{i}`" for i in inputs) + "."]
        if label == "beyond:nfr":
            lines += ["", "From `results/nfr.md` (details, folds of every method and the harmonic content there):", "", nfr.split("## The bandwidth at each amplitude\n", 1)[1].split("## Folds and jumps", 1)[0].strip()]
        lines.append("")
    return "\n".join(lines) + "\n"


def build(params, results):
    return {"manifest.json": json.dumps(manifest(results), indent=2, sort_keys=False) + "\n", "REPORT.md": report(params, results)}


if __name__ == "__main__":
    style.main_text(build)
