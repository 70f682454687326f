"""Snakemake (rule synthetic_cube): the month's synthetic wind cube from its canonical soundings."""

import contextlib
import logging

from hab.core.config import from_dict
from hab.winds.cube import write_cube
from hab.winds.synthetic import build_synthetic_cube

cfg = from_dict(snakemake.config)
with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
    logging.basicConfig(stream=log, level=logging.INFO, force=True)
    ds = build_synthetic_cube(snakemake.input.manifest, snakemake.wildcards.month, cfg)
    write_cube(ds, snakemake.output[0])
    print(ds)
