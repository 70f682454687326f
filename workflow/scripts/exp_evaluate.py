"""Snakemake: fly several models on one month's evaluation set (rules exp_evaluate, exp_transfer_evaluate,
region_transfer_evaluate: there the evaluation set is that of the region `params.region`)."""

import contextlib
import logging

from hab.core.config import from_dict
from hab.experiments.stages import run_evaluate_models, variant_config

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    logging.basicConfig(stream=log, level=logging.INFO, format="%(asctime)s %(name)s: %(message)s", force=True)
    cfg = variant_config(from_dict(snakemake.config), snakemake.params.variant)
    region = getattr(snakemake.params, "region", cfg.region.name)
    if region != cfg.region.name:
        cfg = cfg.for_region(region)
    run_evaluate_models(snakemake.wildcards.month, cfg, (snakemake.input.synthetic, snakemake.input.forecast),
                        list(snakemake.input.models), list(snakemake.output))
