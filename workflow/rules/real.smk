# The real-data check (docs/real-data.md): the offline source against real soundings and against
# the authors' ERA5-against-radiosonde tables. Not part of `all`: `snakemake -c2 real_check`.
# Its inputs are every file of the folders of `real:` in the config, so new pages or tables
# dropped there rerun it.
rule real_check_tables:
    """Real pages accounted for; Tucson-style climatology real vs offline; ERA5 vs radiosonde."""
    input:
        pages=real_files("soundings_dir"),
        radiowinds=real_files("radiowinds_dir"),
    output:
        pages=LAYOUT.table("real_pages"),
        climatology=LAYOUT.table("real_climatology"),
        compare=LAYOUT.table("offline_vs_real"),
        era5=LAYOUT.table("era5_vs_radiosonde"),
    params:
        # the offline source's settings (its soundings and ERA5 view at the stations), the binning,
        # the score and the forecast levels; the folders are the inputs
        config=config_keys("seed", "region", "offline", "stations", "soundings.hours_utc", "winds", "score.n_bins",
                           "score.min_speed_ms", "era5.pressure_levels_hpa", "real"),
    log:
        "logs/real/check.log",
    benchmark:
        "results/benchmarks/rules/real_check.tsv"
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/real_check_tables.py"


rule real_check_figures:
    """The offline source inside the real spread; ERA5 against radiosonde by month."""
    input:
        compare=LAYOUT.table("offline_vs_real"),
        era5=LAYOUT.table("era5_vs_radiosonde"),
    output:
        compare=report(
            LAYOUT.figure("offline_vs_real"),
            caption="../report/offline_vs_real.rst",
            category=SECTION_REAL,
            subcategory="Figures",
        ),
        era5=report(
            LAYOUT.figure("era5_vs_radiosonde"),
            caption="../report/era5_vs_radiosonde.rst",
            category=SECTION_REAL,
            subcategory="Figures",
        ),
    log:
        "logs/real/figures.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/real_check_figures.py"


rule real_check:
    """The whole real-data check: its tables and figures."""
    input:
        rules.real_check_tables.output,
        rules.real_check_figures.output,
