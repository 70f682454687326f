"""Snakemake: evaluate one policy (a baseline, one seed's trained model, or every seed's models as one
ensemble) on one month (rules evaluate_*)."""

import contextlib

from hab.core.config import from_dict
from hab.evaluation.episodes import run_evaluate

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    policy = snakemake.wildcards.get("policy", "dqn")
    df = run_evaluate(
        snakemake.wildcards.month,
        policy,
        from_dict(snakemake.config),
        snakemake.input.synthetic,
        snakemake.input.forecast,
        snakemake.output[0],
        model_path=list(snakemake.input.get("models", [])) or snakemake.input.get("model") or None,
    )
    counted = df["counted"].to_numpy(bool)
    print(f"{len(df)} episodes ({counted.sum()} counted), mean TWR50 {df['twr50'][counted].mean():.3f} counted, "
          f"{df['twr50'].mean():.3f} all -> {snakemake.output[0]}")
