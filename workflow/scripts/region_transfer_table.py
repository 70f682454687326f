"""Snakemake: every region's models in every region, and the regions' forecast scores (rule region_transfer_table)."""

from hab.core.joblog import job_log
from hab.evaluation.transfer import run_region_transfer_table
from hab.report.plots.results import plot_region_transfer

with job_log(snakemake.log[0]):
    files = {(t, f, m, p): paths for t, f, m, p, paths in snakemake.params.files}
    scores = dict(zip(snakemake.params.regions, zip(snakemake.input.scores[::2], snakemake.input.scores[1::2])))
    table, score_table = run_region_transfer_table(files, scores, snakemake.output.table, snakemake.output.scores)
    plot_region_transfer(table, snakemake.output.figure, snakemake.config["source"])
    print(table.to_string(index=False))
    print(score_table.to_string(index=False))
