"""Gain against frequency, one curve per amplitude: Figs. fa_phs and fa_dfs.

Each figure is drawn once per gain definition (<stem>_eq_gain_window,
<stem>_steady_state); <stem> itself is the headline, the definition that
results/table2.csv found closest to the paper for the model.
"""

import numpy as np

from pipeline.describing import PAPER_DF
from pipeline.figures import style

LABELS = {"eq_gain_window": "eq. (gain) over [T, 2T] from rest", "steady_state": "steady state"}
COLUMN = {"eq_gain_window": "gain_eq_dB", "steady_state": "gain_steady_dB"}


def gain_figure(c, amplitudes, gain, title):
    """One gain plot from the sweep columns ``c`` on their finest grid."""
    fig = style.figure(3.3)
    ax = fig.subplots()
    fine = c["grid_step_Hz"] == np.min(c["grid_step_Hz"])
    colours = matplotlib_colours(len(amplitudes))
    for a, colour in zip(amplitudes, colours):
        sel = fine & (c["amplitude_Nm"] == a)
        order = np.argsort(c["freq_Hz"][sel])
        f, g = c["freq_Hz"][sel][order], c[COLUMN[gain]][sel][order]
        ax.plot(f, g, color=colour, label=f"$\\pm${a:g} N m")
        if gain == "steady_state":
            unsettled = c["settled"][sel][order] != "true"
            ax.plot(f[unsettled], g[unsettled], "x", color=colour, markersize=2.5, markeredgewidth=0.6)
    if gain == "steady_state" and np.any(c["settled"] != "true"):
        ax.plot([], [], "x", color="0.3", markersize=3, label="not settled (last period)")
    ax.axhline(0.0, color="k", linewidth=0.6)
    ax.set_xlabel("input frequency [Hz]")
    ax.set_ylabel(r"gain $\tau_{hb}/\tau_{act}$ [dB]")
    ax.set_title(f"{title}: {LABELS[gain]}", fontsize=8)
    ax.set_xlim(np.min(c["freq_Hz"]), np.max(c["freq_Hz"]))
    ax.set_ylim(max(ax.get_ylim()[0], -60), ax.get_ylim()[1])
    fig.legend(loc="outside lower center", ncol=3, fontsize=6)
    return fig


def matplotlib_colours(n):
    import matplotlib

    return [matplotlib.colormaps["viridis"](x) for x in np.linspace(0.0, 0.9, n)]


def draw_model(params, results, model):
    stem, csv_name, title = {"physical": ("fa_phs", "fa_phs.csv", "physical model"), "describing_function": ("fa_dfs", "fa_dfs.csv", "DF model")}[model]
    c = style.columns(results / csv_name)
    if model == "describing_function":
        keep = (c["stiffness"] == PAPER_DF[0]) & (c["inversion"] == PAPER_DF[1])
        c = {k: v[keep] for k, v in c.items()}
    amps = params.experiment.torque_amplitudes_Nm
    figures = {f"{stem}_{gain}": gain_figure(c, amps, gain, title) for gain in LABELS}
    figures[stem] = gain_figure(c, amps, style.headline_gain(results, model), title)
    return figures
