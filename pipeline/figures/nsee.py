"""Fig. 2 (fig:nsee): the NSEE geometry drawn to scale from the params file.

Two coaxial bars about O: the long one (radius R) is drawn fixed, the short
one (radius r) deflected by theta, here the exact deflection at the largest
torque amplitude (results/operating_points.csv). The n springs join their
tips, arms equally spaced around O; each is drawn at its length l_s
(eq. (6)) and its tension F_s (eq. (7)) is given below. The paper says one
bar is driven by the motor and the other linked to the load, not which:
the figure draws r as the motor side, which changes nothing in the model
(it depends on the relative deflection only).
"""

import numpy as np

from pipeline.figures import diagrams, style

LABEL = "fig:nsee"
READS = ("operating_points.csv",)
ABOUT = "the NSEE drawn to scale from the params file at the largest torque amplitude's deflection, bars named by side (motor, load)"


def draw(params, results):
    nsee = params.nsee
    op = style.read_columns(results / "operating_points.csv")
    theta = op["A_exact_rad"][-1]
    R, r, n = nsee.R * 1e3, nsee.r * 1e3, nsee.n_springs  # drawn in mm
    fig = style.figure(3.35)
    ax = fig.subplots()
    lim = 1.2 * R
    diagrams.blank(ax, (-lim, lim), (-lim, lim))
    ax.set_axis_on()
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.grid(False)
    for k in range(n):
        phi = 2 * np.pi * k / n
        P = R * np.array([np.cos(phi), np.sin(phi)])
        Q = r * np.array([np.cos(phi + theta), np.sin(phi + theta)])
        ax.plot(
            [0, P[0]],
            [0, P[1]],
            color="C0",
            linewidth=2.5,
            solid_capstyle="round",
            label=f"bar $R$ = {R:g} mm, load side" if k == 0 else None,
        )
        ax.plot(
            [0, Q[0]],
            [0, Q[1]],
            color="C1",
            linewidth=2.5,
            linestyle=(0, (3, 1)),
            label=f"bar $r$ = {r:g} mm, motor side" if k == 0 else None,
        )
        diagrams.zigzag(ax, Q, P, turns=5, width=0.04 * R, color="0.3", linewidth=0.8)
    ax.plot([0], [0], "ko", markersize=3)
    # in the gap between a motor-side bar and the next load-side bar, the one nearest the lower left (the
    # theta arc is at the right): clear of every bar at any deflection below the gap's width
    mids = 2 * np.pi * np.arange(n) / n + np.pi / n + theta / 2
    mid = mids[np.argmin(np.abs(np.angle(np.exp(1j * (mids - 1.25 * np.pi)))))]
    ax.text(0.14 * R * np.cos(mid), 0.14 * R * np.sin(mid), "O", ha="center", va="center")
    arc = np.linspace(0.0, theta, 30)
    ax.plot(0.6 * r * np.cos(arc), 0.6 * r * np.sin(arc), color="k", linewidth=0.8)
    ax.text(0.75 * r * np.cos(theta / 2), 0.75 * r * np.sin(theta / 2), r"$\theta$", va="center")
    l_s = op["spring_length_m"][-1] * 1e3
    F = op["spring_force_N"][-1]
    fig.legend(loc="outside upper center", ncol=1, frameon=False, handlelength=2.0)
    amp = params.experiment.torque_amplitudes_Nm[-1]
    fig.supxlabel(
        rf"{n} springs; at $\theta$ = {theta:.3f} rad (±{amp:g} N m):"
        + "\n"
        + rf"$l_s$ = {l_s:.1f} mm, $F_s$ = {F:.0f} N each",
        fontsize=style.TEXT_PT,
    )
    return {"nsee": fig}


if __name__ == "__main__":
    style.main(draw)
