"""`HabVecEnv`: an SB3 `VecEnv` whose N envs are the N balloons of one `BatchSimulator` call."""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from hab.rng import generator
from hab.sim.core import BatchSimulator
from hab.sim.episodes import Episodes
from hab.sim.loading import ConfigArg, load_winds, resolve_config, resolve_month
from hab.winds.lookup import ForecastWinds, SyntheticWinds


class HabVecEnv(VecEnv):
    """N balloons stepped by one simulator call, with SB3's auto-reset semantics.

    When a balloon's episode ends (always by its time limit) its info holds
    `terminal_observation`, `TimeLimit.truncated` = True, an `episode` dict {r, l, t} as
    `Monitor` writes it (so `model.ep_info_buffer` fills), and `twr25`, `twr50`, `twr75`; it is
    then reset and the returned observation is the new episode's first. The other infos are
    empty dicts; the per-step arrays of the core (distance_km, within_*, ...) are in `last_info`.
    """

    def __init__(self, sim: BatchSimulator) -> None:
        self.sim = sim
        observation_space = gym.spaces.Box(sim.obs_low, sim.obs_high, dtype=np.float32)
        super().__init__(sim.n, observation_space, gym.spaces.Discrete(3))
        self._actions = np.ones(sim.n, dtype=np.int64)
        self._t_start = time.time()
        self.last_info: dict[str, NDArray] = {}

    def reset(self) -> NDArray[np.float32]:
        """Reset every balloon (reseeding the simulator when `seed` was called) and return obs (N, obs_dim)."""
        seed = self._seeds[0] if self._seeds else None
        if seed is not None:
            self.sim.rng = np.random.default_rng(seed)
        self._reset_seeds()
        self._reset_options()
        self._t_start = time.time()
        return self.sim.reset()

    def step_async(self, actions: NDArray) -> None:
        """Store the actions (N,) for `step_wait`."""
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self) -> VecEnvStepReturn:
        """Step all balloons at once; auto-reset the finished ones."""
        obs, reward, done, info = self.sim.step(self._actions)
        self.last_info = info
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        ended = np.flatnonzero(done)
        if ended.size:
            elapsed = round(time.time() - self._t_start, 6)
            for i in ended:
                infos[i] = {
                    "terminal_observation": obs[i].copy(),
                    "TimeLimit.truncated": True,
                    "episode": {"r": float(info["total_reward"][i]), "l": int(info["steps"][i]), "t": elapsed},
                    "twr25": float(info["twr25"][i]),
                    "twr50": float(info["twr50"][i]),
                    "twr75": float(info["twr75"][i]),
                }
            obs[ended] = self.sim.reset(ended)[ended]
        return obs, reward.astype(np.float32), done.copy(), infos

    def close(self) -> None:
        """Nothing to release (the cubes are plain arrays)."""

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The simulator's attribute, once per selected env (there is one simulator); render_mode is None."""
        if attr_name == "render_mode":
            return [None for _ in self._get_indices(indices)]
        return [getattr(self.sim, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of the simulator (shared by all envs)."""
        setattr(self.sim, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any) -> list[Any]:
        """Call a simulator method once and report its result for each selected env."""
        result = getattr(self.sim, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """No env is wrapped (the Monitor bookkeeping is built in)."""
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[NDArray | None]:
        """Not rendered per env: use `hab.sim.render` on the simulator's trajectory."""
        return [None for _ in range(self.num_envs)]


def make_vec_env(
    month: str | None,
    n_envs: int,
    config: ConfigArg = None,
    seed: int = 0,
    results_dir: str | Path = "results",
    episodes: Episodes | None = None,
    winds: tuple[SyntheticWinds, ForecastWinds] | None = None,
) -> HabVecEnv:
    """An SB3 VecEnv of `n_envs` balloons on `month`'s cubes (loaded unless `winds` is given).

    The simulator's generator is `hab.rng.generator(seed, "vec_env", month)`; with `episodes`
    the balloons draw their episodes uniformly from that pool.
    """
    cfg = resolve_config(config)
    month = resolve_month(month, cfg)
    synthetic, forecast = winds if winds is not None else load_winds(month, cfg, results_dir)
    sim = BatchSimulator(synthetic, forecast, cfg.sim, n_envs, generator(seed, "vec_env", month), episodes=episodes)
    return HabVecEnv(sim)
