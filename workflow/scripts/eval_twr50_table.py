"""Snakemake: the DQN's TWR50 and forecast score per month (paper Table 6; rule twr50_table)."""

import contextlib

from hab.evaluate import run_twr50_table

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    print(run_twr50_table(list(snakemake.input), snakemake.output[0]).to_string(index=False))
