"""Fig. phs: the physical model the simulation integrates (Sec. IV-A).

A torque source tau_act = A_tau sin(omega t) on the inertia J_act, viscous
damping D_act, and the nonlinear rotational spring tau_ns(theta) of
eq. (tns) to the human body as reference: J theta'' + D theta' +
tau_ns(theta) = tau_act, from rest (pipeline/simulate.py).
"""

from matplotlib.patches import Circle

from pipeline.figures import diagrams, style


def draw(params, results):
    act, nsee = params.actuator, params.nsee
    fig = style.figure(1.7)
    ax = fig.subplots()
    diagrams.blank(ax, (-0.2, 3.4), (-0.35, 1.05))
    ax.add_patch(Circle((0.3, 0.45), 0.25, fill=False, linewidth=1.0))
    ax.text(0.3, 0.45, "~", fontsize=12, ha="center", va="center")
    ax.text(0.3, 0.85, r"$\tau_{act} = A_\tau \sin\omega t$", fontsize=7, ha="center")
    diagrams.arrow(ax, (0.55, 0.45), (1.1, 0.45))
    diagrams.box(ax, (1.1, 0.15), 0.7, 0.6, f"$J_{{act}}$\n{act.J_act:g}\nkg m$^2$")
    ax.plot([1.45, 1.45], [0.15, -0.05], color="k", linewidth=1.0)
    diagrams.damper(ax, (1.45, -0.05), (2.6, -0.05))
    ax.text(2.0, -0.28, f"$D_{{act}}$ = {act.D_act:g} N m s/rad", fontsize=6, ha="center")
    diagrams.zigzag(ax, (1.8, 0.55), (2.6, 0.55))
    ax.text(2.2, 0.72, r"$\tau_{ns}(\theta)$, eq. (tns)", fontsize=7, ha="center")
    ax.text(2.2, 0.9, f"$n$ = {nsee.n_springs}, $k_s$ = {nsee.k_s / 1e3:g} N/mm, $R$ = {nsee.R * 1e3:g} mm, $r$ = {nsee.r * 1e3:g} mm", fontsize=5.5, ha="center")
    diagrams.ground(ax, 2.6, -0.15, 0.75)
    ax.text(2.72, 0.3, "human\nbody", fontsize=7, va="center")
    ax.text(1.85, 0.3, r"$\theta$", fontsize=8)
    return {"phs": fig}


if __name__ == "__main__":
    style.main(draw)
