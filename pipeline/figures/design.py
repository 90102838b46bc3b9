"""beyond:design: 0 dB crossing against torque amplitude, every model, with Table II.

Like against like: the 0 dB crossing of the linear response eq. (3) with
each stiffness model (the paper's DF, eq. (20) at the A of eq. (22), i.e.
eq. (23); the exact law's DF; the secant of eq. (8), the paper's sizing;
the linear spring of eq. (5) reaching the same largest torque at the same
deflection), beside the physical model's steady-state guaranteed and
best-case 0 dB bandwidths (the band between shaded: the hysteresis), the
reproduction of Table II by the paper's stated method (both models), the
paper's own Table II where the amplitudes are Table I's, and the paper's
design aim (omega_sat above 15 Hz at +-15 N m, data/paper.toml). Three
readings of 0 dB share the axis and are told apart in the legend: the
linear response (lines), the exact model's steady state (green, marked)
and the window [T, 2T] from rest (Table II's crosses).
"""

import numpy as np

from pipeline.figures import style
from pipeline.model.published import PAPER

LABEL = "beyond:design"
READS = ("design_chart.csv", "bandwidth.csv", "table2.csv")
ABOUT = "the 0 dB crossing of eq. (seatf) with each stiffness model against torque amplitude, beside the physical model's steady-state bandwidths and Table II (paper and reproduced): 0 dB crossings against 0 dB crossings"
CAPTION = "0 dB crossing against torque amplitude: of eq. (seatf) with the paper's DF (eq. (lpv)), the exact law's DF, the secant of eq. (tns) and the equivalent linear spring, beside the physical model's steady-state bandwidths and Table II."

BLUE, ORANGE, SKY, GREEN, VERMILLION, PURPLE = "#0072B2", "#E69F00", "#56B4E9", "#009E73", "#D55E00", "#CC79A7"
DODGE = 0.012  # Table II's two models drawn this share of the largest amplitude either side of their amplitude


def draw(params, results):
    c, bw, t2 = style.read_inputs(results, "design_chart.csv", "bandwidth.csv", "table2.csv")
    fig = style.figure(3.9)
    ax = fig.subplots()
    tau = c["amplitude_Nm"]
    # three readings of "0 dB", told apart: lines, the linear response |G| = 1 of eq. (seatf) with each stiffness;
    # green with markers, the exact model's steady state; crosses, Table II's window [T, 2T] from rest
    ax.plot(tau, c["df_paper_zero_db_Hz"], color=VERMILLION, label="linear: paper's DF")
    ax.plot(tau, c["df_exact_zero_db_Hz"], color=VERMILLION, linestyle="--", label="linear: exact DF")
    ax.plot(tau, c["secant_zero_db_Hz"], color=BLUE, linestyle="-.", label=f"linear: secant, eq. {style.eq('tns')}")
    ax.plot(
        tau, c["linear_spring_zero_db_Hz"], color="0.4", linestyle=":", label=f"linear spring, eq. {style.eq('kdes')}"
    )
    hb = bw["method"] == "multiharmonic"
    a = bw["amplitude_Nm"][hb]
    g, b = bw["guaranteed_Hz"][hb], bw["best_case_Hz"][hb]
    ok = np.isfinite(g) & np.isfinite(b)
    ax.fill_between(a[ok], g[ok], b[ok], color=GREEN, alpha=0.18, linewidth=0, label="steady: hysteresis")
    ax.plot(a, g, "o-", color=GREEN, markersize=3, label="steady: guaranteed")
    ax.plot(a, b, "s--", color=GREEN, markersize=3, markerfacecolor="none", label="steady: best case")
    # the paper's rows often coincide: the DF's marks large and below, the physical ones small on top
    size = {"physical": (3.2, 4), "describing_function": (5.0, 3)}
    for model, marker, colour, name in (
        ("physical", "P", "k", "phys."),
        ("describing_function", "X", VERMILLION, "DF"),
    ):
        sel = t2["model"] == model
        # the two models' marks side by side about their amplitude: where their values coincide, both show
        dodge = {"physical": -1, "describing_function": 1}[model] * DODGE * tau.max()
        ax.plot(
            t2["amplitude_Nm"][sel] + dodge,
            t2["reproduced_Hz"][sel],
            marker,
            color=colour,
            markersize=4,
            markerfacecolor="none",
            markeredgewidth=0.8,
            label=f"Table II {name}, ours",
        )
        if np.isfinite(t2["paper_Hz"][sel]).any():
            markersize, zorder = size[model]
            ax.plot(
                t2["amplitude_Nm"][sel] + dodge,
                t2["paper_Hz"][sel],
                marker,
                color=colour,
                markersize=markersize,
                zorder=zorder,
                label=f"Table II {name}, paper",
            )
    claim = PAPER["design_claim"]
    if claim["torque_amplitude_Nm"] <= tau.max():
        ax.plot(
            claim["torque_amplitude_Nm"],
            claim["saturation_freq_more_than_Hz"],
            "^",
            color=PURPLE,
            markersize=5,
            zorder=5,
            label=f"paper's aim > {claim['saturation_freq_more_than_Hz']:g} Hz",
        )
    ax.set_xlabel(r"torque amplitude $A_\tau$ [N m]")
    ax.set_ylabel("0 dB crossing [Hz]")
    ax.set_xlim(0.0, 1.04 * tau.max())  # the largest amplitude's markers whole, not cut by the frame
    ax.set_ylim(0.0, None)
    fig.legend(loc="outside lower center", ncol=2, handlelength=1.6, columnspacing=0.5)
    return {"design": fig}


if __name__ == "__main__":
    style.main(draw)
