"""Fig. 1 (fig:sea): the simplified SEA (paper Sec. II-A, eqs. (1)-(3)).

One rotary degree of freedom theta, drawn along a line: the motor torque tau_act drives the
equivalent inertia J_act, damped by D_act against the motor's housing (the
fixed frame on the left); the elastic element k_sea couples it to the human
body, the fixed reference on the right, and transmits tau_hb = k_sea theta.
Values from the params file.
"""

from pipeline.figures import diagrams, style

LABEL = "fig:sea"
READS = ("operating_points.csv",)
ABOUT = "the simplified SEA on one rotary degree of freedom: walls hatched outside, the dashpot against the motor's housing, the inertia a disc with the torque and theta as curved arrows about it"


def draw(params, results):
    act = params.actuator
    fig = style.figure(1.25)
    ax = fig.subplots()
    diagrams.blank(ax, (-0.35, 3.75), (-0.62, 0.9))
    y = 0.3  # the line of the degree of freedom
    diagrams.actuator(ax, act, y, "$k_{sea}$", r"$\tau_{hb} = k_{sea}\theta$", r"$\tau_{act}$")
    return {"sea": fig}


if __name__ == "__main__":
    style.main(draw)
