"""Snakemake: each month's models and the baselines on the same month of other years (rule other_years_table)."""

from hab.core.joblog import job_log
from hab.evaluation.transfer import run_other_years_table
from hab.report.plots.results import plot_policies_file

with job_log(snakemake.log[0]):
    files = {(m, t, p): paths for m, t, p, paths in snakemake.params.files}
    print(run_other_years_table(files, snakemake.output.table).to_string(index=False))
    plot_policies_file(snakemake.output.table, snakemake.output.figure, snakemake.config["source"],
                       title="Each month's models on the same month of other years")
