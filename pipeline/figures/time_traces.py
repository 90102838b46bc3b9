"""Input and output torque against time, panels (a)-(d): Figs. phsresult, dfsresult.

Each panel is one trace case from rest to its steady state, with the part
of the run a gain definition reads shaded: the window [T, 2T] of eq. (gain)
(<stem>_eq_gain_window) or the settled steady state, its last P periods
(<stem>_steady_state); <stem> itself shades the model's headline definition
(results/table2.csv).
"""

import numpy as np
from matplotlib.patches import Patch

from pipeline.figures import style
from pipeline.figures.frequency_response import LABELS

PANELS = "abcdefgh"


def trace_figure(phys, df, gain, overlay):
    """Panels of tau_act and tau_hb; ``overlay`` adds the physical tau_hb to DF panels."""
    main = df if overlay else phys
    cases = np.unique(main["case"]).astype(int)
    fig = style.figure(1.45 * len(cases) + 0.3)
    axes = np.atleast_1d(fig.subplots(len(cases), 1))
    for ax, case, panel in zip(axes, cases, PANELS):
        c = {k: v[main["case"] == case] for k, v in main.items()}
        a, f = c["amplitude_Nm"][0], c["freq_Hz"][0]
        T = 1.0 / f
        ax.plot(c["t_s"], c["tau_act_Nm"], color="0.55", linewidth=0.8, label=r"input $\tau_{act}$")
        if overlay:
            p = {k: v[phys["case"] == case] for k, v in phys.items()}
            ax.plot(p["t_s"], p["tau_hb_Nm"], color="C0", linewidth=0.8, label=r"$\tau_{hb}$, physical")
            ax.plot(c["t_s"], c["tau_hb_Nm"], color="C3", linewidth=1.0, linestyle="--", label=r"$\tau_{hb}$, DF")
        else:
            ax.plot(c["t_s"], c["tau_hb_Nm"], color="C0", linewidth=1.0, label=r"output $\tau_{hb}$")
        end = c["t_s"][-1]
        P = max(int(c["steady_periods"][0]), 1)
        start, stop = (T, 2 * T) if gain == "eq_gain_window" else (end - P * T, end)
        ax.axvspan(start, stop, color="C2", alpha=0.15, linewidth=0)
        ax.set_xlim(0, end)
        ax.set_ylabel("torque [N m]")
        ax.set_title(f"({panel}) $\\pm${a:g} N m, {f:g} Hz", fontsize=8, loc="left")
        ax.grid(True)
    axes[-1].set_xlabel("time [s]")
    handles, labels = axes[0].get_legend_handles_labels()
    handles.append(Patch(color="C2", alpha=0.15))
    labels.append(f"gain read: {LABELS[gain]}")
    fig.legend(handles, labels, loc="outside upper center", ncol=2, fontsize=6)
    return fig


def draw_model(params, results, model):
    phys = style.columns(results / "phsresult.csv")
    df = style.columns(results / "dfsresult.csv")
    stem = "phsresult" if model == "physical" else "dfsresult"
    overlay = model == "describing_function"
    figures = {f"{stem}_{gain}": trace_figure(phys, df, gain, overlay) for gain in LABELS}
    figures[stem] = trace_figure(phys, df, style.headline_gain(results, model), overlay)
    return figures
