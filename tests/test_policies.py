"""Policies: greedy's choice on hand-made columns, the altitude controller, stay and random."""

from __future__ import annotations

import numpy as np
import pytest

from hab.agents.policies import (
    ASCEND,
    DESCEND,
    STAY,
    RandomPolicy,
    StayPolicy,
    altitude_actions,
    greedy_target_altitude,
    homeward_alignment,
)
from hab.core.rng import generator

LEVELS = np.array([[16000.0, 18000.0, 20000.0, 22000.0]])


def test_altitude_controller_band():
    alt = np.array([17000.0, 17900.0, 18000.0, 18100.0, 19000.0])
    acts = altitude_actions(alt, 18000.0, 150.0)
    assert acts.tolist() == [ASCEND, STAY, STAY, STAY, DESCEND]


def test_alignment_is_cosine_to_home():
    # home due north (0 deg): a north wind (blowing toward north) aligns, south opposes, east is orthogonal
    u = np.array([[0.0, 0.0, 5.0, 0.0]])
    v = np.array([[3.0, -3.0, 0.0, 0.0]])
    cos = homeward_alignment(u, v, np.array([0.0]))
    np.testing.assert_allclose(cos, [[1.0, -1.0, 0.0, 0.0]], atol=1e-12)


@pytest.mark.parametrize(
    ("bearing", "expected_alt"),
    [(90.0, 20000.0), (270.0, 16000.0), (0.0, 22000.0), (180.0, 18000.0)],
)
def test_greedy_picks_the_level_blowing_home(bearing, expected_alt):
    # level winds blow toward W, S, E, N (u east, v north)
    u = np.array([[-10.0, 0.0, 4.0, 0.0]])
    v = np.array([[0.0, -7.0, 0.0, 2.0]])
    alt = greedy_target_altitude(u, v, LEVELS, np.array([bearing]), 15000.0, 25000.0)
    assert alt.tolist() == [expected_alt]


def test_greedy_prefers_direction_over_speed_and_clips_to_range():
    # home due east; a slow wind straight east beats a fast one 40 deg off
    th = np.radians(40.0)
    u = np.array([[1.0, 20 * np.cos(th), 0.0, 0.0]])
    v = np.array([[0.0, 20 * np.sin(th), 0.0, 0.0]])
    levels = np.array([[26500.0, 18000.0, 20000.0, 22000.0]])
    alt = greedy_target_altitude(u, v, levels, np.array([90.0]), 15000.0, 25000.0)
    assert alt.tolist() == [25000.0]  # the 26.5 km level, clipped to the 25 km ceiling


def test_greedy_ignores_missing_levels_batched():
    u = np.array([[np.nan, -1.0], [2.0, -1.0]])
    v = np.zeros((2, 2))
    levels = np.array([[16000.0, 20000.0], [16000.0, 20000.0]])
    alt = greedy_target_altitude(u, v, levels, np.array([90.0, 90.0]), 15000.0, 25000.0)
    assert alt.tolist() == [20000.0, 16000.0]


def test_stay_and_random():
    obs = np.zeros((1000, 5), dtype=np.float32)
    assert (StayPolicy().act(obs, None) == STAY).all()
    a = RandomPolicy(generator(1, "t")).act(obs, None)
    b = RandomPolicy(generator(1, "t")).act(obs, None)
    assert np.array_equal(a, b)
    counts = np.bincount(a, minlength=3)
    assert counts.min() > 250 and set(np.unique(a)) == {0, 1, 2}


def test_an_ensemble_takes_the_argmax_of_the_mean_action_values():
    import torch
    from stable_baselines3 import DQN
    from test_callbacks import LayerVecEnv

    from hab.agents.policies import DQNPolicy

    env = LayerVecEnv(n_envs=2, length=10, seed=0)
    nets = [DQN("MlpPolicy", env, seed=s, learning_starts=10, policy_kwargs={"net_arch": [8]}) for s in (1, 2, 3)]
    obs = np.random.default_rng(0).normal(size=(200, env.observation_space.shape[0])).astype(np.float32)
    with torch.no_grad():
        q = [n.q_net(torch.as_tensor(obs)).numpy() for n in nets]
    members = [DQNPolicy(n, source=f"seed{k}") for k, n in enumerate(nets)]
    ens = DQNPolicy.ensemble(members).every(5)
    got = ens.decide(obs)
    np.testing.assert_array_equal(got, np.argmax(q[0] + q[1] + q[2], axis=1))
    assert ens.interval_steps == 5 and ens.source == "seed0 + seed1 + seed2"
    # the networks disagree somewhere, and the ensemble is not any one of them
    singles = [np.argmax(x, axis=1) for x in q]
    assert any((got != s).any() for s in singles)
    # one member is that member
    np.testing.assert_array_equal(DQNPolicy.ensemble(members[:1]).decide(obs), singles[0])
    # exploring keeps the members
    explore = ens.exploring(0.0, np.random.default_rng(0))
    np.testing.assert_array_equal(explore.decide(obs), got)
    with pytest.raises(ValueError, match="at least one"):
        DQNPolicy.ensemble([])
