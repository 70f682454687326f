"""hab.sim: the batched SHAB-V station-keeping simulator, its Gymnasium env and its SB3 VecEnv.

Importing this package registers the Gymnasium env `hab/StationKeeping-v0`.
"""

from __future__ import annotations

from hab.sim.core import BatchSimulator, SimState
from hab.sim.episodes import Episodes
from hab.sim.loading import load_winds
from hab.sim.observation import obs_names
from hab.sim.reward import reward

__all__ = ["BatchSimulator", "Episodes", "SimState", "load_winds", "make_vec_env", "obs_names", "reward"]


def make_vec_env(*args, **kwargs):  # noqa: ANN002, ANN003, ANN201
    """`hab.sim.vec_env.make_vec_env` (imported lazily: stable-baselines3 loads torch)."""
    from hab.sim.vec_env import make_vec_env as _make

    return _make(*args, **kwargs)


def _register() -> None:
    import gymnasium

    if "hab/StationKeeping-v0" not in gymnasium.registry:
        gymnasium.register(id="hab/StationKeeping-v0", entry_point="hab.sim.env:StationKeepingEnv")


_register()
