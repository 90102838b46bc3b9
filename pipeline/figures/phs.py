"""Fig. 4 (fig:phs): the physical model the simulation integrates (Sec. IV-A).

Drawn as Fig. 1: one horizontal degree of freedom theta, the damper D_act
against the motor's housing on the left, the inertia J_act driven by the
torque source tau_act = A_tau sin(omega t), and the nonlinear rotational
spring tau_ns(theta) of eq. (8) to the human body on the right:
J theta'' + D theta' + tau_ns(theta) = tau_act, from rest
(pipeline/solvers/simulate.py). Values from the params file.
"""

from pipeline.figures import diagrams, style

LABEL = "fig:phs"
READS = ()
ABOUT = "the physical model on the same rotary degree of freedom as Fig. sea, with the NSEE (a nonlinear spring: a zigzag crossed by an arrow) in place of the linear spring"


def draw(params, results):
    act, nsee = params.actuator, params.nsee
    fig = style.figure(1.6)
    ax = fig.subplots()
    diagrams.blank(ax, (-0.35, 3.75), (-1.42, 0.98))
    y = 0.3  # the line of the degree of freedom
    diagrams.actuator(
        ax,
        act,
        y,
        None,
        rf"$\tau_{{ns}}(\theta)$, eq. {style.eq('tns')}",
        r"$\tau_{act} = A_\tau \sin\omega t$",
        nonlinear=True,
    )
    ax.text(
        1.7,
        -0.9,
        f"NSEE: $n$ = {nsee.n_springs}, $k_s$ = {nsee.k_s / 1e3:g} N/mm,\n$R$ = {nsee.R * 1e3:g} mm, $r$ = {nsee.r * 1e3:g} mm",
        ha="center",
        va="top",
        linespacing=1.15,
    )
    return {"phs": fig}


if __name__ == "__main__":
    style.main(draw)
