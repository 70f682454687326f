"""Snakemake (rule real_soundings): one month's held UWyo page into the month's sounding folder and manifest."""

from pathlib import Path

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.sources.held_pages import import_month_page

with job_log(snakemake.log[0], log_format="plain"):
    import_month_page(from_dict(snakemake.config), snakemake.input.page, snakemake.wildcards.month,
                      Path(snakemake.output[0]).parent)
