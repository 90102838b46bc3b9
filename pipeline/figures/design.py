"""beyond:design: 0 dB crossing against torque amplitude, every model, with Table II.

Like against like: the 0 dB crossing of the linear response eq. (3) with
each stiffness model (the paper's DF, eq. (20) at the A of eq. (22), i.e.
eq. (23); the exact law's DF; the secant of eq. (8), the paper's sizing;
the linear spring of eq. (5) reaching the same largest torque at the same
deflection), beside the physical model's steady-state guaranteed and
best-case 0 dB bandwidths (the band between shaded: the hysteresis), the
reproduction of Table II by the paper's stated method (both models), the
paper's own Table II where the amplitudes are Table I's, and the paper's
design aim (omega_sat above 15 Hz at +-15 N m, data/paper.toml: a bound,
drawn as a bar with an arrow). Three readings of 0 dB share the axis, each
a group of the legend under its heading: the linear response (lines), the
exact model's steady state (green, diamonds) and the window [T, 2T] from
rest (Table II: circle physical, square DF, hollow ours, filled the
paper's, as in zcf.png).
"""

import numpy as np

from pipeline.figures import style
from pipeline.model.published import PAPER

LABEL = "beyond:design"
READS = ("design_chart.csv", "bandwidth.csv", "table2.csv")
ABOUT = "the 0 dB crossing of eq. (seatf) with each stiffness model against torque amplitude, beside the physical model's steady-state bandwidths and Table II (paper and reproduced): 0 dB crossings against 0 dB crossings"
CAPTION = "0 dB crossing against torque amplitude: of eq. (seatf) with the paper's DF (eq. (lpv)), the exact law's DF, the secant of eq. (tns) and the equivalent linear spring, beside the physical model's steady-state bandwidths and Table II."

BLUE, ORANGE, SKY, GREEN, VERMILLION, PURPLE = "#0072B2", "#E69F00", "#56B4E9", "#009E73", "#D55E00", "#CC79A7"
DODGE = 0.018  # Table II's two models drawn this share of the largest amplitude either side of their amplitude


# the legend's groups, one per reading of 0 dB, each under its heading
HEADINGS = (f"linear, eq. {style.eq('seatf')}", "steady, exact model", "[T, 2T]: Table II", "paper's aim")
# Table II's marks as in zcf.png: circle physical, square DF; hollow ours, filled the paper's
TABLE_II = {"physical": ("o", "k", "phys."), "describing_function": ("s", VERMILLION, "DF")}


def draw(params, results):
    c, bw, t2 = style.read_inputs(results, "design_chart.csv", "bandwidth.csv", "table2.csv")
    fig = style.figure(4.1)
    ax = fig.subplots()
    tau = c["amplitude_Nm"]
    # said where the two DF lines cannot be told apart (within 1 % of the largest crossing)
    gap = np.nanmax(np.abs(c["df_exact_zero_db_Hz"] - c["df_paper_zero_db_Hz"]), initial=0.0)
    on_it = " (on it)" if gap <= 0.01 * np.nanmax(c["df_paper_zero_db_Hz"], initial=1.0) else ""
    linear = [
        ax.plot(tau, c["df_paper_zero_db_Hz"], color=VERMILLION, label=f"paper's DF, eq. {style.eq('lpv')}")[0],
        ax.plot(tau, c["df_exact_zero_db_Hz"], color=VERMILLION, linestyle="--", label="exact law's DF" + on_it)[0],
        ax.plot(tau, c["secant_zero_db_Hz"], color=BLUE, linestyle="-.", label=f"secant of eq. {style.eq('tns')}")[0],
        ax.plot(
            tau,
            c["linear_spring_zero_db_Hz"],
            color="0.4",
            linestyle=":",
            label=f"linear spring, eq. {style.eq('kdes')}",
        )[0],
    ]
    hb = bw["method"] == "multiharmonic"
    a = bw["amplitude_Nm"][hb]
    g, b = bw["guaranteed_Hz"][hb], bw["best_case_Hz"][hb]
    ok = np.isfinite(g) & np.isfinite(b)
    steady = [
        ax.plot(a, g, "D-", color=GREEN, markersize=2.6, label="guaranteed")[0],
        ax.plot(a, b, "D--", color=GREEN, markersize=2.6, markerfacecolor="white", label="best case")[0],
        ax.fill_between(a[ok], g[ok], b[ok], color=GREEN, alpha=0.18, linewidth=0, label="hysteresis"),
    ]
    window = []
    for model, (marker, colour, name) in TABLE_II.items():
        sel = t2["model"] == model
        # the two models' marks side by side about their amplitude: where their values coincide, both show
        dodge = {"physical": -1, "describing_function": 1}[model] * DODGE * tau.max()
        window += ax.plot(
            t2["amplitude_Nm"][sel] + dodge,
            t2["reproduced_Hz"][sel],
            marker,
            color=colour,
            markersize=3.6,
            markerfacecolor="white",
            markeredgewidth=0.8,
            zorder=4,
            label=f"{name}, ours",
        )
        if np.isfinite(t2["paper_Hz"][sel]).any():
            window += ax.plot(
                t2["amplitude_Nm"][sel] + dodge,
                t2["paper_Hz"][sel],
                marker,
                color=colour,
                markersize=3.6,
                zorder=4,
                label=f"{name}, paper",
            )
    aim = []
    claim = PAPER["design_claim"]
    if claim["torque_amplitude_Nm"] <= tau.max():
        at, above = claim["torque_amplitude_Nm"], claim["saturation_freq_more_than_Hz"]
        # a bound, not a value: a bar at the frequency with an arrow to the side that meets it
        half = 0.04 * tau.max()
        aim += ax.plot(
            [at - half, at + half],
            [above, above],
            color=PURPLE,
            linewidth=1.6,
            zorder=5,
            label=f"> {above:g} Hz at ±{at:g} N m",
        )
        ax.annotate(
            "",
            (at, above + 1.6),
            xytext=(at, above),
            arrowprops=dict(arrowstyle="->", color=PURPLE, linewidth=1.0, shrinkA=0, shrinkB=0),
            zorder=5,
        )
    ax.set_xlabel(r"torque amplitude $A_\tau$ [N m]")
    ax.set_ylabel("0 dB crossing [Hz]")
    ax.set_xlim(0.0, 1.05 * tau.max())  # the largest amplitude's markers whole, not cut by the frame
    ax.set_ylim(0.0, None)
    first = [style.heading(HEADINGS[0]), *linear, style.heading(HEADINGS[1]), *steady]
    second = [style.heading(HEADINGS[2]), *window] + ([style.heading(HEADINGS[3]), *aim] if aim else [])
    style.column_legend(fig, (first, second), HEADINGS, loc="outside lower center", handlelength=1.6, columnspacing=0.5)
    return {"design": fig}


if __name__ == "__main__":
    style.main(draw)
