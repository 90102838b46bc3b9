"""paper_figs/manifest.json and paper_figs/REPORT.md: the paper, item by item, judged.

REPORT.md opens with the verdict on every claim of the paper's text (from
results/claims.json, which pipeline.stages.claims computes) and the like-for-like
sentence on Table II; then, for each figure and table label in paper
order, its caption, our figure and the claims about it; Table II side by
side, the errata of the derivations, and the beyond-the-paper results with
their numbers. Reads results/ and the figure files' names only.
"""

import json
from pathlib import Path

import numpy as np

from pipeline.build import graph, markdown
from pipeline.figures import style
from pipeline.model.published import PAPER
from pipeline.model.result_names import GAIN_DEFINITIONS

PANEL_LABELS = ["15Nm2Hz", "1Nm2Hz", "15Nm12Hz", "1Nm12Hz"]  # the paper's subfigure labels, panels (a)-(d)

INDEX = True  # lists every label's module: depends on every module (pipeline.build.graph)
WRITES = {
    "manifest.json": "every figure and table label of the paper (subfigures too), and the `beyond:` ones -> its files and the results drawn from",
    "REPORT.md": "the verdict on every claim of the paper (from `results/claims.json`) and the like-for-like Table II sentence first; then each figure and table in paper order with the paper's caption and its claims; Table II side by side; the errata; the beyond-the-paper results with their numbers",
}
READS = ("claims.json", "table2.csv", "bandwidth.csv", "derivations.json")


def items():
    """{label: its Figure (pipeline.build.graph)}: the paper's figures and tables in paper order, then beyond the paper."""
    by_label = {f.label: f for s in graph.stages() for f in s.figures}
    missing = [label for label in PAPER["captions"] if label not in by_label]
    if missing:
        raise RuntimeError(f"no module draws {missing} (pipeline/figures/<stem>.py with LABEL)")
    beyond = [label for label in by_label if label.startswith("beyond:")]
    return {label: by_label[label] for label in [*PAPER["captions"], *beyond]}


def files_of(figure, results):
    """Every file in paper_figs/ that a label's module writes, the headline first.

    A figure drawn under both gain definitions: the bare stem (the headline,
    the paper's stated definition, the same for both models: table2.csv),
    then the headline's own stem and the other definition's.
    """
    names = list(figure.files)
    if any(n.endswith(f"_{g}.png") for n in names for g in GAIN_DEFINITIONS):
        headline = style.headline_gain(results, "physical")
        order = [headline, *(g for g in GAIN_DEFINITIONS if g != headline)]
        names = [f"{s}.{ext}" for s in (figure.stem, *(f"{figure.stem}_{g}" for g in order)) for ext in ("pdf", "png")]
    return names


def manifest(results):
    out = {}
    for label, figure in items().items():
        out[label] = {"files": files_of(figure, results), "results": list(figure.reads)}
        if label in ("fig:phsresult", "fig:dfsresult"):
            suffix = "phs" if label == "fig:phsresult" else "dfs"
            for panel, sub in zip("abcd", PANEL_LABELS):
                out[f"fig:{sub}_{suffix}"] = {**out[label], "panel": panel}
    return out


# -- the report, rendered from results/claims.json ---------------------------

WHERE = {
    "sec:dfnsee": "Sec. III",
    "sec:applicability": "Sec. IV-C",
}


def _where(label):
    return WHERE.get(label, f"`{label}`")


def _span(x, unit, digits=2):
    if x is None:
        return "none in range"
    if np.isclose(x[0], x[1]):
        return f"{x[0]:.{digits}f} {unit}"
    dash = " to " if min(x) < 0 else "-"  # "-15.7 to -2.1", not "-15.7--2.1"
    return f"{x[0]:.{digits}f}{dash}{x[1]:.{digits}f} {unit}"


def verdict_table(claims):
    lines = [
        "| # | the paper says | where | verdict | evidence | condition |",
        "|---|---|---|---|---|---|",
    ]
    for i, c in enumerate(claims, 1):
        lines.append(
            f'| {i} | "{c["claim"]}" | {_where(c["label"])} | **{c["verdict"]}** | {c["evidence"]} | {c["condition"]} |'
        )
    return lines


def beyond_numbers(label, b):
    """The headline numbers of a beyond-the-paper section, in words."""
    if label == "beyond:nfr":
        n = b["nfr"]
        return (
            f"Steady-state 0 dB bandwidth of the exact model (harmonic balance, stable symmetric period-1 orbits): guaranteed {_span(n['guaranteed_Hz'], 'Hz')}, "
            f"best case {_span(n['best_case_Hz'], 'Hz')}, hysteresis band {_span(n['hysteresis_band_Hz'], 'Hz')} wide, over the "
            f"{n['amplitudes_found']} of {n['amplitudes']} amplitudes whose bandwidth lies in the sweep range. Over every orbit family found (the asymmetric and subharmonic ones too, results/nfr.md) the guaranteed bandwidth holds at "
            f"{n['every_family_holds']} of them and is lowered at {n['every_family_lowered']} (`every_family_Hz` in results/bandwidth.csv)."
        )
    if label == "beyond:dfaccuracy":
        a = b["dfaccuracy"]
        return (
            f"Relative error over the design range: eq. {style.eq('mac')} against eq. {style.eq('tns')} up to {100 * a['law_error_design_range'][1]:.1f} %, eq. {style.eq('df')} against the exact law's DF up to "
            f"{100 * a['df_error_design_range'][1]:.1f} %; up to the torque peak {100 * a['law_error_to_peak']:.0f} % and {100 * a['df_error_to_peak']:.0f} %."
        )
    if label == "beyond:control":
        return _control_numbers(b)
    if label == "beyond:datasheet":
        return _datasheet_numbers(b)
    return ""


def _control_numbers(b):
    """The controllers' headline numbers, each bandwidth with the drive it takes in the same sentence."""
    motor, parts = b["motor"], []
    for name, c in b["control"].items():
        margins = (
            f"phase margin {_span(c['phase_margin_deg'], 'deg', 0)}, gain margin {_span(c['gain_margin_dB'], 'dB', 1)}"
            " (a negative one is a conditionally stable loop's gain-reduction margin; inf elsewhere: no phase crossover)"
        )
        drive = (
            f"peak torque {_span(c['bandwidth_peak_torque_Nm'], 'N m', 0)}, RMS {_span(c['bandwidth_rms_torque_Nm'], 'N m', 0)}, "
            f"peak speed {_span(c['bandwidth_peak_speed_rad_s'], 'rad/s', 0)}"
        )
        if motor is None:
            needs = (
                f"which needs a drive of {drive} there, against at most {b['largest_input_Nm']:g} N m the paper ever applies "
                "(no [motor] table: the drive is taken as unlimited; results/controller.csv)"
            )
        else:
            share = c["bandwidth_saturated_share"]
            needs = (
                f"with the drive's torque and speed limits in the loop, where it delivers {drive}, at a bound for {_span([100 * x for x in share] if share else None, '%', 0)} of the period"
                + (
                    f"; that RMS torque is above the drive's continuous {motor['continuous_torque_Nm']:g} N m (nothing here models the heat: the drive could not hold it indefinitely)"
                    if c["bandwidth_rms_torque_Nm"] and c["bandwidth_rms_torque_Nm"][1] > motor["continuous_torque_Nm"]
                    else ""
                )
            )
        parts.append(
            f"{name}: closed-loop -3 dB bandwidth {_span(c['bandwidth_3dB_Hz'], 'Hz', 1)}, {needs}; "
            f"largest closed-loop gain below it {_span(c['peak_gain_dB'], 'dB', 1)}; "
            f"RMS tracking error {_span([100 * x for x in c['rms_error_rel']] if c['rms_error_rel'] else None, '%', 1)}, {margins}"
            + (f", {c['diverged']} diverged" if c["diverged"] else "")
        )
    head = "Over the torque amplitudes"
    if motor is not None:
        head += f", with the drive of the [motor] table (peak {motor['peak_torque_Nm']:g} N m, continuous {motor['continuous_torque_Nm']:g} N m, {motor['speed_rule']} {motor['speed_rad_s']:.3g} rad/s)"
    return head + ", " + "; ".join(parts) + "."


def _datasheet_numbers(b):
    """The deliverable torque's headline, with the drive it is within in the same sentence."""
    d, motor = b["deliverable"], b["motor"]
    within = (
        f"within the drive of the [motor] table (peak {motor['peak_torque_Nm']:g} N m, continuous {motor['continuous_torque_Nm']:g} N m)"
        if motor
        else f"with inputs up to {b['largest_input_Nm']:g} N m and no drive limit (no [motor] table)"
    )
    tau = b["largest_input_Nm"]
    spans = [f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}" for lo, hi in d["holds_Hz"]]
    if not spans:
        holds = f"it reaches ±{tau:g} N m, the largest torque amplitude, at none of the frequencies"
    else:
        holds = f"it reaches ±{tau:g} N m, the largest torque amplitude, at {', '.join(spans)} Hz of the frequency grid"
    bounds = ", ".join(f"{k} at {n}" for k, n in sorted(d["limits"].items(), key=lambda kv: -kv[1]))
    return (
        f"Guaranteed peak output torque, open loop, {within}: {_span(d['guaranteed_Nm'], 'N m', 2)} over {d['range_Hz'][0]:g}-{d['range_Hz'][1]:g} Hz; {holds}. "
        f"What bounds it, by frequencies: {bounds} (docs/motor.md)."
        + (f" At {d['incomplete']} frequencies the arc is incomplete (`status`)." if d["incomplete"] else "")
    )


def table2_side_by_side(results):
    """Table II, the paper's rows above the reproduction by its stated method (results/table2.csv)."""
    t = style.read_csv(Path(results) / "table2.csv")
    amps = list(dict.fromkeys(t["amplitude_Nm"]))
    rows = []
    for model, name in (("physical", "physical model"), ("describing_function", "describing function")):
        at = {a: i for i, (a, m) in enumerate(zip(t["amplitude_Nm"], t["model"])) if m == model}
        rows.append([f"{name}, paper"] + [_hz(t["paper_Hz"][at[a]], digits="g") for a in amps])
        rows.append(
            [f"{name}, reproduced"] + [_hz(t["reproduced_Hz"][at[a]], t["status"][at[a]], digits=".1f") for a in amps]
        )
    return markdown.table(["model"] + [f"+-{float(a):g}" for a in amps], rows)


def table2_outside(params, results):
    """What the sweep range does not hold of Table II, in words (results/table2.csv)."""
    t = style.read_csv(Path(results) / "table2.csv")
    return markdown.crossings_outside(zip(t["model"], t["amplitude_Nm"], t["status"]), params.experiment)


def bandwidth_table(results):
    """The steady-state 0 dB bandwidths of the harmonic balance per amplitude (results/bandwidth.csv)."""
    b = style.read_csv(Path(results) / "bandwidth.csv")
    rows = [
        [f"{float(a):g}", _hz(g, gs), _hz(c, cs)]
        for a, m, g, gs, c, cs in zip(
            b["amplitude_Nm"],
            b["method"],
            b["guaranteed_Hz"],
            b["guaranteed_status"],
            b["best_case_Hz"],
            b["best_case_status"],
        )
        if m == "multiharmonic"
    ]
    return markdown.table(["A_tau [N m]", "guaranteed [Hz]", "best case [Hz]"], rows)


def _hz(value, status=None, digits=".2f"):
    """A frequency cell: its value; else the status that says why there is none, or n/a (nothing published)."""
    if value not in ("", "nan") and np.isfinite(float(value)):
        return format(float(value), digits)
    return status.replace("_", " ") if status not in (None, "found") else "n/a"


def report(params, results):
    paper = PAPER
    doc = json.loads((results / "claims.json").read_text())
    claims = doc["claims"]
    counts = {
        v: sum(c["verdict"] == v for c in claims) for v in ("reproduced", "partly", "not reproduced", "not testable")
    }
    lines = [
        "# Report: the paper's figures and tables, regenerated and judged",
        "",
        f"Written by `make` from `results/` (params: `{params.source}`); the verdicts and their numbers come from `results/claims.json`. "
        "Every claim the paper's text makes, its verdict ("
        + ", ".join(f"{n} {v}" for v, n in counts.items())
        + "), the measured evidence and the condition the verdict depends on; "
        "then each figure and table of the paper in its order, the errata of its mathematics, and what lies beyond the paper. `manifest.json` maps every label to its files and the results they were drawn from.",
        "",
        "## Verdicts",
        "",
        f"**Table II, like for like ({doc['table2_verdict']}).** {doc['table2_sentence']}",
        "",
    ]
    lines += [doc["table2_mixed"], ""] if doc["table2_mixed"] else []
    lines += verdict_table(claims) + [""]
    paper_items = {label: figure for label, figure in items().items() if not label.startswith("beyond:")}
    for label, figure in paper_items.items():
        files, stem = files_of(figure, results), figure.stem
        lines += [f"## {label}: {paper['captions'][label]}", ""]
        if label.startswith("tab:"):
            lines.append(f"See [{stem}.md]({stem}.md) ([csv]({stem}.csv), [tex]({stem}.tex)).")
            if f"{stem}.png" in files:
                lines += ["", f"![{label} as a figure]({stem}.png)"]
        else:
            lines.append(f"![{label}]({files[1]})")
            if len(files) > 2:
                lines += [
                    "",
                    f"Headline: the paper's stated gain definition, the same for both models (`{files[2][:-4]}`); the other one, for comparison: [{files[4]}]({files[4]}) / [{files[5]}]({files[5]}).",
                    "",
                    f"![{label}, other gain definition]({files[5]})",
                ]
        if figure.reads:
            lines += ["", "Drawn from: " + ", ".join(f"`results/{i}`" for i in figure.reads) + "."]
        for c in (c for c in claims if c["label"] == label):
            lines += [
                "",
                f'- Paper: "{c["claim"]}"',
                f"  - **{c['verdict']}**: {c['evidence']}. Condition: {c['condition']}."
                + (f" Test: {c['test']}." if c["test"] else ""),
            ]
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
    errata = [
        f for f in json.loads((results / "derivations.json").read_text())["findings"] if f["verdict"] == "discrepancy"
    ]
    lines += [f"## Errata of the paper's mathematics ({len(errata)}), from results/derivations.md", ""]
    for i, f in enumerate(errata, 1):
        lines += markdown.erratum(i, f)
    lines += ["# Beyond the paper", ""]
    for label, figure in items().items():
        if label not in paper_items:
            lines += [
                f"## {label}: {figure.caption}",
                "",
                f"![{label}]({files_of(figure, results)[1]})",
                "",
                "Drawn from: " + ", ".join(f"`results/{i}`" for i in figure.reads) + ".",
            ]
            numbers = beyond_numbers(label, doc["beyond"])
            if numbers:
                lines += ["", numbers]
            if label == "beyond:nfr":
                lines += [
                    "",
                    *bandwidth_table(results),
                    "",
                    "How each is defined, the folds of every method and the harmonic content: `results/nfr.md`.",
                ]
            lines.append("")
    return "\n".join(lines) + "\n"


def build(params, results):
    return {
        "manifest.json": json.dumps(manifest(results), indent=2, sort_keys=False) + "\n",
        "REPORT.md": report(params, results),
    }


if __name__ == "__main__":
    style.main(build)
