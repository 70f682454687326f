"""Snakemake: the paper's Table 5, the DQN's TWR50 and forecast score per month (rule twr50_table)."""

import contextlib

from hab.evaluation.tables import run_twr50_table

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    print(run_twr50_table(dict(snakemake.params.files), snakemake.output[0]).to_string(index=False))
