"""Snakemake: the zero-score (Table 3) and mean-score (Table 4) tables of all months."""

import contextlib

from hab.score.tables import run_tables

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    run_tables(dict(zip(snakemake.params.months, snakemake.input)), snakemake.output.zero, snakemake.output.mean,
               snakemake.params.table_filter)
