"""Table II (tab:zcf): in the paper's layout, and as a figure.

The table, as CSV, Markdown and LaTeX: the paper's rows beside the
reproduction (results/table2.csv), one column per amplitude, booktabs.

The figure, 0 dB crossing against torque amplitude: the paper's two rows as filled markers; the reproduction by the paper's
stated method, the same for both models (results/table2.csv, named in the
legend's title), as hollow markers joined by lines; the spread of each model's crossing over every
interpretation of gain definition, grid, rule and DF variant
(results/table2_interpretations.csv) as a band; and the physical model's
steady-state guaranteed and best-case 0 dB bandwidths (harmonic balance,
results/bandwidth.csv).
"""

import numpy as np

from pipeline.figures import style

LABEL = "tab:zcf"
READS = ("table2.csv", "table2_interpretations.csv", "bandwidth.csv")
TABLE = True
ABOUT = "in the paper's layout (.csv, .md, .tex: paper beside reproduced, one column per amplitude) and as a figure: the paper's rows, the reproduction by the stated method, each model's spread over every interpretation, the steady-state bandwidths"

BLUE, VERMILLION, GREEN = "#0072B2", "#D55E00", "#009E73"
MODELS = {"physical": ("k", "o", "physical"), "describing_function": (VERMILLION, "s", "DF")}
# The paper's rows often coincide: drawn side by side about their amplitude, so both show.
PAPER_MARKER = {"physical": dict(markersize=3.2, zorder=4), "describing_function": dict(markersize=4.4, zorder=3)}
PAPER_DODGE = {"physical": -0.012, "describing_function": 0.012}  # of the largest amplitude
# the words for the reproduction's gain definition and crossing rule (pipeline.solvers.crossings.RULES)
READING = {"eq_gain_window": "[T, 2T] from rest", "steady_state": "steady state"}
RULE = {
    "first_below_after_peak": "first point below 0 dB",
    "last_at_or_above": "last point at or above 0 dB",
    "interpolated": "interpolated",
}


def draw(params, results):
    t2, it, bw = style.read_inputs(results, "table2.csv", "table2_interpretations.csv", "bandwidth.csv")
    fig = style.figure(3.3)
    ax = fig.subplots()
    for model, (colour, marker, name) in MODELS.items():
        sel = it["model"] == model
        amps = np.unique(it["amplitude_Nm"][sel])
        spread = np.array(
            [
                [np.nanmin(v), np.nanmax(v)] if np.isfinite(v).any() else [np.nan, np.nan]
                for v in (it["reproduced_Hz"][sel & (it["amplitude_Nm"] == a)] for a in amps)
            ]
        )
        # one band filled, the other hatched and unfilled: where they overlap no third colour appears
        band = (
            dict(color=colour, alpha=0.12, linewidth=0)
            if model == "physical"
            else dict(facecolor="none", edgecolor=colour, alpha=0.45, hatch="/////", linewidth=0)
        )
        # the interpretations read at each amplitude (some may find no crossing)
        readings = int(np.sum(sel & (it["amplitude_Nm"] == amps[0])))
        ax.fill_between(amps, spread[:, 0], spread[:, 1], label=f"{name}, over {readings} interpretations", **band)
        if model == "physical":  # its edges drawn: they read under the other band's hatch
            for edge in spread.T:
                ax.plot(amps, edge, color="0.5", linewidth=0.5)
        rows = t2["model"] == model
        ax.plot(
            t2["amplitude_Nm"][rows],
            t2["reproduced_Hz"][rows],
            color=colour,
            linestyle="--" if model == "describing_function" else "-",
            marker=marker,
            markersize=3.5,
            markerfacecolor="none",
            linewidth=0.9,
            label=f"{name}, ours",
        )
        if np.isfinite(t2["paper_Hz"][rows]).any():
            ax.plot(
                t2["amplitude_Nm"][rows] + PAPER_DODGE[model] * np.max(t2["amplitude_Nm"]),
                t2["paper_Hz"][rows],
                marker,
                color=colour,
                linestyle="",
                label=f"{name}, paper",
                **PAPER_MARKER[model],
            )
    hb = bw["method"] == "multiharmonic"
    # over the reproduction's lines, which the best case runs along
    ax.plot(bw["amplitude_Nm"][hb], bw["guaranteed_Hz"][hb], color=GREEN, linewidth=1.0, zorder=5, label="guaranteed")
    ax.plot(
        bw["amplitude_Nm"][hb],
        bw["best_case_Hz"][hb],
        color=GREEN,
        linewidth=1.3,
        linestyle=(0, (1.2, 1.2)),
        zorder=5,
        label="best case",
    )
    amps = np.unique(t2["amplitude_Nm"])
    if amps.size <= 10:  # the computed amplitudes as the ticks, when they are few enough to read
        ax.set_xticks(amps, [f"{a:g}" for a in amps])
    ax.set_xlabel(r"torque amplitude $\pm A_\tau$ [N m]")
    ax.set_ylabel("0 dB crossing [Hz]")
    i = np.flatnonzero(t2["model"] == "physical")[0]
    ours = f"ours: RMS, {READING[t2['gain_definition'][i]]},\n{t2['grid_step_Hz'][i]:g} Hz grid, {RULE[t2['crossing_rule'][i]]}"
    fig.legend(
        loc="outside lower center",
        ncol=2,
        handlelength=1.5,
        columnspacing=0.5,
        title=f"{ours};\nbands: over gain definition, grid, rule (DF: variant);"
        "\nguaranteed, best case: steady state, harm. bal.",
        title_fontsize=style.TEXT_PT,
    )
    csv, md, tex = zcf_table(results)
    return {"zcf": fig, "zcf.csv": csv, "zcf.md": md, "zcf.tex": tex}


def _whole(values):
    finite = values[np.isfinite(values)]
    return bool(np.all(finite == np.round(finite)))


def zcf_table(results):
    t = style.read_columns(results / "table2.csv")
    amps = np.unique(t["amplitude_Nm"])
    rows = []
    for model, label in (("physical", "Physical Model"), ("describing_function", "Describing Function")):
        sel = t["model"] == model
        order = np.argsort(t["amplitude_Nm"][sel])
        paper, reproduced = t["paper_Hz"][sel][order], t["reproduced_Hz"][sel][order]
        i = np.flatnonzero(sel)[0]
        # a crossing read at a whole-hertz grid frequency is a whole number: printed as one
        on_grid = t["crossing_rule"][i] != "interpolated" and float(t["grid_step_Hz"][i]).is_integer()
        rows.append((f"{label} (paper)", paper, 0 if _whole(paper) else 1))
        rows.append((f"{label} (reproduced)", reproduced, 0 if on_grid else 1))
    first = {m: np.flatnonzero(t["model"] == m)[0] for m in ("physical", "describing_function")}
    definitions = {
        m: f"{t['gain_definition'][i]}, {t['grid_step_Hz'][i]:g} Hz grid, {t['crossing_rule'][i]}"
        + (f", DF {t['stiffness'][i]} at A from the {t['inversion'][i]} law" if m == "describing_function" else "")
        for m, i in first.items()
    }

    def cell(x, digits):
        return "n/a" if not np.isfinite(x) else f"{x:.{digits}f}"

    head = [f"+-{a:g}" for a in amps]
    csv = (
        "row,"
        + ",".join(head)
        + "\n"
        + "".join(f"{name}," + ",".join(cell(x, 2) for x in vals) + "\n" for name, vals, _ in rows)
    )
    md = "| | " + " | ".join(head) + " |\n|---|" + "---|" * len(amps) + "\n"
    md += "".join(f"| {name} | " + " | ".join(cell(x, d) for x in vals) + " |\n" for name, vals, d in rows)
    md += "".join(f"\n{m}: {d}\n" for m, d in definitions.items())
    tex = [
        r"\begin{tabular}{l" + "c" * len(amps) + "}",
        r"\toprule",
        r"& \multicolumn{" + str(len(amps)) + r"}{c}{Input Torque Amplitude [Nm]} \\",
        r"\cmidrule(lr){2-" + str(len(amps) + 1) + "}",
        "& " + " & ".join(f"$\\pm${a:g}" for a in amps) + r" \\",
        r"\midrule",
    ]
    for i, (name, vals, d) in enumerate(rows):
        tex.append(f"{name} & " + " & ".join(cell(x, d) for x in vals) + r" \\")
        if i % 2 == 1 and i < len(rows) - 1:
            tex.append(r"\midrule")
    tex += [r"\bottomrule", r"\end{tabular}"]
    return csv, md, "\n".join(tex) + "\n"


if __name__ == "__main__":
    style.main(draw)
