"""beyond:control: the DF-scheduled torque controller against a fixed-gain one.

(a) Closed-loop gain tau_hb / tau_ref (first harmonic) against frequency on
the exact nonlinear model at the smallest and the largest amplitude, both
controllers (colour and line style), the amplitude by marker at the
simulated frequencies, joined only where the response does not jump; (b) the -3 dB bandwidth and (c) the RMS tracking
error at the tracking frequency against torque amplitude; (d) the phase and
(e) the gain margin of each loop at its frozen A (eq. (23); a loop with no
phase crossover has an infinite gain margin, not drawn and named in the
panel), dots at the amplitudes computed.
"""

import numpy as np

from pipeline.figures import style

LABEL = "beyond:control"
READS = ("controller.csv", "controller_response.csv")
ABOUT = "(a) closed-loop response of the scheduled and the fixed-gain torque controller on the exact model, (b) bandwidth, (c) tracking error, (d) phase and (e) gain margin against amplitude"
CAPTION = "A PID torque controller scheduled on the DF amplitude against a fixed-gain one (designed at one amplitude, where the two are the same controller), both in closed loop on the exact nonlinear model: first-harmonic response, -3 dB bandwidth, tracking error and the margins of the loop linearised at each amplitude (a negative gain margin is a conditionally stable loop's: its gain may only fall that far before it goes unstable; an infinite one, no phase crossover)."

BLUE, VERMILLION = "#0072B2", "#D55E00"
CONTROLLERS = {
    "scheduled": dict(color=BLUE, linestyle="-"),
    "fixed": dict(color=VERMILLION, linestyle="--"),
}
# (a)'s two amplitudes by marker; (b)-(e) mark their amplitudes with plain dots, which mean no amplitude
AMPLITUDE_MARKS = (dict(marker="o", markerfacecolor="none"), dict(marker="s"))
JUMP_DB = 6.0  # neighbouring frequencies further apart than this are not joined


def _summary(ax, c, column, scale=1.0):
    for ctrl, st in CONTROLLERS.items():
        sel = c["controller"] == ctrl
        y = c[column][sel] * scale
        ax.plot(
            c["amplitude_Nm"][sel],
            np.where(np.isfinite(y), y, np.nan),
            color=st["color"],
            linestyle=st["linestyle"],
            marker=".",
            markersize=4,
            linewidth=0.9,
        )
    lo, hi = ax.get_ylim()
    pad = 0.12 * (hi - lo if hi > lo else 1.0)
    ax.set_ylim(lo - pad, hi + pad)  # no value on the plot's edge


def draw(params, results):
    r, c = style.read_inputs(results, "controller_response.csv", "controller.csv")
    exp = params.experiment
    amps = exp.torque_amplitudes_Nm
    fig = style.figure(6.0)
    grid = fig.add_gridspec(3, 2, height_ratios=(1.5, 1, 1))
    ax_g = fig.add_subplot(grid[0, :])
    ax_b, ax_e = fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])
    ax_p, ax_m = fig.add_subplot(grid[2, 0], sharex=ax_b), fig.add_subplot(grid[2, 1], sharex=ax_e)
    shown = sorted({amps[0], amps[-1]})
    for a, mark in zip(shown, AMPLITUDE_MARKS):
        for ctrl, st in CONTROLLERS.items():
            sel = (r["amplitude_Nm"] == a) & (r["controller"] == ctrl)
            order = np.argsort(r["freq_Hz"][sel])
            f, g = r["freq_Hz"][sel][order], r["gain_dB"][sel][order]
            ax_g.plot(f, g, linestyle="", color=st["color"], markersize=3, markeredgewidth=0.7, **mark)
            breaks = np.flatnonzero(np.abs(np.diff(g)) > JUMP_DB) + 1
            for part_f, part_g in zip(np.split(f, breaks), np.split(g, breaks)):
                ax_g.plot(part_f, part_g, color=st["color"], linestyle=st["linestyle"], linewidth=0.8)
    ax_g.axhline(-3.0, color="k", linewidth=0.5)
    ax_g.annotate(
        "−3 dB", (0.0, -3.0), xycoords=("axes fraction", "data"), xytext=(2, -2), textcoords="offset points", va="top"
    )
    # a little beyond the simulated frequencies: no marker cut in half by the frame
    style.log_frequency_axis(ax_g, float(np.min(r["freq_Hz"])) / 1.06, float(np.max(r["freq_Hz"])) * 1.06)
    ax_g.set_xlabel("reference frequency [Hz]")
    ax_g.set_ylabel(r"$\tau_{hb}/\tau_{ref}$ [dB], 1st harmonic")
    handles = [
        style.plt.Line2D([], [], color=st["color"], linestyle=st["linestyle"], label=label)
        for (ctrl, st), label in zip(
            CONTROLLERS.items(), ("scheduled on A", f"fixed at ±{exp.control_fixed_design_Nm:g} N m")
        )
    ]
    handles += [
        style.plt.Line2D([], [], color="0.3", linestyle="", markersize=3, label=f"±{a:g} N m", **mark)
        for a, mark in zip(shown, AMPLITUDE_MARKS)
    ]
    # headroom above every response for the legend: the responses may fill the panel anywhere below it
    lo, hi = ax_g.get_ylim()
    ax_g.set_ylim(lo, hi + 0.4 * (hi - lo))
    ax_g.legend(handles=handles, loc="upper center", ncol=2, handlelength=1.6, columnspacing=0.8)
    _summary(ax_b, c, "bandwidth_3dB_Hz")
    ax_b.set_ylabel("-3 dB bandwidth [Hz]")
    _summary(ax_e, c, "rms_error_rel", 100.0)
    ax_e.set_ylabel(f"RMS error at {exp.control_tracking_freq_Hz:g} Hz [%]")
    _summary(ax_p, c, "phase_margin_deg")
    ax_p.set_ylabel("phase margin [deg]")
    gm = c["gain_margin_dB"]
    _summary(ax_m, c, "gain_margin_dB")
    notes = []
    if not np.all(np.isfinite(gm)):
        # where a margin is not drawn, say where (no phase crossover) and for which controller; what a negative one
        # means is the caption's
        at = {k: np.unique(c["amplitude_Nm"][~np.isfinite(gm) & (c["controller"] == k)]) for k in CONTROLLERS}
        same = all(np.array_equal(v, next(iter(at.values()))) for v in at.values())
        for name, inf_at in (("both", next(iter(at.values()))),) if same else at.items():
            if inf_at.size:
                where = (
                    ", ".join(f"{a:g}" for a in inf_at) if inf_at.size <= 2 else f"{inf_at.min():g}-{inf_at.max():g}"
                )
                notes.append(f"∞ at ±{where}\n({name})")
    if notes:
        ax_m.text(0.97, 0.97, "\n".join(notes), transform=ax_m.transAxes, ha="right", va="top")
    ax_m.set_ylabel("gain margin [dB]")
    for ax in (ax_p, ax_m):
        ax.set_xlabel(r"$A_\tau$ [N m]")
    for ax in (ax_b, ax_e):
        ax.tick_params(labelbottom=False)
    style.panel_labels([ax_g, ax_b, ax_e, ax_p, ax_m], x=-0.02, y=1.02)
    return {"control": fig}


if __name__ == "__main__":
    style.main(draw)
