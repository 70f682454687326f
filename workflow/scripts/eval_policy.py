"""Snakemake: evaluate one policy on one month's evaluation episodes (rule evaluate)."""

import contextlib

from hab.config import from_dict
from hab.evaluate import run_evaluate

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    df = run_evaluate(
        snakemake.wildcards.month,
        snakemake.wildcards.policy,
        from_dict(snakemake.config),
        snakemake.input.synthetic,
        snakemake.input.forecast,
        snakemake.output[0],
        model_path=snakemake.input.get("model") or None,
    )
    print(f"{len(df)} episodes, mean TWR50 {df['twr50'].mean():.3f} -> {snakemake.output[0]}")
