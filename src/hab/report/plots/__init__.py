"""hab.report.plots: the figures, one module per stage (winds, score, training, results, experiments)."""
