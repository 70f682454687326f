"""Snakemake: the perfect-forecast table and figure (rule exp_perfect_forecast)."""

import contextlib

from hab.core.config import from_dict
from hab.experiments.stages import run_perfect_forecast

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    table = run_perfect_forecast(snakemake.params.paths, from_dict(snakemake.config), snakemake.output.table,
                                 snakemake.output.figure)
    print(table.to_string(index=False))
