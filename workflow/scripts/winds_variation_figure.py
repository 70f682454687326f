"""Snakemake (rule model_variation_figure): mean and SD of the model variation by level and month."""

import contextlib

import pandas as pd

from hab.report.plots.winds import plot_model_variation

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    plot_model_variation(pd.read_csv(snakemake.input[0], dtype={"month": str}), snakemake.output[0])
