"""`HabVecEnv`: an SB3 `VecEnv` whose N envs are the N balloons of one `BatchSimulator` call."""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from hab.core.rng import generator
from hab.sim.actions import N_ACTIONS
from hab.sim.core import BatchSimulator
from hab.sim.episodes import Episodes
from hab.sim.gym_vector import build_simulator
from hab.sim.loading import ConfigArg, load_winds, resolve_config, resolve_month
from hab.winds.lookup import ForecastWinds, SyntheticWinds

if TYPE_CHECKING:
    from matplotlib.figure import Figure


class HabVecEnv(VecEnv):
    """N balloons stepped by one simulator call, with SB3's auto-reset semantics.

    When a balloon's episode ends (always by its time limit) its info holds
    `terminal_observation`, `TimeLimit.truncated` = True, an `episode` dict {r, l, t} as
    `Monitor` writes it (so `model.ep_info_buffer` fills), and `twr25`, `twr50`, `twr75`; it is
    then reset and the returned observation is the new episode's first. The other infos are
    empty dicts; the per-step arrays of the core (distance_km, within_*, ...) are in `last_info`.

    With `render_mode="rgb_array"` the first `render_envs` balloons' tracks are recorded and
    `get_images()` draws each as the paper's Fig. 1 view (an (H, W, 3) uint8 frame), so SB3's
    `render()` and `VecVideoRecorder` work; drawing costs ~0.1 s a frame, so keep `render_envs` small.
    """

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, sim: BatchSimulator, render_mode: str | None = None, render_envs: int = 1) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"HabVecEnv: render_mode {render_mode!r} is not None or 'rgb_array'")
        if not 1 <= render_envs <= sim.n:
            raise ValueError(f"HabVecEnv: render_envs={render_envs} must be between 1 and the {sim.n} envs")
        self.sim = sim
        self.render_mode = render_mode
        self.render_envs = int(render_envs)
        self._tracks: list[list[tuple[float, float, float, float]]] = [[] for _ in range(self.render_envs)]
        self._figures: list[Figure] = []
        observation_space = gym.spaces.Box(sim.obs_low, sim.obs_high, dtype=np.float32)
        super().__init__(sim.n, observation_space, gym.spaces.Discrete(N_ACTIONS))
        self._actions = np.ones(sim.n, dtype=np.int64)
        self._t_start = time.time()
        self.last_info: dict[str, NDArray] = {}
        self.next_seed: int | None = None

    def reset(self) -> NDArray[np.float32]:
        """Reset every balloon (reseeding the simulator when `seed` was called) and return obs (N, obs_dim)."""
        if self.next_seed is not None:
            self.sim.rng = np.random.default_rng(self.next_seed)
            self.next_seed = None
        self._t_start = time.time()
        obs = self.sim.reset()
        if self.render_mode is not None:
            self._tracks = [[] for _ in range(self.render_envs)]
            self._record()
        return obs

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Reseed the simulator's generator with `seed` at the next `reset` (None: leave it); the
        per-env seeds SB3's `VecEnv.seed` reports (seed + i)."""
        self.next_seed = None if seed is None else int(seed)
        return [None if seed is None else int(seed) + i for i in range(self.num_envs)]

    def step_async(self, actions: NDArray) -> None:
        """Store the actions (N,) for `step_wait`."""
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self) -> VecEnvStepReturn:
        """Step all balloons at once (the action held for `sim.control_interval_steps` simulator
        steps, rewards summed); auto-reset the finished ones."""
        # one kernel call holds the action; an episode ending inside it stops every balloon there
        # (the others decide again now)
        obs, reward, done, info = self.sim.step(self._actions, hold=self.sim.cfg.control_interval_steps)
        self.last_info = info
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        ended = np.flatnonzero(done)
        if ended.size:
            elapsed = round(time.time() - self._t_start, 6)
            for i in ended:
                infos[i] = {
                    "terminal_observation": obs[i].copy(),
                    # the 20 h limit is a truncation (SB3 bootstraps past it) unless sim.time_limit
                    # says terminate (the authors' environment: no bootstrap)
                    "TimeLimit.truncated": self.sim.cfg.time_limit == "truncate",
                    "episode": {"r": float(info["total_reward"][i]), "l": int(info["steps"][i]), "t": elapsed},
                    "twr25": float(info["twr25"][i]),
                    "twr50": float(info["twr50"][i]),
                    "twr75": float(info["twr75"][i]),
                }
            obs[ended] = self.sim.reset(ended)[ended]
            if self.render_mode is not None:
                for i in ended[ended < self.render_envs]:
                    self._tracks[i] = []
        if self.render_mode is not None:
            self._record()
        return obs, reward.astype(np.float32), done.copy(), infos

    def _record(self) -> None:
        s = self.sim
        for i, track in enumerate(self._tracks):
            track.append((float(s.t[i]), float(s.lat[i]), float(s.lon[i]), float(s.alt[i])))

    def close(self) -> None:
        """Release the render figures (the cubes are plain arrays)."""
        self._figures = []

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The simulator's attribute, once per selected env (there is one simulator); render_mode is the VecEnv's."""
        if attr_name == "render_mode":
            return [self.render_mode for _ in env_indices(self.num_envs, indices)]
        return [getattr(self.sim, attr_name) for _ in env_indices(self.num_envs, indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of the simulator (shared by all envs)."""
        setattr(self.sim, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any) -> list[Any]:
        """Call a simulator method once and report its result for each selected env."""
        result = getattr(self.sim, method_name)(*method_args, **method_kwargs)
        return [result for _ in env_indices(self.num_envs, indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """No env is wrapped (the Monitor bookkeeping is built in)."""
        return [False for _ in env_indices(self.num_envs, indices)]

    def get_images(self) -> Sequence[NDArray[np.uint8]]:
        """RGB frames (H, W, 3 uint8) of the first `render_envs` balloons' episodes so far
        (empty without `render_mode="rgb_array"`)."""
        if self.render_mode is None:
            return []
        from hab.sim import render

        while len(self._figures) < self.render_envs:
            self._figures.append(render.new_figure())
        return [render.figure_rgb(render.episode_figure(np.asarray(track, dtype=np.float64), self.sim, i,
                                                        self.sim.cfg, fig=self._figures[i]))
                for i, track in enumerate(self._tracks)]


def env_indices(n_envs: int, indices: VecEnvIndices = None) -> list[int]:
    """The env indices an SB3 `indices` argument selects of `n_envs` (None: all; an int: that one)."""
    if indices is None:
        return list(range(n_envs))
    if isinstance(indices, int):
        return [indices]
    return list(indices)


def make_vec_env(
    month: str | None,
    n_envs: int,
    config: ConfigArg = None,
    seed: int = 0,
    results_dir: str | Path = "results",
    episodes: Episodes | None = None,
    winds: tuple[SyntheticWinds, ForecastWinds] | None = None,
    threads: int | None = None,
    render_mode: str | None = None,
    render_envs: int = 1,
) -> HabVecEnv:
    """An SB3 VecEnv of `n_envs` balloons on `month`'s cubes (loaded unless `winds` is given).

    The simulator's generator is `hab.core.rng.generator(seed, "vec_env", month)`; with `episodes`
    the balloons draw their episodes uniformly from that pool. `threads` numba threads (default
    the config's sim.threads; above 1 the parallel kernel, same results) step the balloons.
    """
    cfg = resolve_config(config)
    month = resolve_month(month, cfg)
    synthetic, forecast = winds if winds is not None else load_winds(month, cfg, results_dir)
    sim = build_simulator(synthetic, forecast, cfg, n_envs, generator(seed, "vec_env", month), episodes=episodes,
                          threads=threads)
    return HabVecEnv(sim, render_mode=render_mode, render_envs=render_envs)
