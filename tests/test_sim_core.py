"""`BatchSimulator.step(hold=)`: one kernel call holding an action equals that many single steps."""

from __future__ import annotations

import numpy as np
import pytest

from hab.core.config import SimConfig
from hab.sim import BatchSimulator, cubes


@pytest.mark.parametrize("observation", ["paper", "history"])
def test_a_held_step_equals_the_single_steps_it_holds(observation: str) -> None:
    """Same state, observation, column, summed reward and generator stream, including a hold cut
    short by an episode end (sim.steps 10 is not a multiple of the hold 4)."""
    cfg = SimConfig().with_("steps", 10, "observation", observation, "history_steps", 3, "control_interval_steps", 4)
    winds = cubes.random(n_times=12)
    held = BatchSimulator(*winds, cfg, 5, np.random.default_rng(7))
    single = BatchSimulator(*winds, cfg, 5, np.random.default_rng(7))
    np.testing.assert_array_equal(held.reset(), single.reset())
    rng = np.random.default_rng(8)
    holds = 0
    for _ in range(9):
        a = rng.integers(0, 3, 5)
        obs_h, r_h, done_h, info_h = held.step(a, hold=4)
        total, far = np.zeros(5), np.zeros(5)
        for _ in range(4):
            obs_s, r_s, done_s, info_s = single.step(a)
            total = total + r_s
            far = np.maximum(far, info_s["distance_km"])
            if done_s.any():
                break
        holds += 1
        np.testing.assert_array_equal(obs_h, obs_s)
        np.testing.assert_array_equal(r_h, total)
        np.testing.assert_array_equal(done_h, done_s)
        np.testing.assert_array_equal(held.X, single.X)
        np.testing.assert_array_equal(held.column()[0], single.column()[0])
        for key in info_h:
            if key != "max_distance_km":
                np.testing.assert_array_equal(info_h[key], info_s[key])
        np.testing.assert_array_equal(info_h["max_distance_km"], far)  # over every step of the hold
        assert held.rng.bit_generator.state == single.rng.bit_generator.state
        if done_h.any():
            np.testing.assert_array_equal(held.reset(done_h), single.reset(done_s))
    assert holds == 9


def test_a_held_step_without_obs_composes_on_observe() -> None:
    cfg = SimConfig().with_("steps", 40, "observation", "history", "history_steps", 2, "control_interval_steps", 3)
    winds = cubes.random(n_times=12)
    a = BatchSimulator(*winds, cfg, 3, np.random.default_rng(1))
    b = BatchSimulator(*winds, cfg, 3, np.random.default_rng(1))
    a.reset()
    b.reset()
    act = np.array([0, 1, 2])
    assert a.step(act, with_obs=False, hold=3)[0] is None
    np.testing.assert_array_equal(a.observe(), b.step(act, hold=3)[0])
    # a reset of some balloons after a step without obs still composes everyone's observation
    a.step(act, with_obs=False, hold=3)
    ob = b.step(act, hold=3)[0]
    np.testing.assert_array_equal(a.reset([0])[1:], b.reset([0])[1:])
    np.testing.assert_array_equal(a.observe()[1:], ob[1:])


def test_hold_must_be_positive() -> None:
    sim = BatchSimulator(*cubes.random(n_times=12), SimConfig(), 2, np.random.default_rng(0))
    sim.reset()
    with pytest.raises(ValueError, match="hold must be at least 1"):
        sim.step(np.array([1, 1]), hold=0)
    with pytest.raises(ValueError, match="action 3 of balloon 1"):
        sim.step(np.array([1, 3]), hold=2)
