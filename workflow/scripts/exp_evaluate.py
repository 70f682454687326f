"""Snakemake: fly several models on one month's evaluation set (rules exp_evaluate, exp_transfer_evaluate,
region_transfer_evaluate: there the evaluation set is that of the region `params.region`)."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.experiments.stages import run_evaluate_models, variant_config

with job_log(snakemake.log[0], log_format="timed"):
    cfg = variant_config(from_dict(snakemake.config), snakemake.params.variant)
    region = getattr(snakemake.params, "region", cfg.region.name)
    if region != cfg.region.name:
        cfg = cfg.for_region(region)
    run_evaluate_models(snakemake.wildcards.month, cfg, (snakemake.input.synthetic, snakemake.input.forecast),
                        list(snakemake.input.models), list(snakemake.output))
