"""Fig. 1 (fig:sea): the simplified SEA (paper Sec. II-A, eqs. (1)-(3)).

One horizontal degree of freedom theta: the motor torque tau_act drives the
equivalent inertia J_act, damped by D_act against the motor's housing (the
fixed frame on the left); the elastic element k_sea couples it to the human
body, the fixed reference on the right, and transmits tau_hb = k_sea theta.
Values from the params file.
"""

from pipeline.figures import diagrams, style

LABEL = "fig:sea"
READS = ("operating_points.csv",)
ABOUT = "the simplified SEA on one horizontal degree of freedom: walls hatched outside, the dashpot against the motor's housing, arrows along theta"


def draw(params, results):
    act = params.actuator
    fig = style.figure(1.25)
    ax = fig.subplots()
    diagrams.blank(ax, (-0.35, 3.75), (-0.62, 0.9))
    y = 0.3  # the line of the degree of freedom
    diagrams.actuator(ax, act, y, "$k_{sea}$", r"$\tau_{hb} = k_{sea}\theta$", theta_y=-0.47)
    diagrams.arrow(ax, (1.35, y + 0.45), (1.85, y + 0.45), r"$\tau_{act}$", offset=(0, 0.04))
    return {"sea": fig}


if __name__ == "__main__":
    style.main(draw)
