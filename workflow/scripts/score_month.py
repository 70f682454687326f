"""Snakemake: score one month's random windows in the forecast and synthetic cubes."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.score.tables import run_score_month

with job_log(snakemake.log[0]):
    df = run_score_month(
        snakemake.input.forecast,
        snakemake.input.synthetic,
        snakemake.output[0],
        from_dict(snakemake.config),
        snakemake.wildcards.month,
    )
    print(f"{len(df)} samples -> {snakemake.output[0]}")
