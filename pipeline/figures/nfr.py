"""beyond:nfr: the steady-state frequency response, one panel per amplitude.

Gain against frequency: the multi-harmonic balance of the exact model (the
reference), the first-harmonic balances with the exact law's DF and with
eq. (df), each solid where stable and dotted where not, their folds, the
stepped up- and down-sweeps of the time-domain model, the from-rest steady
state (Fig. fa_phs) and the paper's static-A DF model (eq. lpv, Fig. fa_dfs).

Reads results/nfr_branches.csv, nfr_pieces.csv, stepped_sweeps.csv, fa_phs.csv,
fa_dfs.csv. A branch cut into pieces (nfr_pieces.csv) is drawn piece by
piece, an end at the torque-peak deflection marked with a cross.
"""

import numpy as np

from pipeline.describing import PAPER_DF
from pipeline.figures import style

STYLES = {
    "multiharmonic": dict(color="k", linewidth=1.1, label="harmonic balance, exact model"),
    "df_exact": dict(color="tab:blue", linewidth=0.8, label="DF balance, exact law"),
    "df_maclaurin": dict(color="tab:orange", linewidth=0.8, label="DF balance, eq. (df)"),
}


def runs(stable):
    """(start, stop, is_stable) of the runs of ``stable``, sharing endpoints."""
    out, start = [], 0
    for i in range(1, stable.size + 1):
        if i == stable.size or stable[i] != stable[start]:
            out.append((start, min(i + 1, stable.size), bool(stable[start])))
            start = i
    return out


def _branch(ax, c, pieces, method):
    """One branch, piece by piece (a piece ends where the branch is cut), folds and torque-peak ends marked."""
    st = STYLES[method]
    for k, p in enumerate(pieces["piece"]):
        on = c["piece"] == p
        f, g, stable = c["freq_Hz"][on], c["gain_dB"][on], c["stable"][on] == "true"
        for a, b, ok in runs(stable):
            ax.plot(f[a:b], g[a:b], color=st["color"], linewidth=st["linewidth"], linestyle="-" if ok else ":")
        for end, i in (("from_end", 0), ("to_end", -1)):
            if pieces[end][k] == "torque_peak" and f.size:
                ax.plot(f[i], g[i], "x", color=st["color"], markersize=3, markeredgewidth=0.7)
    folds = c["fold"] != ""
    ax.plot(c["freq_Hz"][folds], c["gain_dB"][folds], "o", color=st["color"], markersize=2.5, markerfacecolor="none", markeredgewidth=0.6)


def _sorted(c, **match):
    sel = np.ones(c["freq_Hz"].size, dtype=bool)
    for k, v in match.items():
        sel &= c[k] == v
    order = np.argsort(c["freq_Hz"][sel])
    return c["freq_Hz"][sel][order], {k: v[sel][order] for k, v in c.items()}


def draw(params, results):
    exp = params.experiment
    amps = exp.torque_amplitudes_Nm
    branches = style.columns(results / "nfr_branches.csv")
    pieces = style.columns(results / "nfr_pieces.csv")
    sweeps = style.columns(results / "stepped_sweeps.csv")
    phs = style.columns(results / "fa_phs.csv")
    dfs = style.columns(results / "fa_dfs.csv")
    phs = {k: v[phs["grid_step_Hz"] == phs["grid_step_Hz"].min()] for k, v in phs.items()}
    keep = (dfs["grid_step_Hz"] == dfs["grid_step_Hz"].min()) & (dfs["stiffness"] == PAPER_DF[0]) & (dfs["inversion"] == PAPER_DF[1])
    dfs = {k: v[keep] for k, v in dfs.items()}

    # room for the highest resonance of any branch or sweep, 25 dB at least
    top = max(25.0, 5 * np.ceil((np.max(np.concatenate([branches["gain_dB"], sweeps["gain_dB"], [0.0]])) + 3) / 5))
    ncols = 2 if len(amps) > 1 else 1
    nrows = -(-len(amps) // ncols)
    fig = style.plt.figure(figsize=(style.PAGE_IN, 1.55 * nrows + 0.9), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False)).ravel()
    for ax, a in zip(axes, amps):
        f, c = _sorted(phs, amplitude_Nm=a)
        ax.plot(f, c["gain_steady_dB"], color="tab:purple", linewidth=0.6, alpha=0.7)
        f, c = _sorted(dfs, amplitude_Nm=a)
        ax.plot(f, c["gain_steady_dB"], color="0.45", linewidth=0.7, linestyle="-.")
        for method in ("df_maclaurin", "df_exact", "multiharmonic"):
            sel = (branches["method"] == method) & (branches["amplitude_Nm"] == a)
            mine = (pieces["method"] == method) & (pieces["amplitude_Nm"] == a) & (pieces["points"] > 0)
            _branch(ax, {k: v[sel] for k, v in branches.items()}, {k: v[mine] for k, v in pieces.items()}, method)
        for direction, marker, colour in (("up", "^", "tab:red"), ("down", "v", "tab:green")):
            sel = (sweeps["amplitude_Nm"] == a) & (sweeps["direction"] == direction)
            steady = sel & (sweeps["status"] == "settled")
            ax.plot(sweeps["freq_Hz"][steady], sweeps["gain_dB"][steady], marker, color=colour, markersize=2.2, markeredgewidth=0.0, alpha=0.8)
            # not a steady state (drifting, unsettled, subharmonic, past the torque peak): hollow
            ax.plot(sweeps["freq_Hz"][sel & ~steady], sweeps["gain_dB"][sel & ~steady], marker, color=colour, markersize=2.2, markerfacecolor="none", markeredgewidth=0.4, alpha=0.8)
        ax.axhline(0.0, color="k", linewidth=0.5)
        ax.set_title(f"$\\pm${a:g} N m", fontsize=7, pad=2)
        ax.set_xlim(exp.sweep_freq_min_Hz, exp.sweep_freq_max_Hz)
        ax.set_ylim(-45, top)
    for ax in axes[len(amps) :]:
        ax.set_visible(False)
    for ax in axes[-ncols:]:
        ax.set_xlabel("input frequency [Hz]")
    for ax in axes[::ncols]:
        ax.set_ylabel("gain [dB]")
    handles = [style.plt.Line2D([], [], **{k: v for k, v in STYLES[m].items()}) for m in ("multiharmonic", "df_exact", "df_maclaurin")]
    handles += [
        style.plt.Line2D([], [], color="0.3", linestyle=":", label="unstable branch"),
        style.plt.Line2D([], [], color="0.3", marker="o", linestyle="", markerfacecolor="none", markersize=3, label="fold"),
        style.plt.Line2D([], [], color="0.3", marker="x", linestyle="", markersize=3, label="torque-peak deflection reached"),
        style.plt.Line2D([], [], color="tab:red", marker="^", linestyle="", markersize=3, label="stepped sweep up"),
        style.plt.Line2D([], [], color="tab:green", marker="v", linestyle="", markersize=3, label="stepped sweep down"),
        style.plt.Line2D([], [], color="0.3", marker="^", linestyle="", markersize=3, markerfacecolor="none", label="step not settled (drifting, ...)"),
        style.plt.Line2D([], [], color="tab:purple", label="from rest, steady state (Fig. fa_phs)"),
        style.plt.Line2D([], [], color="0.45", linestyle="-.", label="paper's static-A DF (eq. lpv)"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=6)
    return {"nfr": fig}


if __name__ == "__main__":
    style.main(draw)
