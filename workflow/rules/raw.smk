# Raw data: ERA5 per month and the month's soundings, from cfg.source (offline | real).
# The per-ascent CSVs are deliberately NOT declared outputs: Snakemake deletes a rule's outputs
# before rerunning it, and the soundings rule must resume an interrupted month. The manifest,
# written last, is the month's completion marker.
# ERA5 downloads live in the download store data/raw/store/era5/<request key>.nc, which is no
# rule's output (so never deleted by a rerun); data/raw/era5/{month}.nc is a hard link to (or
# copy of) the entry. The params are the request itself (hab.sources.raw.era5_params), so a
# changed seed or request spacing does not rerun the rule, and a rerun for a code change only
# re-derives the link.

from hab.sources.raw import era5_params, soundings_params


rule era5:
    output:
        "data/raw/era5/{month}.nc",
    params:
        request=lambda w: era5_params(CFG, w.month),
    log:
        month_logs("era5"),
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/raw_era5.py"


rule soundings:
    output:
        "data/raw/soundings/{month}/manifest.csv",
    params:
        request=soundings_params(CFG),
    log:
        month_logs("soundings"),
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/raw_soundings.py"


rule soundings_qc:
    """Per month and station: ascents ok / with levels dropped / rejected / missing, drops by rule,
    median top height (table), and the usable shares and top heights (figure). See docs/soundings-qc.md."""
    input:
        expand("data/raw/soundings/{month}/manifest.csv", month=MONTHS),
    output:
        table=report(str(LAYOUT.soundings_qc()[0]), caption="../report/soundings_qc.rst", category=SECTION_WINDS,
                     subcategory="Soundings"),
        figure=report(str(LAYOUT.soundings_qc()[1]), caption="../report/soundings_qc.rst", category=SECTION_WINDS,
                      subcategory="Soundings"),
    params:
        months=MONTHS,
        config=config_keys("winds.altitude_min_m", "winds.altitude_max_m"),
    log:
        "logs/soundings_qc.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/raw_soundings_qc.py"


rule raw:
    input:
        expand("data/raw/era5/{month}.nc", month=MONTHS),
        expand("data/raw/soundings/{month}/manifest.csv", month=MONTHS),


# What `raw` would ask of the services (requests, sizes, time at the configured spacing) and what
# is already on disk; no network. Rerun it whenever you like: it only reads.
rule raw_plan:
    output:
        "results/raw_plan.txt",
    params:
        config=config_keys("source", "months", "region", "era5", "soundings", "stations"),
    log:
        "logs/raw_plan.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/raw_plan.py"
