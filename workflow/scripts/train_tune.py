"""Snakemake: an Optuna study of one month's DQN hyperparameters (rule tune)."""

import contextlib
import dataclasses
import logging

from hab.agents.tune import tune_month
from hab.core.config import from_dict

with open(snakemake.log[0], "a") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    logging.basicConfig(stream=log, level=logging.INFO, format="%(asctime)s %(name)s: %(message)s", force=True)
    cfg = from_dict(snakemake.config)
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, torch_threads=snakemake.threads))
    tune_month(
        cfg,
        snakemake.wildcards.month,
        snakemake.params.storage,
        snakemake.params.study,
        snakemake.params.trials,
        cubes=(snakemake.input.synthetic, snakemake.input.forecast),
        out_yaml=snakemake.output[0],
    )
