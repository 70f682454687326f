"""Result figures: heatmap binning (score 0 left out, small bins hidden), trajectory choice, PNGs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hab.report.plots.results import (
    Trajectory,
    choose_trajectories,
    heatmap_counts,
    local_xy_km,
    plot_trajectories,
    plot_twr50_vs_score,
)


def test_heatmap_excludes_score_zero_and_hides_small_bins():
    # 6 episodes in bin (twr 0.9-1.0, fs 0.8-0.9), 4 in (0.0-0.1, 0.3-0.4), 20 with score 0
    twr = np.r_[np.full(6, 0.95), np.full(4, 0.05), np.full(20, 1.0)]
    fs = np.r_[np.full(6, 0.85), np.full(4, 0.35), np.zeros(20)]
    hm = heatmap_counts(twr, fs, n_bins=10, min_count=5)
    assert hm.n_scored == 10
    assert hm.counts[9, 8] == 6
    assert np.ma.is_masked(hm.counts[0, 3])  # 4 < 5: hidden
    assert hm.counts.count() == 1 and hm.n_used == 6
    assert hm.counts.data[:, 0].sum() == 0  # score-0 episodes are not in the first column


def test_heatmap_closed_last_bin_and_nan():
    twr = np.array([1.0] * 5 + [0.0] * 5 + [np.nan])
    fs = np.array([1.0] * 5 + [0.5] * 5 + [0.5])
    hm = heatmap_counts(twr, fs, n_bins=4, min_count=1)
    assert hm.counts[3, 3] == 5 and hm.counts[0, 2] == 5 and hm.n_scored == 10


def test_choose_trajectories_highest_twr50_first():
    df = pd.DataFrame({"seed": [0, 1, 2, 3], "twr50": [0.2, 0.9, 0.9, 0.5], "twr25": [0.1, 0.3, 0.6, 0.2]})
    assert choose_trajectories(df, 3).tolist() == [2, 1, 3]


def test_local_xy_km():
    x, y = local_xy_km(np.array([35.0, 35.0 + 50 / 111.195]), np.array([-110.0, -110.0]), 35.0, -110.0)
    assert x == pytest.approx([0.0, 0.0], abs=1e-6)
    assert y == pytest.approx([0.0, 50.0], rel=1e-3)


def _frame(rng, n):
    return pd.DataFrame({"twr50": rng.uniform(0, 1, n), "fs_forecast": rng.choice([0, 0.3, 0.6, 0.9], n)})


def test_figures_are_written(tmp_path):
    rng = np.random.default_rng(1)
    frames = {m: _frame(rng, 200) for m in ("2023-01", "2023-07")}
    out = tmp_path / "hm.png"
    maps = plot_twr50_vs_score(frames, out)
    assert out.stat().st_size > 10_000 and set(maps) == set(frames)
    t = np.linspace(0, 2 * np.pi, 100)
    tr = Trajectory(t * 3600, 35 + 0.3 * np.sin(t), -110 + 0.3 * np.cos(t), 20000 + 1000 * np.sin(t), 35.0, -110.0, 0.8, 7)
    out2 = tmp_path / "tr.png"
    plot_trajectories({"2023-01": [tr], "2023-07": [tr, tr]}, out2)
    assert out2.stat().st_size > 10_000
    assert not list(tmp_path.glob(".*.tmp"))


def test_dqn_flights_rerun_and_snapshot(tmp_path, cfg):
    """Recorded DQN flights reproduce the evaluation; the Figure-1 snapshot is drawn from one."""
    import gymnasium as gym
    from stable_baselines3 import DQN
    from test_oracle import small_cfg, two_layer_cubes

    from hab.evaluation.episodes import MonthData, evaluate_policy
    from hab.report.plots.results import draw_snapshot, month_trajectories
    from hab.sim.observation import observation_names
    from hab.winds.lookup import ForecastWinds, SyntheticWinds

    syn, fc = two_layer_cubes()
    data = MonthData("2023-07", SyntheticWinds.from_dataset(syn), ForecastWinds.from_dataset(fc), syn, fc)
    c = small_cfg(cfg, steps=200)
    dim = len(observation_names(data.forecast.n_levels, c.sim.observation, c.sim.history_steps))

    class Spaces(gym.Env):
        observation_space = gym.spaces.Box(-4, 4, (dim,), np.float32)
        action_space = gym.spaces.Discrete(3)

    model = DQN("MlpPolicy", Spaces(), seed=3, policy_kwargs={"net_arch": [8]})
    model.save(tmp_path / "dqn.zip")
    df = evaluate_policy("dqn", data, c, tmp_path / "dqn.zip")
    rows = choose_trajectories(df, 2)
    flights = month_trajectories(data, df, c, tmp_path / "dqn.zip", rows)
    assert [f.seed for f in flights] == df["seed"].to_numpy()[rows].tolist()
    assert flights[0].lat.shape == (c.sim.steps + 1,) and flights[0].twr50 == df["twr50"].max()
    out = tmp_path / "snap.png"
    draw_snapshot(data, flights[0], c, out, "test")
    assert out.stat().st_size > 20_000


def test_policies_figure_from_the_policy_table(tmp_path, monkeypatch):
    from test_tables import eval_frame

    from hab.evaluation.tables import policies_table
    from hab.report.plots.results import plot_policies

    fs = [0.5, 0.5, 0.0, 0.5]
    frames = {("2023-07", p): [eval_frame(4, v, fs)] for p, v in
              (("greedy", [0.2, 0.4, 0.0, 0.6]), ("oracle", [0.6, 0.8, 0.1, 1.0]))}
    frames[("2023-07", "dqn")] = [eval_frame(4, [0.4, 0.6, 0.0, 0.8], fs), eval_frame(4, [0.3, 0.5, 0.9, 0.7], fs)]
    out = tmp_path / "policies.png"
    table = policies_table(frames)
    drawn = []
    import hab.report.plots.results as results

    save = results._save
    monkeypatch.setattr(results, "_save", lambda fig, path: (drawn.append(fig.axes[0]), save(fig, path)))
    plot_policies(table, out, "offline")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # what is drawn: one bar per policy, its height the table's counted mean, its error bar the interval
    (ax,) = drawn
    heights = {c.get_label(): [b.get_height() for b in c] for c in ax.containers if hasattr(c, "patches")}
    rows = table.set_index("policy")
    assert set(heights) == {"greedy", "oracle", "dqn"}
    for pol, h in heights.items():
        assert h == pytest.approx([rows.loc[pol, "counted_twr50_mean"]])
    # by hand: greedy's counted episodes (score > 0) are 0.2, 0.4, 0.6; the DQN's seeds 0.6 and 0.5
    assert heights["greedy"] == pytest.approx([0.4]) and heights["dqn"] == pytest.approx([0.55])
    (bars,) = [c for c in ax.containers if c.get_label() == "dqn"]
    (segment,) = bars.errorbar.lines[2][0].get_segments()
    assert segment[0][1] == pytest.approx(rows.loc["dqn", "counted_twr50_ci_lo"])
    assert segment[1][1] == pytest.approx(rows.loc["dqn", "counted_twr50_ci_hi"])
