"""Stage: results/README.md, the index of every file the stages write there.

One row per group of files, from each stage's own declaration
(pipeline.build.graph): adding a stage adds its row.
"""

from pipeline.build import graph, stage

INDEX = True
WRITES = {"README.md": "this index"}
READS = ()

INTRO = """
# results/

Data written by `make all`; nothing here is edited by hand. With
`make all OUT=dir` the same files land in `dir/results/`, this index
(written from the stage modules' declarations, pipeline/build/graph.py) with them.
"""
OUTRO = """
The `.npy` file is numpy's own format (`numpy.load`), written without a
timestamp. Columns carry their units in their names (`_rad`, `_Nm`, `_Nm_per_rad`, `_Hz`).
Floats are written as the shortest string that round-trips, so the same
inputs give byte-identical files (all but the recording, whose chunk ids are
random).
"""


def build(params):
    return {"README.md": graph.readme("results", INTRO, OUTRO)}


if __name__ == "__main__":
    stage.main(build)
