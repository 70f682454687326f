"""Snakemake (rule synthetic_cube): the month's synthetic wind cube from its canonical soundings."""

from hab.core.config import from_dict
from hab.core.joblog import job_log
from hab.winds.cube import write_cube
from hab.winds.synthetic import build_synthetic_cube

cfg = from_dict(snakemake.config)
with job_log(snakemake.log[0], log_format="plain"):
    ds = build_synthetic_cube(snakemake.input.manifest, snakemake.wildcards.month, cfg)
    write_cube(ds, snakemake.output[0])
    print(ds)
