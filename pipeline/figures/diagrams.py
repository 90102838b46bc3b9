"""Drawing primitives for the schematic figures (sea, nsee, fbs, phs).

Mechanical conventions: a fixed wall is hatched on the side away from the
system; a dashpot is a cylinder open towards its piston; the rotary
inertia is a disc, and the torque on it and its rotation theta are curved
arrows about it; a nonlinear spring is a zigzag crossed by an arrow; a
signal take-off is a dot.
"""

import numpy as np
from matplotlib.patches import Circle, FancyArrowPatch, Rectangle

from pipeline.figures.style import LABEL_PT

LINE = dict(color="k", linewidth=1.0)


def zigzag(ax, p0, p1, turns=6, width=0.08, **kw):
    """A spring from p0 to p1 drawn as a zigzag, straight ends."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    length = np.hypot(*d)
    u, n = d / length, np.array([-d[1], d[0]]) / length
    s = np.linspace(0.15, 0.85, 2 * turns + 1)
    offsets = np.where(np.arange(s.size) % 2 == 0, 0.0, np.where(np.arange(s.size) % 4 == 1, 1.0, -1.0)) * width
    pts = np.array([p0] + [p0 + u * length * si + n * oi for si, oi in zip(s, offsets)] + [p1])
    ax.plot(pts[:, 0], pts[:, 1], **{**LINE, **kw})


def damper(ax, x0, x1, y, height=0.16):
    """A dashpot along y from x0 (the cylinder's end) to x1 (the piston rod's end)."""
    xm = 0.5 * (x0 + x1)
    w = 0.35 * (x1 - x0)  # cylinder length
    c0, c1 = xm - w / 2, xm + w / 2
    ax.plot([x0, c0], [y, y], **LINE)  # rod to the cylinder's closed end
    # open towards x1
    ax.plot([c1, c0, c0, c1], [y + height / 2, y + height / 2, y - height / 2, y - height / 2], **LINE)
    piston = c0 + 0.6 * w
    ax.plot([piston, piston], [y - 0.38 * height, y + 0.38 * height], color="k", linewidth=1.6)
    ax.plot([piston, x1], [y, y], **LINE)


def box(ax, xy, w, h, text, fontsize=LABEL_PT, **kw):
    """A labelled rectangle with lower-left corner ``xy``."""
    ax.add_patch(Rectangle(xy, w, h, fill=False, linewidth=1.0, **kw))
    ax.text(xy[0] + w / 2, xy[1] + h / 2, text, ha="center", va="center", fontsize=fontsize)


def arrow(ax, p0, p1, text=None, offset=(0, 0.06), va="bottom", ha="center", **kw):
    """An arrow from p0 to p1, optionally labelled at its middle."""
    ax.add_patch(
        FancyArrowPatch(
            p0, p1, arrowstyle="-|>", mutation_scale=8, linewidth=1.0, color="k", shrinkA=0, shrinkB=0, **kw
        )
    )
    if text:
        m = 0.5 * (np.asarray(p0) + np.asarray(p1)) + np.asarray(offset)
        ax.text(m[0], m[1], text, ha=ha, va=va, fontsize=LABEL_PT)


def curved_arrow(ax, centre, radius, from_deg, to_deg, text=None, text_deg=None, pad=0.06):
    """An arrow along the circle about ``centre`` from angle ``from_deg`` to ``to_deg`` (a rotation, a torque)."""
    c = np.asarray(centre, float)

    def at(deg, r=radius):
        return c + r * np.array([np.cos(np.radians(deg)), np.sin(np.radians(deg))])

    t = np.radians(to_deg - from_deg)
    ax.add_patch(
        FancyArrowPatch(
            at(from_deg),
            at(to_deg),
            connectionstyle=f"arc3,rad={np.tan(t / 4):.6f}",
            arrowstyle="-|>",
            mutation_scale=8,
            linewidth=1.0,
            color="k",
            shrinkA=0,
            shrinkB=0,
        )
    )
    if text:
        deg = 0.5 * (from_deg + to_deg) if text_deg is None else text_deg
        p = at(deg, radius + pad)
        ha = "left" if np.cos(np.radians(deg)) > 0.3 else ("right" if np.cos(np.radians(deg)) < -0.3 else "center")
        va = "bottom" if np.sin(np.radians(deg)) > 0.3 else ("top" if np.sin(np.radians(deg)) < -0.3 else "center")
        ax.text(p[0], p[1], text, ha=ha, va=va, fontsize=LABEL_PT)


def line(ax, *points):
    """A signal line through the points."""
    pts = np.asarray(points, float)
    ax.plot(pts[:, 0], pts[:, 1], **LINE)


def dot(ax, p):
    """A take-off point."""
    ax.add_patch(Circle(p, 0.035, color="k"))


def ground(ax, x, y0, y1, side="left", hatch=0.06):
    """A fixed wall at x from y0 to y1, hatched on ``side`` (away from the system)."""
    ax.plot([x, x], [y0, y1], color="k", linewidth=1.5)
    sign = -1 if side == "left" else 1
    for y in np.arange(y0, y1 - 0.5 * hatch, hatch * 1.4):
        ax.plot([x, x + sign * hatch], [y + hatch, y], color="k", linewidth=0.6)


def blank(ax, xlim, ylim):
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.axis("off")


def actuator(ax, act, y, spring_label_above, spring_label_below, torque_label, nonlinear=False):
    """Figs. 1 and 4's common drawing: housing, dashpot, inertia, spring, human body, torque and rotation.

    One rotary degree of freedom drawn along a line at height y: the wall
    on the left (the motor's housing) with the dashpot D_act to the
    inertia J_act (a disc), the spring from it to the human body's wall on
    the right (crossed by an arrow where it is ``nonlinear``), the torque
    tau_act on the disc (above it) and its rotation theta (below it) as
    curved arrows about it.
    """
    ground(ax, 0.0, y - 0.4, y + 0.4, side="left")
    ax.text(-0.15, y - 0.45, "housing", ha="center", va="top")
    damper(ax, 0.0, 1.3, y)
    ax.text(0.62, y + 0.14, "$D_{act}$", ha="center", va="bottom")
    ax.text(0.62, y - 0.14, f"{act.D_act:g} N m s/rad", ha="center", va="top")
    ax.add_patch(Circle((1.6, y), 0.3, fill=False, linewidth=1.0))
    ax.text(1.6, y, "$J_{act}$", ha="center", va="center", fontsize=LABEL_PT)
    zigzag(ax, (1.9, y), (3.2, y))
    if nonlinear:  # the spring's rate depends on its deflection
        arrow(ax, (2.3, y - 0.15), (2.8, y + 0.2))
    if spring_label_above:
        ax.text(2.55, y + 0.14, spring_label_above, ha="center", va="bottom")
    ax.text(2.55, y - 0.14 - (0.12 if nonlinear else 0.0), spring_label_below, ha="center", va="top")
    ground(ax, 3.2, y - 0.4, y + 0.4, side="right")
    ax.text(3.45, y - 0.45, "human\nbody", ha="center", va="top")
    curved_arrow(ax, (1.6, y), 0.4, 135, 45, torque_label, text_deg=90)
    curved_arrow(ax, (1.6, y), 0.4, 305, 235, r"$\theta$", text_deg=270, pad=0.02)  # the same sense as tau_act
    ax.text(1.6, y - 0.62, f"$J_{{act}}$ = {act.J_act:g} kg m$^2$", ha="center", va="top")
