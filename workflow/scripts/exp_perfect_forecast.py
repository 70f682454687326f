"""Snakemake: the perfect-forecast table and figure (rule exp_perfect_forecast)."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.experiments.stages import run_perfect_forecast

with job_log(snakemake.log[0]):
    table = run_perfect_forecast(snakemake.params.paths, from_dict(snakemake.config), snakemake.output.table,
                                 snakemake.output.figure)
    print(table.to_string(index=False))
