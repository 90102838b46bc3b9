"""Fig. sea: the simplified SEA (paper Sec. II-A, eqs. ksea-seatf).

Motor torque tau_act drives the equivalent inertia J_act with damping
D_act; the elastic element k_sea couples it to the human body, the fixed
reference. Values from the params file (the stiffness shown is the secant
stiffness at the largest amplitude, results/operating_points.csv).
"""

from pipeline.figures import diagrams, style


def draw(params, results):
    op = style.columns(results / "operating_points.csv")
    k = op["secant_stiffness_Nm_per_rad"][-1]
    fig = style.figure(1.6)
    ax = fig.subplots()
    diagrams.blank(ax, (-0.2, 3.3), (-0.2, 1.0))
    diagrams.ground(ax, 0.0, 0.0, 0.8)
    diagrams.damper(ax, (0.0, 0.2), (1.1, 0.2))
    ax.text(0.55, 0.33, f"$D_{{act}}$ = {params.actuator.D_act:g} N m s/rad", ha="center", fontsize=6)
    diagrams.box(ax, (1.1, 0.05), 0.7, 0.7, f"$J_{{act}}$\n{params.actuator.J_act:g}\nkg m$^2$")
    diagrams.arrow(ax, (1.45, -0.1), (1.45, 0.05), None)
    ax.text(1.55, -0.12, r"$\tau_{act}$, $\theta$", fontsize=8, va="center")
    diagrams.zigzag(ax, (1.8, 0.55), (2.8, 0.55))
    ax.text(2.28, 0.68, "$k_{sea}$", ha="center", fontsize=8)
    ax.text(2.28, 0.9, f"secant {k:.3g} N m/rad at $\\pm${params.experiment.torque_amplitudes_Nm[-1]:g} N m", ha="center", fontsize=6)
    diagrams.ground(ax, 2.8, 0.05, 0.8)
    ax.text(2.95, 0.42, "human\nbody", fontsize=7, va="center")
    ax.text(2.3, 0.35, r"$\tau_{hb} = k_{sea}\theta$", ha="center", fontsize=7)
    return {"sea": fig}


if __name__ == "__main__":
    style.main(draw)
