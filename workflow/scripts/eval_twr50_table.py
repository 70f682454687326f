"""Snakemake: the paper's Table 5, the DQN's TWR50 and forecast score per month (rule twr50_table)."""

from hab.core.joblog import job_log
from hab.evaluation.tables import run_twr50_table

with job_log(snakemake.log[0]):
    print(run_twr50_table(dict(snakemake.params.files), snakemake.output[0]).to_string(index=False))
