# Wind cubes: the synthetic cube from the month's soundings, the ERA5 forecast cube at
# its times, their differences by pressure level (table and figures). See docs/synthetic-winds.md.

MAP_LEVEL_HPA = 50
# What a cube is built from (winds.time_interpolation is how the simulator reads it: not here).
WINDS_CUBE_KEYS = ("winds.altitude_min_m", "winds.altitude_max_m", "winds.bin_m", "winds.grid_deg",
                   "winds.smoothing_sigma_km", "winds.smoothing_sigma_cells", "winds.timewarp_hours")
MAP_DAY_HOUR = "17T00:00:00"  # the paper's Fig. 4 date: the 17th at 00Z (real time)


rule synthetic_cube:
    """The month's synthetic wind cube: soundings binned to 250 m, nearest-station interpolated, smoothed."""
    input:
        manifest="data/raw/soundings/{month}/manifest.csv",
    output:
        directory("results/winds/synthetic/{month}.zarr"),
    params:
        config=config_keys("source", "region", "stations", "soundings.hours_utc", *WINDS_CUBE_KEYS),
    log:
        month_logs("winds/synthetic"),
    benchmark:
        "results/benchmarks/rules/synthetic_cube/{month}.tsv"
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/winds_synthetic.py"


rule forecast_cube:
    """The month's ERA5 forecast cube on the synthetic cube's grid and (warped) times."""
    input:
        era5="data/raw/era5/{month}.nc",
        synthetic="results/winds/synthetic/{month}.zarr",
    output:
        directory("results/winds/forecast/{month}.zarr"),
    params:
        config=config_keys("region", "era5.pressure_levels_hpa", *WINDS_CUBE_KEYS),
    log:
        month_logs("winds/forecast"),
    benchmark:
        "results/benchmarks/rules/forecast_cube/{month}.tsv"
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/winds_forecast.py"


rule model_variation:
    """ERA5 versus synthetic wind by pressure level and month: angle and speed differences (table)."""
    input:
        synthetic=expand("results/winds/synthetic/{month}.zarr", month=MONTHS),
        forecast=expand("results/winds/forecast/{month}.zarr", month=MONTHS),
    output:
        "results/tables/model_variation.csv",
    params:
        months=MONTHS,
    log:
        "logs/winds/model_variation.log",
    benchmark:
        "results/benchmarks/rules/model_variation.tsv"
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/winds_variation.py"


rule model_variation_figure:
    """The model-variation table as the paper's Appendix figure (one panel per month)."""
    input:
        "results/tables/model_variation.csv",
    output:
        report(
            "results/figures/model_variation.png",
            caption="../report/model_variation.rst",
            category=SECTION_WINDS,
            subcategory="Figures",
        ),
    log:
        "logs/winds/model_variation_figure.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/winds_variation_figure.py"


rule winds_maps_figure:
    """ERA5, synthetic and their angle at 50 hPa on the 17th at 00 UTC (the paper's Figure 4)."""
    input:
        synthetic="results/winds/synthetic/{month}.zarr",
        forecast="results/winds/forecast/{month}.zarr",
    output:
        report(
            f"results/figures/winds_{MAP_LEVEL_HPA}hPa_{{month}}.png",
            caption="../report/winds_maps.rst",
            category=SECTION_WINDS,
            subcategory="Figures",
        ),
    params:
        level_hpa=MAP_LEVEL_HPA,
        real_time=lambda wc: f"{wc.month}-{MAP_DAY_HOUR}",
    log:
        month_logs("winds/maps"),
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/winds_maps_figure.py"


rule winds:
    """Every wind-stage table and figure."""
    input:
        "results/tables/model_variation.csv",
        "results/figures/model_variation.png",
        expand(f"results/figures/winds_{MAP_LEVEL_HPA}hPa_{{month}}.png", month=MONTHS),
