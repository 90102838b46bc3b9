"""The build machinery: what turns the stage modules into ``make all``.

The build graph (read from the stages' declarations, on the system Python,
before .venv exists), the stage runner every stage shares (command line,
atomic writes, reports), the fork server that runs stages from a warm
process, and Markdown pieces the reports share. It imports the model only
(for the names and the paper's numbering), so nothing here needs a solver.
"""
