"""Figure stages: one module per paper figure or table, drawn from results/ only; and the report.

A figure module declares its LABEL (or FIGURES) and READS, and runs as
``python -m pipeline.figures.<name> PARAMS RESULTS FIGS``. It reads what the
stages wrote and may import every layer but tools/; style holds what every
figure shares.
"""
