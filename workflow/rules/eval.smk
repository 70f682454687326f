# Evaluation (the paper's section 4.2): every policy on each month's seeded evaluation set, the
# paper's Table 5 (twr50.csv), the per-policy table, Fig. 6 (TWR50 vs forecast score), Fig. 7
# (trajectories) and Fig. 1 (simulator snapshot). Learned policies have one model and one
# evaluation file per training seed, all seeds flown in one job per month; only their jobs wait
# for training.

from hab.core.config import keys_with

# The evaluation set's keys (every policy reads them: the `episodes` role of hab.core.config.ROLES); the
# learned controller's own sim keys (its observation and decision interval) are the policies' that read
# them (registry.LEARNED_SIM_KEYS).
EVAL_KEYS = keys_with("episodes")
# What only one policy reads (its registry entry's config keys).
POLICY_KEYS = {p: registry.policy_config_keys(p) for p in registry.names()}
# The tables and figures need the DQN, so it is always evaluated.
EVAL_POLICIES = list(dict.fromkeys(["dqn", *CFG.eval.policies]))


# One rule flies every kind of policy; the learned and the ensemble rules are it with their own policies
# (and the learned one with one file per seed).
rule evaluate_baseline:
    """Fly one baseline policy (stay, random, greedy, forecast_planner, oracle) on one month's evaluation set."""
    input:
        synthetic=str(LAYOUT.cube("synthetic", "{month}")),
        forecast=str(LAYOUT.cube("forecast", "{month}")),
        # the models the policy flies (registry: every seed's for learned and ensemble, none for a baseline)
        models=lambda wc: [str(p) for p in registry.get(wc.policy).models(LAYOUT, wc.month, SEEDS)],
    output:
        str(LAYOUT.evaluation("{month}", "{policy}")),
    wildcard_constraints:
        policy="|".join(BASELINES),
    params:
        config=lambda wc: config_keys(*EVAL_KEYS, *POLICY_KEYS[wc.policy]),
    log:
        "logs/eval/{month}/{policy}.log",
    benchmark:
        "results/benchmarks/rules/eval/{month}/{policy}.tsv"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=30,
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_policy.py"


use rule evaluate_baseline as evaluate_learned with:
    """Fly each training seed's model of one month (dqn; dqn_tuned: the models trained with the
    month's study's best parameters) on the month's evaluation set, one file per seed, in one job
    (the cubes and torch load once)."""
    output:
        [str(LAYOUT.evaluation("{month}", "{policy}", k, learned=True)) for k in SEEDS],
    wildcard_constraints:
        policy="|".join(LEARNED),


use rule evaluate_baseline as evaluate_ensemble with:
    """Fly all of one month's trained models (every training seed) as one controller, the mean of
    their action values (dqn_ensemble), on the month's evaluation set."""
    wildcard_constraints:
        policy="|".join(ENSEMBLES),


rule twr50_table:
    """The paper's Table 5: the DQN's TWR50 and forecast score per month, counted and all episodes."""
    input:
        [f for m in MONTHS for f in eval_files("dqn", m)],
    output:
        str(LAYOUT.table("twr50")),  # in the report as results/report/tables/twr50.html
    params:
        files={m: eval_files("dqn", m) for m in MONTHS},
    log:
        "logs/eval/twr50_table.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_twr50_table.py"


rule policies_table:
    """Every policy per month: TWR25/50/75 with CIs, paired difference to greedy, gap to the oracle closed."""
    input:
        [f for m in MONTHS for p in EVAL_POLICIES for f in eval_files(p, m)],
    output:
        str(LAYOUT.table("policies")),  # in the report as results/report/tables/policies.html
    params:
        files=[[m, p, eval_files(p, m)] for m in MONTHS for p in EVAL_POLICIES],
    log:
        "logs/eval/policies_table.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_policies_table.py"


rule policies_figure:
    """TWR50 per month and policy with 95 % intervals, on the counted episodes."""
    input:
        str(LAYOUT.table("policies")),
    output:
        report(
            str(LAYOUT.figure("policies")),
            caption="../report/policies_figure.rst",
            category="4.2 Forecast score and TWR evaluation",
            subcategory="Figures",
        ),
    log:
        "logs/eval/policies_figure.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_policies_figure.py"


rule twr50_heatmaps:
    """Fig. 6: TWR50 against forecast score of the first seed's DQN episodes with a score above 0."""
    input:
        [str(LAYOUT.evaluation(m, "dqn", 0)) for m in MONTHS],
    output:
        report(
            str(LAYOUT.figure("twr50_vs_forecast_score")),
            caption="../report/twr50_vs_forecast_score.rst",
            category="4.2 Forecast score and TWR evaluation",
            subcategory="Figures",
        ),
    params:
        months=MONTHS,
        config=config_keys("eval.heatmap_bins", "eval.heatmap_min_count"),
    log:
        "logs/eval/twr50_heatmaps.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_heatmaps.py"


rule trajectories:
    """Fig. 7: the first seed's DQN flights with the highest TWR50 per month, rerun and drawn."""
    input:
        evals=[str(LAYOUT.evaluation(m, "dqn", 0)) for m in MONTHS],
        models=[str(LAYOUT.model(m, 0)) for m in MONTHS],
        synthetic=[str(LAYOUT.cube("synthetic", m)) for m in MONTHS],
        forecast=[str(LAYOUT.cube("forecast", m)) for m in MONTHS],
    output:
        report(
            str(LAYOUT.figure("trajectories")),
            caption="../report/trajectories.rst",
            category="4.2 Forecast score and TWR evaluation",
            subcategory="Figures",
        ),
    params:
        months=MONTHS,
        config=config_keys(*EVAL_KEYS, *POLICY_KEYS["dqn"], "eval.trajectories"),
    log:
        "logs/eval/trajectories.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_trajectories.py"


rule simulator_snapshot:
    """Fig. 1: the simulator's view of the best first-seed DQN episode over all months."""
    input:
        evals=[str(LAYOUT.evaluation(m, "dqn", 0)) for m in MONTHS],
        models=[str(LAYOUT.model(m, 0)) for m in MONTHS],
        synthetic=[str(LAYOUT.cube("synthetic", m)) for m in MONTHS],
        forecast=[str(LAYOUT.cube("forecast", m)) for m in MONTHS],
    output:
        report(
            str(LAYOUT.figure("simulator_snapshot")),
            caption="../report/simulator_snapshot.rst",
            category="2 Station keeping with DQN",
            subcategory="Figures",
        ),
    params:
        months=MONTHS,
        config=config_keys(*EVAL_KEYS, *POLICY_KEYS["dqn"]),
    log:
        "logs/eval/simulator_snapshot.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_snapshot.py"


rule summary:
    """The README's results table (markdown) from the per-policy table."""
    input:
        rules.policies_table.output,
    output:
        "results/summary.md",
    log:
        "logs/eval/summary.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_summary.py"


rule evaluation:
    """Every table and figure of the evaluation stage."""
    input:
        rules.twr50_table.output,
        rules.policies_table.output,
        rules.policies_figure.output,
        rules.twr50_heatmaps.output,
        rules.trajectories.output,
        rules.simulator_snapshot.output,
        rules.summary.output,



# The DQN trained with each month's Optuna study's best parameters, beside the default DQN and the
# baselines: its own target (`tuned`, in `paper_experiments`), not part of `all`, since the study
# costs tune.trials trainings per month. The study -> best.yaml -> train_tuned -> evaluate chain.
TUNED_POLICIES = list(dict.fromkeys([*EVAL_POLICIES, "dqn_tuned"]))


use rule policies_table as policies_tuned_table with:
    """The per-policy table with dqn_tuned (and its paired TWR50 difference to the default DQN)."""
    input:
        [f for m in MONTHS for p in TUNED_POLICIES for f in eval_files(p, m)],
    output:
        report(str(LAYOUT.table("policies_tuned")), caption="../report/policies_tuned.rst",
               category="4.2 Forecast score and TWR evaluation", subcategory="Tables"),
    params:
        files=[[m, p, eval_files(p, m)] for m in MONTHS for p in TUNED_POLICIES],
    log:
        "logs/eval/policies_tuned_table.log",


rule tuned:
    """Every month's tuned DQN (study, best parameters, training, evaluation) in the per-policy table."""
    input:
        rules.policies_tuned_table.output,


localrules:
    policies_tuned_table,
    tuned,
