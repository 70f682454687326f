"""Snakemake: the transfer table and figure (rule exp_transfer)."""

import contextlib

from hab.core.config import from_dict
from hab.experiments.stages import run_transfer

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    table = run_transfer(snakemake.params.paths, snakemake.output.table, snakemake.output.figure,
                         from_dict(snakemake.config).source)
    print(table.to_string(index=False))
