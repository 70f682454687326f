"""Snakemake: an Optuna study of one month's DQN hyperparameters (rule tune)."""

from hab.agents.tune import tune_month
from hab.core.config import from_dict
from hab.core.joblog import job_log

with job_log(snakemake.log[0], append=True, log_format="timed"):
    cfg = from_dict(snakemake.config)
    cfg = cfg.with_("train.torch_threads", snakemake.threads)
    tune_month(
        cfg,
        snakemake.wildcards.month,
        snakemake.params.storage,
        snakemake.params.study,
        snakemake.params.trials,
        cubes=(snakemake.input.synthetic, snakemake.input.forecast),
        out_yaml=snakemake.output[0],
    )
