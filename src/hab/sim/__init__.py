"""hab.sim: the batched SHAB-V station-keeping simulator, its Gymnasium env and its SB3 VecEnv.

Importing `hab` (and so this package) registers the Gymnasium env `hab/StationKeeping-v0`.

May import: hab.winds, hab.sources, hab.core.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from hab.sim.actions import Action
from hab.sim.core import BatchSimulator, SimState
from hab.sim.episodes import Episodes
from hab.sim.loading import load_winds
from hab.sim.observation import history_names, obs_names
from hab.sim.reward import reward

if TYPE_CHECKING:
    from hab.sim.loading import ConfigArg
    from hab.sim.vec_env import HabVecEnv
    from hab.winds.lookup import ForecastWinds, SyntheticWinds

__all__ = ["Action", "BatchSimulator", "Episodes", "SimState", "history_names", "load_winds", "make_vec_env", "obs_names", "reward"]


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
    """An SB3 VecEnv of `n_envs` balloons on `month`'s cubes: `hab.sim.vec_env.make_vec_env`
    (imported on first call, since stable-baselines3 loads torch). `threads` (default the config's
    sim.threads) numba threads step the balloons; `render_mode="rgb_array"` lets `get_images` draw the
    first `render_envs` balloons."""
    from hab.sim.vec_env import make_vec_env as _make

    return _make(month, n_envs, config=config, seed=seed, results_dir=results_dir, episodes=episodes, winds=winds,
                 threads=threads, render_mode=render_mode, render_envs=render_envs)
