"""Snakemake: the transfer table and figure (rule exp_transfer)."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.experiments.stages import run_transfer

with job_log(snakemake.log[0]):
    table = run_transfer(snakemake.params.paths, snakemake.output.table, snakemake.output.figure,
                         from_dict(snakemake.config).source)
    print(table.to_string(index=False))
