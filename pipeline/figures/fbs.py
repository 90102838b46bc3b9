"""Fig. 3 (fig:fbs): the NSEA as a feedback system with the describing-function block.

tau_act minus tau_hb drives the actuator's linear dynamics 1/(J_act s^2 +
D_act s) to the deflection theta; the NSEE, replaced by its describing
function N_tau(A) (eq. (20)), gives the output tau_hb = N_tau(A) theta,
which is also fed back. A, the block's scheduling input, comes from the
torque amplitude by eq. (22). Closed, this is eq. (23) with K = 1.
"""

from matplotlib.patches import Circle

from pipeline.figures import diagrams, style

LABEL = "fig:fbs"
READS = ()
ABOUT = (
    "the feedback system with N_tau(A): its output tau_hb taken off and fed back, and its scheduling input A (eq. (nr))"
)


def draw(params, results):
    fig = style.figure(1.35)
    ax = fig.subplots()
    diagrams.blank(ax, (-0.05, 4.25), (-0.72, 0.98))
    y = 0.2
    diagrams.arrow(ax, (0.0, y), (0.6, y), r"$\tau_{act}$")
    ax.add_patch(Circle((0.7, y), 0.1, fill=False, linewidth=1.0))
    ax.text(0.6, y + 0.09, "+", ha="right", va="bottom")  # at the junction's input, clear of the label
    ax.text(0.62, y - 0.26, "$-$", ha="right", va="center")
    diagrams.arrow(ax, (0.8, y), (1.05, y))
    diagrams.box(ax, (1.05, y - 0.24), 1.2, 0.48, r"$\dfrac{1}{J_{act}s^2 + D_{act}s}$")
    diagrams.arrow(ax, (2.25, y), (2.65, y), r"$\theta$")
    diagrams.box(ax, (2.65, y - 0.22), 0.7, 0.44, r"$N_\tau(A)$")
    diagrams.arrow(ax, (3.0, y + 0.62), (3.0, y + 0.22))
    ax.text(3.05, y + 0.62, rf"$A$ of $\theta$, eq. {style.eq('nr')}", ha="left", va="center")
    diagrams.arrow(ax, (3.35, y), (4.2, y), r"$\tau_{hb}$", offset=(0.22, 0.06))
    diagrams.dot(ax, (3.7, y))
    diagrams.line(ax, (3.7, y), (3.7, -0.55), (0.7, -0.55))
    diagrams.arrow(ax, (0.7, -0.55), (0.7, y - 0.1))
    return {"fbs": fig}


if __name__ == "__main__":
    style.main(draw)
