"""Figs. phsresult and dfsresult: input and output torque against time, panels (a)-(d).

Fig. phsresult draws the physical model, Fig. dfsresult the DF model over it.

Each panel is one trace case: on the left its first START_PERIODS input
periods from rest, on the right its steady state (the last P periods, time
in input periods), where the shape within a period can be seen, on the
same torque axis; each trace's own last periods, titled with the time they
begin (the DF trace's too where it ends sooner). The part of the run a gain definition reads is shaded:
the window [T, 2T] of eq. (21) (<stem>_eq_gain_window, on the left) or the
settled steady state (<stem>_steady_state, on the right); <stem> itself
shades the headline definition (results/table2.csv).
"""

import numpy as np
from matplotlib.patches import Patch

from pipeline.figures import style

PANELS = "abcdefgh"
START_PERIODS = 4
SHADE = dict(color="0.6", alpha=0.25, linewidth=0)

READS = ("phsresult.csv", "dfsresult.csv", "table2.csv")  # both figures: Fig. dfsresult overlays the physical model
BY_GAIN_DEFINITION = True
FIGURES = {
    "phsresult": {
        "label": "fig:phsresult",
        "about": "the physical model's trace cases, panels (a)-(d): four periods from rest beside the steady period; the bare stem shades the paper's stated gain definition",
    },
    "dfsresult": {
        "label": "fig:dfsresult",
        "about": "the DF model's trace cases over the physical model's, panels and gain definitions as in `phsresult`",
    },
}
SHORT = {"eq_gain_window": f"RMS, eq. {style.eq('gain')}, [T, 2T]", "steady_state": "RMS, steady state"}


def trace_figure(phys, df, gain, overlay):
    """Panels of tau_act and tau_hb; ``overlay`` adds the physical tau_hb to DF panels."""
    main = df if overlay else phys
    cases = np.unique(main["case"]).astype(int)
    fig = style.figure(1.25 * len(cases) + 0.45)
    grid = fig.add_gridspec(len(cases), 2, width_ratios=(2.6, 1.0))
    rows = []
    for row, case in enumerate(cases):
        left = fig.add_subplot(grid[row, 0])
        right = fig.add_subplot(grid[row, 1], sharey=left)
        rows.append((left, right))
        c = {k: v[main["case"] == case] for k, v in main.items()}
        p = {k: v[phys["case"] == case] for k, v in phys.items()}
        a, f = c["amplitude_Nm"][0], c["freq_Hz"][0]
        T = 1.0 / f
        P = max(int(c["steady_periods"][0]), 1)
        series = [(c, "tau_act_Nm", dict(color="0.55", linewidth=0.8))]
        if overlay:
            series += [
                (p, "tau_hb_Nm", dict(color="C0", linewidth=0.8)),
                (c, "tau_hb_Nm", dict(color="C3", linewidth=1.0, linestyle="--")),
            ]
        else:
            series += [(c, "tau_hb_Nm", dict(color="C0", linewidth=1.0))]
        for d, key, kw in series:
            start = d["t_s"] <= START_PERIODS * T
            left.plot(d["t_s"][start], d[key][start], **kw)
            last = d["t_s"] >= d["t_s"][-1] - P * T - 1e-12
            right.plot((d["t_s"][last] - (d["t_s"][-1] - P * T)) / T, d[key][last], **kw)
        if gain == "eq_gain_window":
            left.axvspan(T, 2 * T, **SHADE)
        else:
            right.axvspan(0, P, **SHADE)
        left.set_xlim(0, START_PERIODS * T)
        right.set_xlim(0, P)
        right.set_xticks(np.arange(P + 1))
        right.tick_params(labelleft=False)
        left.set_ylabel("torque [N m]")
        left.text(0.0, 1.02, f"({PANELS[row]}) ±{a:g} N m, {f:g} Hz", transform=left.transAxes, ha="left", va="bottom")
        # each trace's own last periods, from the time each begins (the DF run may end sooner)
        since = p["t_s"][-1] - P * T  # the physical trace is drawn over the same P periods
        text = f"steady, from {since:.2f} s"
        if overlay and abs(c["t_s"][-1] - P * T - since) > 5e-3:
            text = f"from {since:.2f} s, DF {c['t_s'][-1] - P * T:.2f} s"
        note = right.text(1.0, 1.02, text, transform=right.transAxes, ha="right", va="bottom")
        # wider than its narrow panel: it reaches over the gap above the left panel's end (the layout check
        # sees it clear of the left title) instead of widening the gap between the columns
        note.set_in_layout(False)
    rows[-1][0].set_xlabel("time from rest [s]")
    rows[-1][1].set_xlabel("input periods")
    handles = [style.plt.Line2D([], [], color="0.55", linewidth=0.8)]
    labels = [r"input $\tau_{act}$"]
    if overlay:
        handles += [
            style.plt.Line2D([], [], color="C0", linewidth=0.8),
            style.plt.Line2D([], [], color="C3", linewidth=1.0, linestyle="--"),
        ]
        labels += [r"$\tau_{hb}$, physical", r"$\tau_{hb}$, DF, eq. " + style.eq("lpv")]
    else:
        handles.append(style.plt.Line2D([], [], color="C0", linewidth=1.0))
        labels.append(r"output $\tau_{hb}$")
    handles.append(Patch(**SHADE))
    labels.append(f"gain read: {SHORT[gain]}")
    fig.legend(handles, labels, loc="outside upper center", ncol=2, handlelength=1.6, columnspacing=1.0)
    return fig


def draw_model(params, results, model):
    phys = style.read_columns(results / "phsresult.csv")
    df = style.read_columns(results / "dfsresult.csv")
    stem = "phsresult" if model == "physical" else "dfsresult"
    overlay = model == "describing_function"
    return style.by_gain_definition(results, model, stem, lambda gain: trace_figure(phys, df, gain, overlay))


def draw(params, results):
    return {**draw_model(params, results, "physical"), **draw_model(params, results, "describing_function")}


if __name__ == "__main__":
    style.main(draw)
