"""Snakemake: seconds per experiment part from the benchmark files (rule exp_timings)."""

import contextlib

from hab.experiments.stages import run_benchmark_summary

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    print(run_benchmark_summary(snakemake.params.files, snakemake.output[0]).to_string(index=False))
