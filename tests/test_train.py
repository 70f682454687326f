"""DQN training: config -> DQN arguments, checkpoints, a killed run that resumes and finishes."""

from __future__ import annotations

import dataclasses

import pandas as pd
import pytest
from stable_baselines3 import DQN
from stable_baselines3.common.callbacks import BaseCallback
from test_callbacks import LayerVecEnv

from hab.agents.train import CheckpointStore, dqn_kwargs, train, training_fingerprint
from hab.config import ConfigError


def tiny(cfg, **train_overrides):
    """`cfg` with a tiny training budget for the toy env."""
    dqn = dict(learning_rate=1e-3, buffer_size=20_000, learning_starts=200, batch_size=32, train_freq=1,
               gradient_steps=1, target_update_interval=400, exploration_fraction=0.33,
               exploration_initial_eps=0.5, exploration_final_eps=0.1, gamma=0.95, net_arch=[32, 32])
    train_cfg = dataclasses.replace(cfg.train, total_timesteps=4000, n_envs=8, checkpoint_every_steps=1000,
                                    curve_every_steps=400, curve_window_episodes=16, dqn=dqn)
    train_cfg = dataclasses.replace(train_cfg, **train_overrides)
    return dataclasses.replace(cfg, train=train_cfg)


class Kill(BaseCallback):
    """Raise (a simulated kill) once `after_steps` env steps are done."""

    def __init__(self, after_steps: int) -> None:
        super().__init__()
        self.after_steps = after_steps

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.after_steps:
            raise KeyboardInterrupt("killed")
        return True


class Record(BaseCallback):
    """Record the step count and exploration rate when training (re)starts and at each step."""

    def __init__(self) -> None:
        super().__init__()
        self.start_steps: int | None = None
        self.eps: list[tuple[int, float]] = []

    def _on_training_start(self) -> None:
        self.start_steps = self.num_timesteps

    def _on_step(self) -> bool:
        self.eps.append((self.num_timesteps, self.model.exploration_rate))
        return True


def test_dqn_kwargs_moves_net_arch_and_rejects_unknown(cfg):
    kw = dqn_kwargs(cfg)
    assert kw["policy_kwargs"] == {"net_arch": list(cfg.train.dqn["net_arch"])}
    assert "net_arch" not in kw and kw["learning_rate"] == cfg.train.dqn["learning_rate"]
    bad = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, dqn={"learning_rat": 1e-4}))
    with pytest.raises(ConfigError, match="learning_rat"):
        dqn_kwargs(bad)


def test_fingerprint_ignores_device_but_not_hyperparameters(cfg):
    base = training_fingerprint(cfg, "2023-07")
    assert training_fingerprint(dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, device="cuda")),
                                "2023-07") == base
    assert training_fingerprint(cfg, "2023-04") != base
    other = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, total_timesteps=7))
    assert training_fingerprint(other, "2023-07") != base


def test_killed_run_resumes_and_finishes(cfg, tmp_path):
    cfg = tiny(cfg)
    paths = dict(out_model=tmp_path / "models" / "dqn.zip", curve_csv=tmp_path / "training" / "curve.csv",
                 checkpoint_dir=tmp_path / "training" / "checkpoints")
    envs: list[int] = []

    def make_env(seed: int) -> LayerVecEnv:
        envs.append(seed)
        return LayerVecEnv(n_envs=8, length=40, seed=seed)

    with pytest.raises(KeyboardInterrupt):
        train(cfg, make_env, **paths, run_key="toy", callbacks=[Kill(2500)], progress=False)
    assert not paths["out_model"].exists()
    ckpt = CheckpointStore(paths["checkpoint_dir"], training_fingerprint(cfg, "toy")).latest()
    assert ckpt is not None and ckpt.steps == 2000
    killed_curve = pd.read_csv(paths["curve_csv"])
    assert killed_curve["steps"].max() >= 2400  # rows written after the checkpoint ...

    rec = Record()
    train(cfg, make_env, **paths, run_key="toy", callbacks=[rec], tb_dir=tmp_path / "tb", progress=False)
    assert rec.start_steps == 2000  # resumed, not restarted
    assert len(envs) == 2 and envs[0] != envs[1]  # the resumed env draws fresh episodes
    # exploration continues on the schedule over the whole 4000 steps: 0.5 -> 0.1 over the first third
    assert all(eps == pytest.approx(0.1) for _, eps in rec.eps)
    model = DQN.load(paths["out_model"])
    assert model.num_timesteps == 4000
    curve = pd.read_csv(paths["curve_csv"])
    steps = curve["steps"].tolist()
    assert steps == sorted(set(steps))  # ... were dropped on resume: appended, not duplicated
    assert steps[0] == 400 and steps[-1] == 4000 and len(steps) == 10
    assert not paths["checkpoint_dir"].exists()  # cleared once the final model is written
    assert list((tmp_path / "tb").iterdir())


def test_resume_keeps_exploration_schedule_mid_decay(cfg, tmp_path):
    cfg = tiny(cfg, total_timesteps=6000, checkpoint_every_steps=800)
    paths = dict(out_model=tmp_path / "dqn.zip", curve_csv=tmp_path / "curve.csv", checkpoint_dir=tmp_path / "ck")

    def make_env(seed: int) -> LayerVecEnv:
        return LayerVecEnv(n_envs=8, length=40, seed=seed)

    with pytest.raises(KeyboardInterrupt):
        train(cfg, make_env, **paths, run_key="toy", callbacks=[Kill(1000)], progress=False)
    rec = Record()
    train(cfg, make_env, **paths, run_key="toy", callbacks=[rec], progress=False)
    assert rec.start_steps == 800
    # linear from 0.5 at 0 to 0.1 at 0.33 * 6000 = 1980 steps; a callback sees the rate of the
    # previous vec step (8 env steps)
    for steps, eps in rec.eps[1:100]:
        assert eps == pytest.approx(max(0.5 - 0.4 * (steps - 8) / 1980, 0.1), abs=1e-6)


def test_checkpoint_of_another_config_is_ignored(cfg, tmp_path):
    cfg = tiny(cfg, total_timesteps=1200, checkpoint_every_steps=400)
    paths = dict(out_model=tmp_path / "dqn.zip", curve_csv=tmp_path / "curve.csv", checkpoint_dir=tmp_path / "ck")

    def make_env(seed: int) -> LayerVecEnv:
        return LayerVecEnv(n_envs=8, length=40, seed=seed)

    with pytest.raises(KeyboardInterrupt):
        train(cfg, make_env, **paths, run_key="toy", callbacks=[Kill(900)], progress=False)
    changed = tiny(cfg, total_timesteps=1200, checkpoint_every_steps=400, n_envs=8,
                   curve_window_episodes=8)
    rec = Record()
    train(changed, make_env, **paths, run_key="toy", callbacks=[rec], progress=False)
    assert rec.start_steps == 0


def test_toy_training_learns(cfg, tmp_path):
    """The training loop improves the policy: the last curve rows beat the first ones."""
    cfg = tiny(cfg, total_timesteps=12_000, checkpoint_every_steps=100_000, curve_every_steps=1000,
               curve_window_episodes=32)
    train(cfg, lambda seed: LayerVecEnv(n_envs=8, length=40, seed=seed), tmp_path / "dqn.zip",
          tmp_path / "curve.csv", tmp_path / "ck", run_key="toy", progress=False)
    curve = pd.read_csv(tmp_path / "curve.csv")
    assert curve["twr50"].iloc[-2:].mean() > curve["twr50"].iloc[:2].mean() + 0.1
