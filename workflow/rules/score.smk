# Forecast Score (paper section 4.1): random windows scored in both cubes -> Tables 3, 4 and Fig. 5.


rule score:
    """Forecast Scores of the month's random windows in both cubes (per-sample CSV)."""
    input:
        forecast="results/winds/forecast/{month}.zarr",
        synthetic="results/winds/synthetic/{month}.zarr",
    output:
        "results/score/{month}.csv",
    params:
        # the sampling and score settings (not Table 4's filter, which only the tables read)
        config=config_keys("seed", "region", "score.n_bins", "score.min_speed_ms", "score.samples",
                           "score.window_hours", "score.edge_km", "score.lookup_hours"),
    log:
        month_logs("score"),
    benchmark:
        "results/benchmarks/rules/score/{month}.tsv"
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/score_month.py"


rule forecast_score_tables:
    """The paper's Tables 3 (share of zero scores) and 4 (mean scores above zero) over all months."""
    input:
        expand("results/score/{month}.csv", month=MONTHS),
    output:
        zero="results/tables/forecast_score_zero.csv",
        mean="results/tables/forecast_score_mean.csv",
    params:
        months=MONTHS,
        table_filter=CFG.score.table_filter,
    log:
        "logs/score/tables.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/score_tables.py"


rule forecast_score_figure:
    """The filtered Forecast Score distributions of both cubes (the paper's Figure 5)."""
    input:
        expand("results/score/{month}.csv", month=MONTHS),
    output:
        report(
            "results/figures/forecast_score_distribution.png",
            caption="../report/forecast_score_distribution.rst",
            category=SECTION_CLASSIFICATION,
            subcategory="Figures",
        ),
    params:
        months=MONTHS,
    log:
        "logs/score/figure.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/score_figure.py"
