"""Snakemake: the plan of the raw downloads (rule raw_plan); reads only, asks no service."""

from hab.core.config import from_dict
from hab.core.io import write_text_atomic
from hab.sources.plan import format_plan, raw_plan

text = format_plan(raw_plan(from_dict(snakemake.config)))
write_text_atomic(snakemake.log[0], text)
write_text_atomic(snakemake.output[0], text)
