"""Snakemake: one month of ERA5 (rule era5)."""

import contextlib

from hab.core.config import from_dict
from hab.sources.raw import build_era5_month

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    build_era5_month(from_dict(snakemake.config), snakemake.wildcards.month, snakemake.output[0])
