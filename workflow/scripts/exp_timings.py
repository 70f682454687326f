"""Snakemake: seconds per experiment part from the benchmark files (rule exp_timings)."""

from hab.core.joblog import job_log
from hab.experiments.stages import run_benchmark_summary

with job_log(snakemake.log[0]):
    print(run_benchmark_summary(snakemake.params.files, snakemake.output[0]).to_string(index=False))
