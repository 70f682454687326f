"""Snakemake (rule model_variation): ERA5-vs-synthetic differences by month and pressure level."""

from hab.core.joblog import job_log
from hab.winds.variation import model_variation_table, write_table

with job_log(snakemake.log[0]):
    table = model_variation_table(
        list(snakemake.params.months), list(snakemake.input.synthetic), list(snakemake.input.forecast)
    )
    write_table(table, snakemake.output[0])
    print(table.to_string(index=False))
