"""Snakemake: one month of soundings and its manifest (rule soundings); the summary also goes to the terminal."""

from pathlib import Path

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.sources.raw import build_soundings_month, fetcher_for, summary

cfg = from_dict(snakemake.config)
month = snakemake.wildcards.month
with job_log(snakemake.log[0]):
    manifest = build_soundings_month(cfg, month, Path(snakemake.output[0]).parent, fetcher_for(cfg))
print(summary(manifest, month))
