"""Snakemake: TWR50 per month and policy with 95 % intervals (rule policies_figure)."""

from hab.core.joblog import job_log
from hab.report.plots.results import plot_policies_file

with job_log(snakemake.log[0]):
    plot_policies_file(snakemake.input[0], snakemake.output[0], snakemake.config["source"])
