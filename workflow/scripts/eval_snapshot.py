"""Snakemake: the simulator's Figure-1 view of the best DQN evaluation episode (rule simulator_snapshot)."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.report.plots.results import run_snapshot

with job_log(snakemake.log[0]):
    tr = run_snapshot(
        snakemake.params.months,
        list(snakemake.input.evals),
        list(snakemake.input.models),
        list(snakemake.input.synthetic),
        list(snakemake.input.forecast),
        snakemake.output[0],
        from_dict(snakemake.config),
    )
    print(f"episode {tr.seed}: TWR50 {tr.twr50:.3f} -> {snakemake.output[0]}")
