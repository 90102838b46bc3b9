"""beyond:lpvbode: the Bode family of eq. (23) over the DF amplitude A.

(a) magnitude and (b) phase of G(i omega, A) at every grid point of
results/lpv.json, coloured by A; the params amplitudes' own A (eq. (22))
drawn thick, and named on the colour bar by their torque amplitude.
"""

import json

import matplotlib
import numpy as np

from pipeline.figures import style

LABEL = "beyond:lpvbode"
READS = ("lpv_bode.csv", "lpv.json")
ABOUT = "Bode family of eq. (lpv) over A, from `results/lpv.json`; the params amplitudes named on the colour bar"
CAPTION = "Bode family of the LPV model of eq. (lpv) over the DF amplitude A (exported as state-space models in results/lpv.json)."


def draw(params, results):
    c = style.read_columns(results / "lpv_bode.csv")
    doc = json.loads((results / "lpv.json").read_text())
    own = dict(zip(doc["schedule"]["params_A_rad"], doc["schedule"]["params_amplitudes_Nm"]))
    grid = np.unique(c["A_rad"])
    cmap = matplotlib.colormaps["viridis"]
    norm = matplotlib.colors.Normalize(vmin=grid.min(), vmax=grid.max())
    fig = style.figure(4.4)
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    for a in grid:
        sel = c["A_rad"] == a
        labelled = any(np.isclose(a, x, rtol=1e-12) for x in own)
        colour = cmap(norm(a))
        # the params' amplitudes thick and on top, the schedule's grid between them thin and faint
        kw = dict(
            color=colour,
            linewidth=1.6 if labelled else 0.35,
            alpha=1.0 if labelled else 0.45,
            zorder=3 if labelled else 2,
        )
        ax_m.semilogx(c["freq_Hz"][sel], c["magnitude_dB"][sel], **kw)
        ax_p.semilogx(c["freq_Hz"][sel], c["phase_deg"][sel], **kw)
    ax_m.axhline(0.0, color="k", linewidth=0.5)
    ax_m.set_ylabel(r"$|G(i\omega, A)|$ [dB]")
    ax_m.set_ylim(-60, 20)
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    ax_p.set_yticks([0, -45, -90, -135, -180])
    ax_m.set_xlim(c["freq_Hz"].min(), c["freq_Hz"].max())
    bar = fig.colorbar(
        matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap),
        ax=[ax_m, ax_p],
        location="bottom",
        shrink=0.95,
        aspect=35,
        pad=0.02,
    )
    bar.set_label("DF amplitude A [rad]")
    # the thick lines, by their torque amplitude: the colour bar's other side
    twin = bar.ax.secondary_xaxis("top")
    ticks = sorted(own)
    twin.set_xticks(ticks, [f"{own[a]:g}" for a in ticks])
    twin.set_xlabel(r"thick lines: $\pm A_\tau$ [N m]")
    style.panel_labels([ax_m, ax_p], x=-0.02, y=1.02)
    return {"lpvbode": fig}


if __name__ == "__main__":
    style.main(draw)
