"""The learners: stable-baselines3's DQN and sb3-contrib's QR-DQN with a batched action selection
for many parallel envs, their keyword arguments from the config, and the device check."""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

import numpy as np
import torch
from sb3_contrib import QRDQN
from stable_baselines3 import DQN
from stable_baselines3.common.vec_env import VecEnv

from hab.core.config import Config, ConfigError
from hab.core.rng import generator


def dqn_kwargs(cfg: Config) -> dict[str, Any]:
    """The keyword arguments of the learner (`stable_baselines3.DQN`, or `sb3_contrib.QRDQN` for
    `train.algorithm: qrdqn`) from `cfg.train.dqn` (net_arch -> policy_kwargs)."""
    kwargs = dict(cfg.train.dqn)
    net_arch = kwargs.pop("net_arch", None)
    n_quantiles = kwargs.pop("n_quantiles", None)  # QR-DQN's policy argument (sb3-contrib default 200)
    cls = learner_class(cfg)
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env"}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise ConfigError(f"config train.dqn: unknown {cls.__name__} argument(s) {unknown}")
    policy_kwargs = dict(kwargs.pop("policy_kwargs", None) or {})
    if net_arch is not None:
        policy_kwargs["net_arch"] = [int(n) for n in net_arch]
    if n_quantiles is not None and cfg.train.algorithm == "qrdqn":
        policy_kwargs["n_quantiles"] = int(n_quantiles)
    kwargs["policy_kwargs"] = policy_kwargs
    return kwargs


def require_device(device: str) -> None:
    """ConfigError if `device` (cpu, cuda, auto, cuda:N) names a GPU that torch cannot see here."""
    if not device.startswith("cuda"):
        return
    if not torch.cuda.is_available():
        raise ConfigError(f"config train.device: {device!r} but torch sees no CUDA GPU on this machine "
                          "(torch.cuda.is_available() is False); use auto (a GPU when present) or cpu")
    index = int(device.split(":", 1)[1]) if ":" in device else 0
    if index >= torch.cuda.device_count():
        raise ConfigError(f"config train.device: {device!r} but this machine has {torch.cuda.device_count()} "
                          f"GPU(s) (cuda:0..cuda:{torch.cuda.device_count() - 1})")


class _BatchedActions:
    """Batched action selection for many parallel envs, shared by the DQN and QR-DQN learners.

    `predict` on an (N, obs_dim) batch evaluates the network once and, when exploring, takes a
    random action for each env independently with probability `exploration_rate` (SB3 draws one
    coin for the whole batch), from a generator seeded by `set_random_seed`. It skips SB3's
    per-call `set_training_mode` walk over the modules (the MLP has no dropout or batch norm, so
    the mode changes nothing). `_update_info_buffer` reads only the finished envs' infos. The
    saved zip is the plain algorithm's (`DQN.load` / `QRDQN.load` read it).
    """

    _eps_rng: np.random.Generator | None = None

    def set_random_seed(self, seed: int | None = None) -> None:
        """Seed SB3 (python, numpy, torch, the env) and this model's exploration generator."""
        super().set_random_seed(seed)  # type: ignore[misc]
        self._eps_rng = generator(0 if seed is None else seed, "explore")

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_eps_rng"]  # type: ignore[misc]

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Greedy actions for an observation batch, epsilon-greedy per env unless `deterministic`."""
        if isinstance(observation, dict) or np.ndim(observation) != 2:
            return super().predict(observation, state, episode_start, deterministic)  # type: ignore[misc]
        with torch.no_grad():
            obs = torch.as_tensor(observation, device=self.device, dtype=torch.float32)
            actions = action_values(self, obs).argmax(dim=1).cpu().numpy()
        if not deterministic and self.exploration_rate > 0.0:
            if self._eps_rng is None:
                self._eps_rng = generator(0 if self.seed is None else self.seed, "explore")
            explore = self._eps_rng.random(actions.shape[0]) < self.exploration_rate
            n = int(explore.sum())
            if n:
                actions[explore] = self._eps_rng.integers(0, int(self.action_space.n), n)
        return actions, state

    def _update_info_buffer(self, infos: list[dict[str, Any]], dones: np.ndarray | None = None) -> None:
        if dones is None:
            super()._update_info_buffer(infos, dones)  # type: ignore[misc]
            return
        ended = np.flatnonzero(dones)
        if ended.size:
            super()._update_info_buffer([infos[i] for i in ended], np.asarray(dones)[ended])  # type: ignore[misc]


def action_values(model: DQN | QRDQN, obs: torch.Tensor) -> torch.Tensor:
    """(N, n_actions) action values of a DQN (its Q-network) or a QR-DQN (the mean of its quantiles)."""
    if isinstance(model, QRDQN):
        return model.quantile_net(obs).mean(dim=1)
    return model.q_net(obs)


class HabDQN(_BatchedActions, DQN):
    """stable-baselines3's DQN with batched action selection (`_BatchedActions`)."""


class HabQRDQN(_BatchedActions, QRDQN):
    """sb3-contrib's QR-DQN (quantile regression, the distributional learner Loon flew) with
    batched action selection; an action's value is the mean of its quantiles."""


LEARNERS: dict[str, type] = {"dqn": HabDQN, "qrdqn": HabQRDQN}


def learner_class(cfg: Config) -> type:
    """The learner of `cfg.train.algorithm` (HabDQN or HabQRDQN)."""
    return LEARNERS[cfg.train.algorithm]


def new_model(cfg: Config, env: VecEnv, seed: int, tb_dir: str | Path | None) -> DQN:
    """A fresh learner (`train.algorithm`) with the configured hyperparameters on `env`."""
    return learner_class(cfg)(
        "MlpPolicy",
        env,
        seed=seed,
        device=cfg.train.device,
        tensorboard_log=None if tb_dir is None else str(tb_dir),
        verbose=0,
        **dqn_kwargs(cfg),
    )
