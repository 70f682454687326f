"""Snakemake: train one month's model of one seed under an experiment variant's config (rule exp_train)."""

from hab.agents.train import train_month
from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.experiments.stages import variant_config

with job_log(snakemake.log[0], append=True, log_format="timed"):
    cfg = variant_config(from_dict(snakemake.config), snakemake.wildcards.variant)
    cfg = cfg.with_("train.torch_threads", snakemake.threads)
    train_month(
        cfg,
        snakemake.wildcards.month,
        snakemake.output.model,
        snakemake.output.curve,
        snakemake.params.checkpoints,
        seed_index=int(snakemake.wildcards.seed),
        cubes=(snakemake.input.synthetic, snakemake.input.forecast),
    )
