"""Snakemake: rerun and draw the DQN flights with the highest TWR50 per month (paper Fig. 7)."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.report.plots.results import run_trajectories

with job_log(snakemake.log[0]):
    flights = run_trajectories(
        snakemake.params.months,
        list(snakemake.input.evals),
        list(snakemake.input.models),
        list(snakemake.input.synthetic),
        list(snakemake.input.forecast),
        snakemake.output[0],
        from_dict(snakemake.config),
    )
    for month, fl in flights.items():
        print(month, "episodes", [f.seed for f in fl], "TWR50", [round(f.twr50, 3) for f in fl])
