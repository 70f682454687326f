"""Snakemake: every month's hyperparameter importances, table and figure (rule exp_tuning_importance)."""

from hab.core.joblog import job_log
from hab.experiments.importance import run_importance_table

with job_log(snakemake.log[0]):
    table = run_importance_table(list(snakemake.input), snakemake.output.table, snakemake.output.figure)
    print(table.to_string(index=False))
