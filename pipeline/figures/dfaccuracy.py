"""beyond:dfaccuracy: eq. (10) and its DF, eq. (20), against the exact law.

(a) The torque of eq. (8) and eq. (10) over theta, and the first-harmonic
torque N(A) A of the exact law's numerical DF and of eq. (20) over A;
(b) their relative errors. Shaded: the design range [0, theta_d] of Fig.
nseechara; dashed: the largest steady-state amplitude the multi-harmonic
balance reaches over the sweep range (the resonant branch).
"""

import numpy as np

from pipeline.figures import style

LABEL = "beyond:dfaccuracy"
READS = ("dfaccuracy.csv", "nfr_branches.csv")
ABOUT = "eq. (mac) and eq. (df) against the exact law and its DF, with relative errors; the design range shaded"
CAPTION = "The approximate law of eq. (mac) and its DF, eq. (df), against the exact law and its numerical DF, with their relative errors."


def draw(params, results):
    c, b = style.read_inputs(results, "dfaccuracy.csv", "nfr_branches.csv")
    reached = b["deflection_rad"][b["method"] == "multiharmonic"]
    A_res = float(np.max(reached)) if reached.size else None  # None: no harmonic balance branch
    x = c["x_rad"]
    theta_d = float(x[c["in_design_range"] == "true"].max())
    fig = style.figure(4.0)
    ax_t, ax_e = fig.subplots(2, 1, sharex=True)
    ax_t.plot(x, c["tau_exact_Nm"], color="tab:blue", label=rf"$\tau_{{ns}}(\theta)$, eq. {style.eq('tns')}")
    ax_t.plot(x, c["tau_maclaurin_Nm"], "--", color="tab:blue", label=rf"$\tau(\theta)$, eq. {style.eq('mac')}")
    ax_t.plot(x, c["N_exact_Nm_per_rad"] * x, color="tab:orange", label=r"$N_\tau(A)A$, exact law")
    ax_t.plot(
        x, c["N_maclaurin_Nm_per_rad"] * x, "--", color="tab:orange", label=rf"$N_\tau(A)A$, eq. {style.eq('df')}"
    )
    ax_t.set_ylabel("torque [N m]")
    ax_t.legend(loc="upper left")
    ax_e.plot(
        x,
        100 * c["law_rel_error"],
        color="tab:blue",
        label=rf"law: eq. {style.eq('mac')} / eq. {style.eq('tns')} $-$ 1, over $\theta$",
    )
    ax_e.plot(
        x, 100 * c["df_rel_error"], color="tab:orange", label=rf"DF: eq. {style.eq('df')} / exact DF $-$ 1, over $A$"
    )
    ax_e.set_ylabel("relative error [%]")
    ax_e.set_xlabel(r"deflection $\theta$ or DF amplitude $A$ [rad]")
    # the errors rise to the right: headroom above them holds the legend, clear of both curves
    errors = 100 * np.concatenate([c["law_rel_error"], c["df_rel_error"]])
    lo, hi = float(np.nanmin(errors)), float(np.nanmax(errors))
    ax_e.set_ylim(min(lo, 0.0) - 0.05 * (hi - lo), hi + 0.75 * (hi - lo))
    ax_e.set_xlim(0.0, x[-1])
    ax_e.legend(loc="upper left")
    for ax in (ax_t, ax_e):
        ax.axvspan(0.0, theta_d, color="0.85", zorder=0, linewidth=0)
        if A_res is not None:
            ax.axvline(A_res, color="k", linestyle="--", linewidth=0.6)
    # upright inside its band, which is narrower than the words
    ax_e.annotate(
        "design range",
        (0.5 * theta_d, 0.3),  # low: clear of the resonant line's label, which may stand just beside the band
        xycoords=("data", "axes fraction"),
        ha="center",
        va="center",
        rotation=90,
    )
    if A_res is not None:
        ax_e.annotate(
            "largest resonant A",
            (A_res, 0.62),
            xycoords=("data", "axes fraction"),
            ha="left",
            va="center",
            xytext=(2, 0),
            textcoords="offset points",
        )
    style.panel_labels([ax_t, ax_e], x=-0.02, y=1.02)
    return {"dfaccuracy": fig}


if __name__ == "__main__":
    style.main(draw)
