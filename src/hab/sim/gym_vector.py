"""`HabGymVectorEnv`: a Gymnasium `VectorEnv` whose N sub-envs are the N balloons of one simulator.

`gymnasium.make_vec("hab/StationKeeping-v0", num_envs=N, ...)` builds it (the registration's
`vector_entry_point`); stable-baselines3 users take `hab.sim.make_vec_env` instead. Neither
imports torch.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from hab.core.config import Config
from hab.core.rng import generator
from hab.sim.actions import N_ACTIONS
from hab.sim.core import BatchSimulator
from hab.sim.episodes import Episodes
from hab.sim.loading import ConfigArg, load_winds, resolve_config, resolve_month
from hab.winds.lookup import ForecastWinds, SyntheticWinds

TWR_KEYS = ("twr25", "twr50", "twr75")


class HabGymVectorEnv(VectorEnv):
    """N balloons stepped by one `BatchSimulator` call, Gymnasium's same-step autoreset.

    Keyword arguments are those of `StationKeepingEnv` (month, config, results_dir, winds,
    episodes) plus `threads` (numba threads of the step kernel, 1 = the serial kernel) and
    `max_episode_steps` (episodes end after min(sim.steps, max_episode_steps) steps, as the
    TimeLimit of `gymnasium.make` cuts the single env). A finished balloon is reset within the same `step`: the
    returned observation is its new episode's first, `infos["final_obs"]` holds the last one and
    `infos["final_info"]` its twr25/twr50/twr75 and episode reward `r` and length `l`
    (each with the `_key` masks Gymnasium uses). Every step's infos hold `distance_km` (km).
    `reset(seed=s)` reseeds the simulator's generator; `reset(options={"episodes": Episodes})`
    starts the N balloons on exactly those episodes (one row each).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int,
        month: str | None = None,
        config: ConfigArg = None,
        results_dir: str | Path = "results",
        winds: tuple[SyntheticWinds, ForecastWinds] | None = None,
        episodes: Episodes | None = None,
        threads: int | None = None,
        max_episode_steps: int | None = None,
        seed: int = 0,
    ) -> None:
        cfg = resolve_config(config)
        self.month = resolve_month(month, cfg)
        if max_episode_steps is not None and int(max_episode_steps) < cfg.sim.steps:
            # What gymnasium.make's TimeLimit does to the single env: the shorter limit wins.
            cfg = cfg.with_("sim.steps", int(max_episode_steps))
        synthetic, forecast = winds if winds is not None else load_winds(self.month, cfg, results_dir)
        self.cfg = cfg
        self.sim = build_simulator(synthetic, forecast, cfg, num_envs, generator(seed, "vec_env", self.month),
                                   episodes=episodes, threads=threads)
        self.num_envs = int(num_envs)
        self.single_observation_space = gym.spaces.Box(self.sim.obs_low, self.sim.obs_high, dtype=np.float32)
        self.single_action_space = gym.spaces.Discrete(N_ACTIONS)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._all = np.ones(self.num_envs, dtype=bool)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset every balloon (a new generator from `seed` when given); returns (obs (N, obs_dim), infos)."""
        if seed is not None:
            self.sim.rng = np.random.default_rng(seed)
            self.single_observation_space.seed(seed)
            self.observation_space.seed(seed)
            self.action_space.seed(seed)
        episodes = (options or {}).get("episodes")
        obs = self.sim.reset(episodes=episodes)
        return obs, {}

    def step(self, actions: NDArray) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_],
                                              NDArray[np.bool_], dict[str, Any]]:
        """Advance every balloon by `sim.dt_s` s; returns (obs, rewards, terminations, truncations, infos)."""
        a = np.asarray(actions, dtype=np.int64).reshape(self.num_envs)
        obs, reward, done, info = self.sim.step(a)
        infos: dict[str, Any] = {"distance_km": np.asarray(info["distance_km"], dtype=np.float64).copy(),
                                 "_distance_km": self._all.copy()}
        ended = np.flatnonzero(done)
        if ended.size:
            mask = np.asarray(done, dtype=bool).copy()
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in ended:
                final_obs[i] = obs[i].copy()
            final_info: dict[str, Any] = {}
            for key in (*TWR_KEYS, "total_reward", "steps"):
                values = np.zeros(self.num_envs, dtype=np.float64)
                values[ended] = np.asarray(info[key])[ended]
                name = {"total_reward": "r", "steps": "l"}.get(key, key)
                final_info[name] = values
                final_info[f"_{name}"] = mask
            infos.update(final_obs=final_obs, _final_obs=mask, final_info=final_info, _final_info=mask)
            obs[ended] = self.sim.reset(ended)[ended]
        return obs, np.asarray(reward, dtype=np.float64), np.zeros(self.num_envs, dtype=bool), done.copy(), infos


def build_simulator(synthetic: SyntheticWinds, forecast: ForecastWinds, cfg: Config, n: int, rng: np.random.Generator,
                    episodes: Episodes | None = None, threads: int | None = None) -> BatchSimulator:
    """The `BatchSimulator` of a vector env: `threads` (default the config's sim.threads) numba threads
    of the parallel step kernel when above 1, else the serial kernel."""
    n_threads = int(cfg.sim.threads if threads is None else threads)
    if n_threads < 1:
        raise ValueError(f"threads must be at least 1, got {n_threads}")
    if n_threads > 1:
        import numba

        if n_threads > numba.config.NUMBA_NUM_THREADS:
            raise ValueError(f"threads={n_threads} exceeds numba's {numba.config.NUMBA_NUM_THREADS} threads on this "
                             "machine (NUMBA_NUM_THREADS)")
        numba.set_num_threads(n_threads)
    return BatchSimulator(synthetic, forecast, cfg.sim, n, rng, episodes=episodes, parallel=n_threads > 1)


def make_gym_vector_env(num_envs: int, **kwargs: Any) -> HabGymVectorEnv:
    """The registration's `vector_entry_point` (what `gymnasium.make_vec` calls)."""
    return HabGymVectorEnv(num_envs, **kwargs)
