"""What every figure stage shares: size, style, reading results, saving.

A figure module defines ``draw(params, results) -> {stem: Figure}`` and
ends with ``style.main(draw)``; it is run as
``python -m pipeline.figures.NAME PARAMS RESULTS FIGS`` and writes each
figure as FIGS/stem.pdf (vector) and FIGS/stem.png (PNG_DPI), atomically
and byte-reproducibly (no timestamps, no software stamps). It only reads
results/: no figure runs a solver.
"""

import os
import sys
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline import STARTED  # noqa: E402
from pipeline.params import load_or_exit  # noqa: E402
from pipeline.stage import publish, read_csv, write_atomic  # noqa: E402

COLUMN_IN = 3.5  # IEEE column width
PAGE_IN = 7.16  # IEEE two-column (page) width, for the multi-panel figures beyond the paper
PNG_DPI = 300
RC = {
    "font.size": 8,
    "axes.labelsize": 8,
    "legend.fontsize": 7,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "lines.linewidth": 1.0,
    "axes.grid": True,
    "grid.linewidth": 0.4,
    "grid.alpha": 0.5,
    "pdf.fonttype": 42,
    "savefig.bbox": "standard",
}
plt.rcParams.update(RC)


def figure(height_in, **kwargs):
    """A column-wide figure ``height_in`` inches tall (constrained layout)."""
    return plt.figure(figsize=(COLUMN_IN, height_in), layout="constrained", **kwargs)


def columns(path):
    """{header: ndarray} of a results CSV; numeric columns as float."""
    out = {}
    for name, values in read_csv(path).items():
        try:
            out[name] = np.array(values, dtype=float)
        except ValueError:
            out[name] = np.array(values)
    return out


def headline_gain(results, model):
    """The gain definition of Table II's reproduction (results/table2.csv): the paper's stated one, both models."""
    t = columns(Path(results) / "table2.csv")
    return str(t["gain_definition"][t["model"] == model][0])


def _save(fig, path, **kwargs):
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        fig.savefig(tmp, format=path.suffix[1:], **kwargs)
        publish(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def save(fig, figs, stem):
    """Write stem.pdf and stem.png into ``figs``; return their names."""
    figs = Path(figs)
    _save(fig, figs / f"{stem}.pdf", metadata={"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None})
    _save(fig, figs / f"{stem}.png", dpi=PNG_DPI, metadata={"Software": None})
    plt.close(fig)
    return [f"{stem}.pdf", f"{stem}.png"]


def _run(argv, write):
    """Parse PARAMS RESULTS FIGS, call write(params, results, figs) -> names, report."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 3:
        print(f"usage: python -m pipeline.figures.{Path(sys.argv[0]).stem} PARAMS RESULTS FIGS", file=sys.stderr)
        sys.exit(2)
    params = load_or_exit(argv[0])
    names = write(params, Path(argv[1]), Path(argv[2]))
    print(f"wrote {', '.join(str(Path(argv[2]) / n) for n in names)} in {time.perf_counter() - STARTED:.2f} s")


def main(draw, argv=None):
    """Run a figure stage: load params, draw, save atomically, report one line."""

    def write(params, results, figs):
        return [name for stem, fig in draw(params, results).items() for name in save(fig, figs, stem)]

    _run(argv, write)


def main_text(build, argv=None):
    """Run a text stage of paper_figs/: ``build(params, results) -> {name: text}``."""

    def write(params, results, figs):
        outputs = build(params, results)
        for name, text in outputs.items():
            write_atomic(figs / name, text)
        return list(outputs)

    _run(argv, write)
