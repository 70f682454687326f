"""hab: station-keeping high-altitude balloons with deep RL.

Importing `hab` registers the Gymnasium env `hab/StationKeeping-v0` by entry-point strings (as
ale_py and minigrid do), so `import hab` stays light: the simulator, numba and the cubes load on
the first `gymnasium.make("hab/StationKeeping-v0", ...)` or `gymnasium.make_vec(...)`. The env's
keyword arguments are listed in `hab.sim.env.StationKeepingEnv`.
"""

__version__ = "0.1.0"

ENV_ID = "hab/StationKeeping-v0"


def _register_envs() -> None:
    """Register `ENV_ID` with Gymnasium (once), its TimeLimit the packaged config's sim.steps."""
    try:
        import gymnasium
    except ImportError:  # pragma: no cover - gymnasium is a dependency; a partial install still imports
        return
    if ENV_ID in gymnasium.registry:
        return
    from hab.core.errors import ConfigError

    try:
        from hab.core.config import SimConfig
    except ConfigError:  # a broken config/config.yaml: named where a command or stage loads the config
        return

    gymnasium.register(
        id=ENV_ID,
        entry_point="hab.sim.env:StationKeepingEnv",
        vector_entry_point="hab.sim.gym_vector:make_gym_vector_env",
        max_episode_steps=SimConfig.steps,
    )


_register_envs()
