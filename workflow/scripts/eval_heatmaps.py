"""Snakemake: TWR50 against forecast score heatmaps of the DQN episodes (the paper's Fig. 6)."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.report.plots.results import run_heatmaps

with job_log(snakemake.log[0]):
    maps = run_heatmaps(snakemake.params.months, list(snakemake.input), snakemake.output[0], from_dict(snakemake.config))
    for month, hm in maps.items():
        print(f"{month}: {hm.n_scored} episodes with score > 0, {hm.n_used} in shown bins")
