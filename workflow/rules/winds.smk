# Wind cubes (issue 3): the synthetic cube from the month's soundings, the ERA5 forecast cube at
# its times, their differences by pressure level (table and figures). See docs/synthetic-winds.md.

MAP_LEVEL_HPA = 50
MAP_DAY_HOUR = "17T00:00:00"  # the paper's Fig. 4 date: the 17th at 00Z (real time)


rule synthetic_cube:
    input:
        manifest="data/raw/soundings/{month}/manifest.csv",
    output:
        directory("results/winds/synthetic/{month}.zarr"),
    log:
        month_logs("winds/synthetic"),
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/winds_synthetic.py"


rule forecast_cube:
    input:
        era5="data/raw/era5/{month}.nc",
        synthetic="results/winds/synthetic/{month}.zarr",
    output:
        directory("results/winds/forecast/{month}.zarr"),
    log:
        month_logs("winds/forecast"),
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/winds_forecast.py"


rule model_variation:
    input:
        synthetic=expand("results/winds/synthetic/{month}.zarr", month=MONTHS),
        forecast=expand("results/winds/forecast/{month}.zarr", month=MONTHS),
    output:
        report(
            "results/tables/model_variation.csv",
            caption="../report/model_variation_table.rst",
            category="Winds",
            subcategory="Tables",
        ),
    params:
        months=MONTHS,
    log:
        "logs/winds/model_variation.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/winds_variation.py"


rule model_variation_figure:
    input:
        "results/tables/model_variation.csv",
    output:
        report(
            "results/figures/model_variation.png",
            caption="../report/model_variation.rst",
            category="Winds",
            subcategory="Figures",
        ),
    log:
        "logs/winds/model_variation_figure.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/winds_variation_figure.py"


rule winds_maps_figure:
    input:
        synthetic="results/winds/synthetic/{month}.zarr",
        forecast="results/winds/forecast/{month}.zarr",
    output:
        report(
            f"results/figures/winds_{MAP_LEVEL_HPA}hPa_{{month}}.png",
            caption="../report/winds_maps.rst",
            category="Winds",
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
    input:
        "results/tables/model_variation.csv",
        "results/figures/model_variation.png",
        expand(f"results/figures/winds_{MAP_LEVEL_HPA}hPa_{{month}}.png", month=MONTHS),
