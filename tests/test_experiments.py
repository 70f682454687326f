"""The paper's other findings (hab.experiments): tables from hand-made frames, the pooled cubes,
config overlays, the figures, and (slow) `paper_experiments` end to end on the tiny config."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hab import experiments as X
from hab.config import ConfigError, deep_merge, from_dict, load_config
from hab.tables import t_interval
from hab.winds.lookup import ForecastWinds, SyntheticWinds

REPO = Path(__file__).resolve().parents[1]


def frame(twr50, fs=None, counted=None, seeds=None) -> pd.DataFrame:
    """A per-episode evaluation frame with the columns the tables read."""
    twr = np.asarray(twr50, dtype=np.float64)
    n = twr.size
    fs = np.linspace(0.05, 0.95, n) if fs is None else np.asarray(fs, dtype=np.float64)
    counted = fs > 0 if counted is None else np.asarray(counted, dtype=bool)
    return pd.DataFrame({"seed": np.arange(n) if seeds is None else seeds, "fs_forecast": fs, "counted": counted,
                         "twr50": twr})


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
    every = from_dict(deep_merge(cfg.to_dict(), {"experiments": {"seeds": None}}))
    assert X.experiment_seeds(every) == list(range(cfg.train.seeds))
    many = from_dict(deep_merge(cfg.to_dict(), {"experiments": {"seeds": cfg.train.seeds + 1}}))
    with pytest.raises(ConfigError, match="experiments.seeds"):
        X.experiment_seeds(many)


def test_score_bins_must_ascend_in_unit_interval():
    cfg = load_config()
    assert X.score_bin_edges(cfg).tolist() == [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    bad = from_dict(deep_merge(cfg.to_dict(), {"experiments": {"score_bins": [0.0, 0.5, 0.4]}}))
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


# --- tables ----------------------------------------------------------------------------------


def test_rewards_table_pairs_seed_with_seed_and_stacks_months():
    rng = np.random.default_rng(0)
    base = {m: [frame(rng.uniform(0.3, 0.9, 40)) for _ in range(3)] for m in ("2023-01", "2023-07")}
    shift = np.array([-0.10, -0.12, -0.08])
    google = {m: [df.assign(twr50=df["twr50"] + d) for df, d in zip(fr, shift, strict=True)] for m, fr in base.items()}
    table = X.rewards_table({"piecewise": base, "google": google})
    assert list(table["month"].unique()) == ["2023-01", "2023-07", "all"]
    row = table[(table["month"] == "2023-01") & (table["reward"] == "google")].iloc[0]
    assert row["seeds"] == 3 and row["ci_method"] == "t over seed means"
    mean, lo, hi = t_interval(shift)
    assert row["counted_minus_piecewise"] == pytest.approx(mean)
    assert row["counted_minus_piecewise_ci_lo"] == pytest.approx(lo)
    assert row["counted_minus_piecewise_ci_hi"] == pytest.approx(hi)
    ref = table[(table["month"] == "2023-01") & (table["reward"] == "piecewise")].iloc[0]
    assert ref["counted_minus_piecewise"] == 0.0
    want = np.mean([df["twr50"].mean() for df in base["2023-01"]])
    assert ref["counted_twr50_mean"] == pytest.approx(want)
    everything = table[(table["month"] == "all") & (table["reward"] == "piecewise")].iloc[0]
    assert everything["counted_episodes"] == 80
    stacked = [np.concatenate([base[m][k]["twr50"] for m in base]).mean() for k in range(3)]
    assert everything["counted_twr50_mean"] == pytest.approx(np.mean(stacked))


def test_rewards_table_counted_and_all_episode_sets_differ():
    df = frame([1.0, 0.0, 0.5, 0.5], fs=[0.0, 0.0, 0.5, 0.5])
    table = X.rewards_table({"piecewise": {"2023-01": [df]}, "google": {"2023-01": [df.assign(twr50=0.25)]}})
    g = table[table["reward"] == "google"].iloc[0]
    assert g["counted_episodes"] == 2 and g["all_episodes"] == 4
    assert g["counted_minus_piecewise"] == pytest.approx(-0.25)
    assert g["all_minus_piecewise"] == pytest.approx(np.mean([0.25 - 1.0, 0.25, -0.25, -0.25]))
    assert g["ci_method"] == "t over episodes"


def test_rewards_table_errors_name_the_problem():
    a = frame([0.5, 0.5])
    with pytest.raises(ValueError, match="reference reward 'piecewise'"):
        X.rewards_table({"google": {"2023-01": [a]}})
    with pytest.raises(ValueError, match="google.*2023-07"):
        X.rewards_table({"piecewise": {"2023-07": [a]}, "google": {"2023-01": [a]}})
    with pytest.raises(ValueError, match="same episodes"):
        X.rewards_table({"piecewise": {"2023-01": [a]}, "google": {"2023-01": [frame([0.5, 0.5], seeds=[3, 4])]}})
    with pytest.raises(ValueError, match="seed k with seed k"):
        X.paired_seeds([a, a], [a], "twr50", "counted")


def test_score_bin_table_shares_of_perfect_twr50_per_bin():
    fs = np.array([0.0, 0.1, 0.2, 0.5, 0.85, 0.9, 1.0, 0.95])
    twr = np.array([1.0, 1.0, 0.0, 0.5, 1.0, 1.0, 0.5, 0.0])
    seed2 = twr.copy()
    seed2[4] = 0.0
    frames = {"synthetic": {"2023-01": [frame(twr, fs), frame(seed2, fs)]}}
    table = X.score_bin_table(frames, [0.0, 0.2, 0.8, 1.0]).set_index("fs_lo")
    # score 0 is in no bin; 0.2 falls in (0, 0.2]
    assert table.loc[0.0, "episodes"] == 2 and table.loc[0.0, "p_twr50_is_1"] == 0.5
    assert table.loc[0.2, "episodes"] == 1 and table.loc[0.2, "twr50_mean"] == 0.5
    top = table.loc[0.8]
    assert top["episodes"] == 4
    assert top["p_twr50_is_1"] == pytest.approx(np.mean([2 / 4, 1 / 4]))
    assert top["twr50_mean"] == pytest.approx(np.mean([2.5 / 4, 1.5 / 4]))
    empty = X.score_bin_table(frames, [0.0, 0.01, 1.0]).set_index("fs_lo")
    assert empty.loc[0.0, "episodes"] == 0 and np.isnan(empty.loc[0.0, "p_twr50_is_1"])


def test_score_bin_table_paired_difference_to_the_reference_model():
    fs = np.array([0.1, 0.9, 0.9, 0.95, 0.85])
    main = frame([1.0, 1.0, 0.5, 0.0, 0.5], fs)
    perfect = frame([1.0, 1.0, 1.0, 1.0, 0.5], fs)
    table = X.score_bin_table({"forecast": {"2023-01": [main]}, "synthetic": {"2023-01": [perfect]}},
                              [0.0, 0.8, 1.0], reference="forecast")
    top = table[(table["model"] == "synthetic") & (table["fs_lo"] == 0.8)].iloc[0]
    diffs = np.array([0.0, 1.0, 1.0, 0.0])  # TWR50 = 1 indicators, perfect minus main, episode by episode
    mean, lo, hi = t_interval(diffs)
    assert top["p_minus_ref"] == pytest.approx(mean) and top["p_minus_ref_ci_lo"] == pytest.approx(lo)
    assert top["p_minus_ref_ci_hi"] == pytest.approx(hi)
    assert top["twr50_minus_ref"] == pytest.approx(np.mean([0.0, 0.5, 1.0, 0.0]))
    ref = table[table["model"] == "forecast"]
    assert (ref["p_minus_ref"].fillna(0.0) == 0.0).all()
    with pytest.raises(ValueError, match="reference model 'main'"):
        X.score_bin_table({"forecast": {"2023-01": [main]}}, [0.0, 1.0], reference="main")


def test_transfer_table_diagonal_is_the_own_evaluation():
    rng = np.random.default_rng(1)
    own = {m: [frame(rng.uniform(0, 1, 30), seeds=np.arange(30) + i) for _ in range(2)]
           for i, m in enumerate(("2023-01", "2023-07"))}
    frames = {
        "2023-01": {"2023-01": own["2023-01"], "2023-07": [df.assign(twr50=df["twr50"] * 0.5) for df in own["2023-07"]]},
        "2023-07": {"2023-01": [df.assign(twr50=0.1) for df in own["2023-01"]], "2023-07": own["2023-07"]},
        "pooled": {m: fr[:1] for m, fr in own.items()},
    }
    table = X.transfer_table(frames).set_index(["train_month", "eval_month"])
    for m, fr in own.items():
        assert table.loc[(m, m), "counted_twr50_mean"] == pytest.approx(np.mean([df["twr50"].mean() for df in fr]))
        assert table.loc[(m, m), "counted_minus_own"] == 0.0
    assert table.loc[("2023-07", "2023-01"), "counted_twr50_mean"] == pytest.approx(0.1)
    assert table.loc[("2023-01", "2023-07"), "counted_minus_own"] == pytest.approx(
        -0.5 * table.loc[("2023-07", "2023-07"), "counted_twr50_mean"])
    assert table.loc[("pooled", "2023-01"), "seeds"] == 1


def test_importance_frame_and_benchmark_summary(tmp_path):
    f = X.importance_frame("2023-01", {"gamma": 0.1, "learning_rate": 0.6, "batch_size": 0.3}, 8, 0.71)
    assert f["param"].tolist() == ["learning_rate", "batch_size", "gamma"]
    assert f["rank"].tolist() == [1, 2, 3] and (f["trials_complete"] == 8).all()
    for name, s in (("a.tsv", 12.5), ("b.tsv", 30.0)):
        (tmp_path / name).write_text(f"s\th:m:s\tmax_rss\n{s}\t0:00:{int(s)}\t100\n")
    table = X.run_benchmark_summary({"train": [tmp_path / "a.tsv", tmp_path / "b.tsv", tmp_path / "gone.tsv"],
                                     "none": []}, tmp_path / "t.csv")
    row = table.set_index("part").loc["train"]
    assert row["jobs"] == 2 and row["job_s_sum"] == 42.5 and row["job_s_max"] == 30.0
    assert table.set_index("part").loc["none", "jobs"] == 0
    assert (tmp_path / "t.csv").is_file()


# --- pooled cubes ----------------------------------------------------------------------------


def month_cubes(nt: int, dt: float, value: float) -> tuple[SyntheticWinds, ForecastWinds]:
    t = np.arange(nt) * dt
    z, y, x, lev = np.array([15e3, 20e3, 25e3]), np.array([30.0, 31.0]), np.array([-110.0, -109.0]), np.array([50.0, 70.0])
    rng = np.random.default_rng(int(value))
    u = value + rng.normal(size=(nt, 3, 2, 2))
    fu = value + rng.normal(size=(nt, 2, 2, 2))
    alt = np.broadcast_to(np.array([20e3, 18e3])[None, :, None, None], (nt, 2, 2, 2))
    return SyntheticWinds(t, z, y, x, u, -u), ForecastWinds(t, lev, y, x, fu, -fu, alt)


def test_pooled_offsets_leave_one_snapshot_step():
    assert X.pooled_offsets([100.0, 50.0, 10.0], [10.0, 5.0, 1.0]).tolist() == [0.0, 110.0, 165.0]


def test_pooled_winds_keep_each_month_at_its_offset():
    parts = {"2023-01": month_cubes(5, 3600.0, 1.0), "2023-04": month_cubes(4, 3600.0, 10.0)}
    syn, fc, offsets = X.pooled_winds(parts)
    assert offsets == {"2023-01": 0.0, "2023-04": 5 * 3600.0}
    assert syn.t_s.tolist() == (np.arange(9) * 3600.0).tolist() and np.array_equal(fc.t_s, syn.t_s)
    t = np.array([1800.0, 7000.0])
    for month, (s, f) in parts.items():
        u0, v0 = s.wind(t, 17e3, 30.4, -109.3)
        u1, v1 = syn.wind(t + offsets[month], 17e3, 30.4, -109.3)
        np.testing.assert_allclose(u1, u0, rtol=1e-6)
        np.testing.assert_allclose(v1, v0, rtol=1e-6)
        c0, c1 = f.column(t, 30.4, -109.3), fc.column(t + offsets[month], 30.4, -109.3)
        for a, b in zip(c0, c1, strict=True):
            np.testing.assert_allclose(b, a, rtol=1e-6)


def test_pooled_winds_refuse_different_grids():
    s, f = month_cubes(3, 3600.0, 1.0)
    other = SyntheticWinds(s.t_s, s.alt_m, s.lat + 0.5, s.lon, s.u, s.v)
    with pytest.raises(ValueError, match="2023-04's latitude grid differs"):
        X.pooled_winds({"2023-01": (s, f), "2023-04": (other, f)})


def test_shift_episodes_moves_only_start_times():
    from hab.sim.episodes import Episodes

    ep = Episodes(np.array([30.0, 31.0]), np.array([-110.0, -109.0]), np.array([0.0, 50.0]), np.array([16e3, 17e3]))
    moved = X.shift_episodes(ep, 1000.0)
    assert moved.t0_s.tolist() == [1000.0, 1050.0]
    assert np.array_equal(moved.target_lat, ep.target_lat) and np.array_equal(moved.alt0_m, ep.alt0_m)


# --- figures ---------------------------------------------------------------------------------


def test_figures_are_written(tmp_path):
    from hab.plots import experiments as P

    rng = np.random.default_rng(2)
    base = {m: [frame(rng.uniform(0, 1, 60), fs=rng.uniform(0, 1, 60))] for m in ("2023-01", "2023-07")}
    rewards = X.rewards_table({"piecewise": base, "euclidean": base})
    P.plot_rewards(rewards, tmp_path / "r.png", "offline")
    P.plot_perfect_forecast({"forecast": base["2023-01"][0], "synthetic": base["2023-07"][0]}, tmp_path / "p.png",
                            X.PERFECT_LABELS, 5, 1)
    P.plot_transfer(X.transfer_table({"2023-01": base, "2023-07": base}), tmp_path / "t.png", "offline")
    imp = pd.concat([X.importance_frame(m, {"learning_rate": 0.7, "gamma": 0.3}, 4, 0.5) for m in base])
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
    from hab.evaluate import read_eval

    cfg = load_config(REPO / "config/config.yaml", REPO / ".test/config.yaml")
    out = tmp_path / "again.csv"
    X.run_evaluate_models("2023-07", cfg, (res / "winds/synthetic/2023-07.zarr", res / "winds/forecast/2023-07.zarr"),
                                  [res / "models/2023-07/seed0/dqn.zip"], [out])
    main = read_eval(res / "eval/2023-07/dqn/seed0.csv")
    pd.testing.assert_frame_equal(read_eval(out), main)
