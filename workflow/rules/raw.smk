# Raw data (issue 2): ERA5 per month and the month's soundings, from cfg.source (offline | real).
# The per-ascent CSVs are deliberately NOT declared outputs: Snakemake deletes a rule's outputs
# before rerunning it, and the soundings rule must resume an interrupted month. The manifest,
# written last, is the month's completion marker.


rule era5:
    output:
        "data/raw/era5/{month}.nc",
    params:
        provenance=CFG.hash("source", "seed", "region", "era5", "soundings", "offline"),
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
        provenance=CFG.hash("source", "seed", "region", "soundings", "stations", "offline"),
    log:
        month_logs("soundings"),
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/raw_soundings.py"


rule raw:
    input:
        expand("data/raw/era5/{month}.nc", month=MONTHS),
        expand("data/raw/soundings/{month}/manifest.csv", month=MONTHS),
