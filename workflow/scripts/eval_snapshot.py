"""Snakemake: the simulator's Figure-1 view of the best DQN evaluation episode (rule simulator_snapshot)."""

import contextlib

from hab.core.config import from_dict
from hab.report.plots.results import run_snapshot

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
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
