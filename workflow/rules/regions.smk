# Other regions (the config's `regions`) and the paper's region-transfer claim (its Discussion: models
# trained in one region do worse in another than models trained there). Each other region's whole
# pipeline is this workflow again, as a Snakemake module: its config is the home config with the
# region's overlay merged over it (`Config.for_region`, which validates it; it has no regions of its own),
# its paths are prefixed with regions/<name>/ and its rules are named <name>_<rule> (e.g.
# `snakemake -c2 equatorial_evaluation`). The home region's targets keep their paths.
# `region_transfer` flies every region's models of each month in every region, Table 5's protocol.
from hab.core.layout import region_layout

HOME = CFG.region.name
REGIONS = [HOME, *CFG.regions]
REGION_LAYOUT = {HOME: LAYOUT, **{r: region_layout(r) for r in CFG.regions}}
SECTION_REGIONS = "6 Region transfer"

for _region in CFG.regions:
    REGION_MODULE = f"region_{_region}"
    REGION_ALIAS = f"{_region}_"

    module:
        name:
            REGION_MODULE
        snakefile:
            str(Path(workflow.basedir) / "Snakefile")
        config:
            CFG.for_region(_region).to_dict()
        prefix:
            str(REGION_LAYOUT[_region].root.parent)

    use rule * from REGION_MODULE exclude all, region_transfer_evaluate, region_transfer_table, region_transfer as REGION_ALIAS*


use rule exp_transfer_evaluate as region_transfer_evaluate with:
    """Fly region `trained`'s models of one month (every training seed) on region `flown`'s evaluation
    set of that month (the flown region's config: its cubes, episodes and forecast scores)."""
    input:
        synthetic=lambda wc: str(REGION_LAYOUT[wc.flown].cube("synthetic", wc.month)),
        forecast=lambda wc: str(REGION_LAYOUT[wc.flown].cube("forecast", wc.month)),
        models=lambda wc: [str(REGION_LAYOUT[wc.trained].model(wc.month, k)) for k in SEEDS],
    output:
        [str(LAYOUT.region_transfer_evaluation("{trained}", "{flown}", "{month}", k)) for k in SEEDS],
    wildcard_constraints:
        trained="|".join(REGIONS),
        flown="|".join(REGIONS),
    params:
        region=lambda wc: wc.flown,
        config=config_keys(*EVAL_KEYS, *POLICY_KEYS["dqn"]),
    log:
        "logs/regions/transfer/{trained}/{flown}/{month}.log",
    benchmark:
        "results/benchmarks/rules/regions/transfer/{trained}/{flown}/{month}.tsv"


REGION_TRANSFER_FILES = region_transfer_files(REGION_LAYOUT)


rule region_transfer_table:
    """Every region's models in every region with the baselines beside them (TWR50 with intervals over
    seeds, the paired difference to the models trained there, gap closed), and the regions' forecast scores."""
    input:
        [p for row in REGION_TRANSFER_FILES for p in row[-1]],
        scores=[str(REGION_LAYOUT[r].table(t)) for r in REGIONS for t in ("forecast_score_zero", "forecast_score_mean")],
    output:
        table=report(str(LAYOUT.table("region_transfer")), caption="../report/region_transfer.rst",
                     category=SECTION_REGIONS, labels={"table": "region transfer"}),
        figure=report(str(LAYOUT.figure("region_transfer")), caption="../report/region_transfer.rst",
                      category=SECTION_REGIONS, labels={"figure": "region transfer"}),
        scores=str(LAYOUT.table("region_scores")),
    params:
        files=REGION_TRANSFER_FILES,
        regions=REGIONS,
    log:
        "logs/regions/region_transfer_table.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/region_transfer_table.py"


rule region_transfer:
    """The region-transfer table, its figure and the regions' forecast-score table."""
    input:
        rules.region_transfer_table.output,


localrules:
    region_transfer_table,
    region_transfer,
