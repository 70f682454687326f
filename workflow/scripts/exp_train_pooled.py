"""Snakemake: train one model on every month at once (rule exp_train_pooled)."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.experiments.pooled import train_pooled

with job_log(snakemake.log[0], append=True, log_format="timed"):
    cfg = from_dict(snakemake.config)
    cfg = cfg.with_("train.torch_threads", snakemake.threads)
    cubes = dict(zip(snakemake.params.months, zip(snakemake.input.synthetic, snakemake.input.forecast, strict=True),
                     strict=True))
    train_pooled(cfg, cubes, snakemake.output.model, snakemake.output.curve, snakemake.params.checkpoints,
                 seed_index=int(snakemake.wildcards.seed))
