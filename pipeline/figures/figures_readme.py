"""paper_figs/README.md: the index of every figure, table and report written there.

One row per figure or table module (its label and ``ABOUT``) and per
report, from each module's own declaration (pipeline.build.graph): adding a
figure module adds its row.
"""

from pipeline.build import graph
from pipeline.figures import style

INDEX = True
WRITES = {"README.md": "this index"}
READS = ()

INTRO = """
# paper_figs/

Figures, tables and the report, written by `make all` from `results/` only
(no figure runs a solver); nothing here is edited by hand. With
`make all OUT=dir` they land in `dir/paper_figs/`, this index (written from
the figure modules' declarations, pipeline/build/graph.py) with them.

Every figure is drawn at the width the paper includes its figures at
(`width=205pt`, 2.85 in): no text below 7 pt there, nothing cut off, no two
labels colliding (`tests/legibility.py` checks each figure, for the paper's
actuator and the test actuators); equations and figures are named by the
paper's printed numbers (`data/paper.toml`); colours are colour-blind safe
and told apart in grey by line style and marker too; multi-panel figures
carry (a), (b), ...
"""
OUTRO = """
`make test-viewer` (`tests/test_viewer.py`), not `make all`, adds `viewer/`:
`results/traces.rrd` in rerun's web viewer in headless Chromium
(`traces.png`, `stepped_sweeps.png`: the layout's two tabs once the data has
arrived, and `load_time.txt`: how long it took).

PDFs are vector; PNGs are 300 dpi. Both carry no timestamps, so the same
results give byte-identical files.
"""


def draw(params, results):
    return {"README.md": graph.readme("paper_figs", INTRO, OUTRO)}


if __name__ == "__main__":
    style.main(draw)
