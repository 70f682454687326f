"""Snakemake: one month of soundings and its manifest (rule soundings); the summary also goes to the terminal."""

import contextlib
from pathlib import Path

from hab.core.config import from_dict
from hab.sources.raw import build_soundings_month, fetcher_for, summary

cfg = from_dict(snakemake.config)
month = snakemake.wildcards.month
with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    manifest = build_soundings_month(cfg, month, Path(snakemake.output[0]).parent, fetcher_for(cfg))
print(summary(manifest, month))
