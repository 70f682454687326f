"""Snakemake: the README's results table from policies.csv (rule summary)."""

import contextlib

from hab.evaluation.tables import run_summary

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    print(run_summary(snakemake.input[0], snakemake.output[0], snakemake.config["source"]))
