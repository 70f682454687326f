"""Snakemake: one results table as the report's HTML page (hab.report.html.render_table)."""

import contextlib

from hab.report.html import render_table

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    render_table(snakemake.input[0], snakemake.output[0], snakemake.params.title)
