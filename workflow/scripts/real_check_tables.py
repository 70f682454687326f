"""Snakemake: the real-data check's tables (hab.score.real_check)."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.score.real_check import run_real_check

with job_log(snakemake.log[0]):
    run_real_check(from_dict(snakemake.config), snakemake.output.pages, snakemake.output.climatology,
                   snakemake.output.compare, snakemake.output.era5)
