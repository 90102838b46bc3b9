"""The numeric pipeline, in layers that data flows through, each a folder:

    model/    the paper's physics and the params file: the NSEE law, the
              linear SEA, the describing functions, units, budget, names
    solvers/  roots, the integrators and their compiled loops, shooting,
              the harmonic and first-harmonic balances, continuation
    stages/   one module per group of results/ files (``make all`` runs each)
    figures/  one module per figure or table of paper_figs/, and the report
    build/    what runs the stages: the build graph, the stage runner, the
              fork server
    tools/    command-line tools beside the build: bench, view, inverse
              design, the params check

A module imports from its own layer and those above it in this list, never
below (tests/test_build_graph.py checks), with three rules of their own: a
stage never imports another stage (what it hands on is a file), a figure
reads results/ and calls no solver, build/ imports model/ only; tools/ may
import anything.
"""

import time

# When the first pipeline module was imported: a stage's reported time
# includes its imports, which is what the user waits for.
STARTED = time.perf_counter()
