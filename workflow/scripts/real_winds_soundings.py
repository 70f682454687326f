"""Snakemake (rule real_soundings): one month's held UWyo page into the month's sounding folder and manifest."""

import contextlib
import logging
from pathlib import Path

from hab.core.config import from_dict
from hab.sources.held_pages import import_month_page

with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    logging.basicConfig(stream=log, level=logging.INFO, force=True)
    import_month_page(from_dict(snakemake.config), snakemake.input.page, snakemake.wildcards.month,
                      Path(snakemake.output[0]).parent)
