"""beyond:control: the DF-scheduled torque controller against a fixed-gain one.

(a) Closed-loop gain tau_hb / tau_ref (first harmonic) against frequency on
the exact nonlinear model, per amplitude, both controllers; (b) the -3 dB
bandwidth and (c) the RMS tracking error at the tracking frequency, against
torque amplitude, with the frozen-A phase margin.

Reads results/controller_response.csv and results/controller.csv.
"""

import numpy as np

from pipeline.figures import style
from pipeline.figures.frequency_response import matplotlib_colours

LINES = {"scheduled": "-", "fixed": "--"}


def draw(params, results):
    r = style.columns(results / "controller_response.csv")
    c = style.columns(results / "controller.csv")
    amps = params.experiment.torque_amplitudes_Nm
    fig = style.figure(5.6)
    ax_g, ax_s = fig.subplots(2, 1, height_ratios=[3, 2])
    for a, colour in zip(amps, matplotlib_colours(len(amps))):
        for ctrl, ls in LINES.items():
            sel = (r["amplitude_Nm"] == a) & (r["controller"] == ctrl)
            order = np.argsort(r["freq_Hz"][sel])
            ax_g.semilogx(r["freq_Hz"][sel][order], r["gain_dB"][sel][order], ls, color=colour, linewidth=0.8)
    ax_g.axhline(-3.0, color="k", linewidth=0.5)
    ax_g.set_xlabel("reference frequency [Hz]")
    ax_g.set_ylabel(r"closed loop $\tau_{hb}/\tau_{ref}$ [dB]")
    ax_g.plot([], [], "-", color="0.3", label="scheduled on A")
    ax_g.plot([], [], "--", color="0.3", label=f"fixed, designed at $\\pm${params.experiment.control_fixed_design_Nm:g} N m")
    ax_g.legend(loc="lower left", fontsize=6)
    ax_g.set_title("exact nonlinear model; colour: amplitude (dark = small)", fontsize=7)
    for ctrl, ls in LINES.items():
        sel = c["controller"] == ctrl
        ax_s.plot(c["amplitude_Nm"][sel], c["bandwidth_3dB_Hz"][sel], ls, marker="o", markersize=3, color="tab:blue")
    ax_s.set_xlabel(r"torque amplitude $A_\tau$ [N m]")
    ax_s.set_ylabel("-3 dB bandwidth [Hz]", color="tab:blue")
    ax_e = ax_s.twinx()
    for ctrl, ls in LINES.items():
        sel = c["controller"] == ctrl
        ax_e.plot(c["amplitude_Nm"][sel], 100 * c["rms_error_rel"][sel], ls, marker="s", markersize=3, color="tab:red")
    ax_e.set_ylabel(f"RMS error at {params.experiment.control_tracking_freq_Hz:g} Hz [%]", color="tab:red")
    ax_e.grid(False)
    return {"control": fig}


if __name__ == "__main__":
    style.main(draw)
