"""beyond:datasheet: the actuator on one page, printed at the page's width.

(a) The NSEE's torque and (b) its stiffness against deflection over the
design range (eqs. (tns), (kns); results/nseechara.csv). (c) The exact
model's guaranteed and best-case steady-state 0 dB bandwidth against the
torque amplitude, the hysteresis band between them shaded (results/
datasheet.csv). (d) The largest steady peak output torque the actuator
delivers open loop at each frequency within the drive's limits (or up to
the experiment's largest input without a [motor] table): guaranteed and
best case, the band between them where a coexisting state decides
("hysteresis"; white rings, "unstable above": the symmetric orbit loses
stability above that output, where the asymmetric or subharmonic
families, not followed here, decide), a jump between neighbouring
frequencies not joined, beside
the linear spring of eq. (kdes) under the same limits ("linear") (results/
deliverable_torque.csv). (e) The spring's largest stored energy and (f) the
drive's peak mechanical power over the cycle at the guaranteed bandwidth;
open markers where that is beyond the drive's limits; the torque and speed
it takes are in results/datasheet.md.
"""

import numpy as np

from pipeline.figures import style

LABEL = "beyond:datasheet"
READS = ("nseechara.csv", "datasheet.csv", "deliverable_torque.csv")
ABOUT = "the actuator's datasheet on one page: torque and stiffness against deflection, the 0 dB bandwidths against amplitude, the deliverable output torque against frequency within the drive's limits, the stored energy and the peak power at the guaranteed bandwidth"
CAPTION = "Datasheet: (a) torque and (b) stiffness of the NSEE; (c) guaranteed and best-case 0 dB bandwidth of the exact model, hysteresis band shaded; (d) deliverable peak output torque within the drive's limits against the linear spring of eq. (kdes); (e) stored energy and (f) peak drive power at the guaranteed bandwidth."

BLUE, ORANGE, GREEN, GREY = "#0072B2", "#E69F00", "#009E73", "0.35"
JUMP = 3.0  # neighbouring frequencies whose outputs differ by more than this factor are not joined


def draw(params, results):
    chara, sheet, deliv = style.read_inputs(results, "nseechara.csv", "datasheet.csv", "deliverable_torque.csv")
    fig = style.page_figure(6.2)
    (ax_t, ax_k), (ax_b, ax_d), (ax_e, ax_p) = fig.subplots(3, 2)
    theta = chara["theta_rad"]
    ax_t.plot(theta, chara["tau_exact_Nm"], color=BLUE)
    ax_t.set_ylabel(r"torque $\tau_{ns}$ [N m]")
    ax_k.plot(theta, chara["k_exact_Nm_per_rad"], color=BLUE)
    ax_k.set_ylabel(r"stiffness $k_{ns}$ [N m/rad]")
    for ax in (ax_t, ax_k):
        ax.set_xlabel("deflection θ [rad]")
    fit_bandwidths = _bandwidths(ax_b, sheet)
    fit_deliverable = _deliverable(ax_d, deliv, params.motor, max(params.experiment.torque_amplitudes_Nm))
    a, ok = sheet["amplitude_Nm"], sheet["status"] == "ok"
    beyond = ok & ~np.isin(sheet["drive"], ("within", "unlimited"))
    for ax, column, color, label in (
        (ax_e, "stored_energy_J", GREEN, "stored energy [J]"),
        (ax_p, "peak_power_W", ORANGE, "peak drive power [W]"),
    ):
        drive = ax is ax_p and beyond.any()  # the drive's power, not the spring's energy, is the drive's to supply
        ax.plot(a[ok], sheet[column][ok], "-" if drive else "o-", color=color, markersize=3)
        if drive:
            ax.plot(
                a[ok & ~beyond], sheet[column][ok & ~beyond], "o", color=color, markersize=3, label="within the drive"
            )
            ax.plot(
                a[beyond],
                sheet[column][beyond],
                "o",
                color=color,
                markersize=3,
                markerfacecolor="none",
                label="beyond the drive's limits",
            )
            ax.legend(loc="upper left")
        ax.set_ylabel(label)
        ax.set_xlabel(r"$A_\tau$ at its guaranteed bandwidth [N m]")
        ax.set_xlim(0.0, 1.05 * float(np.max(a)))
        ax.set_ylim(bottom=-0.04 * ax.get_ylim()[1])  # a little below 0: the smallest amplitude's marker whole
        if not ok.any():  # a recorded outcome, said where the curve would be
            ax.set_yticks([])
            ax.text(
                0.5,
                0.5,
                "no guaranteed bandwidth\nin the sweep range",
                transform=ax.transAxes,
                ha="center",
                va="center",
            )
    style.panel_labels([ax_t, ax_k, ax_b, ax_d, ax_e, ax_p], x=-0.02, y=1.02)
    fit_bandwidths()
    fit_deliverable()
    return {"datasheet": fig}


def _bandwidths(ax, sheet):
    a = sheet["amplitude_Nm"]
    g, b = sheet["guaranteed_Hz"], sheet["best_case_Hz"]
    up, down = sheet["jump_up_Hz"], sheet["jump_down_Hz"]
    band = np.isfinite(up) & np.isfinite(down)
    ax.fill_between(a[band], up[band], down[band], color=GREEN, alpha=0.2, linewidth=0, label="hysteresis band")
    # diamonds, as in design.png and nfr.png
    ax.plot(a, g, "D-", color=GREEN, markersize=2.8, label="guaranteed")
    ax.plot(a, b, "D--", color=GREEN, markersize=2.8, markerfacecolor="white", label="best case")
    ax.set_xlabel(r"torque amplitude $A_\tau$ [N m]")
    ax.set_ylabel("0 dB bandwidth [Hz]")
    for values, name, y in ((g, "guaranteed", 0.05), (b, "best case", 0.15)):
        if not np.isfinite(values).any():
            ax.text(0.03, y, f"{name}: none in the sweep range", transform=ax.transAxes, ha="left", va="bottom")
    ax.legend(loc="upper left", ncol=2, handlelength=1.6, columnspacing=0.8)
    shown = np.concatenate([v[np.isfinite(v)] for v in (g, b, up, down)])
    if not shown.size:
        return lambda: None
    # the markers whole inside the frame; a flat curve a few per cent either side
    pad = max(0.06 * np.ptp(shown), 0.03 * np.max(np.abs(shown)), 1e-3)
    # the bandwidths rise with amplitude, steeply or not: the legend above them all
    return lambda: style.legend_headroom(ax, shown.min() - pad, shown.max() + pad)


def _broken(x, y):
    """(x, y) with a NaN between neighbours whose y differ by more than a factor JUMP: a jump is not joined."""
    with np.errstate(divide="ignore", invalid="ignore"):
        at = np.flatnonzero(np.abs(np.diff(np.log(y))) > np.log(JUMP)) + 1
    return np.insert(np.asarray(x, dtype=float), at, np.nan), np.insert(np.asarray(y, dtype=float), at, np.nan)


def _deliverable(ax, d, motor, tau_max):
    f = d["freq_Hz"]
    g, b, lin = d["guaranteed_Nm"], d["best_case_Nm"], d["linear_Nm"]
    ax.fill_between(f, g, b, where=b > g, color=BLUE, alpha=0.2, linewidth=0, label="hysteresis")
    for y, style_kw, label in ((g, {}, "guaranteed"), (b, {"linestyle": "--"}, "best case")):
        ax.plot(*_broken(f, y), color=BLUE, label=label, **style_kw)
        ax.plot(f, y, ".", color=BLUE, markersize=2)
    ax.plot(f, lin, color=GREY, linestyle=":", label=f"linear, eq. {style.eq('kdes')}")
    ax.axhline(tau_max, color="0.55", linewidth=0.6, linestyle="-.")  # light: curves run along it
    label = ax.annotate(
        rf"largest $A_\tau$, {tau_max:g} N m",
        (f[-1], tau_max),
        xytext=(0, 1.5),
        textcoords="offset points",
        ha="right",
        va="bottom",
    )
    lost = d["guaranteed_limit"] == "unstable"  # past it the asymmetric or subharmonic families decide
    if lost.any():
        ax.plot(
            f[lost],
            g[lost],
            "o",
            color=BLUE,
            markersize=4,
            markeredgewidth=0.7,
            markerfacecolor="white",  # a ring over the line, not read as a filled dot
            zorder=3,
            label="unstable above",
        )
    ax.set_yscale("log")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("peak output torque [N m]")
    if motor is None:
        title = f"no drive given: inputs up to {d['input_max_Nm'][0]:g} N m"
    else:
        speed = (
            f"max. {motor.max_speed:.3g} rad/s"
            if motor.max_speed is not None
            else f"no-load {motor.no_load_speed:.3g} rad/s"
        )
        title = f"drive: {motor.peak_torque:g} N m peak, {motor.continuous_torque:g} N m RMS, {speed}"
    ax.set_title(title, fontsize=style.TEXT_PT, loc="right")
    shown = np.concatenate([y[np.isfinite(y) & (y > 0)] for y in (g, b, lin)] + [[tau_max]])
    lo, hi = float(shown.min()) / 1.5, float(shown.max())
    ax.set_ylim(lo, hi)
    ax.legend(loc="upper center", ncol=3, handlelength=1.4, columnspacing=0.6)
    return lambda: style.legend_headroom(ax, lo, hi, log=True, texts=((label, tau_max),))


if __name__ == "__main__":
    style.main(draw)
