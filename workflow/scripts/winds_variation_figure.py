"""Snakemake (rule model_variation_figure): mean and SD of the model variation by level and month."""

import pandas as pd

from hab.core.joblog import job_log
from hab.report.plots.winds import plot_model_variation

with job_log(snakemake.log[0]):
    plot_model_variation(pd.read_csv(snakemake.input[0], dtype={"month": str}), snakemake.output[0])
