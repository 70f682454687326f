"""Snakemake: the rewards table and figure (rule exp_rewards)."""

import contextlib

from hab.core.config import from_dict
from hab.experiments.stages import run_rewards

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    cfg = from_dict(snakemake.config)
    table = run_rewards(snakemake.params.paths, snakemake.output.table, snakemake.output.figure, cfg.source,
                        reference=cfg.sim.reward)
    print(table.to_string(index=False))
