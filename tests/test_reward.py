"""The paper's rewards (Eqs. 2-4) against values worked out by hand, every argument moved once."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hab.sim.reward import REWARDS, cliff_tau_km, reward, reward_code


def cliff(d_km: float, c: float = 0.4, tau: float = 100.0, rho: float = 50.0) -> float:
    """The cliff beyond the station circle, c * 2 ** (-(d - rho) / tau), by hand."""
    return c * 2.0 ** (-(d_km - rho) / tau)


def test_piecewise_is_2_inside_25_km_1_to_50_km_then_the_cliff():
    d = [0.0, 10.0, 25.0, 25.001, 40.0, 50.0, 50.001, 60.0, 150.0]
    expected = [2, 2, 2, 1, 1, 1, cliff(50.001), 0.4 * 2 ** -0.1, 0.4 * 0.5]
    np.testing.assert_allclose(reward(d), expected, rtol=1e-12)
    assert reward(60.0) == pytest.approx(0.37321, abs=1e-5)  # 0.4 * 2 ** (-0.1)


def test_google_is_1_inside_the_station_then_the_cliff():
    np.testing.assert_allclose(reward([0.0, 49.999, 50.0, 75.0], "google"), [1, 1, 0.4, cliff(75.0)], rtol=1e-12)


def test_euclidean_falls_linearly_from_2_to_1_then_the_cliff():
    np.testing.assert_allclose(reward([0.0, 12.5, 25.0, 49.0, 50.0, 150.0], "euclidean"),
                               [2.0, 1.75, 1.5, 1.02, 0.4, 0.2], rtol=1e-12)


def test_every_parameter_is_used():
    assert reward(30.0, inner_km=35.0) == 2.0  # a wider inner circle
    assert reward(45.0, radius_km=40.0) == pytest.approx(0.4 * 2 ** -0.05)  # a smaller station
    assert reward(45.0, "euclidean", radius_km=60.0) == pytest.approx(2 - 45 / 60)
    assert reward(45.0, "google", radius_km=40.0) == pytest.approx(cliff(45.0, rho=40.0))
    assert reward(80.0, c_cliff=1.0) == pytest.approx(2 ** -0.3)
    assert reward(80.0, tau_km=30.0) == pytest.approx(0.4 * 2 ** -1.0)


def test_shape_is_kept():
    out = reward(np.array([[0.0, 30.0], [60.0, 200.0]]))
    assert out.shape == (2, 2)
    np.testing.assert_allclose(out, [[2.0, 1.0], [0.4 * 2 ** -0.1, 0.4 * 2 ** -1.5]])


def test_cliff_base_is_a_decay_length():
    assert cliff_tau_km(100.0) == 100.0  # base 2 is the kernels' own
    assert cliff_tau_km(100.0, math.e) == pytest.approx(100.0 * math.log(2))  # e ** (-x / 100) = 2 ** (-x / 69.3)
    assert cliff_tau_km(50.0, 4.0) == pytest.approx(25.0)
    d = 50.0 + np.array([10.0, 70.0])
    np.testing.assert_allclose(reward(d, tau_km=cliff_tau_km(100.0, 10.0)), 0.4 * 10.0 ** (-(d - 50.0) / 100.0))
    for bad in (1.0, 0.5):
        with pytest.raises(ValueError, match=f"cliff base must be above 1, got {bad}"):
            cliff_tau_km(100.0, bad)


def test_reward_codes_and_unknown_names():
    assert [reward_code(n) for n in ("piecewise", "google", "euclidean")] == [0, 1, 2]
    assert REWARDS == ("piecewise", "google", "euclidean")
    with pytest.raises(ValueError, match=r"unknown reward 'linear'; choose one of \('piecewise'"):
        reward_code("linear")
