"""Physics of the batched simulator: motion, vertical speeds, clamping, episodes, branching."""

from __future__ import annotations

import numpy as np
import pytest

from hab.core.config import SimConfig
from hab.core.geo import EARTH_RADIUS_KM, KM_PER_DEG_LAT
from hab.sim import BatchSimulator, Episodes, cubes
from hab.sim.reference import ScalarReference

CFG = SimConfig(steps=120, observation="paper")  # the scalar reference computes the paper layout


def _episodes(n: int, lat: float = 33.0, lon: float = -111.0, t0: float = 0.0, alt: float = 20000.0) -> Episodes:
    return Episodes(np.full(n, lat), np.full(n, lon), np.full(n, t0), np.full(n, alt))


def test_no_wind_no_horizontal_motion() -> None:
    sim = BatchSimulator(*cubes.uniform(0.0, 0.0), CFG, 8, np.random.default_rng(0))
    sim.reset(episodes=_episodes(8))
    rng = np.random.default_rng(1)
    for _ in range(CFG.steps):
        _, _, done, info = sim.step(rng.integers(0, 3, 8))
    assert done.all()
    np.testing.assert_array_equal(sim.lat, 33.0)
    np.testing.assert_array_equal(sim.lon, -111.0)
    np.testing.assert_array_equal(info["distance_km"], 0.0)
    np.testing.assert_array_equal(info["twr25"], 1.0)


@pytest.mark.parametrize(("u", "v"), [(10.0, 0.0), (0.0, -7.5), (6.0, 8.0)])
def test_uniform_wind_moves_u_t_and_v_t(u: float, v: float) -> None:
    sim = BatchSimulator(*cubes.uniform(u, v), CFG, 1, np.random.default_rng(0))
    sim.reset(episodes=_episodes(1))
    for _ in range(CFG.steps):
        sim.step(np.array([1]))
    t = CFG.steps * CFG.dt_s
    r_m = EARTH_RADIUS_KM * 1000
    north_m = np.radians(sim.lat[0] - 33.0) * r_m
    assert north_m == pytest.approx(v * t, abs=1e-3)
    # A constant (u, v) is a rhumb line: d(lon) = u dt / (R cos(lat)), exactly
    # (u / v) * (psi(lat1) - psi(lat0)) with the Mercator psi, or u t / (R cos(lat0)) when v = 0.
    p0, p1 = np.radians(33.0), np.radians(sim.lat[0])
    if v == 0:
        dlon = u * t / (r_m * np.cos(p0))
    else:
        psi = lambda p: np.log(np.tan(np.pi / 4 + p / 2))  # noqa: E731
        dlon = u / v * (psi(p1) - psi(p0))
    east_m = np.radians(sim.lon[0] + 111.0) * r_m * np.cos(p0)
    assert east_m == pytest.approx(dlon * r_m * np.cos(p0), abs=1e-3)


# The paper's Table 1 (action space): mean +- SD of the vertical speed, m/s, as printed there.
TABLE1_MS = {0: (-2.80, 0.30), 1: (0.00, 1.25), 2: (1.80, 0.14)}  # descend, stay, ascend


def test_action_speeds_are_table1s_normals() -> None:
    """Each step's vertical speed is mean + sd * z with the paper's Table 1 numbers and z the
    simulator's standard normal draw (replayed from its generator), so the check is exact; the
    sample's mean and SD agree with Table 1 too."""
    n = 500
    sim = BatchSimulator(*cubes.uniform(0.0, 0.0), CFG, n, np.random.default_rng(2))
    for action, (mean, sd) in TABLE1_MS.items():
        sim.reset(episodes=_episodes(n))
        replay = np.random.default_rng(0)
        replay.bit_generator.state = sim.rng.bit_generator.state
        z = replay.standard_normal((1, n))[0]
        sim.step(np.full(n, action))
        w = (sim.alt - 20000.0) / CFG.dt_s
        np.testing.assert_allclose(w, mean + sd * z, rtol=0, atol=1e-9)
        assert np.mean(w) == pytest.approx(mean, abs=4 * sd / np.sqrt(n))
        assert np.std(w) == pytest.approx(sd, rel=0.1)


def test_deterministic_speeds_are_the_means() -> None:
    sim = BatchSimulator(*cubes.uniform(0.0, 0.0), CFG, 3, np.random.default_rng(2), deterministic=True)
    sim.reset(episodes=_episodes(3))
    state = sim.rng.bit_generator.state
    sim.step(np.array([0, 1, 2]))
    np.testing.assert_allclose(sim.alt, 20000.0 + 60.0 * np.array([TABLE1_MS[a][0] for a in range(3)]))
    assert sim.rng.bit_generator.state == state  # no draws


def test_altitude_is_clamped() -> None:
    sim = BatchSimulator(*cubes.uniform(0.0, 0.0), CFG, 2, np.random.default_rng(3))
    sim.reset(episodes=Episodes(np.full(2, 33.0), np.full(2, -111.0), np.zeros(2), np.array([15100.0, 24950.0])))
    for _ in range(10):
        sim.step(np.array([0, 2]))
    np.testing.assert_array_equal(sim.alt, [CFG.altitude_min_m, CFG.altitude_max_m])


def test_episode_sampling_respects_the_margins(cfg) -> None:  # noqa: ANN001
    winds = cubes.shear()
    c = cfg.sim.with_("steps", 600)
    ep = Episodes.sample(winds, c, 5000, np.random.default_rng(4))
    syn = winds[0]
    margin_lat = c.arena_km / 2 / KM_PER_DEG_LAT
    assert ep.target_lat.min() >= syn.lat[0] + margin_lat and ep.target_lat.max() <= syn.lat[-1] - margin_lat
    margin_lon = c.arena_km / 2 / (KM_PER_DEG_LAT * np.cos(np.radians(ep.target_lat)))
    assert np.all(ep.target_lon >= syn.lon[0] + margin_lon) and np.all(ep.target_lon <= syn.lon[-1] - margin_lon)
    assert ep.t0_s.min() >= 0 and ep.t0_s.max() + c.steps * c.dt_s <= syn.t_s[-1]
    assert ep.alt0_m.min() >= c.altitude_min_m and ep.alt0_m.max() <= c.altitude_max_m
    assert len(ep.take(np.arange(10))) == 10
    assert list(ep.to_frame().columns) == ["target_lat", "target_lon", "t0_s", "alt0_m"]
    assert Episodes.from_frame(ep.to_frame()).take([3]).t0_s[0] == ep.t0_s[3]
    with pytest.raises(ValueError, match="less than one episode"):
        Episodes.sample(winds, c.with_("steps", 100000), 1, np.random.default_rng(0))
    with pytest.raises(ValueError, match="smaller than one arena"):
        Episodes.sample(winds, c.with_("arena_km", 2000.0), 1, np.random.default_rng(0))


def test_same_seed_same_episode_and_trajectory() -> None:
    winds = cubes.shear()

    def run(seed: int) -> tuple[np.ndarray, np.ndarray]:
        sim = BatchSimulator(*winds, CFG, 4, np.random.default_rng(seed))
        obs = [sim.reset()]
        for k in range(50):
            obs.append(sim.step(np.array([k % 3, 2, 0, 1]))[0])
        return np.array(obs), sim.X.copy()

    a, b, c = run(7), run(7), run(8)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[1], c[1])


def test_reset_from_pool_and_partial_reset() -> None:
    winds = cubes.shear()
    pool = Episodes.sample(winds, CFG, 3, np.random.default_rng(0))
    sim = BatchSimulator(*winds, CFG, 50, np.random.default_rng(1), episodes=pool)
    sim.reset()
    assert set(np.round(sim.target_lat, 9)) <= set(np.round(pool.target_lat, 9))
    for _ in range(5):
        sim.step(np.ones(50, dtype=np.int64))
    before = sim.X.copy()
    sim.reset(idx=[0, 2])
    assert np.all(sim.steps[[0, 2]] == 0) and np.all(sim.steps[1] == 5)
    np.testing.assert_array_equal(sim.X[:, 3:], before[:, 3:])
    with pytest.raises(ValueError, match="does not fit"):
        sim.reset(idx=[0], episodes=_episodes(1, t0=1e9))


def test_step_rejects_bad_actions_and_unstarted() -> None:
    sim = BatchSimulator(*cubes.shear(), CFG, 2, np.random.default_rng(1))
    with pytest.raises(RuntimeError, match="reset"):
        sim.step(np.array([1, 1]))
    sim.reset()
    with pytest.raises(ValueError, match="0 \\(descend\\)"):
        sim.step(np.array([1, 3]))
    with pytest.raises(ValueError, match="0 \\(descend\\)"):
        sim.step(np.array([-1, 1]))
    with pytest.raises(TypeError):
        sim.step(np.array([1.0, 1.0]))
    with pytest.raises(ValueError, match="2 balloons"):
        sim.step(np.array([1]))


def test_flight_range_outside_the_cube_is_an_error() -> None:
    with pytest.raises(ValueError, match="do not cover the flight range"):
        BatchSimulator(*cubes.shear(n_alt=20), CFG, 1, np.random.default_rng(0))


def test_state_branching_replays_exactly() -> None:
    sim = BatchSimulator(*cubes.random(n_times=12), CFG, 16, np.random.default_rng(5))
    sim.reset()
    for _ in range(10):
        sim.step(np.full(16, 2))
    state = sim.get_state()
    acts = np.random.default_rng(0).integers(0, 3, (20, 16))
    first = [sim.step(a)[0] for a in acts]
    sim.set_state(state)
    again = [sim.step(a)[0] for a in acts]
    np.testing.assert_array_equal(np.array(first), np.array(again))
    sim.set_state(state, restore_rng=False)
    other = sim.step(acts[0])[0]
    assert not np.array_equal(other, first[0])


@pytest.mark.parametrize("observe", ["forecast", "synthetic"])
def test_batched_core_equals_the_scalar_reference(observe: str) -> None:
    winds = (cubes.random(n_times=12)[0], cubes.random(seed=1, n_times=12)[1])  # a forecast unlike the truth
    cfg = CFG.with_("observe", observe)
    sim = BatchSimulator(*winds, cfg, 1, np.random.default_rng(9))
    obs = sim.reset()
    ep = sim.episodes()
    ref = ScalarReference(*winds, cfg, sim.rng)  # continues the same stream as the core
    np.testing.assert_allclose(ref.reset(ep.target_lat[0], ep.target_lon[0], ep.t0_s[0], ep.alt0_m[0]), obs[0],
                               atol=2e-6)
    state = sim.get_state()
    acts = np.random.default_rng(3).integers(0, 3, CFG.steps)
    core_obs = [sim.step(np.array([a]))[0][0] for a in acts]
    ref.rng = np.random.default_rng(0)
    ref.rng.bit_generator.state = state.rng_state
    ref_obs = [ref.step(int(a))[0] for a in acts]
    np.testing.assert_allclose(np.array(core_obs), np.array(ref_obs), atol=2e-6)
    assert sim.lat[0] == pytest.approx(ref.lat, abs=1e-10)
    assert sim.alt[0] == pytest.approx(ref.alt, abs=1e-8)
    assert sim.total_reward[0] == pytest.approx(ref.total, rel=1e-12)


@pytest.mark.slow
def test_parallel_kernel_gives_the_same_steps() -> None:
    winds = cubes.random(n_times=12)
    a = BatchSimulator(*winds, CFG, 256, np.random.default_rng(4))
    b = BatchSimulator(*winds, CFG, 256, np.random.default_rng(4), parallel=True)
    np.testing.assert_array_equal(a.reset(), b.reset())
    rng = np.random.default_rng(0)
    for _ in range(20):
        acts = rng.integers(0, 3, 256)
        for x, y in zip(a.step(acts), b.step(acts), strict=True):
            if isinstance(x, dict):
                for k in x:
                    np.testing.assert_array_equal(x[k], y[k])
            else:
                np.testing.assert_array_equal(x, y)


def test_twr_counters_of_a_flight_due_north() -> None:
    """A meridian is a great circle: at 9.5 m/s north the balloon is 0.57 k km from its target after
    step k, so by hand it is within 25 km for k <= 43, 50 km for k <= 87, 75 km for k <= 131 of 150."""
    cfg = CFG.with_("steps", 150)
    sim = BatchSimulator(*cubes.uniform(0.0, 9.5), cfg, 2, np.random.default_rng(0))
    sim.reset(episodes=_episodes(2))
    for k in range(1, 151):
        _, _, done, info = sim.step(np.array([0, 2]))
        assert done.all() == (k == 150)
        np.testing.assert_allclose(info["distance_km"], 0.57 * k, rtol=1e-9)
        for r in (25, 50, 75):  # the share so far
            np.testing.assert_allclose(info[f"twr{r}"], np.sum(0.57 * np.arange(1, k + 1) <= r) / k, rtol=1e-12)
    for r, n in ((25, 43), (50, 87), (75, 131)):
        np.testing.assert_allclose(sim.twr(r), n / 150, rtol=1e-12)


def test_a_hold_stops_at_the_end_of_one_balloons_episode() -> None:
    sim = BatchSimulator(*cubes.uniform(0.0, 9.5), CFG.with_("steps", 5), 1, np.random.default_rng(0))
    sim.reset(episodes=_episodes(1))
    _, _, done, _ = sim.step(np.array([1]), hold=3)
    assert not done.any() and sim.steps.tolist() == [3]
    _, _, done, info = sim.step(np.array([1]), hold=3)  # two steps left: it stops there
    assert done.all() and sim.steps.tolist() == [5]
    np.testing.assert_allclose(info["distance_km"], 0.57 * 5, rtol=1e-9)


def test_the_threaded_kernel_is_built_once_and_steps_like_the_serial_one() -> None:
    from hab.sim.dynamics import step_kernel_parallel

    assert step_kernel_parallel() is step_kernel_parallel()
    winds = cubes.random(n_times=12)
    a = BatchSimulator(*winds, CFG, 4, np.random.default_rng(4))
    b = BatchSimulator(*winds, CFG, 4, np.random.default_rng(4), parallel=True)
    np.testing.assert_array_equal(a.reset(), b.reset())
    for acts in np.random.default_rng(0).integers(0, 3, (3, 4)):
        np.testing.assert_array_equal(a.step(acts)[0], b.step(acts)[0])


def test_a_history_of_one_decision_holds_its_action() -> None:
    cfg = SimConfig(steps=120, observation="history", history_steps=1, control_interval_steps=1)
    sim = BatchSimulator(*cubes.random(n_times=12), cfg, 3, np.random.default_rng(0))
    sim.reset()
    obs = sim.step(np.array([0, 1, 2]))[0]
    base = obs.shape[1] - 6  # descend, stay, ascend, toward home, across, altitude
    np.testing.assert_array_equal(obs[:, base:base + 3], np.eye(3))
