# Training (issue 6): one DQN per month on its cubes, the learning curve (paper Fig. 3), Optuna tuning.
# Checkpoints (model + replay buffer) live in results/training/{month}/checkpoints and are
# deliberately NOT declared outputs: Snakemake deletes a job's outputs before rerunning it, and a
# killed training must resume from them. They are removed once dqn.zip is written.


rule train:
    input:
        synthetic="results/winds/synthetic/{month}.zarr",
        forecast="results/winds/forecast/{month}.zarr",
    output:
        model="results/models/{month}/dqn.zip",
        curve="results/training/{month}/learning_curve.csv",
    params:
        checkpoints=lambda wc: f"results/training/{wc.month}/checkpoints",
        tensorboard=lambda wc: f"results/training/{wc.month}/tb",
        provenance=CFG.hash("seed", "source", "sim", "score", "train"),
    log:
        month_logs("train"),
    threads: CFG.train.torch_threads
    resources:
        mem_mb=4000,
        runtime=60,
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/train_month.py"


rule learning_curve_figure:
    input:
        "results/training/{month}/learning_curve.csv",
    output:
        report("results/figures/learning_curve_{month}.png", category="Training"),
    log:
        month_logs("learning_curve_figure"),
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/train_curve_figure.py"


rule learning_curves:
    input:
        expand("results/figures/learning_curve_{month}.png", month=MONTHS),


rule tune:
    input:
        synthetic="results/winds/synthetic/{month}.zarr",
        forecast="results/winds/forecast/{month}.zarr",
    output:
        "results/tuning/{month}/best.yaml",
    params:
        storage=CFG.tune.storage,
        study=lambda wc: f"hab-dqn-{wc.month}",
        trials=CFG.tune.trials,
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
