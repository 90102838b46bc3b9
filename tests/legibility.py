"""Legibility of a figure at the paper's width (issue 13).

The paper includes every figure at width=205pt. A figure drawn W inches
wide is scaled by 205 / (72 W) there, and every text with it. The checks,
on the drawn figure (matplotlib reports each text's size and extent):

- every visible text is at least MIN_PT at the paper's width
  (sub- and superscripts are smaller by design and not checked: matplotlib
  reports a mathtext string's base size);
- every visible text lies inside the figure (nothing cut at its edge), and
  inside its axes' clip box where it is clipped to it;
- no two annotation texts (axis labels, titles, texts and legend entries;
  tick labels are matplotlib's to place) overlap;

and of its layout (``layout``, in ``problems`` too):

- no marker is cut by its axes' frame: a marker drawn with its centre
  within its half-extent of the frame is partly outside the plot (a disc's
  radius; across a '|' or '_' tick, half its stroke); a marker wholly
  outside the view is one the axes limits leave out, and one drawn with
  clip_on=False is drawn whole over the frame: neither is cut;
- no legend hides more than LEGEND_HIDES of the data under it: the data
  lines of its axes, sampled every few points of their drawn length, and
  their markers; no text and no tick label lies under a legend, and every
  legend lies inside the figure.
"""

import numpy as np
from matplotlib.collections import PathCollection
from matplotlib.text import Text

PAPER_WIDTH_PT = 205.0
MIN_PT = 7.0
LEGEND_HIDES = 0.05  # the share of an axes' drawn data a legend may cover
SAMPLE_PX = 2.0  # a data line is sampled every this many pixels of its drawn length
EDGE_PX = 0.25  # a marker may overhang its frame by this much (rounding), not by a visible sliver


def _tick_labels(fig):
    """(ids of the tick labels matplotlib draws, ids of those it does not: ticks outside the view)."""
    drawn, hidden = set(), set()
    for ax in fig.axes:
        for axis, view in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            lo, hi = min(view), max(view)
            span = hi - lo
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                inside = lo - 1e-9 * span <= tick.get_loc() <= hi + 1e-9 * span
                for label in (tick.label1, tick.label2):
                    (drawn if inside else hidden).add(id(label))
    return drawn, hidden


def _texts(fig, hidden):
    for t in fig.findobj(Text):
        if id(t) in hidden:
            continue
        if t.get_visible() and t.get_text().strip() and (t.axes is None or t.axes.get_visible()):
            yield t


def problems(fig):
    """Sentences naming each text that is too small, cut off or colliding."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    width_pt = getattr(fig, "print_width_pt", PAPER_WIDTH_PT)  # a page-wide figure says so (style.page_figure)
    scale = width_pt / (72.0 * fig.get_figwidth())
    box = fig.bbox
    found = []
    annotations = []
    tick_labels, hidden = _tick_labels(fig)
    for t in _texts(fig, hidden):
        text = t.get_text().replace("\n", " ")
        size = t.get_fontsize() * scale
        if size < MIN_PT - 1e-9:
            found.append(f"{size:.1f} pt at {width_pt:g} pt wide: {text!r}")
        bb = t.get_window_extent(renderer)
        if bb.x0 < box.x0 - 1 or bb.y0 < box.y0 - 1 or bb.x1 > box.x1 + 1 or bb.y1 > box.y1 + 1:
            found.append(f"cut at the figure's edge: {text!r}")
        clip = t.get_clip_box()
        if (
            t.get_clip_on()
            and clip is not None
            and (bb.x0 < clip.x0 - 1 or bb.x1 > clip.x1 + 1 or bb.y0 < clip.y0 - 1 or bb.y1 > clip.y1 + 1)
        ):
            found.append(f"clipped by its axes: {text!r}")
        if id(t) not in tick_labels:
            annotations.append((t, bb, text))
    for i, (a, ba, ta) in enumerate(annotations):
        for b, bb, tb in annotations[i + 1 :]:
            if ba.overlaps(bb) and ba.intersection(ba, bb).width > 1 and ba.intersection(ba, bb).height > 1:
                found.append(f"overlap: {ta!r} and {tb!r}")
    return found + layout(fig)


def _name(artist):
    label = artist.get_label()
    return repr(label) if label and not label.startswith("_") else f"an unlabelled {type(artist).__name__}"


# markers that are a line across one direction: their half-extent that way is half their stroke
THIN = {"|": "x", "_": "y"}


def _markers(ax):
    """(artist, display points [n, 2], (x, y) half-extents [px]) of every visible marker set of ``ax``, drawn clipped to it."""
    px = ax.figure.dpi / 72.0
    for line in ax.get_lines():
        marker = line.get_marker()
        if line.get_visible() and marker not in (None, "", " ", "None", "none") and line.get_clip_on():
            xy = line.get_transform().transform(np.column_stack(line.get_data()).astype(float))
            r = line.get_markersize() * px / 2
            thin = line.get_markeredgewidth() * px / 2
            radius = (thin if THIN.get(marker) == "x" else r, thin if THIN.get(marker) == "y" else r)
            yield line, xy[np.all(np.isfinite(xy), axis=1)], radius
    for c in ax.collections:
        if isinstance(c, PathCollection) and c.get_visible() and c.get_clip_on() and len(c.get_offsets()):
            xy = c.get_offset_transform().transform(np.asarray(c.get_offsets(), dtype=float))
            sizes = c.get_sizes() if len(c.get_sizes()) else [36.0]
            r = float(np.sqrt(np.max(sizes))) * px / 2
            yield c, xy[np.all(np.isfinite(xy), axis=1)], (r, r)


def _data_points(ax):
    """Display points sampling every data line of ``ax`` along its drawn length, and every marker."""
    box = ax.bbox
    out = []
    for line in ax.get_lines():
        if (
            not line.get_visible()
            or len(line.get_xdata()) <= 2
            and line.get_marker() in (None, "", " ", "None", "none")
        ):
            continue  # a reference line (axhline, a target), not data
        xy = line.get_transform().transform(np.column_stack(line.get_data()).astype(float))
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if line.get_linestyle() not in ("None", "none", "", " ") and len(xy) > 1:
            seg = np.diff(xy, axis=0)
            n = np.maximum(1, np.ceil(np.hypot(*seg.T) / SAMPLE_PX)).astype(int)
            xy = np.concatenate(
                [
                    xy[:-1].repeat(n, axis=0)
                    + seg.repeat(n, axis=0) * np.concatenate([np.arange(k) / k for k in n])[:, None],
                    xy[-1:],
                ]
            )
        out.append(xy)
    for c in ax.collections:
        if isinstance(c, PathCollection) and c.get_visible() and len(c.get_offsets()):
            out.append(c.get_offset_transform().transform(np.asarray(c.get_offsets(), dtype=float)))
    if not out:
        return np.zeros((0, 2))
    xy = np.concatenate(out)
    inside = (xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1)
    return xy[inside]


def layout(fig):
    """Sentences naming each marker cut by its axes' frame, each legend over more than LEGEND_HIDES of the data,
    over a text or a tick label, or past the figure's edge."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    found = [] if widest_legend_fits(fig) else ["a legend cut at the figure's edge"]
    found += _legends_over_tick_labels(fig, renderer)
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        box = ax.bbox
        for artist, xy, (rx, ry) in _markers(ax):
            x, y = xy[:, 0], xy[:, 1]
            near = (x > box.x0 - rx) & (x < box.x1 + rx) & (y > box.y0 - ry) & (y < box.y1 + ry)
            whole = (
                (x >= box.x0 + rx - EDGE_PX)
                & (x <= box.x1 - rx + EDGE_PX)
                & (y >= box.y0 + ry - EDGE_PX)
                & (y <= box.y1 - ry + EDGE_PX)
            )
            cut = int(np.sum(near & ~whole))
            if cut:
                found.append(f"{cut} marker(s) of {_name(artist)} cut by the axes frame")
        legend = ax.get_legend()
        if legend is not None and legend.get_visible():
            lb = legend.get_window_extent(renderer)
            own = {id(t) for t in legend.get_texts()} | {id(legend.get_title())}
            for t in ax.texts:
                bb = t.get_window_extent(renderer)
                if t.get_visible() and id(t) not in own and bb.overlaps(lb):
                    found.append(f"text under a legend: {t.get_text()!r}")
            xy = _data_points(ax)
            if len(xy):
                under = (xy[:, 0] >= lb.x0) & (xy[:, 0] <= lb.x1) & (xy[:, 1] >= lb.y0) & (xy[:, 1] <= lb.y1)
                if under.mean() > LEGEND_HIDES:
                    found.append(
                        f"a legend hides {100 * under.mean():.0f} % of its axes' data (at most {100 * LEGEND_HIDES:.0f} %)"
                    )
    return found


def _legends_over_tick_labels(fig, renderer):
    """A sentence for each drawn tick label a legend (of any axes, or the figure's) lies over."""
    drawn, _ = _tick_labels(fig)
    labels = [t for t in fig.findobj(Text) if id(t) in drawn and t.get_visible() and t.get_text().strip()]
    legends = [ax.get_legend() for ax in fig.axes if ax.get_visible() and ax.get_legend()] + list(fig.legends)
    found = []
    for legend in legends:
        if not legend.get_visible():
            continue
        lb = legend.get_window_extent(renderer)
        for t in labels:
            bb = t.get_window_extent(renderer)
            if bb.overlaps(lb) and lb.intersection(lb, bb).width > 1 and lb.intersection(lb, bb).height > 1:
                found.append(f"a legend over the tick label {t.get_text()!r}")
    return found


def widest_legend_fits(fig):
    """Whether every legend lies inside the figure."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legends = [lg for ax in fig.axes for lg in ([ax.get_legend()] if ax.get_legend() else [])] + list(fig.legends)
    return all(
        fig.bbox.contains(*lg.get_window_extent(renderer).p0) and fig.bbox.contains(*lg.get_window_extent(renderer).p1)
        for lg in legends
    )
