"""Snakemake: score one month's random windows in the forecast and synthetic cubes."""

import contextlib

from hab.core.config import from_dict
from hab.score.tables import run_score_month

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    df = run_score_month(
        snakemake.input.forecast,
        snakemake.input.synthetic,
        snakemake.output[0],
        from_dict(snakemake.config),
        snakemake.wildcards.month,
    )
    print(f"{len(df)} samples -> {snakemake.output[0]}")
