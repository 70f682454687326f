"""Snakemake (rule real_train): one calendar month's DQN on its training years joined along time."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.experiments.real_winds import train_past_years

with job_log(snakemake.log[0], append=True, log_format="timed"):
    cfg = from_dict(snakemake.config)
    cfg = cfg.with_("train.torch_threads", snakemake.threads)
    cubes = dict(zip(snakemake.params.months, zip(snakemake.input.synthetic, snakemake.input.forecast, strict=True),
                     strict=True))
    train_past_years(cfg, cubes, snakemake.output.model, snakemake.output.curve, snakemake.params.checkpoints,
                     calendar=snakemake.wildcards.calendar, seed_index=int(snakemake.wildcards.seed))
