"""Snakemake: the rewards table and figure (rule exp_rewards)."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.experiments.stages import run_rewards

with job_log(snakemake.log[0]):
    cfg = from_dict(snakemake.config)
    table = run_rewards(snakemake.params.paths, snakemake.output.table, snakemake.output.figure, cfg.source,
                        reference=cfg.sim.reward)
    print(table.to_string(index=False))
