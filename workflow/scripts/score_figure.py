"""Snakemake: the filtered Forecast Score distributions of every month (Figure 5)."""

from hab.core.joblog import job_log
from hab.report.plots.score import plot_score_files

with job_log(snakemake.log[0]):
    plot_score_files(dict(zip(snakemake.params.months, snakemake.input)), snakemake.output[0])
