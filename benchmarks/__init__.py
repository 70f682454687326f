"""Benchmarks of the hot paths (run by hand or by the Snakemake `benchmark` rule, never as unit tests)."""
