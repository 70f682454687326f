"""The paper's other findings (hab.experiments.stages): tables from hand-made frames, the pooled cubes,
config overlays, the figures, and (slow) `paper_experiments` end to end on the tiny config."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_experiment_tables import frame

from hab.core.config import ConfigError, load_config
from hab.experiments import stages as X
from hab.experiments import tables as T
from hab.experiments.importance import importance_frame

REPO = Path(__file__).resolve().parents[1]


# --- configuration ---------------------------------------------------------------------------


def test_variant_config_overlays_one_key_and_rejects_unknown_variants():
    cfg = load_config()
    google = X.variant_config(cfg, "reward-google")
    assert google.sim.reward == "google" and google.sim.observe == cfg.sim.observe
    assert google.train == cfg.train and google.eval == cfg.eval
    assert X.variant_config(cfg, X.PERFECT).sim.observe == "synthetic"
    assert X.variant_config(cfg, X.POOLED) is cfg
    with pytest.raises(ConfigError, match="reward-nope"):
        X.variant_config(cfg, "reward-nope")
    with pytest.raises(ConfigError, match="experiments.rewards"):
        X.reward_variant("piecewise")


def test_experiment_seeds_default_and_bounds():
    cfg = load_config()
    assert X.experiment_seeds(cfg) == list(range(cfg.experiments.seeds))
    every = cfg.with_("experiments.seeds", None)
    assert X.experiment_seeds(every) == list(range(cfg.train.seeds))
    many = cfg.with_("experiments.seeds", cfg.train.seeds + 1)
    with pytest.raises(ConfigError, match="experiments.seeds"):
        X.experiment_seeds(many)


def test_score_bins_must_ascend_in_unit_interval():
    cfg = load_config()
    assert X.score_bin_edges(cfg).tolist() == [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    bad = cfg.with_("experiments.score_bins", [0.0, 0.5, 0.4])
    with pytest.raises(ConfigError, match="experiments.score_bins"):
        X.score_bin_edges(bad)


def test_layout_paths_follow_the_main_naming():
    lay = X.ExperimentLayout("res")
    assert lay.variant("reward-google").model("2023-01", 1) == Path("res/experiments/reward-google/models/2023-01/seed1/dqn.zip")
    assert lay.variant(X.PERFECT).evaluation("2023-04", "dqn", 0) == Path(
        "res/experiments/observe-synthetic/eval/2023-04/dqn/seed0.csv")
    assert lay.pooled_model(2) == Path("res/experiments/pooled/models/all/seed2/dqn.zip")
    assert lay.transfer_evaluation("2023-01", "2023-07", 0) == Path(
        "res/experiments/transfer/from-2023-01/eval/2023-07/dqn/seed0.csv")
    assert lay.evaluations("main", "2023-01", [0, 1]) == ["res/eval/2023-01/dqn/seed0.csv",
                                                          "res/eval/2023-01/dqn/seed1.csv"]
    assert lay.evaluations(X.POOLED, "2023-01", [0]) == ["res/experiments/pooled/eval/2023-01/dqn/seed0.csv"]
    assert lay.models(X.POOLED, "2023-01", [1]) == ["res/experiments/pooled/models/all/seed1/dqn.zip"]
    assert lay.models("reward-google", "2023-01", [0]) == ["res/experiments/reward-google/models/2023-01/seed0/dqn.zip"]
    assert X.flat_paths({"a": {"m1": ["x", "y"], "m2": ["z"]}, "b": {"m1": ["w"]}}) == ["x", "y", "z", "w"]


# --- stage files ------------------------------------------------------------------------------


def test_benchmark_summary(tmp_path):
    for name, s in (("a.tsv", 12.5), ("b.tsv", 30.0)):
        (tmp_path / name).write_text(f"s\th:m:s\tmax_rss\n{s}\t0:00:{int(s)}\t100\n")
    table = X.run_benchmark_summary({"train": [tmp_path / "a.tsv", tmp_path / "b.tsv", tmp_path / "gone.tsv"],
                                     "none": []}, tmp_path / "t.csv")
    row = table.set_index("part").loc["train"]
    assert row["jobs"] == 2 and row["job_s_sum"] == 42.5 and row["job_s_max"] == 30.0
    assert table.set_index("part").loc["none", "jobs"] == 0
    assert (tmp_path / "t.csv").is_file()


# --- figures ---------------------------------------------------------------------------------


def test_figures_are_written(tmp_path):
    from hab.report.plots import experiments as P

    rng = np.random.default_rng(2)
    base = {m: [frame(rng.uniform(0, 1, 60), fs=rng.uniform(0, 1, 60))] for m in ("2023-01", "2023-07")}
    rewards = T.rewards_table({"piecewise": base, "euclidean": base})
    P.plot_rewards(rewards, tmp_path / "r.png", "offline")
    P.plot_perfect_forecast({"forecast": base["2023-01"][0], "synthetic": base["2023-07"][0]}, tmp_path / "p.png",
                            X.PERFECT_LABELS, 5, 1)
    P.plot_transfer(T.transfer_table({"2023-01": base, "2023-07": base}), tmp_path / "t.png", "offline")
    imp = pd.concat([importance_frame(m, {"learning_rate": 0.7, "gamma": 0.3}, 4, 0.5) for m in base])
    P.plot_importance(imp, tmp_path / "i.png", [4, 4])
    for name in ("r", "p", "t", "i"):
        assert (tmp_path / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- end to end ------------------------------------------------------------------------------


@pytest.mark.slow
def test_paper_experiments_end_to_end(tmp_path):
    """Every experiment rule on the tiny config: tables and figures, the transfer diagonal equal to
    Table 5, and an experiment evaluation of the month's own model equal to the main evaluation."""
    cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "--directory", str(tmp_path),
           "--configfile", str(REPO / ".test" / "config.yaml"), "-c2", "paper_experiments",
           "results/tables/twr50.csv"]
    run = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-8000:]
    res = tmp_path / "results"
    for name in ("rewards", "perfect_forecast", "transfer", "tuning_importance"):
        assert (res / "tables" / f"{name}.csv").is_file() and (res / "figures" / f"{name}.png").is_file()
    rewards = pd.read_csv(res / "tables/rewards.csv")
    assert set(rewards["reward"]) == {"piecewise", "google", "euclidean"}
    assert rewards[["counted_twr50_mean", "counted_minus_piecewise"]].notna().all().all()
    assert (rewards.loc[rewards["reward"] == "piecewise", "counted_minus_piecewise"] == 0).all()
    perfect = pd.read_csv(res / "tables/perfect_forecast.csv")
    assert set(perfect["model"]) == {"forecast", "synthetic"} and len(perfect) == 2 * 5
    transfer = pd.read_csv(res / "tables/transfer.csv").set_index(["train_month", "eval_month"])
    twr = pd.read_csv(res / "tables/twr50.csv").set_index("month")
    assert transfer.loc[("2023-07", "2023-07"), "counted_twr50_mean"] == pytest.approx(
        twr.loc["2023-07", "counted_twr50_mean"], abs=1e-4)
    assert ("pooled", "2023-07") in transfer.index
    importance = pd.read_csv(res / "tables/tuning_importance.csv")
    assert importance["importance"].sum() == pytest.approx(1.0, abs=1e-3)
    timings = pd.read_csv(res / "tables/experiments_time.csv").set_index("part")
    assert timings.loc["rewards: training", "jobs"] == 2 and timings.loc["tuning", "job_s_sum"] > 0
    # the experiments' evaluation path gives the main pipeline's evaluation of the same model
    from hab.evaluation.episodes import read_eval

    cfg = load_config(REPO / "config/config.yaml", REPO / ".test/config.yaml")
    out = tmp_path / "again.csv"
    X.run_evaluate_models("2023-07", cfg, (res / "winds/synthetic/2023-07.zarr", res / "winds/forecast/2023-07.zarr"),
                                  [res / "models/2023-07/seed0/dqn.zip"], [out])
    main = read_eval(res / "eval/2023-07/dqn/seed0.csv")
    pd.testing.assert_frame_equal(read_eval(out), main)
