"""Drawing primitives for the schematic figures (sea, nsee, fbs, phs)."""

import numpy as np
from matplotlib.patches import FancyArrowPatch, Rectangle


def zigzag(ax, p0, p1, turns=6, width=0.08, **kw):
    """A spring from p0 to p1 drawn as a zigzag, straight ends."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    length = np.hypot(*d)
    u, n = d / length, np.array([-d[1], d[0]]) / length
    s = np.linspace(0.15, 0.85, 2 * turns + 1)
    offsets = np.where(np.arange(s.size) % 2 == 0, 0.0, np.where(np.arange(s.size) % 4 == 1, 1.0, -1.0)) * width
    pts = [p0] + [p0 + u * length * si + n * oi for si, oi in zip(s, offsets)] + [p1]
    pts = np.array(pts)
    ax.plot(pts[:, 0], pts[:, 1], **{"color": "k", "linewidth": 1.0, **kw})


def damper(ax, p0, p1, width=0.1, **kw):
    """A dashpot from p0 to p1 (horizontal)."""
    (x0, y), (x1, _) = p0, p1
    xm = 0.5 * (x0 + x1)
    style = {"color": "k", "linewidth": 1.0, **kw}
    ax.plot([x0, xm - 0.05], [y, y], **style)
    ax.plot([xm - 0.08, xm + 0.08, xm + 0.08, xm - 0.08], [y + width, y + width, y - width, y - width], **style)
    ax.plot([xm - 0.05, xm - 0.05], [y - 0.7 * width, y + 0.7 * width], **style)
    ax.plot([xm - 0.05, x1], [y, y], **style)


def box(ax, xy, w, h, text, **kw):
    """A labelled rectangle with lower-left corner ``xy``."""
    ax.add_patch(Rectangle(xy, w, h, fill=False, linewidth=1.0, **kw))
    ax.text(xy[0] + w / 2, xy[1] + h / 2, text, ha="center", va="center", fontsize=8)


def arrow(ax, p0, p1, text=None, offset=(0, 0.06), **kw):
    """An arrow from p0 to p1, optionally labelled at its middle."""
    ax.add_patch(FancyArrowPatch(p0, p1, arrowstyle="-|>", mutation_scale=8, linewidth=1.0, color="k", **kw))
    if text:
        m = 0.5 * (np.asarray(p0) + np.asarray(p1)) + np.asarray(offset)
        ax.text(m[0], m[1], text, ha="center", va="bottom", fontsize=8)


def ground(ax, x, y0, y1, hatch=0.05):
    """A fixed wall at x from y0 to y1, hatched on its left."""
    ax.plot([x, x], [y0, y1], color="k", linewidth=1.5)
    for y in np.arange(y0, y1, hatch * 1.5):
        ax.plot([x - hatch, x], [y, y + hatch], color="k", linewidth=0.6)


def blank(ax, xlim, ylim):
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.axis("off")
