"""`hab/StationKeeping-v0`: the Gymnasium view of one balloon of the batched simulator."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from hab.sim.actions import N_ACTIONS
from hab.sim.core import BatchSimulator
from hab.sim.episodes import Episodes
from hab.sim.loading import ConfigArg, load_winds, resolve_config, resolve_month
from hab.winds.lookup import ForecastWinds, SyntheticWinds


class StationKeepingEnv(gym.Env):
    """One SHAB-V balloon keeping station over a random target for `sim.steps` steps of `sim.dt_s` s.

    Actions: Discrete(3), 0 descend, 1 stay, 2 ascend. Observations: the Box of
    `hab.sim.observation` (docs/simulator.md). Episodes end by truncation only (time limit).
    `reset(seed=...)` seeds `self.np_random`, the generator the simulator draws from;
    `reset(options={"episode": Episodes})` flies exactly that (one-row) episode.

    `gymnasium.make("hab/StationKeeping-v0", **kwargs)` takes these keyword arguments:

    - `month`: "YYYY-MM" whose cubes to fly (default: the config's first month);
    - `config`: a `hab.core.config.Config`, a YAML path, or None (the packaged config/config.yaml);
    - `results_dir`: the folder holding winds/synthetic/{month}.zarr and winds/forecast/{month}.zarr;
    - `winds`: (SyntheticWinds, ForecastWinds) already loaded, instead of reading the cubes;
    - `episodes`: an `Episodes` pool to draw starts from (default: fresh random starts);
    - `render_mode`: None, "rgb_array" (frames from `render()`) or "human" (a matplotlib window).

    The registration's `max_episode_steps` is the packaged config's sim.steps (1200); the env
    also truncates itself after its config's sim.steps, so the shorter of the two ends an episode.
    `gymnasium.make_vec("hab/StationKeeping-v0", num_envs=N, ...)` takes the same arguments plus
    `threads` and returns `hab.sim.gym_vector.HabGymVectorEnv` (one batched simulator, no copies).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}

    def __init__(
        self,
        month: str | None = None,
        config: ConfigArg = None,
        results_dir: str | Path = "results",
        render_mode: str | None = None,
        winds: tuple[SyntheticWinds, ForecastWinds] | None = None,
        episodes: Episodes | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']}")
        self.cfg = resolve_config(config)
        self.month = resolve_month(month, self.cfg)
        synthetic, forecast = winds if winds is not None else load_winds(self.month, self.cfg, results_dir)
        self.render_mode = render_mode
        self.sim = BatchSimulator(synthetic, forecast, self.cfg.sim, 1, self.np_random, episodes=episodes)
        self.action_space = gym.spaces.Discrete(N_ACTIONS)
        self.observation_space = gym.spaces.Box(self.sim.obs_low, self.sim.obs_high, dtype=np.float32)
        self._action = np.zeros(1, dtype=np.int64)
        self._history: list[tuple[float, float, float, float]] = []
        self._figure = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start a new episode; returns (obs, info)."""
        super().reset(seed=seed)
        self.sim.rng = self.np_random
        episode = (options or {}).get("episode")
        obs = self.sim.reset(episodes=episode)
        self._history = []
        if self.render_mode is not None:
            self._record()
        return obs[0], self._reset_info()

    def step(self, action: int) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """One decision: `action` held for `sim.control_interval_steps` simulator steps of `sim.dt_s` s
        each (10 x 60 s = 600 s by default; fewer when the episode ends inside them).

        Returns (obs, reward, terminated, truncated, info): the reward is summed over the steps taken;
        the episode's end (`sim.steps` steps, 20 h) is a truncation (`terminated=False`), or a
        termination with `sim.time_limit: terminate`; info holds `distance_km` (km) and
        `within_25/50/75` after the last step, and `twr25/50/75` once the episode has ended.
        """
        self._action[0] = action
        # the action held for the control interval (or until the episode ends)
        obs, reward, done, info = self.sim.step(self._action, hold=self.cfg.sim.control_interval_steps)
        if self.render_mode is not None:
            self._record()
            if self.render_mode == "human":
                self.render()
        out = {
            "distance_km": float(info["distance_km"][0]),
            "within_25": bool(info["within_25"][0]),
            "within_50": bool(info["within_50"][0]),
            "within_75": bool(info["within_75"][0]),
        }
        if done[0]:
            out.update(twr25=float(info["twr25"][0]), twr50=float(info["twr50"][0]), twr75=float(info["twr75"][0]))
        ended = bool(done[0])
        if self.sim.cfg.time_limit == "terminate":  # the authors' environment: the limit ends the episode
            return obs[0], float(reward[0]), ended, False, out
        return obs[0], float(reward[0]), False, ended, out

    def _reset_info(self) -> dict[str, Any]:
        s = self.sim
        return {"target_lat": float(s.target_lat[0]), "target_lon": float(s.target_lon[0]),
                "t0_s": float(s.t[0]), "alt0_m": float(s.alt[0])}

    def _record(self) -> None:
        s = self.sim
        self._history.append((float(s.t[0]), float(s.lat[0]), float(s.lon[0]), float(s.alt[0])))

    def trajectory(self) -> NDArray[np.float64]:
        """The episode so far as rows (t s, lat deg, lon deg, alt m); recorded only with a render_mode."""
        return np.asarray(self._history, dtype=np.float64).reshape(-1, 4)

    def render(self) -> NDArray[np.uint8] | None:
        """The paper's Fig. 1 view of the episode so far: an RGB array, or a window ("human")."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        from hab.sim import render

        if self._figure is None:
            if self.render_mode == "human":
                import matplotlib.pyplot as plt

                self._figure = plt.figure(figsize=(12, 6))
            else:
                self._figure = render.new_figure()
        render.episode_figure(self.trajectory(), self.sim, 0, self.cfg.sim, fig=self._figure)
        if self.render_mode == "rgb_array":
            return render.figure_rgb(self._figure)
        import matplotlib.pyplot as plt

        plt.pause(0.001)
        return None

    def close(self) -> None:
        """Close the render window, if any."""
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None
