"""Figure stages: one module per paper figure, drawing from results/ only."""
