"""Snakemake (rule real_train): one calendar month's DQN on its training years joined along time."""

import contextlib
import dataclasses
import logging

from hab.core.config import from_dict
from hab.experiments.real_winds import train_past_years

with open(snakemake.log[0], "a") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    logging.basicConfig(stream=log, level=logging.INFO, format="%(asctime)s %(name)s: %(message)s", force=True)
    cfg = from_dict(snakemake.config)
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, torch_threads=snakemake.threads))
    cubes = dict(zip(snakemake.params.months, zip(snakemake.input.synthetic, snakemake.input.forecast, strict=True),
                     strict=True))
    train_past_years(cfg, cubes, snakemake.output.model, snakemake.output.curve, snakemake.params.checkpoints,
                     calendar=snakemake.wildcards.calendar, seed_index=int(snakemake.wildcards.seed))
