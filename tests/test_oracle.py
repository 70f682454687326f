"""The oracle planner: pure pieces, and it beats stay and random on a two-layer cube."""

from __future__ import annotations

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
    return cfg.with_({"sim": {"steps": steps}, "eval": {"episodes": 24, "batch_size": 16,
                                                        "oracle": {"candidates": 5, "horizon_steps": 60, "replan_steps": 20}}})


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


def _scattered_sim(d, c, n: int = 6, seed: int = 3):
    from hab.sim import BatchSimulator, Episodes

    rng = np.random.default_rng(seed)
    ep = Episodes(np.full(n, 36.0), np.full(n, -109.5), np.full(n, 3600.0), rng.uniform(15500.0, 24500.0, n))
    sim = BatchSimulator(d.synthetic, d.forecast, c.sim, n, np.random.default_rng(0))
    sim.reset(episodes=ep)
    sim.X[1] += rng.uniform(-0.6, 0.6, n)  # scattered around the target
    return sim


def _oracle(d, c, **keys):
    return OraclePolicy(d.synthetic, d.forecast, c.sim, c.eval.oracle.with_(keys))


def test_a_beam_that_keeps_every_plan_finds_the_best_pair_of_targets(two_layer_month, cfg):
    """With `beam` >= K + 1 and two segments the search keeps every plan, so its best score is
    the best of all (K + 1)^2 (first target, second target) plans, each flown here on its own in a
    fresh look-ahead simulator (the second target's candidates are the altitude at the switch and
    the K levels); a narrow beam can only find less."""
    from hab.agents.policies import altitude_actions
    from hab.sim import BatchSimulator

    c = small_cfg(cfg)
    d = two_layer_month
    sim = _scattered_sim(d, c)
    full = _oracle(d, c, segments=2, beam=36)
    plans, score = full._beam(sim.get_state(), np.array([0, 6, 12]))
    k, tol = c.eval.oracle.candidates, full.plan_tolerance_m
    lo, hi = c.sim.altitude_min_m, c.sim.altitude_max_m
    look = BatchSimulator(d.synthetic, d.forecast, full.plan_cfg, sim.n, np.random.default_rng(0), deterministic=True)
    best = np.full(sim.n, -np.inf)
    best_plan = np.zeros((sim.n, 2))
    for j in range(k + 1):
        for m in range(k + 1):
            look.set_state(sim.get_state(), restore_rng=False)
            t1 = candidate_altitudes(look.alt, k, lo, hi)[:, j]
            total = np.zeros(sim.n)
            for step in range(12):
                if step == 6:
                    t2 = candidate_altitudes(look.alt, k, lo, hi)[:, m]
                _, r, _, _ = look.step(altitude_actions(look.alt, t1 if step < 6 else t2, tol))
                total += r * full.plan_ratio
            sc = plan_scores(total, look.X[15], c.eval.oracle.terminal_weight_per_km)  # row 15: distance (km)
            better = sc > best + 1e-12
            best = np.where(better, sc, best)
            best_plan = np.where(better[:, None], np.stack([t1, t2], axis=1), best_plan)
    np.testing.assert_allclose(score, best, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(plans, best_plan)
    _, narrow = _oracle(d, c, segments=2, beam=1)._beam(sim.get_state(), np.array([0, 6, 12]))
    assert (narrow <= score + 1e-9).all()


def test_more_segments_never_plan_worse_than_one(two_layer_month, cfg):
    """The one-target plans compete with the beam's, so at the same state the best plan of 2 or 4
    segments scores at least as high for every balloon (and higher for some); flown on the same
    episodes the mean TWR50 is not lower."""
    from hab.evaluation.episodes import evaluate_policy

    c1 = small_cfg(cfg)
    d = two_layer_month
    sim = _scattered_sim(d, c1, n=12)
    s1 = _oracle(d, c1).plan_full(sim)[2]
    one = evaluate_policy("oracle", d, c1)["twr50"].to_numpy()
    for segments in (2, 4):
        c2 = c1.with_("eval.oracle.segments", segments)
        s2 = _oracle(d, c2).plan_full(sim)[2]
        assert (s2 >= s1 - 1e-9).all() and (s2 > s1 + 1e-6).any(), segments
        more = evaluate_policy("oracle", d, c2)["twr50"].to_numpy()
        assert more.mean() >= one.mean() - 1e-9, segments


def test_the_oracle_flies_its_plan_segment_by_segment(two_layer_month, cfg):
    """With segments shorter than the replanning interval the controller switches to the next
    target at the step its segment starts, not at the next replan."""
    c = small_cfg(cfg)
    c = c.with_("eval.oracle.segments", 4, "eval.oracle.replan_steps", 40, "eval.oracle.horizon_steps", 60)
    d = two_layer_month
    sim = _scattered_sim(d, c, n=12)
    oracle = _oracle(d, c)
    targets, starts, _ = oracle.plan_full(sim)
    assert targets.shape == (12, 4) and starts[0] == 0 and np.all(np.diff(starts) > 0)
    np.testing.assert_array_equal(starts, np.linspace(0, 60 // oracle.plan_ratio, 5).round()[:-1] * oracle.plan_ratio)
    from hab.agents.policies import altitude_actions

    oracle.reset(sim)
    for step in range(40):
        actions = oracle.act(None, sim)
        segment = int(np.searchsorted(starts, step, side="right")) - 1
        np.testing.assert_array_equal(actions, altitude_actions(sim.alt, targets[:, segment], c.eval.oracle.tolerance_m))
        sim.step(actions)
    assert (targets[:, 1] != targets[:, 0]).any()  # some plans do switch
