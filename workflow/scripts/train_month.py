"""Snakemake: train (or resume) one month's DQN (rule train)."""

import contextlib
import dataclasses
import logging
from pathlib import Path

from hab.agents.train import train_month
from hab.config import from_dict

with open(snakemake.log[0], "a") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    logging.basicConfig(stream=log, level=logging.INFO, format="%(asctime)s %(name)s: %(message)s", force=True)
    cfg = from_dict(snakemake.config)
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, torch_threads=snakemake.threads))
    train_month(
        cfg,
        snakemake.wildcards.month,
        snakemake.output.model,
        snakemake.output.curve,
        snakemake.params.checkpoints,
        results_dir=Path(snakemake.input.synthetic).parents[2],
        tb_dir=snakemake.params.tensorboard,
    )
