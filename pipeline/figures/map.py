"""beyond:map: the steady-state map of the NSEE over torque amplitude and frequency.

The (A_tau, f) plane, A_tau on a log axis from near zero to the largest
params amplitude: where the main resonance is bistable (between the
multi-harmonic balance's jump-up and jump-down fold curves, shaded, from
the cusp where its hysteresis begins), where the symmetric period-1 orbit
is unstable without a fold and an asymmetric family is stable instead
(asymmetric_ranges.csv: born at its symmetry-breaking points, a bar at
each params amplitude, lightly filled between them, which interpolates),
where a 1:nu subharmonic family exists (between its folds, a bar at each
amplitude where from-rest runs reach it, nothing between:
subharmonic_ranges.csv), the fold curves of the DF balances beside the
harmonic balance's, the guaranteed and best-case 0 dB bandwidths as curves
(bandwidth_curves.csv), and Table II, the paper's and ours, as points.
Okabe-Ito colours, told apart in grey by line style and marker.
"""

import numpy as np

from pipeline.figures import style
from pipeline.model.result_names import BRANCH_METHODS

LABEL = "beyond:map"
READS = ("fold_curves.csv", "bandwidth_curves.csv", "asymmetric_ranges.csv", "subharmonic_ranges.csv", "table2.csv")
ABOUT = "the (torque amplitude, frequency) plane: the bistable region between the harmonic balance's fold curves from their cusp, where the asymmetric orbits are stable, the subharmonic families' existence, the DF balances' fold curves, the guaranteed and best-case 0 dB bandwidths as curves, and Table II (paper and ours) as points"
CAPTION = "Steady-state map over torque amplitude and frequency: the bistable region bounded by the fold curves and their cusp, where the asymmetric orbits are stable (the symmetric one is not) and where a subharmonic exists, each computed at the params' amplitudes (bars; the asymmetric band is interpolated between them), the 0 dB bandwidth curves, and Table II. Curves that coincide are drawn over one another: the exact DF balance's folds may lie on the harmonic balance's, and where the resonance is bistable the guaranteed 0 dB curve (broad, beneath) and the best-case one run along its folds."

DODGE_RATIO = 1.07  # Table II's two models drawn this factor either side of their amplitude (log axis)
X_FROM = 3e-3  # of the largest amplitude: the left end of the axis, below the 0 dB crossing's onset
BLUE, GREEN, VERMILLION, SKY, PURPLE, ORANGE, YELLOW = (
    "#0072B2",
    "#009E73",
    "#D55E00",
    "#56B4E9",
    "#CC79A7",
    "#E69F00",
    "#F0E442",
)
# by nu, in increasing order (a 1:2, 1:3 and 1:4 family at most in one plot)
SUBHARMONIC_COLOURS = (
    PURPLE,
    ORANGE,
    YELLOW,
)
FOLDS = {
    "multiharmonic": dict(color="k", linewidth=1.1, linestyle="-", label="folds, harmonic bal."),
    "df_exact": dict(color=BLUE, linewidth=0.8, linestyle=(0, (4, 2)), label="folds, DF bal., exact"),
    "df_maclaurin": dict(
        color=VERMILLION,
        linewidth=0.8,
        linestyle=(0, (1.5, 1.5, 4, 1.5)),
        label=f"folds, DF bal., eq. {style.eq('df')}",
    ),
}


def _fold_branch(folds, method, kind):
    """(A_tau, f) of one kind of fold of a balance, in order of A_tau, with its cusp."""
    on = (folds["method"] == method) & np.isin(folds["kind"], (kind, "cusp"))
    a, f = folds["amplitude_Nm"][on], folds["freq_Hz"][on]
    order = np.argsort(a, kind="stable")
    return a[order], f[order]


def draw(params, results):
    folds, curves, asym, sub, t2 = style.read_inputs(results, *READS)
    A_max = float(np.max(params.experiment.torque_amplitudes_Nm))
    fig = style.figure(3.6)
    ax = fig.subplots()
    # bistable: between the harmonic balance's jump-up and jump-down folds
    up_a, up_f = _fold_branch(folds, "multiharmonic", "jump_up")
    down_a, down_f = _fold_branch(folds, "multiharmonic", "jump_down")
    if up_a.size > 1 and down_a.size > 1:
        lo, hi = max(up_a.min(), down_a.min()), min(up_a.max(), down_a.max())
        grid = np.geomspace(lo, hi, 200)
        ax.fill_between(
            grid,
            np.interp(grid, up_a, up_f),
            np.interp(grid, down_a, down_f),
            color="0.85",
            linewidth=0,
            label="bistable",
        )
    # where an asymmetric family is stable (born at the symmetric orbit's symmetry-breaking points), joined between amplitudes
    on = (asym["status"] == "found") & np.isfinite(asym["stable_from_Hz"])
    a, lo, hi = asym["amplitude_Nm"][on], asym["stable_from_Hz"][on], asym["stable_to_Hz"][on]
    if a.size:
        ax.vlines(a, lo, hi, color=SKY, linewidth=1.2, label="asymmetric stable")
        if a.size > 1 and np.unique(a).size == a.size:  # one family per amplitude: interpolated between them, lightly
            ax.fill_between(a, lo, hi, color=SKY, alpha=0.25, linewidth=0, label="  (interpolated)")
    # where a subharmonic family exists (between its folds), at the amplitudes it was continued at
    for k, nu in enumerate(sorted(set(sub["nu"][sub["status"] == "found"].astype(int)))):
        on = (sub["nu"] == nu) & (sub["status"] == "found")
        a, lo, hi = sub["amplitude_Nm"][on], sub["from_Hz"][on], sub["to_Hz"][on]
        colour = SUBHARMONIC_COLOURS[k % len(SUBHARMONIC_COLOURS)]
        # a bar at each amplitude it was continued at (further nu a thinner bar), nothing drawn between them:
        # a family found at few amplitudes says nothing of the amplitudes between
        ax.vlines(a, lo, hi, color=colour, linewidth=2.5 - 0.7 * k, label=f"1:{nu} subharmonic exists")
    for method in ("df_maclaurin", "df_exact", "multiharmonic"):
        st = FOLDS[method]
        for k, kind in enumerate(("jump_up", "jump_down")):
            a, f = _fold_branch(folds, method, kind)
            ax.plot(
                a,
                f,
                color=st["color"],
                linewidth=st["linewidth"],
                linestyle=st["linestyle"],
                label=st["label"] if k == 0 else None,
            )
        cusp = (folds["method"] == method) & (folds["kind"] == "cusp")
        ax.plot(
            folds["amplitude_Nm"][cusp],
            folds["freq_Hz"][cusp],
            "*",  # a star: a ring is Table II's
            color=st["color"],
            markersize=5.5,
            markerfacecolor="white",
            markeredgewidth=0.8,
            zorder=4,
        )
    if np.any(folds["kind"] == "cusp"):
        ax.plot([], [], "*", color="k", markersize=5.5, markerfacecolor="white", label="cusp")
    # the bandwidth curves of the harmonic balance (the reference)
    hb = curves["method"] == BRANCH_METHODS[-1]
    a = curves["amplitude_Nm"][hb]
    # broad and beneath: the jump-up fold it follows at large amplitudes stays visible on top of it
    ax.plot(a, curves["guaranteed_Hz"][hb], color=GREEN, linewidth=2.6, alpha=0.7, zorder=1.5, label="guaranteed 0 dB")
    ax.plot(a, curves["best_case_Hz"][hb], color=GREEN, linewidth=0.9, linestyle=(0, (3, 1.5)), label="best-case 0 dB")
    # Table II's marks as in zcf.png and design.png: circle physical, square DF; hollow ours, filled the paper's
    for model, marker, colour, name in (
        ("physical", "o", "k", "phys."),
        ("describing_function", "s", VERMILLION, "DF"),
    ):
        sel = t2["model"] == model
        # the two models' marks side by side about their amplitude: where their values coincide, both show
        dodge = {"physical": 1 / DODGE_RATIO, "describing_function": DODGE_RATIO}[model]
        ax.plot(
            t2["amplitude_Nm"][sel] * dodge,
            t2["reproduced_Hz"][sel],
            marker,
            color=colour,
            markersize=3.4,
            markerfacecolor="white",
            markeredgewidth=0.8,
            zorder=4,
            label=f"Table II {name}, ours",
        )
        if np.isfinite(t2["paper_Hz"][sel]).any():
            ax.plot(
                t2["amplitude_Nm"][sel] * dodge,
                t2["paper_Hz"][sel],
                marker,
                color=colour,
                markersize=3.4,
                zorder=4,
                label=f"Table II {name}, paper",
            )
    # a log axis with plain-number ticks, room for the last (dodged) markers
    style.log_frequency_axis(ax, A_max * X_FROM, A_max * DODGE_RATIO * 1.08)
    ax.set_ylim(0.0, None)
    ax.set_xlabel(r"torque amplitude $A_\tau$ [N m]")
    ax.set_ylabel("frequency [Hz]")
    fig.legend(loc="outside lower center", ncol=2, handlelength=1.6, columnspacing=0.4)
    return {"map": fig}


if __name__ == "__main__":
    style.main(draw)
