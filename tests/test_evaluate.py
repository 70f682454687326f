"""Evaluation metrics against hand cases, the per-episode format, and the tables."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hab.evaluation.episodes import EVAL_COLUMNS, batch_slices, read_eval, real_start_times, write_eval


def time_within(distance_km, radius_km):
    """An independent oracle of TWR: the share of steps (axis 0) with distance <= radius (km)."""
    return np.mean(np.asarray(distance_km, float) <= radius_km, axis=0)


def test_time_within_and_total_reward_of_a_hand_flight():
    """A balloon drifting due north at 10 m/s: after step k (60 s) it is 0.6 k km from its target
    (a meridian is a great circle), whatever its altitude. By hand, over 120 steps: within 25 km
    for k <= 41, within 50 km for k <= 83, within 75 km always; the piecewise reward is 2 for
    k <= 41, 1 for 42..83, then 0.4 * 2 ** (-(0.6 k - 50) / 100)."""
    from hab.agents.policies import RandomPolicy
    from hab.agents.rollout import run_batch
    from hab.core.config import SimConfig
    from hab.sim import BatchSimulator, Episodes, cubes

    cfg = SimConfig(steps=120, observation="paper")
    sim = BatchSimulator(*cubes.uniform(0.0, 10.0), cfg, 2, np.random.default_rng(0))
    ep = Episodes(np.array([33.0, 34.0]), np.array([-111.0, -108.0]), np.zeros(2), np.array([18e3, 22e3]))
    out, _ = run_batch(RandomPolicy(np.random.default_rng(1)), sim, ep)
    np.testing.assert_allclose(out["twr25"], 41 / 120)
    np.testing.assert_allclose(out["twr50"], 83 / 120)
    np.testing.assert_allclose(out["twr75"], 1.0)
    k = np.arange(84, 121)
    total = 41 * 2.0 + 42 * 1.0 + np.sum(0.4 * 2.0 ** (-(0.6 * k - 50.0) / 100.0))
    np.testing.assert_allclose(out["total_reward"], total, rtol=1e-9)
    np.testing.assert_allclose(out["final_distance_km"], 72.0, rtol=1e-9)
    np.testing.assert_allclose(out["max_distance_km"], 72.0, rtol=1e-9)


def test_real_start_times_interpolate_between_snapshots():
    cube_t = np.array([0.0, 3 * 3600.0, 6 * 3600.0])  # warped 3 h apart
    real = np.array(["2023-07-01T00", "2023-07-01T12", "2023-07-02T00"], dtype="datetime64[ns]")
    out = real_start_times([0.0, 1.5 * 3600.0, 6 * 3600.0], cube_t, real)
    assert out.tolist() == list(np.array(["2023-07-01T00", "2023-07-01T06", "2023-07-02T00"], dtype="datetime64[ns]").tolist())


def test_batch_slices_cover_once():
    sl = batch_slices(10, 4)
    assert [(s.start, s.stop) for s in sl] == [(0, 4), (4, 8), (8, 10)]
    with pytest.raises(ValueError):
        batch_slices(3, 0)


from test_tables import eval_frame as _frame  # noqa: E402


def test_eval_csv_round_trip(tmp_path):
    df = _frame(5, [0.1, 0.2, 0.3, 0.4, 0.5], [0, 0.2, 0.4, 0.6, 0.8])
    path = tmp_path / "2023-07" / "dqn.csv"
    write_eval(df, path)
    back = read_eval(path)
    assert list(back.columns) == list(EVAL_COLUMNS)
    pd.testing.assert_series_equal(back["start_time"], df["start_time"].astype("datetime64[ns]"), check_freq=False)
    np.testing.assert_allclose(back["twr50"], df["twr50"])
    with pytest.raises(ValueError, match="lacks columns"):
        write_eval(df.drop(columns="twr50"), tmp_path / "bad.csv")


# ---------------------------------------------------------------------------------------------
# Through the simulator (the two-layer cube of test_oracle)
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def two_layer():
    from test_oracle import two_layer_cubes

    from hab.evaluation.episodes import MonthData
    from hab.winds.lookup import ForecastWinds, SyntheticWinds

    syn, fc = two_layer_cubes()
    return MonthData("2023-07", SyntheticWinds.from_dataset(syn), ForecastWinds.from_dataset(fc), syn, fc)


@pytest.fixture(scope="module")
def small(cfg):
    from test_oracle import small_cfg

    return small_cfg(cfg, steps=200)  # > 3 h: every window holds a snapshot


def test_every_policy_gets_the_same_episodes(two_layer, small):
    from hab.evaluation.episodes import evaluate_policy

    frames = {p: evaluate_policy(p, two_layer, small) for p in ("stay", "random", "greedy")}
    cols = ["seed", "lat", "lon", "start_time", "initial_altitude_m", "fs_forecast", "fs_synthetic"]
    ref = frames["stay"][cols]
    assert len(ref) == small.eval.episodes and ref["seed"].tolist() == list(range(small.eval.episodes))
    for df in frames.values():
        pd.testing.assert_frame_equal(df[cols], ref)
    # real UTC start: the cube's 3 h warped steps are 12 h of real time, so starts spread over days
    assert ref["start_time"].min() >= pd.Timestamp("2023-07-01")
    # two opposite layers in every column: each level has an opposite one
    np.testing.assert_allclose(ref["fs_forecast"], 1.0)
    # the evaluation is reproducible and stay differs from random
    again = evaluate_policy("random", two_layer, small)
    pd.testing.assert_frame_equal(again, frames["random"])
    assert not np.allclose(frames["stay"]["total_reward"], frames["random"]["total_reward"])


def test_recorded_flights_reproduce_the_evaluation(two_layer, small):
    from hab.evaluation.episodes import evaluate_policy, record_flights

    df = evaluate_policy("random", two_layer, small)
    rows = [20, 3]  # batches 1 and 0 of 16
    tracks, metrics = record_flights("random", two_layer, small, rows)
    np.testing.assert_allclose(metrics["twr50"], df["twr50"].to_numpy()[rows])
    np.testing.assert_allclose(metrics["total_reward"], df["total_reward"].to_numpy()[rows])
    assert tracks[0].lat.shape == (small.sim.steps + 1,)
    assert tracks[1].lat[0] == pytest.approx(df["lat"].iloc[3])


def test_dqn_policy_matches_sb3_predict(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import DQN

    from hab.agents.policies import DQNPolicy

    class Dummy(gym.Env):
        observation_space = gym.spaces.Box(-1, 1, (6,), np.float32)
        action_space = gym.spaces.Discrete(3)

        def reset(self, seed=None, options=None):
            return np.zeros(6, np.float32), {}

        def step(self, action):
            return np.zeros(6, np.float32), 0.0, True, False, {}

    model = DQN("MlpPolicy", Dummy(), seed=0, policy_kwargs={"net_arch": [16]})
    model.save(tmp_path / "dqn.zip")
    pol = DQNPolicy.load(tmp_path / "dqn.zip")
    obs = np.random.default_rng(0).uniform(-1, 1, (500, 6)).astype(np.float32)
    expected, _ = model.predict(obs, deterministic=True)
    np.testing.assert_array_equal(pol.act(obs, None), expected)
    with pytest.raises(ValueError, match="expects observations of size 6"):
        pol.act(obs[:, :5], None)
    with pytest.raises(FileNotFoundError, match="nope.zip"):
        DQNPolicy.load(tmp_path / "nope.zip")


def test_metrics_agree_with_the_simulators_counters(two_layer, small):
    from hab.agents.policies import RandomPolicy
    from hab.core.rng import generator
    from hab.evaluation.episodes import evaluation_set, run_batch
    from hab.sim import BatchSimulator

    ep = evaluation_set("2023-07", small, two_layer).episodes.take(np.arange(8))
    sim = BatchSimulator(two_layer.synthetic, two_layer.forecast, small.sim, 8, generator(0, "t"))
    out, tracks = run_batch(RandomPolicy(generator(1, "t")), sim, ep, record=True)
    for r in (25, 50, 75):
        np.testing.assert_allclose(out[f"twr{r}"], sim.twr(r))
    # the kernel's TWR against the oracle on the recorded track's distances (after each step)
    from hab.core import geo

    d = geo.haversine_km(tracks.lat[1:], tracks.lon[1:], ep.target_lat[None, :], ep.target_lon[None, :])
    for r in (25, 50, 75):
        np.testing.assert_allclose(out[f"twr{r}"], time_within(d, r), atol=1e-12)
    np.testing.assert_allclose(out["max_distance_km"], d.max(axis=0), rtol=1e-6)
    # the total reward from the track's distances through the paper's piecewise reward, by hand
    cfg = small.sim
    assert (cfg.reward, cfg.inner_radius_km, cfg.radius_km, cfg.cliff_base) == ("piecewise", 25.0, 50.0, 2.0)
    by_hand = np.where(d <= 25.0, 2.0, np.where(d <= 50.0, 1.0, cfg.c_cliff * 2.0 ** (-(d - 50.0) / cfg.tau_km)))
    np.testing.assert_allclose(out["total_reward"], by_hand.sum(axis=0), rtol=1e-6)
    np.testing.assert_allclose(out["final_distance_km"], d[-1], rtol=1e-6)
    assert tracks.lat.shape == (small.sim.steps + 1, 8)
    np.testing.assert_allclose(tracks.lat[0], ep.target_lat)


def test_the_tables_pair_the_learned_policies_with_the_forecast_planner():
    """policies.csv gains, for the DQN and the ensemble (not the baselines), the paired TWR50
    difference to the forecast planner and the share of the greedy-to-planner gap closed; the
    README's table prints them beside the oracle's."""
    from test_tables import eval_frame

    from hab.evaluation.tables import policies_table, summary_markdown

    fs = [0.5, 0.5, 0.0, 0.5]
    frames = {
        ("2023-01", "greedy"): [eval_frame(4, [0.2, 0.4, 0.0, 0.6], fs)],
        ("2023-01", "oracle"): [eval_frame(4, [0.6, 0.8, 0.1, 1.0], fs)],
        ("2023-01", "forecast_planner"): [eval_frame(4, [0.4, 0.6, 0.1, 0.7], fs)],
        ("2023-01", "dqn"): [eval_frame(4, [0.4, 0.6, 0.0, 0.8], fs), eval_frame(4, [0.3, 0.5, 0.9, 0.7], fs)],
        ("2023-01", "dqn_ensemble"): [eval_frame(4, [0.5, 0.6, 0.0, 0.8], fs)],
    }
    t = policies_table(frames).set_index("policy")
    # DQN: counted means 0.55 (seed means 0.6, 0.5) against the planner's 0.5667
    assert t.loc["dqn", "counted_twr50_minus_forecast_planner"] == pytest.approx(0.55 - 1.7 / 3)
    assert t.loc["dqn_ensemble", "counted_twr50_minus_forecast_planner"] == pytest.approx((1.9 - 1.7) / 3)
    # gap closed to the planner: (0.55 - 0.4) / (0.5667 - 0.4)
    assert t.loc["dqn", "counted_gap_closed_forecast_planner"] == pytest.approx(0.15 / (1.7 / 3 - 0.4))
    assert t.loc["dqn", "counted_gap_closed_forecast_planner_ci_lo"] <= t.loc["dqn", "counted_gap_closed_forecast_planner_ci_hi"]
    assert pd.isna(t.loc["greedy", "counted_twr50_minus_forecast_planner"])
    assert pd.isna(t.loc["forecast_planner", "counted_twr50_minus_forecast_planner"])
    lines = summary_markdown(policies_table(frames)).strip().splitlines()
    assert lines[2] == ("| month | episodes (counted / all) | dqn | dqn_ensemble | greedy | forecast_planner | oracle "
                        "| DQN - greedy | gap closed | DQN - forecast_planner | dqn_ensemble - forecast_planner "
                        "| gap closed to forecast_planner |")
    assert "| 90 % [" in lines[4]
