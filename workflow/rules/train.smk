# Training (the paper's section 2.6): one model per month and training seed on the month's cubes,
# the learning curves (the paper's Fig. 2), Optuna tuning. Checkpoints (model + replay buffer)
# live in the run's training folder and are deliberately NOT declared outputs: Snakemake deletes
# a job's outputs before rerunning it, and a killed training must resume from them. They are
# removed once the model is written.

from hab.agents.studies import model_keys, study_name

# What a trained model depends on (the library's one list; also a checkpoint's fingerprint).
TRAIN_KEYS = model_keys(CFG)


rule train:
    """Train (or resume) one month's model of one training seed (train.algorithm, train.total_timesteps)."""
    input:
        synthetic=str(LAYOUT.cube("synthetic", "{month}")),
        forecast=str(LAYOUT.cube("forecast", "{month}")),
    output:
        model=str(LAYOUT.model("{month}", "{seed}")),
        curve=str(LAYOUT.curve("{month}", "{seed}")),
    wildcard_constraints:
        seed=r"\d+",
    params:
        checkpoints=beside_curve("checkpoints"),
        tensorboard=beside_curve("tb"),
        config=config_keys(*TRAIN_KEYS),
    log:
        "logs/train/{month}/seed{seed}.log",
    benchmark:
        "results/benchmarks/rules/train/{month}/seed{seed}.tsv"
    threads: CFG.train.torch_threads
    # the longest jobs first (the 12 trainings are ~75 % of the demo's job time): the short evaluations
    # and figures then fill the cores beside the last trainings instead of one training running alone at the end
    priority: 10
    resources:
        mem_mb=4000,
        runtime=60,
        gpu=1 if CFG.train.device != "cpu" else 0,
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/train_month.py"


rule learning_curve_figure:
    """Fig. 2: one month's learning curves, every training seed."""
    input:
        [str(LAYOUT.curve("{month}", k)) for k in SEEDS],
    output:
        report(
            str(LAYOUT.figure("learning_curve_{month}")),
            caption="../report/learning_curve.rst",
            category="2 Station keeping with DQN",
            subcategory="Learning curves",
        ),
    log:
        month_logs("learning_curve_figure"),
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/train_curve_figure.py"


rule learning_curves:
    """Every month's learning-curve figure."""
    input:
        expand(str(LAYOUT.figure("learning_curve_{month}")), month=MONTHS),


rule tune:
    """A small Optuna study of one month (tune.*); the best trial's DQN settings as YAML."""
    input:
        synthetic=str(LAYOUT.cube("synthetic", "{month}")),
        forecast=str(LAYOUT.cube("forecast", "{month}")),
    output:
        str(LAYOUT.best_params("{month}")),
    params:
        storage=CFG.tune.storage,
        study=lambda wc: study_name(CFG, wc.month),
        trials=CFG.tune.trials,
        config=config_keys(*TRAIN_KEYS, "tune"),
    log:
        month_logs("tune"),
    threads: CFG.train.torch_threads
    resources:
        mem_mb=4000,
        runtime=240,
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/train_tune.py"


use rule train as train_tuned with:
    """Train one month's model of one training seed with the month's study's best parameters (policy dqn_tuned)."""
    input:
        synthetic=str(LAYOUT.cube("synthetic", "{month}")),
        forecast=str(LAYOUT.cube("forecast", "{month}")),
        best=str(LAYOUT.best_params("{month}")),
    output:
        model=str(LAYOUT.model("{month}", "{seed}", tuned=True)),
        curve=str(LAYOUT.curve("{month}", "{seed}", tuned=True)),
    log:
        "logs/train/{month}/tuned/seed{seed}.log",
    benchmark:
        "results/benchmarks/rules/train/{month}/tuned/seed{seed}.tsv"
