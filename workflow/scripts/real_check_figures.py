"""Snakemake: the real-data check's figures (hab.report.plots.real_check)."""

import contextlib

from hab.report.plots.real_check import plot_real_check_files

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    plot_real_check_files(snakemake.input.compare, snakemake.input.era5, snakemake.output.compare,
                          snakemake.output.era5)
