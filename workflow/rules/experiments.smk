# The paper's other findings (hab.experiments.stages): rewards (section 2.5), perfect forecasts and transfer
# across months (section 4.2), hyperparameter importance (section 2.6). Variants are config overlays
# with their own results under results/experiments/<variant>/ (hab.core.layout's naming); the main
# pipeline's models and evaluations are reused where a variant equals it. `paper_experiments`
# builds every table and figure; it is not part of `all`.
from hab.experiments.stages import (PERFECT, POOLED, ExperimentLayout, experiment_seeds, flat_paths, reward_variant,
                             score_bin_edges)
from hab.experiments.importance import importance_study
from hab.core.months import same_month_of

EXP = ExperimentLayout("results")
EXP_SEEDS = experiment_seeds(CFG)
EXP_REWARDS = [reward_variant(r) for r in CFG.experiments.rewards]
EXP_TRAINED = [*EXP_REWARDS, PERFECT]
score_bin_edges(CFG)  # a bad experiments.score_bins is an error before anything runs
SECTION_EXP = "5 The paper's other findings"


rule exp_train:
    """Train one month's model of one seed under a variant's config overlay (a reward, or perfect forecasts)."""
    input:
        synthetic=str(LAYOUT.cube("synthetic", "{month}")),
        forecast=str(LAYOUT.cube("forecast", "{month}")),
    output:
        model=str(EXP.variant("{variant}").model("{month}", "{seed}")),
        curve=str(EXP.variant("{variant}").curve("{month}", "{seed}")),
    wildcard_constraints:
        variant="|".join(EXP_TRAINED),
        seed=r"\d+",
    params:
        checkpoints=beside_curve("checkpoints"),
        config=config_keys(*TRAIN_KEYS),
    log:
        "logs/experiments/train/{variant}/{month}/seed{seed}.log",
    benchmark:
        "results/benchmarks/rules/experiments/train/{variant}/{month}/seed{seed}.tsv"
    threads: CFG.train.torch_threads
    resources:
        mem_mb=4000,
        runtime=60,
        gpu=1 if CFG.train.device != "cpu" else 0,
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/exp_train.py"


rule exp_train_pooled:
    """Train one model (one seed) on every month at once: the cubes joined along time, each month's pool."""
    input:
        synthetic=[str(LAYOUT.cube("synthetic", m)) for m in MONTHS],
        forecast=[str(LAYOUT.cube("forecast", m)) for m in MONTHS],
    output:
        model=str(EXP.pooled_model("{seed}")),
        curve=str(EXP.pooled_curve("{seed}")),
    wildcard_constraints:
        seed=r"\d+",
    params:
        months=MONTHS,
        checkpoints=beside_curve("checkpoints"),
        config=config_keys("months", *TRAIN_KEYS),
    log:
        "logs/experiments/train/pooled/seed{seed}.log",
    benchmark:
        "results/benchmarks/rules/experiments/train/pooled/seed{seed}.tsv"
    threads: CFG.train.torch_threads
    resources:
        mem_mb=8000,
        runtime=120,
        gpu=1 if CFG.train.device != "cpu" else 0,
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/exp_train_pooled.py"


rule exp_evaluate:
    """Fly a variant's models (every experiment seed; the pooled model too) on one month's evaluation set."""
    input:
        synthetic=str(LAYOUT.cube("synthetic", "{month}")),
        forecast=str(LAYOUT.cube("forecast", "{month}")),
        models=lambda wc: EXP.models(wc.variant, wc.month, EXP_SEEDS),
    output:
        [str(EXP.variant("{variant}").evaluation("{month}", "dqn", k)) for k in EXP_SEEDS],
    wildcard_constraints:
        variant="|".join([*EXP_TRAINED, POOLED]),
    params:
        variant=lambda wc: wc.variant,
        config=config_keys(*EVAL_KEYS),
    log:
        "logs/experiments/eval/{variant}/{month}.log",
    benchmark:
        "results/benchmarks/rules/experiments/eval/{variant}/{month}.tsv"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=30,
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/exp_evaluate.py"


use rule exp_evaluate as exp_transfer_evaluate with:
    """Fly month `source`'s main models (every training seed) on another month's evaluation set."""
    input:
        synthetic=str(LAYOUT.cube("synthetic", "{month}")),
        forecast=str(LAYOUT.cube("forecast", "{month}")),
        models=[str(LAYOUT.model("{source}", k)) for k in SEEDS],
    output:
        [str(EXP.transfer_evaluation("{source}", "{month}", k)) for k in SEEDS],
    wildcard_constraints:
        source=r"\d{4}-\d{2}",
    params:
        variant="main",
    log:
        "logs/experiments/transfer/{source}/{month}.log",
    benchmark:
        "results/benchmarks/rules/experiments/transfer/{source}/{month}.tsv"


rule exp_tune:
    """One month's importance study (experiments.tuning_trials random-search trials in tune.storage)."""
    input:
        synthetic=str(LAYOUT.cube("synthetic", "{month}")),
        forecast=str(LAYOUT.cube("forecast", "{month}")),
    output:
        str(EXP.importance("{month}")),
    params:
        config=config_keys(*TRAIN_KEYS, "tune", "experiments.tuning_trials", "experiments.tuning_timesteps"),
        # named by a hash of what its trials depend on, search space included: a new name reruns it
        study=lambda wc: importance_study(CFG, wc.month),
    log:
        "logs/experiments/tune/{month}.log",
    benchmark:
        "results/benchmarks/rules/experiments/tune/{month}.tsv"
    threads: CFG.train.torch_threads
    resources:
        mem_mb=4000,
        runtime=120,
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/exp_tune.py"


EXP_REWARD_PATHS = {
    CFG.sim.reward: {m: EXP.evaluations("main", m, EXP_SEEDS) for m in MONTHS},
    **{v.split("-", 1)[1]: {m: EXP.evaluations(v, m, EXP_SEEDS) for m in MONTHS} for v in EXP_REWARDS},
}
EXP_PERFECT_PATHS = {
    "forecast": {m: EXP.evaluations("main", m, EXP_SEEDS) for m in MONTHS},
    "synthetic": {m: EXP.evaluations(PERFECT, m, EXP_SEEDS) for m in MONTHS},
}
EXP_TRANSFER_PATHS = {
    **{s: {m: (eval_files("dqn", m) if s == m else [str(EXP.transfer_evaluation(s, m, k)) for k in SEEDS])
           for m in MONTHS} for s in MONTHS},
    POOLED: {m: EXP.evaluations(POOLED, m, EXP_SEEDS) for m in MONTHS},
}


rule exp_rewards:
    """TWR50 of the DQN trained with each reward (piecewise: the main models), paired to piecewise."""
    input:
        flat_paths(EXP_REWARD_PATHS),
    output:
        table=report(str(LAYOUT.table("rewards")), caption="../report/exp_rewards.rst", category=SECTION_EXP,
                     subcategory="Rewards"),
        figure=report(str(LAYOUT.figure("rewards")), caption="../report/exp_rewards.rst", category=SECTION_EXP,
                      subcategory="Rewards"),
    params:
        paths=EXP_REWARD_PATHS,
    log:
        "logs/experiments/rewards.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/exp_rewards.py"


rule exp_perfect_forecast:
    """Perfect forecasts (sim.observe: synthetic) against the main models, per forecast-score bin."""
    input:
        flat_paths(EXP_PERFECT_PATHS),
    output:
        table=report(str(LAYOUT.table("perfect_forecast")), caption="../report/exp_perfect_forecast.rst",
                     category=SECTION_EXP, subcategory="Perfect forecasts"),
        figure=report(str(LAYOUT.figure("perfect_forecast")), caption="../report/exp_perfect_forecast.rst",
                      category=SECTION_EXP, subcategory="Perfect forecasts"),
    params:
        paths=EXP_PERFECT_PATHS,
        config=config_keys("experiments.score_bins", "eval.heatmap_bins", "eval.heatmap_min_count"),
    log:
        "logs/experiments/perfect_forecast.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/exp_perfect_forecast.py"


rule exp_transfer:
    """Every month's models (and the pooled model) on every month's evaluation set."""
    input:
        flat_paths(EXP_TRANSFER_PATHS),
    output:
        table=report(str(LAYOUT.table("transfer")), caption="../report/exp_transfer.rst", category=SECTION_EXP,
                     subcategory="Transfer across months"),
        figure=report(str(LAYOUT.figure("transfer")), caption="../report/exp_transfer.rst", category=SECTION_EXP,
                      subcategory="Transfer across months"),
    params:
        paths=EXP_TRANSFER_PATHS,
    log:
        "logs/experiments/transfer.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/exp_transfer.py"


rule exp_tuning_importance:
    """Every month's hyperparameter importances (PED-ANOVA over its importance study)."""
    input:
        [str(EXP.importance(m)) for m in MONTHS],
    output:
        table=report(str(LAYOUT.table("tuning_importance")), caption="../report/exp_tuning_importance.rst",
                     category=SECTION_EXP, subcategory="Hyperparameter importance"),
        figure=report(str(LAYOUT.figure("tuning_importance")), caption="../report/exp_tuning_importance.rst",
                      category=SECTION_EXP, subcategory="Hyperparameter importance"),
    log:
        "logs/experiments/tuning_importance.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/exp_importance.py"


EXP_BENCH = "results/benchmarks/rules/experiments"
EXP_TIMING_FILES = {
    "rewards: training": [f"{EXP_BENCH}/train/{v}/{m}/seed{k}.tsv" for v in EXP_REWARDS for m in MONTHS
                          for k in EXP_SEEDS],
    "rewards: evaluation": [f"{EXP_BENCH}/eval/{v}/{m}.tsv" for v in EXP_REWARDS for m in MONTHS],
    "perfect forecast: training": [f"{EXP_BENCH}/train/{PERFECT}/{m}/seed{k}.tsv" for m in MONTHS for k in EXP_SEEDS],
    "perfect forecast: evaluation": [f"{EXP_BENCH}/eval/{PERFECT}/{m}.tsv" for m in MONTHS],
    "transfer: evaluation": [f"{EXP_BENCH}/transfer/{s}/{m}.tsv" for s in MONTHS for m in MONTHS if s != m],
    "transfer: pooled training": [f"{EXP_BENCH}/train/pooled/seed{k}.tsv" for k in EXP_SEEDS],
    "transfer: pooled evaluation": [f"{EXP_BENCH}/eval/{POOLED}/{m}.tsv" for m in MONTHS],
    "tuning": [f"{EXP_BENCH}/tune/{m}.tsv" for m in MONTHS],
}


rule exp_timings:
    """Seconds per experiment part, from the experiment rules' benchmark files."""
    input:
        rules.exp_rewards.output,
        rules.exp_perfect_forecast.output,
        rules.exp_transfer.output,
        rules.exp_tuning_importance.output,
    output:
        str(LAYOUT.table("experiments_time")),
    params:
        files=EXP_TIMING_FILES,
    log:
        "logs/experiments/timings.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/exp_timings.py"


# Other years' weather: each month's main models (every training seed) and every baseline fly the same
# calendar month of each year of eval.other_years, Table 5's protocol; the models are those of the
# month (exp_transfer_evaluate), the baselines and the cubes those of the other month's own rules.
OTHER_YEARS = [(m, same_month_of(m, y)) for m in MONTHS for y in CFG.eval.other_years]
OTHER_YEARS_FILES = [
    [m, t, p, [str(EXP.transfer_evaluation(m, t, k)) for k in SEEDS] if p == "dqn" else eval_files(p, t)]
    for m, t in OTHER_YEARS for p in EVAL_POLICIES if p not in ENSEMBLES
]


rule other_years_table:
    """Each month's models and the baselines on the same month of other years: TWR50 with intervals,
    the paired difference to greedy and the gap to the oracle closed."""
    input:
        [f for _, _, _, files in OTHER_YEARS_FILES for f in files],
    output:
        table=report(str(LAYOUT.table("other_years")), caption="../report/other_years.rst",
                     category="4.2 Forecast score and TWR evaluation", subcategory="Other years"),
        figure=report(str(LAYOUT.figure("other_years")), caption="../report/other_years.rst",
                      category="4.2 Forecast score and TWR evaluation", subcategory="Other years"),
    params:
        files=OTHER_YEARS_FILES,
    log:
        "logs/eval/other_years_table.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_other_years.py"


rule other_years:
    """The other years' table and figure (eval.other_years)."""
    input:
        rules.other_years_table.output,


rule paper_experiments:
    """The paper's other findings: rewards, perfect forecasts, transfer across months, tuning importance.
    The tuned DQN (four full Optuna studies, then its trainings) is a target of its own, `tuned`."""
    input:
        rules.exp_rewards.output,
        rules.exp_perfect_forecast.output,
        rules.exp_transfer.output,
        rules.exp_tuning_importance.output,
        rules.exp_timings.output,


localrules:
    other_years_table,
    other_years,
    exp_rewards,
    exp_perfect_forecast,
    exp_transfer,
    exp_tuning_importance,
    exp_timings,
    paper_experiments,
