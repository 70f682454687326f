"""Snakemake: the learning-curve figure of one month, every training seed (rule learning_curve_figure)."""

import contextlib

from hab.report.plots.training import plot_learning_curve_files

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    plot_learning_curve_files(list(snakemake.input), snakemake.output[0], snakemake.wildcards.month)
