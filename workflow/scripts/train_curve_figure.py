"""Snakemake: the learning-curve figure of one month, every training seed (rule learning_curve_figure)."""

from hab.core.joblog import job_log
from hab.report.plots.training import plot_learning_curve_files

with job_log(snakemake.log[0]):
    plot_learning_curve_files(list(snakemake.input), snakemake.output[0], snakemake.wildcards.month)
