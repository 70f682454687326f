"""Snakemake: one month's importance study and its parameter importances (rule exp_tune)."""

import contextlib
import dataclasses
import logging

from hab.core.config import from_dict
from hab.experiments.importance import run_importance

with open(snakemake.log[0], "a") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    logging.basicConfig(stream=log, level=logging.INFO, format="%(asctime)s %(name)s: %(message)s", force=True)
    cfg = from_dict(snakemake.config)
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, torch_threads=snakemake.threads))
    frame = run_importance(cfg, snakemake.wildcards.month, (snakemake.input.synthetic, snakemake.input.forecast),
                           snakemake.output[0], study=snakemake.params.study)
    print(frame.to_string(index=False))
