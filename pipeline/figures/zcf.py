"""Table II (tab:zcf) as a figure: 0 dB crossing against torque amplitude.

The paper's two rows as filled markers; the reproduction by the paper's
stated method, the same for both models (results/table2.csv), as hollow
markers joined by lines; the spread of each model's crossing over every
interpretation of gain definition, grid, rule and DF variant
(results/table2_interpretations.csv) as a band; and the physical model's
steady-state guaranteed and best-case 0 dB bandwidths (harmonic balance,
results/bandwidth.csv).
"""

import numpy as np

from pipeline.figures import style

BLUE, VERMILLION, GREEN = "#0072B2", "#D55E00", "#009E73"
MODELS = {"physical": ("k", "o", "physical"), "describing_function": (VERMILLION, "s", "DF")}
# The paper's rows often coincide: the DF's squares large and below, the physical dots small on top.
PAPER_MARKER = {"physical": dict(markersize=2.8, zorder=4), "describing_function": dict(markersize=4.8, zorder=3)}


def draw(params, results):
    t2 = style.read_columns(results / "table2.csv")
    it = style.read_columns(results / "table2_interpretations.csv")
    bw = style.read_columns(results / "bandwidth.csv")
    fig = style.figure(3.3)
    ax = fig.subplots()
    for model, (colour, marker, name) in MODELS.items():
        sel = it["model"] == model
        amps = np.unique(it["amplitude_Nm"][sel])
        spread = np.array([[np.nanmin(v), np.nanmax(v)] if np.isfinite(v).any() else [np.nan, np.nan] for v in (it["reproduced_Hz"][sel & (it["amplitude_Nm"] == a)] for a in amps)])
        ax.fill_between(amps, spread[:, 0], spread[:, 1], color=colour, alpha=0.12, linewidth=0, label=f"{name}, all readings")
        rows = t2["model"] == model
        ax.plot(t2["amplitude_Nm"][rows], t2["reproduced_Hz"][rows], color=colour, linestyle="--" if model == "describing_function" else "-", marker=marker, markersize=3.5, markerfacecolor="none", linewidth=0.9, label=f"{name}, stated method")
        if np.isfinite(t2["paper_Hz"][rows]).any():
            ax.plot(t2["amplitude_Nm"][rows], t2["paper_Hz"][rows], marker, color=colour, linestyle="", label=f"{name}, paper", **PAPER_MARKER[model])
    hb = bw["method"] == "multiharmonic"
    ax.plot(bw["amplitude_Nm"][hb], bw["guaranteed_Hz"][hb], color=GREEN, linewidth=0.9, label="guaranteed BW")
    ax.plot(bw["amplitude_Nm"][hb], bw["best_case_Hz"][hb], color=GREEN, linewidth=0.9, linestyle=":", label="best-case BW")
    ax.set_xlabel(r"torque amplitude $\pm A_\tau$ [N m]")
    ax.set_ylabel("0 dB crossing [Hz]")
    fig.legend(loc="outside lower center", ncol=2, handlelength=1.8, columnspacing=0.6)
    return {"zcf": fig}


if __name__ == "__main__":
    style.main(draw)
