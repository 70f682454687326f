"""Snakemake: one month of ERA5 (rule era5)."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.sources.raw import build_era5_month

with job_log(snakemake.log[0]):
    build_era5_month(from_dict(snakemake.config), snakemake.wildcards.month, snakemake.output[0])
