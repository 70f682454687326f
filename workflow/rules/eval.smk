# Evaluation (issue 7): every policy on each month's fixed, seeded evaluation episodes, the paper's
# Table 6 (twr50.csv), the per-policy table, Fig. 6 (TWR50 vs forecast score) and Fig. 7
# (trajectories). Only the dqn job needs the month's model, so the baselines do not wait for training.

# The twr50 table and the figures need dqn, so it is always a valid policy.
EVAL_POLICIES = sorted(set(CFG.eval.policies) | {"dqn"})


rule evaluate:
    input:
        synthetic="results/winds/synthetic/{month}.zarr",
        forecast="results/winds/forecast/{month}.zarr",
        # only the dqn job needs (and waits for) the month's model
        model=lambda wc: f"results/models/{wc.month}/dqn.zip" if wc.policy == "dqn" else [],
    output:
        "results/eval/{month}/{policy}.csv",
    wildcard_constraints:
        policy="|".join(EVAL_POLICIES),
    params:
        provenance=CFG.hash("seed", "source", "sim", "score", "eval"),
    log:
        "logs/eval/{month}/{policy}.log",
    threads: 1
    resources:
        mem_mb=3000,
        runtime=30,
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_policy.py"


rule twr50_table:
    input:
        expand("results/eval/{month}/dqn.csv", month=MONTHS),
    output:
        report(
            "results/tables/twr50.csv",
            caption="../report/twr50.rst",
            category="Evaluation",
            subcategory="Tables",
        ),
    log:
        "logs/eval/twr50_table.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_twr50_table.py"


rule policies_table:
    input:
        expand("results/eval/{month}/{policy}.csv", month=MONTHS, policy=list(CFG.eval.policies)),
    output:
        report(
            "results/tables/policies.csv",
            caption="../report/policies.rst",
            category="Evaluation",
            subcategory="Tables",
        ),
    log:
        "logs/eval/policies_table.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_policies_table.py"


rule twr50_heatmaps:
    input:
        expand("results/eval/{month}/dqn.csv", month=MONTHS),
    output:
        report(
            "results/figures/twr50_vs_forecast_score.png",
            caption="../report/twr50_vs_forecast_score.rst",
            category="Evaluation",
            subcategory="Figures",
        ),
    log:
        "logs/eval/twr50_heatmaps.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_heatmaps.py"


rule trajectories:
    input:
        evals=expand("results/eval/{month}/dqn.csv", month=MONTHS),
        models=expand("results/models/{month}/dqn.zip", month=MONTHS),
        synthetic=expand("results/winds/synthetic/{month}.zarr", month=MONTHS),
        forecast=expand("results/winds/forecast/{month}.zarr", month=MONTHS),
    output:
        report(
            "results/figures/trajectories.png",
            caption="../report/trajectories.rst",
            category="Evaluation",
            subcategory="Figures",
        ),
    params:
        months=MONTHS,
    log:
        "logs/eval/trajectories.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_trajectories.py"


rule simulator_snapshot:
    input:
        evals=expand("results/eval/{month}/dqn.csv", month=MONTHS),
        models=expand("results/models/{month}/dqn.zip", month=MONTHS),
        synthetic=expand("results/winds/synthetic/{month}.zarr", month=MONTHS),
        forecast=expand("results/winds/forecast/{month}.zarr", month=MONTHS),
    output:
        report(
            "results/figures/simulator_snapshot.png",
            caption="../report/simulator_snapshot.rst",
            category="Evaluation",
            subcategory="Figures",
        ),
    params:
        months=MONTHS,
    log:
        "logs/eval/simulator_snapshot.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_snapshot.py"


# Every table and figure of the evaluation stage.
rule evaluation:
    input:
        "results/tables/twr50.csv",
        "results/tables/policies.csv",
        "results/figures/twr50_vs_forecast_score.png",
        "results/figures/trajectories.png",
        "results/figures/simulator_snapshot.png",
