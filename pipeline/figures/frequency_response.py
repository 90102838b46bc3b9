"""Figs. fa_phs and fa_dfs: gain against frequency, one curve per amplitude.

Fig. fa_phs draws the physical model, Fig. fa_dfs the paper's DF model.

Each figure is drawn once per gain definition (<stem>_eq_gain_window,
<stem>_steady_state); <stem> itself is the headline, the paper's stated
definition (eq. (21) over [T, 2T] from rest), the same for both models
(results/table2.csv). Both models share their axes: a log frequency axis,
which spreads the low frequencies where the curves crowd, and one gain
range. Each curve's 0 dB crossing is ticked in its colour where the curve
crosses (interpolated on its grid; Table II reads the grid frequency after it);
in the steady-state figures a curve is dotted over each stretch of cases
that are not a settled period-1 steady state (drifting, unsettled,
subharmonic), marked once at the stretch's middle, and the stretches
marked below the gain axis counted in the legend.
"""

import numpy as np

from pipeline.figures import style
from pipeline.model.result_names import GAIN_COLUMNS, PAPER_DF

# the gain both definitions read is an RMS ratio; where over the run they read it
LABELS = {
    "eq_gain_window": f"RMS, eq. {style.eq('gain')}, [T, 2T] from rest",
    "steady_state": "RMS over the steady state",
}
FLOOR_DB = -60.0  # the gain axis' lower end
# How the cases that are not at a settled period-1 steady state are marked.
MARKS = {
    "drifting": ("o", "drifting offset"),
    "unsettled": ("+", "not settled"),
    "subharmonic": ("^", "subharmonic (repeats after 2-4 periods)"),
    "beyond_torque_peak": ("x", "past the torque peak"),  # nfr.png's cross
}
MODELS = {"physical": ("fa_phs", "fa_phs.csv"), "describing_function": ("fa_dfs", "fa_dfs.csv")}

# Both figures read both sweeps: they share their axes.
READS = ("fa_phs.csv", "fa_dfs.csv", "table2.csv", "table2_interpretations.csv")
BY_GAIN_DEFINITION = True
FIGURES = {
    "fa_phs": {
        "label": "fig:fa_phs",
        "about": "the physical model's gain against frequency per amplitude and gain definition, on one log axis and gain range for both models; 0 dB crossings interpolated on the curve (Table II reads the grid point after) and unsettled cases marked",
    },
    "fa_dfs": {
        "label": "fig:fa_dfs",
        "about": "the paper's DF model's gain against frequency, as `fa_phs` and on its axes",
    },
}


def _model_columns(results, model):
    c = style.read_columns(results / MODELS[model][1])
    if model == "describing_function":
        keep = (c["stiffness"] == PAPER_DF[0]) & (c["inversion"] == PAPER_DF[1])
        c = {k: v[keep] for k, v in c.items()}
    fine = c["grid_step_Hz"] == np.min(c["grid_step_Hz"])
    return {k: v[fine] for k, v in c.items()}


def gain_limits(results):
    """One gain range for both models and both definitions [dB]."""
    top = max(float(np.max(_model_columns(results, m)[GAIN_COLUMNS[g]])) for m in MODELS for g in GAIN_COLUMNS)
    return FLOOR_DB, 5 * np.ceil((top + 3) / 5)


def crossings(results, model, gain, grid):
    """{amplitude: crossing [Hz]} where the curve on ``grid`` [Hz] crosses 0 dB under ``gain`` (table2_interpretations.csv)."""
    it = style.read_columns(results / "table2_interpretations.csv")
    sel = (
        (it["model"] == model)
        & (it["gain_definition"] == gain)
        & (it["grid_step_Hz"] == grid)
        & (it["crossing_rule"] == "interpolated")
    )
    if model == "describing_function":
        sel &= (it["stiffness"] == PAPER_DF[0]) & (it["inversion"] == PAPER_DF[1])
    return {float(a): float(f) for a, f in zip(it["amplitude_Nm"][sel], it["reproduced_Hz"][sel]) if np.isfinite(f)}


def stretches(status):
    """(start, stop, status) of each run of equal ``status``, stop exclusive."""
    if not status.size:
        return []
    edges = np.flatnonzero(status[1:] != status[:-1]) + 1
    bounds = np.concatenate([[0], edges, [status.size]])
    return [(int(a), int(b), str(status[a])) for a, b in zip(bounds[:-1], bounds[1:])]


def _steady_curve(ax, f, g, status, colour, label, floor, shown):
    """A curve solid where settled at period 1 and dotted over each other stretch, marked once at its middle.

    ``shown`` counts, per status, the stretches whose mark lies below ``floor`` and is not drawn.
    """
    settled = status == "settled"
    ax.plot(f, np.where(settled, g, np.nan), color=colour, label=label)
    for a, b, key in stretches(status):
        if key == "settled":
            continue
        # dotted from the settled point before to the one after: a jump into the stretch reads as part of it
        span = slice(max(a - 1, 0), min(b + 1, f.size))
        ax.plot(f[span], g[span], color=colour, linestyle=(0, (1, 1.2)), linewidth=1.0)
        mid = (a + b - 1) // 2
        shown.setdefault(key, 0)
        if g[mid] < floor:
            shown[key] += 1
            continue
        marker = MARKS[key][0]
        # drawn whole over the frame at the range's end, not cut by it
        ax.plot(
            f[mid],
            g[mid],
            marker,
            color=colour,
            markersize=3.0,
            markerfacecolor="none",
            markeredgewidth=0.7,
            clip_on=False,
            zorder=3,
        )


def gain_figure(c, amplitudes, gain, limits, cross):
    """One gain plot from the sweep columns ``c`` (finest grid)."""
    fig = style.figure(3.2)
    ax = fig.subplots()
    lo, hi = limits
    shown = {}  # status: how many of its stretches are marked below the gain axis
    for a, colour in zip(amplitudes, style.amplitude_colours(len(amplitudes))):
        sel = c["amplitude_Nm"] == a
        order = np.argsort(c["freq_Hz"][sel])
        f, g = c["freq_Hz"][sel][order], c[GAIN_COLUMNS[gain]][sel][order]
        if gain != "steady_state":
            ax.plot(f, g, color=colour, label=f"±{a:g}")
        else:
            _steady_curve(ax, f, g, c["status"][sel][order], colour, f"±{a:g}", lo, shown)
        if a in cross:
            # a thin tick in the curve's colour, outlined: neighbours stay apart, each names its curve, and it
            # shows on a curve falling through 0 dB upright; drawn whole at the range's end
            ax.plot(cross[a], 0.0, "|", color="k", markersize=8, markeredgewidth=1.8, zorder=4, clip_on=False)
            ax.plot(cross[a], 0.0, "|", color=colour, markersize=7, markeredgewidth=0.8, zorder=5, clip_on=False)
    ax.axhline(0.0, color="k", linewidth=0.6)
    style.log_frequency_axis(ax, np.min(c["freq_Hz"]), np.max(c["freq_Hz"]))
    ax.set_xlabel("input frequency [Hz]")
    ax.set_ylabel(r"gain $\tau_{hb}/\tau_{act}$ [dB]" + f"\n{LABELS[gain]}")
    ax.set_ylim(lo, hi)
    ax.legend(
        loc="lower left",
        ncol=2,
        title=r"$\pm A_\tau$ [N m]",
        title_fontsize=style.TEXT_PT,
        columnspacing=0.8,
        handlelength=1.2,
        borderaxespad=0.3,
    )
    handles = [style.plt.Line2D([], [], color="0.3", marker="|", linestyle="", markersize=8, markeredgewidth=1.1)]
    labels = ["0 dB crossing, interpolated, in its curve's colour\n(Table II reads the grid point after it)"]
    if shown:
        handles.append(style.plt.Line2D([], [], color="0.3", linestyle=(0, (1, 1.2)), linewidth=1.0))
        labels.append("not a settled period-1 steady state;\none mark per stretch, at its middle:")
    for key in sorted(shown):
        marker, text = MARKS[key]
        handles.append(
            style.plt.Line2D([], [], color="0.3", marker=marker, linestyle="", markersize=3, markerfacecolor="none")
        )
        n = shown[key]
        labels.append(text + (f"; {n} stretch{'es' if n > 1 else ''} below {lo:g} dB, not drawn" if n else ""))
    fig.legend(handles, labels, loc="outside lower center", ncol=1, handlelength=1.2)
    return fig


def draw_model(params, results, model):
    c = _model_columns(results, model)
    amps = params.experiment.torque_amplitudes_Nm
    limits = gain_limits(results)
    stem = MODELS[model][0]
    return style.by_gain_definition(
        results,
        model,
        stem,
        lambda gain: gain_figure(c, amps, gain, limits, crossings(results, model, gain, float(c["grid_step_Hz"][0]))),
    )


def draw(params, results):
    return {**draw_model(params, results, "physical"), **draw_model(params, results, "describing_function")}


if __name__ == "__main__":
    style.main(draw)
