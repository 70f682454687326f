"""Snakemake (rule real_twr50_table): the real-winds table, the seasonal ordering and their figure."""

from hab.core.joblog import job_log
from hab.evaluation.real_winds import run_real_tables
from hab.report.plots.real_winds import plot_seasonal_ordering

with job_log(snakemake.log[0]):
    paths = {(month, policy): list(ps) for month, policy, ps in snakemake.params.files}
    table, ordering = run_real_tables(paths, snakemake.params.test_years, snakemake.params.forecast,
                                      snakemake.output.table, snakemake.output.ordering)
    plot_seasonal_ordering(table, snakemake.output.figure, snakemake.params.forecast)
    print(ordering.to_string(index=False))
