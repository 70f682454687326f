"""Snakemake: train (or resume) one month's model of one training seed (rules train, and train_tuned
with the study's best parameters over the config)."""

from hab.agents.train import train_month
from hab.core.config import from_dict
from hab.core.joblog import job_log

with job_log(snakemake.log[0], append=True, log_format="timed"):
    cfg = from_dict(snakemake.config)
    if "best" in snakemake.input.keys():
        from hab.agents.tune import tuned_config

        cfg = tuned_config(cfg, snakemake.input.best)
    cfg = cfg.with_("train.torch_threads", snakemake.threads)
    train_month(
        cfg,
        snakemake.wildcards.month,
        snakemake.output.model,
        snakemake.output.curve,
        snakemake.params.checkpoints,
        tb_dir=snakemake.params.tensorboard,
        seed_index=int(snakemake.wildcards.seed),
        cubes=(snakemake.input.synthetic, snakemake.input.forecast),
    )
