"""Snakemake: every policy per month with CIs and paired differences (rule policies_table)."""

import contextlib

from hab.evaluation.tables import run_policies_table

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    files = {(m, p): paths for m, p, paths in snakemake.params.files}
    print(run_policies_table(files, snakemake.output[0]).to_string(index=False))
