"""Snakemake: the README's results table from policies.csv (rule summary)."""

from hab.core.joblog import job_log
from hab.evaluation.tables import run_summary

with job_log(snakemake.log[0]):
    print(run_summary(snakemake.input[0], snakemake.output[0], snakemake.config["source"]))
