"""Snakemake (rule forecast_cube): the month's ERA5 forecast cube at the synthetic cube's times."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.winds.cube import write_cube
from hab.winds.forecast import build_forecast_cube

cfg = from_dict(snakemake.config)
with job_log(snakemake.log[0], log_format="plain"):
    ds = build_forecast_cube(snakemake.input.era5, snakemake.input.synthetic, cfg)
    write_cube(ds, snakemake.output[0])
    print(ds)
