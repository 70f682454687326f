"""Snakemake: the real-data check's tables (hab.score.real_check)."""

import contextlib

from hab.core.config import from_dict
from hab.score.real_check import run_real_check

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    run_real_check(from_dict(snakemake.config), snakemake.output.pages, snakemake.output.climatology,
                   snakemake.output.compare, snakemake.output.era5)
