"""paper_figs/manifest.json and paper_figs/REPORT.md: the paper, item by item, judged.

REPORT.md opens with the verdict on every claim of the paper's text (from
results/claims.json, which pipeline.claims computes) and the like-for-like
sentence on Table II; then, for each figure and table label in paper
order, its caption, our figure and the claims about it; Table II side by
side, the errata of the derivations, and the beyond-the-paper results with
their numbers. Reads results/ and the figure files' names only.
"""

import json
import tomllib
from pathlib import Path

import numpy as np

from pipeline import markdown
from pipeline.figures import style
from pipeline.figures.frequency_response import LABELS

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
    "tab:zcf": ("zcf", ["table2.csv", "table2_interpretations.csv", "bandwidth.csv"], "table"),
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
        f"The approximate law of eq. {style.eq('mac')} and its DF, eq. {style.eq('df')}, against the exact law and its numerical DF, with their relative errors.",
    ),
    "beyond:design": (
        "design",
        ["design_chart.csv", "bandwidth.csv", "table2.csv"],
        f"0 dB crossing against torque amplitude: of eq. {style.eq('seatf')} with the paper's DF (eq. {style.eq('lpv')}), the exact law's DF, the secant of eq. {style.eq('tns')} and the equivalent linear spring, beside the physical model's steady-state bandwidths and Table II.",
    ),
    "beyond:control": (
        "control",
        ["controller.csv", "controller_response.csv"],
        "A PID torque controller scheduled on the DF amplitude against a fixed-gain one, both in closed loop on the exact nonlinear model: response, -3 dB bandwidth and tracking error.",
    ),
    "beyond:lpvbode": (
        "lpvbode",
        ["lpv_bode.csv", "lpv.json"],
        f"Bode family of the LPV model of eq. {style.eq('lpv')} over the DF amplitude A (exported as state-space models in results/lpv.json).",
    ),
}
TABLE_FIGURES = {"zcf"}  # tables that have a figure too
MODEL = {"fig:phsresult": "physical", "fig:fa_phs": "physical", "fig:dfsresult": "describing_function", "fig:fa_dfs": "describing_function"}


def files_of(label, results):
    """Every file in paper_figs/ that ``label`` maps to (headline first)."""
    stem, _, kind = ITEMS[label]
    if kind == "table":
        return [f"{stem}.csv", f"{stem}.md", f"{stem}.tex"] + ([f"{stem}.pdf", f"{stem}.png"] if stem in TABLE_FIGURES else [])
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


# -- the report, rendered from results/claims.json ---------------------------

WHERE = {
    "sec:dfnsee": "Sec. III",
    "sec:applicability": "Sec. IV-C",
}


def _where(label):
    return WHERE.get(label, f"`{label}`")


def _span(x, unit, digits=2):
    return "none in range" if x is None else (f"{x[0]:.{digits}f} {unit}" if np.isclose(x[0], x[1]) else f"{x[0]:.{digits}f}-{x[1]:.{digits}f} {unit}")


def verdict_table(claims):
    lines = [
        "| # | the paper says | where | verdict | evidence | condition |",
        "|---|---|---|---|---|---|",
    ]
    for i, c in enumerate(claims, 1):
        lines.append(f'| {i} | "{c["claim"]}" | {_where(c["label"])} | **{c["verdict"]}** | {c["evidence"]} | {c["condition"]} |')
    return lines


def beyond_numbers(label, b):
    """The headline numbers of a beyond-the-paper section, in words."""
    if label == "beyond:nfr":
        n = b["nfr"]
        return (
            f"Steady-state 0 dB bandwidth of the exact model (harmonic balance, stable symmetric period-1 orbits): guaranteed {_span(n['guaranteed_Hz'], 'Hz')}, "
            f"best case {_span(n['best_case_Hz'], 'Hz')}, hysteresis band {_span(n['hysteresis_band_Hz'], 'Hz')} wide, over the "
            f"{n['amplitudes_found']} of {n['amplitudes']} amplitudes whose bandwidth lies in the sweep range."
        )
    if label == "beyond:dfaccuracy":
        a = b["dfaccuracy"]
        return (
            f"Relative error over the design range: eq. {style.eq('mac')} against eq. {style.eq('tns')} up to {100 * a['law_error_design_range'][1]:.1f} %, eq. {style.eq('df')} against the exact law's DF up to "
            f"{100 * a['df_error_design_range'][1]:.1f} %; up to the torque peak {100 * a['law_error_to_peak']:.0f} % and {100 * a['df_error_to_peak']:.0f} %."
        )
    if label == "beyond:control":
        parts = []
        for name, c in b["control"].items():
            parts.append(
                f"{name}: closed-loop -3 dB bandwidth {_span(c['bandwidth_3dB_Hz'], 'Hz', 1)}, RMS tracking error {_span([100 * x for x in c['rms_error_rel']] if c['rms_error_rel'] else None, '%', 1)}, "
                f"phase margin {_span(c['phase_margin_deg'], 'deg', 0)}, gain margin {_span(c['gain_margin_dB'], 'dB', 1)}" + (f", {c['diverged']} diverged" if c["diverged"] else "")
            )
        return "Over the torque amplitudes, " + "; ".join(parts) + "."
    return ""


def table2_side_by_side(results):
    """Table II, the paper's rows above the reproduction by its stated method (results/table2.csv)."""
    t = style.read_csv(Path(results) / "table2.csv")
    amps = list(dict.fromkeys(t["amplitude_Nm"]))
    rows = []
    for model, name in (("physical", "physical model"), ("describing_function", "describing function")):
        at = {a: i for i, (a, m) in enumerate(zip(t["amplitude_Nm"], t["model"])) if m == model}
        rows.append([f"{name}, paper"] + [_hz(t["paper_Hz"][at[a]], digits="g") for a in amps])
        rows.append([f"{name}, reproduced"] + [_hz(t["reproduced_Hz"][at[a]], t["status"][at[a]], digits=".1f") for a in amps])
    return markdown.table(["model"] + [f"+-{float(a):g}" for a in amps], rows)


def table2_outside(params, results):
    """What the sweep range does not hold of Table II, in words (results/table2.csv)."""
    t = style.read_csv(Path(results) / "table2.csv")
    return markdown.crossings_outside(zip(t["model"], t["amplitude_Nm"], t["status"]), params.experiment)


def bandwidth_table(results):
    """The steady-state 0 dB bandwidths of the harmonic balance per amplitude (results/bandwidth.csv)."""
    b = style.read_csv(Path(results) / "bandwidth.csv")
    rows = [[f"{float(a):g}", _hz(g, gs), _hz(c, cs)] for a, m, g, gs, c, cs in zip(b["amplitude_Nm"], b["method"], b["guaranteed_Hz"], b["guaranteed_status"], b["best_case_Hz"], b["best_case_status"]) if m == "multiharmonic"]
    return markdown.table(["A_tau [N m]", "guaranteed [Hz]", "best case [Hz]"], rows)


def _hz(value, status=None, digits=".2f"):
    """A frequency cell: its value; else the status that says why there is none, or n/a (nothing published)."""
    if value not in ("", "nan") and np.isfinite(float(value)):
        return format(float(value), digits)
    return status.replace("_", " ") if status not in (None, "found") else "n/a"


def report(params, results):
    paper = tomllib.loads(PAPER_VALUES.read_text())
    doc = json.loads((results / "claims.json").read_text())
    claims = doc["claims"]
    counts = {v: sum(c["verdict"] == v for c in claims) for v in ("reproduced", "partly", "not reproduced", "not testable")}
    lines = [
        "# Report: the paper's figures and tables, regenerated and judged",
        "",
        f"Written by `make` from `results/` (params: `{params.source}`); the verdicts and their numbers come from `results/claims.json`. "
        "Every claim the paper's text makes, its verdict (" + ", ".join(f"{n} {v}" for v, n in counts.items()) + "), the measured evidence and the condition the verdict depends on; "
        "then each figure and table of the paper in its order, the errata of its mathematics, and what lies beyond the paper. `manifest.json` maps every label to its files and the results they were drawn from.",
        "",
        "## Verdicts",
        "",
        f"**Table II, like for like ({doc['table2_verdict']}).** {doc['table2_sentence']}",
        "",
    ]
    lines += verdict_table(claims) + [""]
    for label, (stem, inputs, kind) in ITEMS.items():
        files = files_of(label, results)
        lines += [f"## {label}: {paper['captions'][label]}", ""]
        if kind == "figure":
            lines.append(f"![{label}]({files[1]})")
            if len(files) > 2:
                lines += [
                    "",
                    f"Headline: the paper's stated gain definition, the same for both models (`{files[2][:-4]}`); the other one, for comparison: [{files[4]}]({files[4]}) / [{files[5]}]({files[5]}).",
                    "",
                    f"![{label}, other gain definition]({files[5]})",
                ]
        else:
            lines.append(f"See [{stem}.md]({stem}.md) ([csv]({stem}.csv), [tex]({stem}.tex)).")
            if stem in TABLE_FIGURES:
                lines += ["", f"![{label} as a figure]({stem}.png)"]
        if inputs:
            lines += ["", "Drawn from: " + ", ".join(f"`results/{i}`" for i in inputs) + "."]
        for c in (c for c in claims if c["label"] == label):
            lines += ["", f'- Paper: "{c["claim"]}"', f"  - **{c['verdict']}**: {c['evidence']}. Condition: {c['condition']}." + (f" Test: {c['test']}." if c["test"] else "")]
        lines.append("")
    lines += [
        "## Table II, side by side",
        "",
        *table2_side_by_side(results),
        *table2_outside(params, results),
        "",
        f"**Verdict ({doc['table2_verdict']}).** {doc['table2_sentence']}",
        "",
        "The sensitivity to the definition, and the best fits over every interpretation: `results/table2.md`.",
        "",
    ]
    errata = [f for f in json.loads((results / "derivations.json").read_text())["findings"] if f["verdict"] == "discrepancy"]
    lines += [f"## Errata of the paper's mathematics ({len(errata)}), from results/derivations.md", ""]
    for i, f in enumerate(errata, 1):
        lines += markdown.erratum(i, f)
    lines += ["# Beyond the paper", ""]
    for label, (stem, inputs, caption) in BEYOND.items():
        lines += [f"## {label}: {caption}", "", f"![{label}]({stem}.png)", "", "Drawn from: " + ", ".join(f"`results/{i}`" for i in inputs) + "."]
        numbers = beyond_numbers(label, doc["beyond"])
        if numbers:
            lines += ["", numbers]
        if label == "beyond:nfr":
            lines += ["", *bandwidth_table(results), "", "How each is defined, the folds of every method and the harmonic content: `results/nfr.md`."]
        lines.append("")
    return "\n".join(lines) + "\n"


def build(params, results):
    return {"manifest.json": json.dumps(manifest(results), indent=2, sort_keys=False) + "\n", "REPORT.md": report(params, results)}


if __name__ == "__main__":
    style.main_text(build)
