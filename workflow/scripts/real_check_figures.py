"""Snakemake: the real-data check's figures (hab.report.plots.real_check)."""

from hab.core.joblog import job_log
from hab.report.plots.real_check import plot_real_check_files

with job_log(snakemake.log[0]):
    plot_real_check_files(snakemake.input.compare, snakemake.input.era5, snakemake.output.compare,
                          snakemake.output.era5)
