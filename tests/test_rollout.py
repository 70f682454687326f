"""`run_batch` holds a deciding policy in the simulator: the same flights as stepping it one step at a time."""

from __future__ import annotations

import numpy as np

from hab.agents.policies import DQNPolicy
from hab.agents.rollout import run_batch
from hab.core.config import SimConfig
from hab.core.geo import haversine_km
from hab.sim import BatchSimulator, Episodes, cubes


class _Model:
    """A stand-in Q-network reader: DQNPolicy needs only the observation size before deciding."""

    def __init__(self, dim: int) -> None:
        import gymnasium

        self.observation_space = gymnasium.spaces.Box(-5, 5, (dim,), np.float32)


def _policy(sim: BatchSimulator, interval: int) -> DQNPolicy:
    pol = DQNPolicy(_Model(sim.obs_dim), interval_steps=interval)
    # a deterministic function of the observation, so the two runs decide alike only if they see alike
    pol.decide = lambda obs: (np.floor(np.abs(obs[:, 0]) * 1000 + obs[:, -1] * 100).astype(np.int64) % 3)
    return pol


def test_held_decisions_fly_the_same_episodes_as_single_steps() -> None:
    # 23 steps at 5 per decision: the last decision is cut short by the episodes' end
    cfg = SimConfig().with_("steps", 23, "observation", "history", "history_steps", 2, "control_interval_steps", 5)
    winds = cubes.random(n_times=12)
    ep = Episodes.sample(winds, cfg, 6, np.random.default_rng(0))
    a = BatchSimulator(*winds, cfg, 6, np.random.default_rng(1))
    b = BatchSimulator(*winds, cfg, 6, np.random.default_rng(1))
    held, _ = run_batch(_policy(a, 5), a, ep)                     # held in the kernel (no tracks)
    single, tracks = run_batch(_policy(b, 5), b, ep, record=True)  # one step at a time (tracks)
    assert tracks is not None and tracks.lat.shape == (24, 6)
    for key in single:
        np.testing.assert_array_equal(held[key], single[key], err_msg=key)
    np.testing.assert_array_equal(a.X, b.X)
    # the largest distance is over every step, not only the decision points: the tracks' own
    d = haversine_km(tracks.lat[1:], tracks.lon[1:], ep.target_lat, ep.target_lon)
    np.testing.assert_allclose(held["max_distance_km"], d.max(axis=0), rtol=1e-9)
    at_decisions = d[4::5].max(axis=0)  # after steps 5, 10, 15, 20
    assert np.any(held["max_distance_km"] > at_decisions)
