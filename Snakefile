# hab: ERA5 + radiosondes -> wind cubes -> forecast scores -> DQN station-keeping -> the paper's results.
# Stages live in workflow/rules/*.smk; every rule's logic is a function of the `hab` library.
import sys
from pathlib import Path

from snakemake.utils import min_version

from hab.core.config import from_dict

min_version("8.20")


# Resolved beside this Snakefile, so `--directory DIR` runs the workflow elsewhere (the CI test does).
configfile: str(Path(workflow.basedir) / "config" / "config.yaml")


# validated against config/schema.yaml and the cross-field rules; an error names the key and the rule
CFG = from_dict(config)
MONTHS = list(CFG.months)


report: "workflow/report/workflow.rst"


wildcard_constraints:
    month=r"\d{4}-\d{2}",


include: "workflow/rules/common.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/raw.smk"
include: "workflow/rules/winds.smk"
include: "workflow/rules/score.smk"
include: "workflow/rules/sim.smk"
include: "workflow/rules/train.smk"
include: "workflow/rules/eval.smk"
include: "workflow/rules/experiments.smk"
include: "workflow/rules/regions.smk"
include: "workflow/rules/real.smk"
include: "workflow/rules/real_winds.smk"


rule all:
    # Every table and figure of the paper (and the report's contents); `make demo` builds this.
    default_target: True
    input:
        rules.winds.input,
        "results/tables/forecast_score_zero.csv",
        "results/tables/forecast_score_mean.csv",
        "results/figures/forecast_score_distribution.png",
        rules.learning_curves.input,
        rules.evaluation.input,
        rules.report_tables.input,
        rules.soundings_qc.output,


# Run on the submitting host, not as cluster jobs: the downloads (compute nodes often have no
# internet; the CDS queues the ERA5 requests for hours, UWyo is asked slowly) and the quick
# table, figure and target rules.
localrules:
    all,
    raw,
    era5,
    soundings,
    winds,
    model_variation_figure,
    winds_maps_figure,
    forecast_score_tables,
    forecast_score_figure,
    learning_curve_figure,
    learning_curves,
    twr50_table,
    policies_table,
    policies_figure,
    twr50_heatmaps,
    evaluation,
    raw_plan,
    soundings_qc,
    simulate_figure,
