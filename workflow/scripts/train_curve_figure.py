"""Snakemake: the learning-curve figure of one month (rule learning_curve_figure)."""

import contextlib

from hab.plots.training import plot_learning_curve_file

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    plot_learning_curve_file(snakemake.input[0], snakemake.output[0], snakemake.wildcards.month)
