"""beyond:lpvbode: the Bode family of eq. (23) over the DF amplitude A.

(a) magnitude and (b) phase of G(i omega, A) at every grid point of
results/lpv.json, thin and grey; the params amplitudes' own A (eq. (22))
drawn thick, each in its own colour, evenly spaced along viridis by rank
(the amplitudes crowd at large A, where colours spaced by A would be
alike), and named in the legend by torque amplitude and A.
"""

import json

import numpy as np

from pipeline.figures import style

LABEL = "beyond:lpvbode"
READS = ("lpv_bode.csv", "lpv.json")
ABOUT = "Bode family of eq. (lpv) over A, from `results/lpv.json`, the schedule's grid thin; the params amplitudes thick, named in the legend"
CAPTION = "Bode family of the LPV model of eq. (lpv) over the DF amplitude A (exported as state-space models in results/lpv.json): the schedule's grid thin, the params amplitudes' A thick."
GRID_GREY = "0.72"


def draw(params, results):
    c = style.read_columns(results / "lpv_bode.csv")
    doc = json.loads((results / "lpv.json").read_text())
    own = dict(zip(doc["schedule"]["params_A_rad"], doc["schedule"]["params_amplitudes_Nm"]))
    grid = np.unique(c["A_rad"])
    fig = style.figure(4.4)
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    for a in grid:
        if any(np.isclose(a, x, rtol=1e-12) for x in own):
            continue
        sel = c["A_rad"] == a
        for ax, column in ((ax_m, "magnitude_dB"), (ax_p, "phase_deg")):
            ax.semilogx(c["freq_Hz"][sel], c[column][sel], color=GRID_GREY, linewidth=0.35, zorder=2)
    handles = [style.plt.Line2D([], [], color=GRID_GREY, linewidth=0.6, label="schedule grid")]
    ticks = sorted(own)
    for a, colour in zip(ticks, style.amplitude_colours(len(ticks))):
        sel = np.isclose(c["A_rad"], a, rtol=1e-12)
        for ax, column in ((ax_m, "magnitude_dB"), (ax_p, "phase_deg")):
            ax.semilogx(c["freq_Hz"][sel], c[column][sel], color=colour, linewidth=1.1, zorder=3)
        handles.append(style.plt.Line2D([], [], color=colour, linewidth=1.1, label=f"±{own[a]:g} ({a:.3f})"))
    ax_m.axhline(0.0, color="k", linewidth=0.5)
    ax_m.set_ylabel(r"$|G(i\omega, A)|$ [dB]")
    ax_m.set_ylim(-60, 20)
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    ax_p.set_yticks([0, -45, -90, -135, -180])
    ax_m.set_xlim(c["freq_Hz"].min(), c["freq_Hz"].max())
    for ncol in (3, 2, 1):  # as many columns as the figure's width holds
        legend = fig.legend(
            handles=handles,
            loc="outside lower center",
            ncol=ncol,
            title=r"$\pm A_\tau$ [N m] ($A$ [rad])",
            title_fontsize=style.TEXT_PT,
            handlelength=1.4,
            columnspacing=0.8,
        )
        fig.canvas.draw()
        if legend.get_window_extent().width <= fig.bbox.width or ncol == 1:
            break
        legend.remove()
    style.panel_labels([ax_m, ax_p], x=-0.02, y=1.02)
    return {"lpvbode": fig}


if __name__ == "__main__":
    style.main(draw)
