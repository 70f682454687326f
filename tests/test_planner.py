"""The forecast planner: the forecast on altitudes, the measured correction, and that it never
reads the true winds beyond what the balloon measured."""

from __future__ import annotations

import numpy as np
import pytest
from test_oracle import small_cfg, two_layer_cubes

from hab.agents.planner import correction, forecast_winds, measurements


def planner_cfg(cfg, **keys):
    """`small_cfg` with a forecast planner as small as its oracle (and `keys` over it)."""
    c = small_cfg(cfg)
    o = c.eval.oracle
    same = {"candidates": o.candidates, "horizon_steps": o.horizon_steps, "replan_steps": o.replan_steps}
    return c.with_({"eval": {"forecast_planner": {**same, **keys}}})


def _forecast(level_alt, u, v):
    """A one-column forecast (2 times, 2 x 2 grid) with levels at `level_alt` (m)."""
    from hab.winds.lookup import ForecastWinds

    n = len(level_alt)
    shape = (2, n, 2, 2)
    cube = lambda col: np.broadcast_to(np.asarray(col, np.float32)[None, :, None, None], shape)  # noqa: E731
    return ForecastWinds([0.0, 3600.0], np.linspace(150.0, 20.0, n), [35.0, 36.0], [-110.0, -109.0],
                         cube(u), cube(v), cube(level_alt))


def test_forecast_winds_interpolate_each_column_in_altitude_and_hold_beyond_its_levels():
    fc = _forecast([16000.0, 18000.0, 22000.0], [2.0, 6.0, -10.0], [0.0, 1.0, 3.0])
    w = forecast_winds(fc, 15000.0, 25000.0)
    assert w.alt_m[0] == 15000.0 and w.alt_m[-1] == 25000.0 and np.allclose(np.diff(w.alt_m), 250.0)
    z = np.array([15000.0, 16000.0, 17000.0, 18000.0, 20000.0, 22000.0, 25000.0])
    u, v = w.wind(np.full(z.size, 1800.0), z, np.full(z.size, 35.5), np.full(z.size, -109.5))
    np.testing.assert_allclose(u, [2.0, 2.0, 4.0, 6.0, -2.0, -10.0, -10.0], atol=1e-5)
    np.testing.assert_allclose(v, [0.0, 0.0, 0.5, 1.0, 2.0, 3.0, 3.0], atol=1e-5)


def test_the_correction_is_the_nearest_measurement_offset_decayed_in_altitude_and_time():
    meas_alt = np.array([[18000.0, 20000.0, 0.0]])
    offset = np.array([[[1.0, -2.0], [4.0, 0.0], [100.0, 100.0]]])
    valid = np.array([[True, True, False]])  # the third decision was not made yet
    alts = np.array([18000.0, 18900.0, 20000.0, 21000.0, 0.0])
    rows = np.zeros(alts.size, dtype=int)
    c = correction(alts, meas_alt[rows], offset[rows], valid[rows], np.zeros(alts.size), 1000.0, 3600.0)
    np.testing.assert_allclose(c[0], [1.0, -2.0])  # at a measured altitude, now: the whole offset
    np.testing.assert_allclose(c[1], np.exp(-0.9) * np.array([1.0, -2.0]))  # nearest is 18 km
    np.testing.assert_allclose(c[2], [4.0, 0.0])
    np.testing.assert_allclose(c[3], np.exp(-1.0) * np.array([4.0, 0.0]))
    np.testing.assert_allclose(c[4], np.exp(-18.0) * np.array([1.0, -2.0]))  # the invalid one is never used
    later = correction(alts[:1], meas_alt, offset, valid, [3600.0], 1000.0, 3600.0)
    np.testing.assert_allclose(later[0], np.exp(-1.0) * np.array([1.0, -2.0]))
    assert not correction(alts, meas_alt[rows], offset[rows], valid[rows], np.zeros(alts.size), 0.0, 3600.0).any()


def test_measurements_are_the_present_wind_and_the_decisions_the_history_observation_holds():
    from hab.sim.core import SimState

    X = np.zeros((16, 2))
    X[2], X[4], X[5] = [17000.0, 21000.0], [3.0, -1.0], [0.5, 0.25]
    past = np.zeros((4, 2, 21))
    past[0] = -1.0
    past[:, 0, 10] = [2.0, 7.0, 8.0, 18000.0]  # balloon 0's previous decision (10 steps back)
    past[:, 0, 5] = [2.0, 99.0, 99.0, 99.0]  # not a decision end: not in the observation
    state = SimState(X, np.zeros((2, 1), np.float32), np.ones(2, bool), {}, past)
    alt, u, v, ok = measurements(state, history_steps=3, interval_steps=10)
    assert alt.shape == (2, 3)
    assert alt[0].tolist() == [17000.0, 18000.0, 0.0] and u[0, :2].tolist() == [3.0, 7.0] and v[0, 1] == 8.0
    assert ok.tolist() == [[True, True, False], [True, False, False]]


@pytest.fixture(scope="module")
def wrong_forecast_month():
    """A two-layer month whose truth differs from its forecast: the layers split 1 km higher and
    the truth has a 3 m/s northward wind the forecast lacks (so the measurement matters)."""
    from hab.evaluation.episodes import MonthData
    from hab.winds.lookup import ForecastWinds, SyntheticWinds

    syn, _ = two_layer_cubes(split_m=21000.0)
    _, fc = two_layer_cubes()
    syn["v"] = syn["v"] + 3.0
    return MonthData("2023-07", SyntheticWinds.from_dataset(syn), ForecastWinds.from_dataset(fc), syn, fc)


def _path_cells(winds, tracks):
    """Mask (time, altitude, lat, lon) of the synthetic cube's cells that an interpolated lookup at
    any recorded position (t s, alt m, lat, lon) of `tracks` may read (the stencil, one cell wider)."""
    axes = (winds.t_s, winds.alt_m, winds.lat, winds.lon)
    mask = np.zeros(tuple(a.size for a in axes), dtype=bool)
    for tr in tracks.values():
        pts = [tr.t.reshape(-1), tr.alt.reshape(-1), tr.lat.reshape(-1), tr.lon.reshape(-1)]
        idx = [np.clip(np.searchsorted(a, p, side="right") - 1, 0, a.size - 2) for a, p in zip(axes, pts)]
        for d in np.ndindex(4, 4, 4, 4):
            mask[tuple(np.clip(i + k - 1, 0, a.size - 1) for i, k, a in zip(idx, d, axes))] = True
    return mask


def _fly(policy, data, cfg, synthetic=None):
    from hab.agents.rollout import simulate_policy
    from hab.evaluation.episodes import evaluation_set, make_policy_factory

    syn = data.synthetic if synthetic is None else synthetic
    episodes = evaluation_set(data.month, cfg, data).episodes
    factory = make_policy_factory(policy, data.month, cfg, syn, data.forecast)
    return simulate_policy(factory, syn, data.forecast, episodes, cfg, data.month, record=True)


def _off_path(data, tracks, seed: int = 5):
    """The true winds with every cell off the recorded paths changed by up to 20 m/s."""
    from hab.winds.lookup import SyntheticWinds

    w = data.synthetic
    keep = _path_cells(w, tracks)
    rng = np.random.default_rng(seed)
    u = np.where(keep, w.u, w.u + rng.uniform(-20.0, 20.0, w.u.shape)).astype(np.float32)
    v = np.where(keep, w.v, w.v + rng.uniform(-20.0, 20.0, w.v.shape)).astype(np.float32)
    assert (~keep).mean() > 0.5  # most of the cube is changed
    return SyntheticWinds(w.t_s, w.alt_m, w.lat, w.lon, u, v, start_time=w.start_time, real_time=w.real_time)


def _same_flights(a, b):
    (ma, ta), (mb, tb) = a, b
    return all(np.array_equal(ma[k], mb[k]) for k in ma) and all(
        np.array_equal(getattr(ta[i], f), getattr(tb[i], f)) for i in ta for f in ("lat", "lon", "alt", "t"))


def test_the_forecast_planner_never_reads_the_true_winds_off_the_balloons_paths(wrong_forecast_month, cfg):
    """Every true wind the balloons did not fly through changed: the forecast planner's flights are
    the same, value for value (it reads the truth only through what the balloon measures); the
    oracle's, perturbed off its own paths the same way, change (the positive control)."""
    c = planner_cfg(cfg)
    d = wrong_forecast_month
    planned = _fly("forecast_planner", d, c)
    assert _same_flights(planned, _fly("forecast_planner", d, c, _off_path(d, planned[1])))
    oracle = _fly("oracle", d, c)
    assert not _same_flights(oracle, _fly("oracle", d, c, _off_path(d, oracle[1])))


def test_the_measured_correction_helps_where_the_forecast_is_wrong(wrong_forecast_month, cfg):
    """With the truth's layers split 1 km above the forecast's, the planner that corrects the
    forecast with what the balloon measured keeps station better than the one that does not, and
    both beat staying."""
    from hab.evaluation.episodes import evaluate_policy

    d = wrong_forecast_month
    twr = {name: evaluate_policy("forecast_planner", d, planner_cfg(cfg, measured_decay_m=m))["twr50"].mean()
           for name, m in (("corrected", 1000.0), ("forecast only", 0.0))}
    stay = evaluate_policy("stay", d, small_cfg(cfg))["twr50"].mean()
    assert twr["corrected"] > twr["forecast only"] + 0.02, twr
    assert twr["forecast only"] > stay + 0.2, (twr, stay)
