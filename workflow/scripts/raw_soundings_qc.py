"""Snakemake (rule soundings_qc): the soundings' QC table and figure from the months' manifests."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.report.plots.soundings import plot_soundings_qc
from hab.sources.raw import flight_layer, write_qc_table

cfg = from_dict(snakemake.config)
with job_log(snakemake.log[0]):
    table, tops = write_qc_table(list(snakemake.input), snakemake.params.months, snakemake.output.table)
    plot_soundings_qc(table, tops, flight_layer(cfg), snakemake.output.figure)
    print(table.to_string(index=False))
