"""Snakemake: the filtered Forecast Score distributions of every month (Figure 5)."""

import contextlib

from hab.report.plots.score import plot_score_files

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    plot_score_files(dict(zip(snakemake.params.months, snakemake.input)), snakemake.output[0])
