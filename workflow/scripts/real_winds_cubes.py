"""Snakemake (rule real_cubes): the (truth, forecast) pair of the profile's observed-forecast mode."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.winds.cube import write_cube
from hab.winds.observed_forecast import build_observed_forecast

cfg = from_dict(snakemake.config)
with job_log(snakemake.log[0], log_format="plain"):
    truth, forecast = build_observed_forecast(snakemake.input.truth, snakemake.input.manifest, cfg,
                                              cfg.real_winds.forecast)
    write_cube(truth, snakemake.output.synthetic)
    write_cube(forecast, snakemake.output.forecast)
    print(forecast)
