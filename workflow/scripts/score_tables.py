"""Snakemake: the zero-score (Table 3) and mean-score (Table 4) tables of all months."""

from hab.core.joblog import job_log
from hab.score.tables import run_tables

with job_log(snakemake.log[0]):
    run_tables(dict(zip(snakemake.params.months, snakemake.input)), snakemake.output.zero, snakemake.output.mean,
               snakemake.params.table_filter)
