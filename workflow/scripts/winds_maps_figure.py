"""Snakemake (rule winds_maps_figure): ERA5, synthetic and difference maps at one level and date."""

from hab.core.joblog import job_log
from hab.report.plots.winds import plot_level_maps
from hab.winds.cube import open_cube

with job_log(snakemake.log[0]):
    stats = plot_level_maps(
        open_cube(snakemake.input.synthetic, kind="synthetic"),
        open_cube(snakemake.input.forecast, kind="forecast"),
        snakemake.params.real_time,
        snakemake.params.level_hpa,
        snakemake.output[0],
    )
    print(stats)
