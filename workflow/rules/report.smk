# The report (`snakemake --report results/report.html`): categories that follow the paper's
# sections, and every results table as a readable HTML page (hab.report.html), pivoted month x policy
# where it has a policy column, with the paper's Tables 3-5 beside the measured values.

# Report categories, named after the paper's sections (the report lists them in this order).
SECTION_DQN = "2 Station keeping with DQN"
SECTION_WINDS = "3 Synthetic forecast modeling"
SECTION_CLASSIFICATION = "4.1 Forecast classification"
SECTION_TWR = "4.2 Forecast score and TWR evaluation"
SECTION_REAL = "5 Real winds: the offline source checked"

# results/tables/{name}.csv -> (title, report category, caption file in workflow/report/).
REPORT_TABLES = {
    "forecast_score_zero": ("Table 3: share of forecast scores of zero", SECTION_CLASSIFICATION, "forecast_score_zero.rst"),
    "forecast_score_mean": ("Table 4: mean forecast scores above zero", SECTION_CLASSIFICATION, "forecast_score_mean.rst"),
    "twr50": ("Table 5: DQN TWR50 and forecast score per month", SECTION_TWR, "twr50.rst"),
    "policies": ("Every policy on the same episodes, month x policy", SECTION_TWR, "policies.rst"),
    "model_variation": ("ERA5 versus synthetic winds per pressure level", SECTION_WINDS, "model_variation_table.rst"),
}


# One rule per table (report_table_{name}), so that each entry keeps its own caption file.
for _table, (_title, _section, _caption) in REPORT_TABLES.items():

    rule:
        name:
            f"report_table_{_table}"
        """Render one results table as the report's HTML page (paper values beside, the CSV inside)."""
        input:
            f"results/tables/{_table}.csv",
        output:
            report(
                f"results/report/tables/{_table}.html",
                caption=f"../report/{_caption}",
                category=_section,
                subcategory="Tables",
                labels={"table": _title},
            ),
        params:
            title=_title,
        log:
            f"logs/report/{_table}.log",
        localrule: True
        conda:
            "../envs/hab.yaml"
        script:
            "../scripts/report_table.py"


rule report_tables:
    """Every results table as HTML for the report."""
    localrule: True
    input:
        expand("results/report/tables/{table}.html", table=list(REPORT_TABLES)),
