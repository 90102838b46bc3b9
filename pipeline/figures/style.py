"""What every figure stage shares: size, style, reading results, saving.

A figure module declares the label it draws and the results it reads
(pipeline.build.graph), defines ``draw(params, results) -> {stem: Figure}`` and
ends with ``style.main(draw)``; it is run as
``python -m pipeline.figures.NAME PARAMS RESULTS FIGS`` and writes each
figure as FIGS/stem.pdf (vector) and FIGS/stem.png (that PDF rendered at PNG_DPI), atomically
and byte-reproducibly (no timestamps, no software stamps). It only reads
results/: no figure runs a solver.
"""

import io
import time
from pathlib import Path

import matplotlib

matplotlib.use("agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pypdfium2  # noqa: E402
from fontTools import subset  # noqa: E402
from matplotlib.backends.backend_pdf import FigureCanvasPdf  # noqa: E402

from pipeline import STARTED
from pipeline.build import graph
from pipeline.build.stage import (  # noqa: E402, F401  (read_*: the figures' readers)
    atomic_path,
    check_outputs,
    parse_args,
    read_columns,
    read_csv,
    read_inputs,
    write_output,
)
from pipeline.model.numbering import eq, fig_number, panel, table_number  # noqa: E402, F401  (the figures' names for them)
from pipeline.model.params import load_or_exit  # noqa: E402
from pipeline.model.result_names import GAIN_DEFINITIONS  # noqa: E402

# Every figure is drawn at the width the paper includes it at (width=205pt),
# so that its text sizes are the printed ones (STYLE_FILE).
COLUMN_IN = 205 / 72
# A page-wide figure (the datasheet) is printed at the IEEE two-column text width.
PAGE_PT = 516.0
PNG_DPI = 300
# zlib's level 3, not PIL's default 6: on these line plots the files grow a
# little and the encoding takes much less time (the pixels are the same)
PNG_COMPRESSION = 3
DATA = ("pipeline/figures/paper.mplstyle",)  # read here (pipeline.build.graph: every figure stage depends on it)
STYLE_FILE = Path(__file__).resolve().parents[2] / DATA[0]
plt.style.use(STYLE_FILE)
TEXT_PT = plt.rcParams["font.size"]  # the smallest text: ticks, legends, annotations
LABEL_PT = plt.rcParams["axes.labelsize"]  # axis labels
# The PDF places every glyph itself, so an embedded font's layout tables
# (substitutions, positioning) are never read: the subsetter leaves them out,
# which is most of its work per font and per PDF. They are deleted as the font
# is loaded, too: the subsetter reads them (to check their formats) before it
# drops them, a third of what is left of its time.
LAYOUT_TABLES = ("GSUB", "GPOS", "GDEF")
subset.Options._drop_tables_default += list(LAYOUT_TABLES)
_load_font = subset.load_font


def _load_font_without_layout(font_file, options, *args, **kwargs):
    font = _load_font(font_file, options, *args, **kwargs)
    if "GPOS" in font and "kern" in font and not options.legacy_kern:
        del font["kern"]  # as the subsetter does where GPOS holds the kerning
    for tag in LAYOUT_TABLES:
        if tag in font and tag in options.drop_tables:
            del font[tag]
    return font


subset.load_font = _load_font_without_layout


def log_frequency_axis(ax, f_min, f_max):
    """A log frequency axis from f_min to f_max [Hz] with plain-number ticks (1, 2, 5, 10, ...)."""
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    ax.set_xscale("log")
    ax.set_xlim(f_min, f_max)
    decades = np.arange(np.floor(np.log10(f_min)), np.ceil(np.log10(f_max)) + 1)
    ticks = [m * 10**d for d in decades for m in (1, 2, 5) if f_min <= m * 10**d <= f_max]
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda x, _: f"{x:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    if len(ticks) > 8:
        ax.xaxis.set_minor_locator(NullLocator())


def panel_labels(axes, x=0.0, y=1.0):
    """(a), (b), ... at the top left of each axes, outside the plotting area."""
    for k, ax in enumerate(axes):
        ax.text(x, y, panel(k), transform=ax.transAxes, ha="left", va="bottom", fontsize=TEXT_PT, fontweight="bold")


def amplitude_colours(n):
    """``n`` colours for ``n`` amplitudes in order: viridis, evenly spaced by rank, short of its palest yellow."""
    return [matplotlib.colormaps["viridis"](x) for x in np.linspace(0.0, 0.9, n)]


def heading(text):
    """A legend entry with no mark: ``text`` as a heading of the entries under it (``column_legend``)."""
    return plt.Line2D([], [], linestyle="", label=text)


def column_legend(fig, columns, headings, **kwargs):
    """A figure legend of ``columns`` (lists of handles), one column each, padded to one height.

    Entries whose label is in ``headings`` are set bold. ``kwargs`` go to fig.legend.
    """
    rows = max(len(c) for c in columns)
    handles = [h for c in columns for h in [*c, *[heading(" ")] * (rows - len(c))]]
    legend = fig.legend(handles=handles, ncol=len(columns), **kwargs)
    for text in legend.get_texts():
        if text.get_text() in headings:
            text.set_fontweight("bold")
    return legend


def legend_headroom(ax, lo, hi, log=False, texts=()):
    """Set the y limits from ``lo`` so that the data up to ``hi`` lies under a band as tall as the legend.

    A legend at the top of ``ax`` then covers no data wherever the curves run
    below ``hi``. ``texts``: (text, level) pairs, annotations drawn above a
    data level, kept under the band too. Measured on the laid-out figure, so
    called once every panel is drawn; twice, as the new limits' tick labels
    may move the layout a little.
    """
    if ax.get_legend() is None or not hi > lo:
        return
    scale = np.log10 if log else float
    for _ in range(2):
        ax.figure.canvas.draw()
        height = ax.bbox.height
        # the share under the band; a legend taller than most of the panel is the layout check's to name
        below = max(1.0 - ax.get_legend().get_window_extent().height / height - 0.03, 0.25)
        span = (scale(hi) - scale(lo)) / below
        for text, level in texts:
            # the text's top above its level [px], which the limits do not change
            rise = text.get_window_extent().y1 - ax.transData.transform((0.0, level))[1]
            span = max(span, (scale(level) - scale(lo)) / max(below - rise / height - 0.02, 0.1))
        ax.set_ylim(lo, 10 ** (scale(lo) + span) if log else lo + span)


def figure(height_in, **kwargs):
    """A column-wide figure ``height_in`` inches tall (constrained layout)."""
    return plt.figure(figsize=(COLUMN_IN, height_in), layout="constrained", **kwargs)


def page_figure(height_in, **kwargs):
    """A page-wide figure ``height_in`` inches tall, printed at PAGE_PT (its ``print_width_pt``)."""
    fig = plt.figure(figsize=(PAGE_PT / 72, height_in), layout="constrained", **kwargs)
    fig.print_width_pt = PAGE_PT  # what tests/legibility.py scales its text to
    return fig


def headline_gain(results, model):
    """The gain definition of Table II's reproduction (results/table2.csv): the paper's stated one, both models."""
    t = read_columns(Path(results) / "table2.csv")
    return str(t["gain_definition"][t["model"] == model][0])


def by_gain_definition(results, model, stem, draw_one):
    """{stem_<definition>: draw_one(definition)} for each GAIN_DEFINITIONS, and stem: the headline's.

    The headline (``headline_gain``) is that definition's figure itself,
    which ``main`` writes under both names.
    """
    figures = {f"{stem}_{gain}": draw_one(gain) for gain in GAIN_DEFINITIONS}
    figures[stem] = figures[f"{stem}_{headline_gain(results, model)}"]
    return figures


# savefig's arguments: no timestamps, no software stamps (byte-reproducible)
PDF_SAVE = {"metadata": {"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None}}


def _save(fig, path, **kwargs):
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix[1:], **kwargs)


def png_of_pdf(pdf_bytes):
    """The PNG of a one-page PDF, rendered at PNG_DPI by PDFium (no metadata beyond its dpi).

    The PNG is the PDF rasterised, so that it shows what the PDF shows, and
    matplotlib's Agg need not draw the whole figure a second time (make
    bench times the two).
    """
    document = pypdfium2.PdfDocument(pdf_bytes)
    try:
        image = document[0].render(scale=PNG_DPI / 72).to_pil()
    finally:
        document.close()
    out = io.BytesIO()
    image.save(out, format="png", dpi=(PNG_DPI, PNG_DPI), compress_level=PNG_COMPRESSION)
    return out.getvalue()


def _save_png(pdf, png):
    write_output(png, png_of_pdf(pdf.read_bytes()))


def block_difference(png_a, png_b, block=16):
    """The mean absolute grey difference [0-255] of two PNGs over ``block`` x ``block`` pixel blocks, over their common top-left area.

    How far two renderings of one figure differ: PDFium's and Agg's measure
    text apart (a legend's box moves by a pixel or two), which whole blocks
    average out and a different picture does not.
    """
    from PIL import Image

    a, b = (np.asarray(Image.open(io.BytesIO(p)).convert("L"), dtype=float) for p in (png_a, png_b))
    rows, cols = (min(a.shape[i], b.shape[i]) // block for i in (0, 1))
    a, b = (x[: rows * block, : cols * block].reshape(rows, block, cols, block).mean(axis=(1, 3)) for x in (a, b))
    return float(np.abs(a - b).mean())


def _copy_saved(figs, saved_stem, stem):
    """Write stem.pdf and stem.png as copies of the saved_stem files that ``save`` wrote."""
    for ext in ("pdf", "png"):
        write_output(Path(figs) / f"{stem}.{ext}", (Path(figs) / f"{saved_stem}.{ext}").read_bytes())


def lay_out(fig):
    """Run the figure's layout engine once, as savefig runs it for a PDF, and keep that layout (no engine left).

    savefig runs the engine inside a first draw of the whole figure, its
    renderer disabled: a pass over every artist that only the layout needs.
    Run here on a PDF canvas, which measures the text as that savefig does,
    the layout is the same (the files are byte-identical) without that pass.
    """
    engine = fig.get_layout_engine()
    if engine is None:
        return
    dpi, canvas = fig.dpi, fig.canvas
    FigureCanvasPdf(fig)  # the figure's canvas while the engine runs
    try:
        engine.execute(fig)
    finally:
        fig.dpi = dpi  # the PDF canvas sets 72
        fig.set_canvas(canvas)
    # No engine at all, not "none" (a placeholder): savefig would otherwise
    # draw the figure a first time, its renderer disabled, for an engine that
    # does nothing.
    fig.set_layout_engine(None)


def save(fig, figs, stem):
    """Write stem.pdf and stem.png into ``figs``; return their names.

    The layout is computed once (``lay_out``); the PNG is the PDF rendered (``png_of_pdf``).
    """
    figs = Path(figs)
    lay_out(fig)
    _save(fig, figs / f"{stem}.pdf", **PDF_SAVE)
    _save_png(figs / f"{stem}.pdf", figs / f"{stem}.png")
    plt.close(fig)
    return [f"{stem}.pdf", f"{stem}.png"]


def main(draw, argv=None):
    """Run a figure stage: load params, draw, save atomically, report one line.

    ``draw(params, results)`` returns {stem: Figure} (written as stem.pdf and
    stem.png) and {file name: text} for tables and reports; what it writes
    must be what the module declares (pipeline.build.graph).
    """
    args = parse_args(("PARAMS", "RESULTS", "FIGS"), argv)
    params = load_or_exit(args.params)
    figs = Path(args.figs)
    items = draw(params, Path(args.results))
    names = [f"{stem}.{ext}" for stem, item in items.items() if not isinstance(item, str) for ext in ("pdf", "png")] + [
        name for name, item in items.items() if isinstance(item, str)
    ]
    path = draw.__globals__["__file__"]  # the defining module, however it was run (python -m, runpy)
    check_outputs(path, names, graph.declared_outputs(path))
    figs.mkdir(parents=True, exist_ok=True)
    saved = {}  # id(figure) -> the stem it was written as
    for key, item in items.items():
        if isinstance(item, str):
            write_output(figs / key, item)
        elif id(item) in saved:  # one figure under a second name: its bytes again, not a second rendering
            _copy_saved(figs, saved[id(item)], key)
        else:
            save(item, figs, key)
            saved[id(item)] = key
    print(f"wrote {', '.join(str(figs / n) for n in names)} in {time.perf_counter() - STARTED:.2f} s")
