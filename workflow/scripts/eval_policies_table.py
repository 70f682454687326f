"""Snakemake: mean and SD of TWR25/50/75 per month and policy (rule policies_table)."""

import contextlib

from hab.evaluate import run_policies_table

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    print(run_policies_table(list(snakemake.input), snakemake.output[0]).to_string(index=False))
