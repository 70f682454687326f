# Station keeping on real winds (docs/real-winds.md): the real-winds profile's months (config/tucson.yaml:
# one station's held UWyo pages in real.soundings_dir) imported, their truth cube built by the
# pipeline's own rules, the observed forecast made without ERA5 (real_winds.forecast: synthetic |
# persistence), each calendar month's DQN trained on the past years joined along time, and every
# policy flown on every month (the test years out of sample, the training years in sample).
# Not in `all`:  snakemake -c2 real_winds --configfile config/config.yaml config/tucson.yaml
# The plan (which months train and which fly) is read lazily, so that other profiles never check it.
from hab.experiments.real_winds import evaluation_files, model_paths, real_plan
from hab.sources.held_pages import month_pages

REAL_MODE = CFG.real_winds.forecast
# real.soundings_dir relative to the working directory, else to the workflow's own folder (the vendored pages)
REAL_PAGES = next((d for d in (Path(CFG.real.soundings_dir), Path(workflow.basedir) / CFG.real.soundings_dir)
                   if d.is_dir()), Path(CFG.real.soundings_dir))
REAL_LAYOUT = Layout(f"results/real_winds/{REAL_MODE}")
REAL_TRUTH = "results/real_winds/truth/{month}.zarr"
REAL_MANIFEST = "data/real_winds/soundings/{month}/manifest.csv"
REAL_TABLE = "real_twr50" if REAL_MODE == "persistence" else f"real_twr50_{REAL_MODE}"
REAL_BASELINES = [p for p in CFG.eval.policies if p not in LEARNED and p not in ENSEMBLES]
REAL_POLICIES = ["dqn", *(p for p in CFG.eval.policies if p != "dqn")]
SECTION_REAL_WINDS = "7 Real winds: station keeping"


rule real_soundings:
    """One month's held UWyo page imported (every ascent written or rejected with its reason) and its manifest."""
    input:
        page=lambda wc: str(month_pages(REAL_PAGES, [wc.month])[wc.month]),
    output:
        REAL_MANIFEST,
    params:
        config=config_keys("stations", "soundings.hours_utc", "winds.altitude_min_m", "winds.altitude_max_m"),
    log:
        "logs/real_winds/soundings/{month}.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/real_winds_soundings.py"


rule real_truth_cube:
    """The month's truth cube from its soundings alone (one station: horizontally uniform)."""
    input:
        manifest=REAL_MANIFEST,
    output:
        directory(REAL_TRUTH),
    params:
        config=config_keys("region", "stations", "soundings.hours_utc", "real_winds.min_ascent_days",
                           *WINDS_CUBE_KEYS),
    log:
        "logs/real_winds/truth/{month}.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/real_winds_truth.py"


rule real_cubes:
    """The (truth, forecast) pair the profile's mode flies: the observed forecast made without ERA5."""
    input:
        truth=REAL_TRUTH,
        manifest=REAL_MANIFEST,
    output:
        synthetic=directory(str(REAL_LAYOUT.cube("synthetic", "{month}"))),
        forecast=directory(str(REAL_LAYOUT.cube("forecast", "{month}"))),
    params:
        config=config_keys("era5.pressure_levels_hpa", "real_winds.forecast"),
    log:
        f"logs/real_winds/{REAL_MODE}/cubes/{{month}}.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/real_winds_cubes.py"


rule real_train:
    """One calendar month's DQN (one training seed) on its training years joined along time."""
    input:
        synthetic=lambda wc: [str(REAL_LAYOUT.cube("synthetic", m))
                              for m in real_plan(CFG, REAL_PAGES)[wc.calendar].train],
        forecast=lambda wc: [str(REAL_LAYOUT.cube("forecast", m)) for m in real_plan(CFG, REAL_PAGES)[wc.calendar].train],
    output:
        model=str(REAL_LAYOUT.model("past-{calendar}", "{seed}")),
        curve=str(REAL_LAYOUT.curve("past-{calendar}", "{seed}")),
    wildcard_constraints:
        calendar=r"\d{2}",
    params:
        months=lambda wc: list(real_plan(CFG, REAL_PAGES)[wc.calendar].train),
        checkpoints=beside_curve("checkpoints"),
        config=config_keys(*TRAIN_KEYS, "real_winds.test_years"),
    log:
        f"logs/real_winds/{REAL_MODE}/train/{{calendar}}/seed{{seed}}.log",
    benchmark:
        f"results/benchmarks/rules/real_winds/{REAL_MODE}/train/{{calendar}}/seed{{seed}}.tsv"
    threads: CFG.train.torch_threads
    priority: 10
    resources:
        mem_mb=4000,
        runtime=240,
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/real_winds_train.py"


# One rule flies every policy; the DQN's and the ensemble's rules are it with their own policy (and the
# DQN's with one file per seed).
rule real_evaluate_baseline:
    """Fly one baseline on one real month's evaluation set."""
    input:
        synthetic=str(REAL_LAYOUT.cube("synthetic", "{month}")),
        forecast=str(REAL_LAYOUT.cube("forecast", "{month}")),
        # every seed's past-years model of the month's calendar month (none for a baseline)
        models=lambda wc: model_paths(REAL_LAYOUT, wc.month, SEEDS) if registry.get(wc.policy).needs_models else [],
    output:
        str(REAL_LAYOUT.evaluation("{month}", "{policy}", learned=False)),
    wildcard_constraints:
        policy="|".join(REAL_BASELINES),
    params:
        config=lambda wc: config_keys(*EVAL_KEYS, *POLICY_KEYS.get(wc.policy, ())),
    log:
        f"logs/real_winds/{REAL_MODE}/eval/{{month}}/{{policy}}.log",
    benchmark:
        f"results/benchmarks/rules/real_winds/{REAL_MODE}/eval/{{month}}/{{policy}}.tsv"
    threads: 1
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/eval_policy.py"


use rule real_evaluate_baseline as real_evaluate_dqn with:
    """Fly each seed's past-years model of the month's calendar month on the month's evaluation set."""
    output:
        [str(REAL_LAYOUT.evaluation("{month}", "{policy}", k, learned=True)) for k in SEEDS],
    wildcard_constraints:
        policy="dqn",


use rule real_evaluate_baseline as real_evaluate_ensemble with:
    """Fly every seed's past-years model of the month's calendar month as one controller."""
    wildcard_constraints:
        policy="dqn_ensemble",


rule real_twr50_table:
    """Month x year x policy on real winds (TWR50 with intervals, DQN - greedy, gap closed), the
    seasonal ordering per year, and its figure."""
    input:
        lambda wc: [p for row in evaluation_files(CFG, REAL_LAYOUT, SEEDS, REAL_POLICIES, REAL_PAGES)
                    for p in row[-1]],
    output:
        table=report(str(LAYOUT.table(REAL_TABLE)), caption="../report/real_winds.rst",
                     category=SECTION_REAL_WINDS,
                     labels={"table": REAL_TABLE}),
        ordering=str(LAYOUT.table(f"{REAL_TABLE}_ordering")),
        figure=report(str(LAYOUT.figure(REAL_TABLE)), caption="../report/real_winds.rst", category=SECTION_REAL_WINDS,
                      labels={"figure": REAL_TABLE}),
    params:
        files=lambda wc: evaluation_files(CFG, REAL_LAYOUT, SEEDS, REAL_POLICIES, REAL_PAGES),
        test_years=list(CFG.real_winds.test_years),
        forecast=REAL_MODE,
    log:
        f"logs/real_winds/{REAL_MODE}/table.log",
    conda:
        "../envs/hab.yaml"
    script:
        "../scripts/real_winds_table.py"


rule real_winds:
    """The real-winds table, the seasonal ordering and its figure (not in `all`)."""
    input:
        rules.real_twr50_table.output,


localrules:
    real_twr50_table,
    real_winds,
