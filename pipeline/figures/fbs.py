"""Fig. fbs: the NSEA as a feedback system with the describing-function block.

tau_act minus tau_hb drives 1/(J_act s^2 + D_act s) to the deflection theta;
the NSEE, replaced by its describing function N_tau(A) (eq. df) at the
amplitude A from eq. (nr), returns tau_hb = N_tau(A) theta. Closed, this is
eq. (lpv) with K = 1.
"""

from matplotlib.patches import Circle

from pipeline.figures import diagrams, style


def draw(params, results):
    fig = style.figure(1.5)
    ax = fig.subplots()
    diagrams.blank(ax, (-0.1, 4.3), (-0.75, 0.55))
    diagrams.arrow(ax, (0.0, 0.2), (0.8, 0.2), r"$\tau_{act}$")
    ax.add_patch(Circle((0.9, 0.2), 0.1, fill=False, linewidth=1.0))
    ax.text(0.74, 0.26, "+", fontsize=7)
    ax.text(0.93, 0.0, "$-$", fontsize=8)
    diagrams.arrow(ax, (1.0, 0.2), (1.5, 0.2))
    diagrams.box(ax, (1.5, 0.0), 1.2, 0.4, r"$\frac{1}{J_{act}s^2 + D_{act}s}$")
    diagrams.arrow(ax, (2.7, 0.2), (3.6, 0.2), r"$\theta$")
    ax.plot([3.3, 3.3], [0.2, -0.45], color="k", linewidth=1.0)
    diagrams.arrow(ax, (3.3, -0.45), (2.65, -0.45))
    diagrams.box(ax, (1.55, -0.65), 1.1, 0.4, r"$N_\tau(A)$")
    ax.plot([1.55, 0.9], [-0.45, -0.45], color="k", linewidth=1.0)
    diagrams.arrow(ax, (0.9, -0.45), (0.9, 0.1))
    ax.text(1.2, -0.4, r"$\tau_{hb}$", fontsize=8)
    ax.text(3.65, 0.2, r"$\tau_{hb} = N_\tau(A)\,\theta$", fontsize=7, va="center")
    ax.text(2.1, -0.73, "A from eq. (nr) at the input amplitude", fontsize=6, ha="center", va="top")
    return {"fbs": fig}


if __name__ == "__main__":
    style.main(draw)
