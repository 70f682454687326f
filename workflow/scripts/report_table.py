"""Snakemake: one results table as the report's HTML page (hab.report.html.render_table)."""

from hab.core.joblog import job_log
from hab.report.html import render_table

with job_log(snakemake.log[0]):
    render_table(snakemake.input[0], snakemake.output[0], snakemake.params.title)
