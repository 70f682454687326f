"""Snakemake (rule real_truth_cube): a real month's truth cube from its soundings, after the days check."""

import contextlib
import logging

from hab.core.config import from_dict
from hab.winds.cube import write_cube
from hab.winds.observed_forecast import check_ascent_days
from hab.winds.synthetic import build_synthetic_cube

cfg = from_dict(snakemake.config)
with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    logging.basicConfig(stream=log, level=logging.INFO, force=True)
    month = snakemake.wildcards.month
    check_ascent_days(snakemake.input.manifest, month, cfg.real_winds.min_ascent_days)
    ds = build_synthetic_cube(snakemake.input.manifest, month, cfg, progress=False)
    write_cube(ds, snakemake.output[0])
    print(ds)
