"""The stages of ``make all`` that write results/: one module per group of files.

Each declares at its top what it WRITES and READS (pipeline.build.graph
reads the declarations and writes the Makefile's rules) and runs as
``python -m pipeline.stages.<name> PARAMS RESULTS``. A stage imports the
model, the solvers and the stage runner (pipeline.build.stage), never
another stage: what one stage hands another is a file of results/. A
module here that declares no outputs is one stage's helper (its report
writer, steady_state_report).
"""
