"""Snakemake: one month's importance study and its parameter importances (rule exp_tune)."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.experiments.importance import run_importance

with job_log(snakemake.log[0], append=True, log_format="timed"):
    cfg = from_dict(snakemake.config)
    cfg = cfg.with_("train.torch_threads", snakemake.threads)
    frame = run_importance(cfg, snakemake.wildcards.month, (snakemake.input.synthetic, snakemake.input.forecast),
                           snakemake.output[0], study=snakemake.params.study)
    print(frame.to_string(index=False))
