"""The oracle planner: pure pieces, and it beats stay and random on a two-layer cube."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hab.agents.oracle import OraclePolicy, best_candidate, branch_state, candidate_altitudes, plan_scores


def two_layer_cubes(speed_ms: float = 10.0, split_m: float = 20000.0) -> tuple[xr.Dataset, xr.Dataset]:
    """A synthetic and a forecast cube whose wind blows east below `split_m` and west above it:
    a balloon must switch layers to come back."""
    time = pd.date_range("2023-07-01", periods=13, freq="3h").to_numpy().astype("datetime64[ns]")
    real = pd.date_range("2023-07-01", periods=13, freq="12h").to_numpy().astype("datetime64[ns]")
    lat = np.arange(33.0, 39.01, 0.25)
    lon = np.arange(-114.0, -104.99, 0.25)
    alt = np.arange(14000.0, 26001.0, 250.0)
    u_col = np.where(alt < split_m, speed_ms, -speed_ms)
    shape = (time.size, alt.size, lat.size, lon.size)
    u = np.broadcast_to(u_col[None, :, None, None], shape).astype(np.float32)
    coords = {"time": time, "latitude": lat, "longitude": lon, "real_time": ("time", real)}
    syn = xr.Dataset(
        {"u": (("time", "altitude", "latitude", "longitude"), u),
         "v": (("time", "altitude", "latitude", "longitude"), np.zeros(shape, np.float32))},
        coords={**coords, "altitude": alt},
    )
    level = np.array([150.0, 125.0, 100.0, 70.0, 50.0, 30.0, 20.0])
    level_alt = np.linspace(15500.0, 24500.0, level.size)
    fshape = (time.size, level.size, lat.size, lon.size)
    fu = np.broadcast_to(np.where(level_alt < split_m, speed_ms, -speed_ms)[None, :, None, None], fshape)
    fc = xr.Dataset(
        {"u": (("time", "level", "latitude", "longitude"), fu.astype(np.float32)),
         "v": (("time", "level", "latitude", "longitude"), np.zeros(fshape, np.float32)),
         "altitude": (("time", "level", "latitude", "longitude"),
                      np.broadcast_to(level_alt[None, :, None, None], fshape).astype(np.float32))},
        coords={**coords, "level": level},
    )
    for ds in (syn, fc):
        for k in ("u", "v"):
            ds[k].attrs["units"] = "m s-1"
    return syn, fc


def small_cfg(cfg, steps: int = 240):
    """The default config with short episodes and a small oracle (fast tests)."""
    oracle = dataclasses.replace(cfg.eval.oracle, candidates=5, horizon_steps=60, replan_steps=20)
    ev = dataclasses.replace(cfg.eval, episodes=24, batch_size=16, oracle=oracle)
    return dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, steps=steps), eval=ev)


def test_candidates_and_choice():
    cand = candidate_altitudes([17000.0, 21000.0], 3, 15000.0, 25000.0)
    np.testing.assert_allclose(cand, [[17000, 15000, 20000, 25000], [21000, 15000, 20000, 25000]])
    scores = plan_scores([[10.0, 12.0, 12.0, 5.0]], [[0.0, 50.0, 0.0, 0.0]], 0.02)
    assert scores.tolist() == [[10.0, 11.0, 12.0, 5.0]]
    assert best_candidate(scores).tolist() == [2]
    assert best_candidate([[3.0, 3.0]]).tolist() == [0]  # ties: hold


def test_branch_state_is_balloon_major():
    from hab.sim.core import SimState

    X = np.arange(6.0).reshape(2, 3)
    st = SimState(X, np.zeros((3, 4), np.float32), np.ones(3, bool), {})
    b = branch_state(st, 2)
    assert b.X.tolist() == [[0, 0, 1, 1, 2, 2], [3, 3, 4, 4, 5, 5]]
    assert b.obs.shape == (6, 4) and b.n == 6


@pytest.fixture(scope="module")
def two_layer_month():
    from hab.evaluation.episodes import MonthData
    from hab.winds.lookup import ForecastWinds, SyntheticWinds

    syn, fc = two_layer_cubes()
    return MonthData("2023-07", SyntheticWinds.from_dataset(syn), ForecastWinds.from_dataset(fc), syn, fc)


def test_oracle_beats_stay_and_random_when_it_must_switch_layers(two_layer_month, cfg):
    from hab.evaluation.episodes import evaluate_policy

    c = small_cfg(cfg)
    twr = {p: evaluate_policy(p, two_layer_month, c)["twr50"] for p in ("stay", "random", "oracle")}
    # staying drifts away at 36 km/h: out of the 50 km circle after ~1.4 h of the 4 h episode
    assert twr["stay"].mean() < 0.5
    assert twr["oracle"].mean() > 0.9
    assert twr["oracle"].mean() > twr["random"].mean() + 0.3
    assert (twr["oracle"] >= twr["stay"] - 1e-9).mean() > 0.9


def test_oracle_plan_switches_toward_home(two_layer_month, cfg):
    """East of the target the oracle picks the westward (upper) layer, west of it the lower one."""
    from hab.sim import BatchSimulator, Episodes

    c = small_cfg(cfg)
    d = two_layer_month
    ep = Episodes(np.full(2, 36.0), np.full(2, -109.5), np.full(2, 3600.0), np.full(2, 18000.0))
    sim = BatchSimulator(d.synthetic, d.forecast, c.sim, 2, np.random.default_rng(0))
    sim.reset(episodes=ep)
    sim.X[1, 0] += 0.5  # balloon 0 ~45 km east of its target
    sim.X[1, 1] -= 0.5  # balloon 1 ~45 km west
    target = OraclePolicy(d.synthetic, d.forecast, c.sim, c.eval.oracle).plan(sim)
    assert target[0] > 20000.0 and target[1] < 20000.0


def test_two_segment_plans_are_every_ordered_pair():
    from hab.agents.oracle import plan_targets

    cand = np.array([[17000.0, 15000.0, 25000.0], [21000.0, 15000.0, 25000.0]])
    first, second = plan_targets(cand, 1)
    np.testing.assert_array_equal(first, cand)
    np.testing.assert_array_equal(second, cand)
    first, second = plan_targets(cand, 2)
    assert first.shape == second.shape == (2, 9)
    # plan j * 3 + k: candidate j, then candidate k
    np.testing.assert_array_equal(first[0], [17000] * 3 + [15000] * 3 + [25000] * 3)
    np.testing.assert_array_equal(second[1], [21000, 15000, 25000] * 3)
    with pytest.raises(ValueError, match="segments"):
        plan_targets(cand, 3)


def test_the_two_segment_oracle_is_never_below_the_one_segment_one(two_layer_month, cfg):
    """Its plans include the one-target plans, so at the same state its best plan scores at least as
    high for every balloon (and higher for some); flown on the same episodes its mean TWR50 is not lower."""
    from hab.evaluation.episodes import evaluate_policy
    from hab.sim import BatchSimulator, Episodes

    c1 = small_cfg(cfg)
    c2 = dataclasses.replace(c1, eval=dataclasses.replace(c1.eval, oracle=dataclasses.replace(c1.eval.oracle,
                                                                                              segments=2)))
    d = two_layer_month
    rng = np.random.default_rng(3)
    n = 12
    ep = Episodes(np.full(n, 36.0), np.full(n, -109.5), np.full(n, 3600.0), rng.uniform(15500.0, 24500.0, n))
    sim = BatchSimulator(d.synthetic, d.forecast, c1.sim, n, np.random.default_rng(0))
    sim.reset(episodes=ep)
    sim.X[1] += rng.uniform(-0.6, 0.6, n)  # scattered around the target
    _, s1 = OraclePolicy(d.synthetic, d.forecast, c1.sim, c1.eval.oracle).plan_scored(sim)
    _, s2 = OraclePolicy(d.synthetic, d.forecast, c2.sim, c2.eval.oracle).plan_scored(sim)
    assert (s2 >= s1 - 1e-9).all() and (s2 > s1 + 1e-6).any()
    one = evaluate_policy("oracle", d, c1)["twr50"].to_numpy()
    two = evaluate_policy("oracle", d, c2)["twr50"].to_numpy()
    assert two.mean() >= one.mean() - 1e-9
