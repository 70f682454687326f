"""Snakemake (rule real_truth_cube): a real month's truth cube from its soundings, after the days check."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.winds.cube import write_cube
from hab.winds.observed_forecast import check_ascent_days
from hab.winds.synthetic import build_synthetic_cube

cfg = from_dict(snakemake.config)
with job_log(snakemake.log[0], log_format="plain"):
    month = snakemake.wildcards.month
    check_ascent_days(snakemake.input.manifest, month, cfg.real_winds.min_ascent_days)
    ds = build_synthetic_cube(snakemake.input.manifest, month, cfg, progress=False)
    write_cube(ds, snakemake.output[0])
    print(ds)
