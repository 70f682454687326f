"""The learning-curve writer, the periodic and progress callbacks (no simulator needed)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from gymnasium import spaces
from stable_baselines3 import DQN
from stable_baselines3.common.vec_env import VecEnv

from hab.agents.callbacks import (
    CURVE_COLUMNS,
    LearningCurve,
    LearningCurveCallback,
    PeriodicCallback,
    TqdmCallback,
    episode_record,
)


class LayerVecEnv(VecEnv):
    """A tiny batched station-keeping game with the HabVecEnv info contract.

    Position x (km) on a line; two wind layers blow at +-`wind` km/step (altitude < 0.5: +,
    above: -); actions 0/1/2 descend / stay / ascend by 0.2. Reward 2 within 25 km, 1 within
    50 km, 0.4 * 2**-(d-50)/100 beyond. Episodes last `length` steps and end with the SB3
    "episode" dict plus twr25/50/75 (fractions of steps within 25/50/75 km).
    """

    def __init__(self, n_envs: int = 8, length: int = 40, wind: float = 6.0, seed: int = 0) -> None:
        obs_space = spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float32)
        self.render_mode = None
        super().__init__(n_envs, obs_space, spaces.Discrete(3))
        self.length, self.wind = length, wind
        self.rng = np.random.default_rng(seed)
        self._actions = np.zeros(n_envs, dtype=np.int64)
        self.x = np.zeros(n_envs)
        self.alt = np.zeros(n_envs)
        self.t = np.zeros(n_envs, dtype=np.int64)
        self.ret = np.zeros(n_envs)
        self.inside = np.zeros((n_envs, 3))

    def _reset_rows(self, rows: np.ndarray) -> None:
        k = int(rows.sum()) if rows.dtype == bool else len(rows)
        self.x[rows] = self.rng.uniform(-40, 40, k)
        self.alt[rows] = self.rng.uniform(0, 1, k)
        self.t[rows] = 0
        self.ret[rows] = 0.0
        self.inside[rows] = 0.0

    def _obs(self) -> np.ndarray:
        layer = np.where(self.alt < 0.5, 1.0, -1.0)
        return np.stack([self.x / 50.0, self.alt, layer], axis=1).astype(np.float32)

    def reset(self) -> np.ndarray:
        self._reset_rows(np.ones(self.num_envs, dtype=bool))
        return self._obs()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        self.alt = np.clip(self.alt + 0.2 * (self._actions - 1), 0.0, 1.0)
        self.x = self.x + np.where(self.alt < 0.5, self.wind, -self.wind)
        d = np.abs(self.x)
        reward = np.where(d <= 25, 2.0, np.where(d <= 50, 1.0, 0.4 * 2.0 ** (-(d - 50) / 100)))
        self.inside += np.stack([d <= 25, d <= 50, d <= 75], axis=1)
        self.ret += reward
        self.t += 1
        done = self.t >= self.length
        infos: list[dict] = [{} for _ in range(self.num_envs)]
        obs = self._obs()
        for i in np.flatnonzero(done):
            twr = self.inside[i] / self.length
            infos[i] = {"terminal_observation": obs[i].copy(), "TimeLimit.truncated": True,
                        "episode": {"r": float(self.ret[i]), "l": int(self.length), "t": 0.0},
                        "twr25": twr[0], "twr50": twr[1], "twr75": twr[2]}
        if done.any():
            self._reset_rows(done)
            obs = self._obs()
        return obs, reward.astype(np.float32), done, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name, indices=None):
        return [getattr(self, attr_name)] * self.num_envs

    def set_attr(self, attr_name, value, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        return [getattr(self, method_name)(*args, **kwargs)] * self.num_envs

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * self.num_envs


def test_episode_record_reads_info_or_episode_dict():
    assert episode_record({}) is None
    assert episode_record({"episode": {"r": 3.0, "l": 5, "t": 0}, "twr25": 0.1, "twr50": 0.5, "twr75": 1.0}) == (
        3.0, 0.1, 0.5, 1.0)
    rec = episode_record({"episode": {"r": 1.0, "l": 5, "t": 0, "twr50": 0.25}})
    assert rec[0] == 1.0 and rec[2] == 0.25 and math.isnan(rec[1])


def test_curve_means_truncate_and_csv_roundtrip(tmp_path):
    curve = LearningCurve()
    assert not curve.add(10, [], 0.5)
    assert curve.add(100, [(2.0, 0.0, 0.5, 1.0), (4.0, 0.2, 0.7, 1.0)], 0.4)
    assert curve.add(200, [(6.0, 0.4, 0.9, 1.0)], 0.3)
    row = curve.rows[0]
    assert row["mean_reward"] == 3.0 and row["twr25"] == pytest.approx(0.1) and row["twr50"] == pytest.approx(0.6)
    assert row["episodes"] == 2
    path = tmp_path / "sub" / "curve.csv"
    curve.write_csv(path)
    frame = pd.read_csv(path)
    assert list(frame.columns) == list(CURVE_COLUMNS)
    assert frame["steps"].tolist() == [100, 200]
    back = LearningCurve.read_csv(path)
    assert back.rows == curve.rows
    back.truncate(150)
    assert [r["steps"] for r in back.rows] == [100]
    assert not list(tmp_path.glob("sub/.*"))  # no temporaries left


def test_curve_read_rejects_missing_columns(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("steps,mean_reward\n1,2\n")
    with pytest.raises(ValueError, match="bad.csv.*twr25"):
        LearningCurve.read_csv(path)


def test_callbacks_during_learning(tmp_path):
    env = LayerVecEnv(n_envs=8, length=20)
    model = DQN("MlpPolicy", env, learning_starts=100, buffer_size=5000, seed=1, policy_kwargs={"net_arch": [16]})
    curve = LearningCurve()
    seen: list[int] = []
    csv = tmp_path / "curve.csv"
    often = LearningCurve()  # rows asked for every 80 steps, episodes end every 160: no repeated rows
    cbs = [LearningCurveCallback(curve, csv, every_steps=400, window=16),
           LearningCurveCallback(often, None, every_steps=80, window=8),
           PeriodicCallback(500, lambda m, steps: seen.append(steps)),
           TqdmCallback(2000)]
    model.learn(2000, callback=cbs)
    # episodes of 20 steps x 8 envs finish every 160 env steps; a row every 400 steps
    assert [r["steps"] for r in curve.rows] == [400, 800, 1200, 1600, 2000]
    assert all(r["episodes"] == 16 for r in curve.rows)
    assert all(0.0 <= r["twr25"] <= r["twr50"] <= r["twr75"] <= 1.0 for r in curve.rows)
    assert seen == [504, 1000, 1504, 2000]
    assert [r["steps"] for r in often.rows] == list(range(160, 2001, 160))
    assert pd.read_csv(csv)["steps"].tolist() == [400, 800, 1200, 1600, 2000]


def test_callbacks_reject_bad_intervals():
    with pytest.raises(ValueError):
        LearningCurveCallback(LearningCurve(), None, every_steps=0, window=1)
    with pytest.raises(ValueError):
        PeriodicCallback(0, lambda m, s: None)
