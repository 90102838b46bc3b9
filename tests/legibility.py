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
  tick labels are matplotlib's to place) overlap.
"""

from matplotlib.text import Text

PAPER_WIDTH_PT = 205.0
MIN_PT = 7.0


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
