"""Snakemake (rule forecast_cube): the month's ERA5 forecast cube at the synthetic cube's times."""

import contextlib
import logging

from hab.core.config import from_dict
from hab.winds.cube import write_cube
from hab.winds.forecast import build_forecast_cube

cfg = from_dict(snakemake.config)
with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    logging.basicConfig(stream=log, level=logging.INFO, force=True)
    ds = build_forecast_cube(snakemake.input.era5, snakemake.input.synthetic, cfg)
    write_cube(ds, snakemake.output[0])
    print(ds)
