"""beyond:nfr: the steady-state frequency response, one panel per amplitude.

Gain against frequency: the harmonic balance of the exact model (the
reference), the first-harmonic balances with the exact law's DF (dashed,
over it) and with eq. (20), each solid where stable and dotted where not,
their folds, where a branch reaches the torque peak, the stepped up- and
down-sweeps of the time-domain model (hollow where a step did not settle),
the from-rest steady state (Fig. 7's steady-state variant) and the paper's
static-A DF model (eq. (23), Fig. 9's). At 0 dB, the guaranteed and
best-case bandwidth of results/bandwidth.csv.
Every gain here is a steady state; two definitions share each panel, and
the legend's columns are the two: lines are the first-harmonic gain (the
balances, eq. (23)), markers and the from-rest line the RMS ratio of the
time-domain model; the harmonic balance's bandwidths, first-harmonic
readings, close column two under their own heading. The paper's Table II, read through the [T, 2T]
window from rest, is a third definition and is compared in design.png and
zcf.png, not here. The gain axis stops at -45 dB: the swept points below
-43 dB (the roll-off's tail) are not drawn. Colours are the Okabe-Ito
colour-blind-safe set, told apart in grey by line style and marker shape too.
"""

import numpy as np

from pipeline.figures import style
from pipeline.model.result_names import PAPER_DF

LABEL = "beyond:nfr"
READS = (
    "nfr_branches.csv",
    "nfr_pieces.csv",
    "bandwidth.csv",
    "stepped_sweeps.csv",
    "fa_phs.csv",
    "fa_dfs.csv",
)
ABOUT = "one panel per amplitude, steady-state gain against frequency: first-harmonic gain (lines) of the harmonic balance and both DF balances (solid stable, dotted unstable, circles at folds, crosses where a branch reaches the torque-peak deflection and is cut) and the paper's static-A DF; RMS ratio (markers) of the stepped sweeps (hollow where not settled) and the from-rest steady state; at 0 dB the guaranteed and best-case bandwidths"
CAPTION = "Steady-state frequency response: harmonic balance of the exact model and the DF balances with their stable and unstable branches and folds, stepped up/down sweeps, the from-rest steady state and the paper's static-A DF. Two gains share the axis: the lines are first-harmonic gains, the time-domain runs' markers and the from-rest line RMS ratios. Where the exact law's DF balance and the harmonic balance coincide, its dashed line and folds lie on theirs."

# Okabe & Ito's colour-blind-safe palette
BLUE, ORANGE, SKY, VERMILLION, PURPLE, GREY = (
    "#0072B2",
    "#E69F00",
    "#56B4E9",
    "#D55E00",
    "#CC79A7",
    "0.45",
)
STYLES = {
    "multiharmonic": dict(color="k", linewidth=1.3, dashes=None, label="harmonic balance"),
    "df_exact": dict(color=BLUE, linewidth=0.9, dashes=(4, 2), label="DF balance, exact law"),
    "df_maclaurin": dict(
        color=VERMILLION, linewidth=0.9, dashes=(1.5, 1.5, 4, 1.5), label=f"DF balance, eq. {style.eq('df')}"
    ),
}
# the exact-law DF over the harmonic balance it nearly equals
DRAW_ORDER = (
    "df_maclaurin",
    "multiharmonic",
    "df_exact",
)
SWEEPS = {"up": ("^", ORANGE, "sweep up"), "down": ("v", SKY, "sweep down")}


def runs(stable):
    """(start, stop, is_stable) of the runs of ``stable``, sharing endpoints."""
    out, start = [], 0
    for i in range(1, stable.size + 1):
        if i == stable.size or stable[i] != stable[start]:
            out.append((start, min(i + 1, stable.size), bool(stable[start])))
            start = i
    return out


def _branch(ax, c, pieces, method, marks):
    """One branch, piece by piece (a piece ends where the branch is cut), folds and torque-peak ends marked.

    ``marks`` collects the kinds of mark drawn (for the legend).
    """
    st = STYLES[method]
    for k, p in enumerate(pieces["piece"]):
        on = c["piece"] == p
        f, g, stable = c["freq_Hz"][on], c["gain_dB"][on], c["stable"][on] == "true"
        for a, b, ok in runs(stable):
            kw = dict(color=st["color"], linewidth=st["linewidth"], zorder=3)  # over the swept markers
            line = ax.plot(f[a:b], g[a:b], linestyle="-" if ok else ":", **kw)[0]
            if not ok:
                marks.add("unstable")
            if ok and st["dashes"]:
                line.set_dashes(st["dashes"])
        for end, i in (("from_end", 0), ("to_end", -1)):
            if pieces[end][k] == "torque_peak" and f.size:
                ax.plot(f[i], g[i], "x", color=st["color"], markersize=3.5, markeredgewidth=0.8, zorder=4)
                marks.add("torque_peak")
    folds = c["fold"] != ""
    if folds.any():
        marks.add("fold")
    ax.plot(
        c["freq_Hz"][folds],
        c["gain_dB"][folds],
        "o",
        color=st["color"],
        markersize=3.4,
        markerfacecolor="white",  # a ring, not read as a filled dot
        markeredgewidth=0.7,
        zorder=4,
    )


def _sorted(c, **match):
    sel = np.ones(c["freq_Hz"].size, dtype=bool)
    for k, v in match.items():
        sel &= c[k] == v
    order = np.argsort(c["freq_Hz"][sel])
    return c["freq_Hz"][sel][order], {k: v[sel][order] for k, v in c.items()}


def _line(**kw):
    return style.plt.Line2D([], [], **kw)


# the legend's columns are the two gain definitions, each under its heading; the bandwidths are
# read on the harmonic balance
HEADINGS = ("first-harmonic gain", "RMS ratio", "harm. bal. at 0 dB")


def _legend_handles(marks):
    """(column one, column two): the first-harmonic lines and their marks; the RMS runs, then the bandwidths.

    A kind of mark enters the legend only where ``marks`` says it is drawn.
    """
    lines = [
        _line(
            **{k: v for k, v in STYLES[m].items() if k != "dashes" and v is not None},
            **({"dashes": STYLES[m]["dashes"]} if STYLES[m]["dashes"] else {}),
        )
        for m in ("multiharmonic", "df_exact", "df_maclaurin")
    ]
    first = [
        style.heading(HEADINGS[0]),
        *lines,
        _line(color=GREY, linestyle="-.", label=f"static A, eq. {style.eq('lpv')}"),
        *([_line(color="0.3", linestyle=":", label="unstable")] if "unstable" in marks else []),
        *(
            [_line(color="0.3", marker="o", linestyle="", markerfacecolor="white", markersize=3.4, label="fold")]
            if "fold" in marks
            else []
        ),
        *(
            [_line(color="0.3", marker="x", linestyle="", markersize=3, label="torque peak")]
            if "torque_peak" in marks
            else []
        ),
    ]
    second = [
        style.heading(HEADINGS[1]),
        *(_line(color=c, marker=m, linestyle="", markersize=3, label=t) for m, c, t in SWEEPS.values()),
        *(
            [_line(color="0.3", marker="^", linestyle="", markersize=3, markerfacecolor="none", label="not settled")]
            if "not_settled" in marks
            else []
        ),
        _line(color=PURPLE, linewidth=0.6, label="from rest, settled"),
    ]
    readings = [
        _line(color="k", marker="D", linestyle="", markersize=3, markerfacecolor=face, label=text)
        for key, face, text in (("guaranteed", "k", "guaranteed"), ("best_case", "white", "best case"))
        if key in marks
    ]
    second += [style.heading(HEADINGS[2]), *readings] if readings else []
    return first, second


FLOOR_MARGIN_DB = 2.0  # a swept point this close above the floor would be drawn half-cut


def draw(params, results):
    exp = params.experiment
    amps = exp.torque_amplitudes_Nm
    branches, pieces, sweeps, bw, phs, dfs = style.read_inputs(
        results,
        "nfr_branches.csv",
        "nfr_pieces.csv",
        "stepped_sweeps.csv",
        "bandwidth.csv",
        "fa_phs.csv",
        "fa_dfs.csv",
    )
    phs = {k: v[phs["grid_step_Hz"] == phs["grid_step_Hz"].min()] for k, v in phs.items()}
    keep = (
        (dfs["grid_step_Hz"] == dfs["grid_step_Hz"].min())
        & (dfs["stiffness"] == PAPER_DF[0])
        & (dfs["inversion"] == PAPER_DF[1])
    )
    dfs = {k: v[keep] for k, v in dfs.items()}

    # room for the highest resonance of any branch or sweep, 25 dB at least
    top = max(25.0, 5 * np.ceil((np.max(np.concatenate([branches["gain_dB"], sweeps["gain_dB"], [0.0]])) + 3) / 5))
    # the resonance and its 0 dB crossing, not the roll-off's tail: swept points below the floor are
    # left out whole (none drawn half-cut by the frame), and half a marker's room is kept at the ends
    pad = 0.03 * (exp.sweep_freq_max_Hz - exp.sweep_freq_min_Hz)
    bottom = -45.0
    sweeps = {k: v[~(sweeps["gain_dB"] < bottom + FLOOR_MARGIN_DB)] for k, v in sweeps.items()}
    ncols = 2 if len(amps) > 1 else 1
    nrows = -(-len(amps) // ncols)
    fig = style.figure(1.24 * nrows + 1.55)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False)).ravel()
    marks = set()  # the kinds of mark drawn, for the legend
    for i, (ax, a) in enumerate(zip(axes, amps)):
        f, c = _sorted(phs, amplitude_Nm=a)
        # settled period-1 steady states only, as the legend says (Fig. 7's variant marks the others)
        ax.plot(f, np.where(c["status"] == "settled", c["gain_steady_dB"], np.nan), color=PURPLE, linewidth=0.6)
        f, c = _sorted(dfs, amplitude_Nm=a)
        ax.plot(f, c["gain_steady_dB"], color=GREY, linewidth=0.7, linestyle="-.")
        for method in DRAW_ORDER:
            sel = (branches["method"] == method) & (branches["amplitude_Nm"] == a)
            mine = (pieces["method"] == method) & (pieces["amplitude_Nm"] == a) & (pieces["points"] > 0)
            _branch(
                ax, {k: v[sel] for k, v in branches.items()}, {k: v[mine] for k, v in pieces.items()}, method, marks
            )
        for direction, (marker, colour, _) in SWEEPS.items():
            sel = (sweeps["amplitude_Nm"] == a) & (sweeps["direction"] == direction)
            steady = sel & (sweeps["status"] == "settled")
            ax.plot(
                sweeps["freq_Hz"][steady],
                sweeps["gain_dB"][steady],
                marker,
                color=colour,
                markersize=2.6,
                markeredgewidth=0.0,
            )
            # not a steady state (drifting, unsettled, subharmonic, past the torque peak): hollow
            if (sel & ~steady).any():
                marks.add("not_settled")
            ax.plot(
                sweeps["freq_Hz"][sel & ~steady],
                sweeps["gain_dB"][sel & ~steady],
                marker,
                color=colour,
                markersize=2.6,
                markerfacecolor="none",
                markeredgewidth=0.5,
            )
        here = (bw["amplitude_Nm"] == a) & (bw["method"] == "multiharmonic")
        for key, face in (("guaranteed", "k"), ("best_case", "white")):
            x = bw[f"{key}_Hz"][here]
            if x.size and np.isfinite(x[0]):
                marks.add(key)
                ax.plot(x[0], 0.0, "D", color="k", markerfacecolor=face, markersize=3.0, markeredgewidth=0.7, zorder=5)
        ax.axhline(0.0, color="k", linewidth=0.5)
        # above the panel: inside it, every corner holds data for some amplitude
        ax.set_title(f"({'abcdefghijklmnop'[i]}) ±{a:g} N m", loc="left", fontsize=style.TEXT_PT, pad=2)
        ax.xaxis.set_major_locator(style.plt.MaxNLocator(nbins=4, integer=True))
        ax.set_xlim(exp.sweep_freq_min_Hz - pad, exp.sweep_freq_max_Hz + pad)
        ax.set_ylim(bottom, top)
    for ax in axes[len(amps) :]:
        ax.set_visible(False)
    for ax in axes[len(amps) - ncols : len(amps)]:
        ax.set_xlabel("frequency [Hz]")
    fig.supylabel("steady-state gain [dB]: 1st harmonic or RMS", fontsize=style.LABEL_PT)
    style.column_legend(
        fig, _legend_handles(marks), HEADINGS, loc="outside lower center", handlelength=1.5, columnspacing=0.6
    )
    return {"nfr": fig}


if __name__ == "__main__":
    style.main(draw)
