"""Snakemake: TWR50 per month and policy with 95 % intervals (rule policies_figure)."""

import contextlib

from hab.report.plots.results import plot_policies_file

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    plot_policies_file(snakemake.input[0], snakemake.output[0], snakemake.config["source"])
