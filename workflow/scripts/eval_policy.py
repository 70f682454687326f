"""Snakemake: evaluate one policy on one month (rules evaluate_*): a baseline, every training seed's
model of a learned policy (one output file per seed, in one job), or every seed's models as one
ensemble."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.evaluation import registry
from hab.evaluation.episodes import run_evaluate_each

with job_log(snakemake.log[0]):
    policy = snakemake.wildcards.get("policy", "dqn")
    models = list(snakemake.input.get("models", []))
    if registry.get(policy).per_seed:  # each seed's model to its own file
        runs = list(zip(models, snakemake.output, strict=True))
    else:
        runs = [(models or None, snakemake.output[0])]
    frames = run_evaluate_each(
        snakemake.wildcards.month, policy, from_dict(snakemake.config), snakemake.input.synthetic,
        snakemake.input.forecast, runs,
    )
    for (_, out), df in zip(runs, frames, strict=True):
        counted = df["counted"].to_numpy(bool)
        print(f"{len(df)} episodes ({counted.sum()} counted), mean TWR50 {df['twr50'][counted].mean():.3f} counted, "
              f"{df['twr50'].mean():.3f} all -> {out}")
