"""Pooled winds: every month's cubes joined along time for the pooled model."""

from __future__ import annotations

import numpy as np
import pytest

from hab.experiments.pooled import pooled_offsets, pooled_winds, shift_episodes
from hab.winds.lookup import ForecastWinds, SyntheticWinds


def month_cubes(nt: int, dt: float, value: float) -> tuple[SyntheticWinds, ForecastWinds]:
    t = np.arange(nt) * dt
    z, y, x, lev = np.array([15e3, 20e3, 25e3]), np.array([30.0, 31.0]), np.array([-110.0, -109.0]), np.array([50.0, 70.0])
    rng = np.random.default_rng(int(value))
    u = value + rng.normal(size=(nt, 3, 2, 2))
    fu = value + rng.normal(size=(nt, 2, 2, 2))
    alt = np.broadcast_to(np.array([20e3, 18e3])[None, :, None, None], (nt, 2, 2, 2))
    return SyntheticWinds(t, z, y, x, u, -u), ForecastWinds(t, lev, y, x, fu, -fu, alt)


def test_pooled_offsets_leave_one_snapshot_step():
    assert pooled_offsets([100.0, 50.0, 10.0], [10.0, 5.0, 1.0]).tolist() == [0.0, 110.0, 165.0]


def test_pooled_winds_keep_each_month_at_its_offset():
    parts = {"2023-01": month_cubes(5, 3600.0, 1.0), "2023-04": month_cubes(4, 3600.0, 10.0)}
    syn, fc, offsets = pooled_winds(parts)
    assert offsets == {"2023-01": 0.0, "2023-04": 5 * 3600.0}
    assert syn.t_s.tolist() == (np.arange(9) * 3600.0).tolist() and np.array_equal(fc.t_s, syn.t_s)
    t = np.array([1800.0, 7000.0])
    for month, (s, f) in parts.items():
        u0, v0 = s.wind(t, 17e3, 30.4, -109.3)
        u1, v1 = syn.wind(t + offsets[month], 17e3, 30.4, -109.3)
        np.testing.assert_allclose(u1, u0, rtol=1e-6)
        np.testing.assert_allclose(v1, v0, rtol=1e-6)
        c0, c1 = f.column(t, 30.4, -109.3), fc.column(t + offsets[month], 30.4, -109.3)
        for a, b in zip(c0, c1, strict=True):
            np.testing.assert_allclose(b, a, rtol=1e-6)


def test_pooled_winds_refuse_different_grids():
    s, f = month_cubes(3, 3600.0, 1.0)
    other = SyntheticWinds(s.t_s, s.alt_m, s.lat + 0.5, s.lon, s.u, s.v)
    with pytest.raises(ValueError, match="2023-04's latitude grid differs"):
        pooled_winds({"2023-01": (s, f), "2023-04": (other, f)})


def test_shift_episodes_moves_only_start_times():
    from hab.sim.episodes import Episodes

    ep = Episodes(np.array([30.0, 31.0]), np.array([-110.0, -109.0]), np.array([0.0, 50.0]), np.array([16e3, 17e3]))
    moved = shift_episodes(ep, 1000.0)
    assert moved.t0_s.tolist() == [1000.0, 1050.0]
    assert np.array_equal(moved.target_lat, ep.target_lat) and np.array_equal(moved.alt0_m, ep.alt0_m)
