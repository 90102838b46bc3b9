"""beyond:dfaccuracy: eq. (10) and its DF, eq. (20), against the exact law.

Over the deflection theta: (a) the spring torque of eq. (8) and of
eq. (10), (b) eq. (10)'s relative error. Over the DF amplitude A: (c) the
DF gain N_tau(A) of the exact law (b_1 / A by quadrature of eq. (14)) and
of eq. (20), (d) eq. (20)'s relative error. One quantity per axis: a law is
a function of theta, its DF a function of A. Shaded: the design range
[0, theta_d] of Fig. nseechara (for A too: a sine of amplitude A <= theta_d
stays in it); dashed: the largest steady-state deflection the harmonic
balance reaches over the sweep range (the resonant branch), which is its
largest amplitude too.
"""

import numpy as np

from pipeline.figures import style

LABEL = "beyond:dfaccuracy"
READS = ("dfaccuracy.csv", "nfr_branches.csv")
ABOUT = "eq. (mac) against the exact law over the deflection, and eq. (df) against the exact law's DF over the amplitude, each with its relative error; the design range shaded"
CAPTION = "The approximate law of eq. (mac) against the exact law over the deflection, and its DF, eq. (df), against the exact law's numerical DF over the amplitude, with their relative errors."


def draw(params, results):
    c, b = style.read_inputs(results, "dfaccuracy.csv", "nfr_branches.csv")
    reached = b["deflection_rad"][b["method"] == "multiharmonic"]
    A_res = float(np.max(reached)) if reached.size else None  # None: no harmonic balance branch
    x = c["x_rad"]
    theta_d = float(x[c["in_design_range"] == "true"].max())
    fig = style.figure(5.6)
    # two pairs, each on its own x axis: the law over theta, its DF over A
    grid = fig.add_gridspec(5, 1, height_ratios=(1, 1, 0.12, 1, 1))
    ax_t = fig.add_subplot(grid[0])
    ax_te = fig.add_subplot(grid[1], sharex=ax_t)
    ax_n = fig.add_subplot(grid[3], sharex=ax_t)
    ax_ne = fig.add_subplot(grid[4], sharex=ax_t)
    ax_t.plot(x, c["tau_exact_Nm"], color="tab:blue", label=f"eq. {style.eq('tns')}, exact")
    ax_t.plot(x, c["tau_maclaurin_Nm"], "--", color="tab:blue", label=f"eq. {style.eq('mac')}")
    ax_t.set_ylabel("spring torque\n[N m]")
    ax_te.plot(x, 100 * c["law_rel_error"], color="tab:blue")
    ax_te.set_ylabel(f"eq. {style.eq('mac')} / eq. {style.eq('tns')} $-$ 1\n[%]")
    ax_te.set_xlabel(r"deflection $\theta$ [rad]")
    ax_n.plot(x, c["N_exact_Nm_per_rad"], color="tab:orange", label="exact law")
    ax_n.plot(x, c["N_maclaurin_Nm_per_rad"], "--", color="tab:orange", label=f"eq. {style.eq('df')}")
    ax_n.set_ylabel("DF gain $N_\\tau(A)$\n[N m/rad]")
    ax_ne.plot(x, 100 * c["df_rel_error"], color="tab:orange")
    ax_ne.set_ylabel(f"eq. {style.eq('df')} / exact DF $-$ 1\n[%]")
    ax_ne.set_xlabel(r"DF amplitude $A$ [rad]")
    ax_t.tick_params(labelbottom=False)
    ax_n.tick_params(labelbottom=False)
    for ax in (ax_t, ax_n):
        ax.legend(loc="best", handlelength=1.8)  # the curves' shape is the actuator's: where they leave room
    ax_ne.set_xlim(0.0, x[-1])
    for ax in (ax_t, ax_te, ax_n, ax_ne):
        ax.axvspan(0.0, theta_d, color="0.85", zorder=0, linewidth=0)
        if A_res is not None:
            ax.axvline(A_res, color="k", linestyle="--", linewidth=0.6)
    if A_res is not None:
        # on the side of the line with more room
        right = A_res < 0.5 * x[-1]
        for ax, what in ((ax_te, r"largest steady $\theta$"), (ax_ne, "largest steady $A$")):
            ax.annotate(
                what,
                (A_res, 0.95),
                xycoords=("data", "axes fraction"),
                ha="left" if right else "right",
                va="top",
                xytext=(2 if right else -2, 0),
                textcoords="offset points",
            )
    style.panel_labels([ax_t, ax_te, ax_n, ax_ne], x=-0.02, y=1.02)
    for ax in (ax_te, ax_ne):
        _label_design_range(ax, theta_d, A_res, x[-1])
    return {"dfaccuracy": fig}


def _label_design_range(ax, theta_d, A_res, x_max):
    """'design range' upright inside its band where it fits, else level beside it, pointing back at it.

    Level: between the band and the resonant line where the words fit there,
    else past the line, else just past the band; inside the panel. Measured
    on the laid-out figure.
    """
    fig = ax.figure
    fig.canvas.draw()
    to_px = ax.transData.transform
    band_px = to_px((theta_d, 0))[0] - to_px((0.0, 0))[0]
    if band_px > 1.6 * style.TEXT_PT * fig.dpi / 72 and (A_res is None or A_res > theta_d):
        ax.annotate(
            "design range",
            (0.5 * theta_d, 0.55),
            xycoords=("data", "axes fraction"),
            ha="center",
            va="center",
            rotation=90,
        )
        return
    gap = 0.04 * x_max
    label = ax.annotate(
        "design range",
        (0.5 * theta_d, 0.55),
        xycoords=("data", "axes fraction"),
        xytext=(theta_d + gap, 0.55),
        textcoords=("data", "axes fraction"),
        ha="left",
        va="center",
        arrowprops=dict(arrowstyle="->", linewidth=0.6, shrinkA=1, shrinkB=0),
    )
    fig.canvas.draw()
    width = (
        ax.transData.inverted().transform((label.get_window_extent().width, 0))[0]
        - ax.transData.inverted().transform((0, 0))[0]
    )
    if A_res is not None and theta_d < A_res < theta_d + 2 * gap + width and A_res + gap + width < x_max:
        label.set_position((A_res + gap, 0.55))  # no room before the resonant line: past it


if __name__ == "__main__":
    style.main(draw)
