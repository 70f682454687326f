"""Snakemake: every policy per month with CIs and paired differences (rule policies_table)."""

from hab.core.joblog import job_log
from hab.evaluation.tables import run_policies_table

with job_log(snakemake.log[0]):
    files = {(m, p): paths for m, p, paths in snakemake.params.files}
    print(run_policies_table(files, snakemake.output[0]).to_string(index=False))
