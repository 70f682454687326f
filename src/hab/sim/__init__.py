"""hab.sim: the batched SHAB-V station-keeping simulator, its Gymnasium env and its SB3 VecEnv.

Importing this package registers the Gymnasium env `hab/StationKeeping-v0`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from hab.sim.core import BatchSimulator, SimState
from hab.sim.episodes import Episodes
from hab.sim.loading import load_winds
from hab.sim.observation import obs_names
from hab.sim.reward import reward

if TYPE_CHECKING:
    from hab.sim.loading import ConfigArg
    from hab.sim.vec_env import HabVecEnv
    from hab.winds.lookup import ForecastWinds, SyntheticWinds

__all__ = ["BatchSimulator", "Episodes", "SimState", "load_winds", "make_vec_env", "obs_names", "reward"]


def make_vec_env(
    month: str | None,
    n_envs: int,
    config: ConfigArg = None,
    seed: int = 0,
    results_dir: str | Path = "results",
    episodes: Episodes | None = None,
    winds: tuple[SyntheticWinds, ForecastWinds] | None = None,
) -> HabVecEnv:
    """An SB3 VecEnv of `n_envs` balloons on `month`'s cubes: `hab.sim.vec_env.make_vec_env`
    (imported on first call, since stable-baselines3 loads torch)."""
    from hab.sim.vec_env import make_vec_env as _make

    return _make(month, n_envs, config=config, seed=seed, results_dir=results_dir, episodes=episodes, winds=winds)


def _register() -> None:
    import gymnasium

    if "hab/StationKeeping-v0" not in gymnasium.registry:
        gymnasium.register(id="hab/StationKeeping-v0", entry_point="hab.sim.env:StationKeepingEnv")


_register()
