"""Snakemake: every month's hyperparameter importances, table and figure (rule exp_tuning_importance)."""

import contextlib

from hab.experiments.importance import run_importance_table

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    table = run_importance_table(list(snakemake.input), snakemake.output.table, snakemake.output.figure)
    print(table.to_string(index=False))
