"""Snakemake (rule real_cubes): the (truth, forecast) pair of the profile's observed-forecast mode."""

import contextlib
import logging

from hab.core.config import from_dict
from hab.winds.cube import write_cube
from hab.winds.observed_forecast import build_observed_forecast

cfg = from_dict(snakemake.config)
with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    logging.basicConfig(stream=log, level=logging.INFO, force=True)
    truth, forecast = build_observed_forecast(snakemake.input.truth, snakemake.input.manifest, cfg,
                                              cfg.real_winds.forecast)
    write_cube(truth, snakemake.output.synthetic)
    write_cube(forecast, snakemake.output.forecast)
    print(forecast)
