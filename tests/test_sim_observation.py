"""Distances, bearings, rewards and the observation vector, against hand-computed cases."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from hab.core import geo
from hab.core.config import SimConfig
from hab.core.geo import KM_PER_DEG_LAT
from hab.sim import BatchSimulator, Episodes, cubes, obs_names, reward
from hab.sim import dynamics as dyn
from hab.sim.geometry import acos_deg, angle_to_deg, range_home
from hab.sim.reference import ScalarReference


@numba.njit
def _range_home_many(a, b, c, d):  # noqa: ANN001, ANN202
    out = np.empty((a.shape[0], 3))
    for i in range(a.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = range_home(a[i], b[i], c[i], d[i])
    return out


@numba.njit
def _acos_many(x):  # noqa: ANN001, ANN202
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = acos_deg(x[i])
    return out


def test_distance_and_bearing_hand_cases() -> None:
    # 1 deg of latitude north; 1 deg of longitude east on the equator; the same point.
    lat1 = np.array([33.0, 0.0, 0.0, 40.0, 33.0])
    lon1 = np.array([-111.0, 10.0, 10.0, -100.0, -111.0])
    lat2 = np.array([34.0, 0.0, 0.0, 40.0, 33.0])
    lon2 = np.array([-111.0, 11.0, 9.0, -100.0 + 75 / (KM_PER_DEG_LAT * np.cos(np.radians(40))), -111.0])
    out = _range_home_many(lat1, lon1, lat2, lon2)
    d, east, north = out.T
    assert d[0] == pytest.approx(KM_PER_DEG_LAT, rel=1e-12) and (east[0], north[0]) == pytest.approx((0, 1), abs=1e-12)
    assert d[1] == pytest.approx(KM_PER_DEG_LAT, rel=1e-12) and (east[1], north[1]) == pytest.approx((1, 0), abs=1e-12)
    assert (east[2], north[2]) == pytest.approx((-1, 0), abs=1e-12)
    assert d[3] == pytest.approx(75.0, abs=0.01)  # 75 km along a parallel ~ the great circle
    assert (d[4], east[4], north[4]) == (0.0, 0.0, 0.0)
    rng = np.random.default_rng(0)
    a = np.stack([rng.uniform(30, 45, 500), rng.uniform(-125, -100, 500), rng.uniform(30, 45, 500),
                  rng.uniform(-125, -100, 500)])
    out = _range_home_many(*a)
    np.testing.assert_allclose(out[:, 0], geo.haversine_km(*a), rtol=1e-9)
    bearing = np.degrees(np.arctan2(out[:, 1], out[:, 2])) % 360
    ref = geo.bearing_deg(*a)
    np.testing.assert_allclose(np.abs((bearing - ref + 180) % 360 - 180), 0, atol=1e-7)


def test_fast_arccos_accuracy() -> None:
    x = np.linspace(-1, 1, 20001)
    np.testing.assert_allclose(_acos_many(x), np.degrees(np.arccos(x)), atol=2e-6)
    assert angle_to_deg.py_func(0.0, 0.0, 1.0, 0.0) == 90.0
    assert angle_to_deg.py_func(0.0, -5.0, 0.0, -1.0) == pytest.approx(0.0, abs=1e-5)
    assert angle_to_deg.py_func(0.0, 5.0, 0.0, -1.0) == pytest.approx(180.0, abs=1e-5)


def test_rewards_at_25_50_75_km() -> None:
    d = np.array([0.0, 25.0, 25.01, 50.0, 75.0])
    cliff75 = 0.4 * 2 ** (-25 / 100)
    np.testing.assert_allclose(reward(d, "piecewise"), [2, 2, 1, 1, cliff75])
    np.testing.assert_allclose(reward(d, "google"), [1, 1, 1, 0.4, cliff75])
    np.testing.assert_allclose(reward(d, "euclidean"), [2, 1.5, 2 - 25.01 / 50, 0.4, cliff75])
    assert reward(150.0, "piecewise", c_cliff=0.5, tau_km=50.0) == pytest.approx(0.5 * 2 ** -2)
    with pytest.raises(ValueError, match="unknown reward"):
        reward(1.0, "manhattan")


def test_core_reward_and_within_flags() -> None:
    winds = cubes.uniform(0.0, 0.0)
    cfg = SimConfig(steps=10)
    sim = BatchSimulator(*winds, cfg, 4, np.random.default_rng(0))
    off = np.array([10.0, 40.0, 60.0, 80.0])  # km north of the targets
    # Start 'on target' at a shifted target so the balloon sits `off` km from the real one.
    sim.reset(episodes=Episodes(np.full(4, 33.0), np.full(4, -111.0), np.zeros(4), np.full(4, 20000.0)))
    sim.X[dyn.TLAT] = 33.0 - off / KM_PER_DEG_LAT
    _, r, _, info = sim.step(np.ones(4, dtype=np.int64))
    np.testing.assert_allclose(info["distance_km"], off, rtol=1e-9)
    np.testing.assert_allclose(r, reward(off))
    np.testing.assert_array_equal(info["within_25"], [True, False, False, False])
    np.testing.assert_array_equal(info["within_50"], [True, True, False, False])
    np.testing.assert_array_equal(info["within_75"], [True, True, True, False])
    np.testing.assert_array_equal(info["twr50"], [1, 1, 0, 0])
    np.testing.assert_allclose(info["total_reward"], r)


def _known_column(observe: str) -> np.ndarray:
    """A balloon 30 km north of its target; synthetic wind blowing south (home), forecast east."""
    syn, _ = cubes.uniform(0.0, -10.0)
    _, fc = cubes.uniform(12.0, 0.0)
    cfg = SimConfig(steps=10, observation="paper").with_("observe", observe)
    sim = BatchSimulator(syn, fc, cfg, 1, np.random.default_rng(0))
    lat = 33.0 + 30.0 / KM_PER_DEG_LAT
    sim.reset(episodes=Episodes([lat], [-111.0], [0.0], [17500.0]))
    sim.X[dyn.TLAT] = 33.0
    sim.set_state(sim.get_state())  # recompute the observation from the edited state
    return sim.observe()[0]


def test_observation_of_a_known_column() -> None:
    obs = _known_column("forecast")
    names = obs_names(7)
    assert len(obs) == len(names) == 24
    assert obs[0] == pytest.approx((17500 - 20000) / 5000)
    assert obs[1] == pytest.approx(30.0 / 75.0, rel=1e-6)
    assert obs[2] == pytest.approx(0.0, abs=1e-5)  # moving straight home
    level_alt = cubes.level_altitude_m(np.array(cubes.LEVELS_HPA))
    np.testing.assert_allclose(obs[3::3], np.clip((level_alt - 20000) / 5000, -4, 4), atol=1e-6)
    np.testing.assert_allclose(obs[4::3], 12.0 / 30.0, atol=1e-6)
    np.testing.assert_allclose(obs[5::3], 0.5, atol=1e-5)  # east wind, home is south: 90 deg
    perfect = _known_column("synthetic")
    np.testing.assert_allclose(perfect[4::3], 10.0 / 30.0, atol=1e-6)
    np.testing.assert_allclose(perfect[5::3], 0.0, atol=1e-5)  # the synthetic wind blows home
    np.testing.assert_allclose(perfect[:4], obs[:4])


def test_observation_stays_in_bounds_and_matches_reference() -> None:
    winds = cubes.random(n_times=12, sd_ms=40.0)
    cfg = SimConfig(steps=50, observation="paper")  # the layout the scalar reference computes
    sim = BatchSimulator(*winds, cfg, 64, np.random.default_rng(1))
    obs = sim.reset()
    rng = np.random.default_rng(2)
    for _ in range(cfg.steps):
        obs, *_ = sim.step(rng.integers(0, 3, 64))
        assert np.all(obs >= sim.obs_low) and np.all(obs <= sim.obs_high)
    ref = ScalarReference(*winds, cfg, np.random.default_rng(0))
    ep = sim.episodes()
    ref.reset(ep.target_lat[5], ep.target_lon[5], ep.t0_s[5], ep.alt0_m[5])
    ref.lat, ref.lon, ref.alt, ref.t = sim.lat[5], sim.lon[5], sim.alt[5], sim.t[5]
    ref.u, ref.v = sim.wind_u[5], sim.wind_v[5]
    np.testing.assert_allclose(ref.observe(), obs[5], atol=2e-6)


def test_history_observation_layout_and_both_env_checkers() -> None:
    import warnings

    import gymnasium
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    from hab.core.config import load_config
    from hab.sim.observation import history_names, observation_names

    cfg = load_config()
    k, interval = 3, 2
    sim_cfg = cfg.sim.with_({"steps": 40, "observation": "history", "history_steps": k,
                             "control_interval_steps": interval})
    winds = cubes.uniform(6.0, 8.0)
    sim = BatchSimulator(*winds, sim_cfg, 2, np.random.default_rng(0))
    base = len(obs_names(sim.n_levels))
    assert sim.obs_dim == base + 6 * k
    assert sim.obs_names[base:] == history_names(k)
    assert sim.obs_names == observation_names(sim.n_levels, "history", k)
    assert sim.obs_names[base:base + 6] == ("decision1_descend", "decision1_stay", "decision1_ascend",
                                            "decision1_toward_home", "decision1_across_home", "decision1_altitude")
    ep = Episodes(np.array([33.0, 33.0]), np.array([-111.0, -111.0]), np.zeros(2), np.full(2, 20000.0))
    obs = sim.reset(episodes=ep)
    assert np.all(obs[:, base:] == 0)  # no decision yet
    alts = []
    for a in ([2, 0], [2, 0], [1, 0], [1, 0]):  # two decisions of `interval` steps each
        obs, *_ = sim.step(np.array(a))
        alts.append(sim.alt.copy())
    hist = obs[:, base:].reshape(2, k, 6)
    np.testing.assert_array_equal(hist[0, :, :3], [[0, 1, 0], [0, 0, 1], [0, 0, 0]])  # stay, then ascend (newest first)
    np.testing.assert_array_equal(hist[1, :, :3], [[1, 0, 0], [1, 0, 0], [0, 0, 0]])
    # the altitude at the end of each decision (scaled as `altitude`), zero for the one not yet made
    mid, half = 0.5 * (sim_cfg.altitude_min_m + sim_cfg.altitude_max_m), 0.5 * (sim_cfg.altitude_max_m - sim_cfg.altitude_min_m)
    np.testing.assert_allclose(hist[:, 0, 5], (alts[3] - mid) / half, atol=1e-6)
    np.testing.assert_allclose(hist[:, 1, 5], (alts[1] - mid) / half, atol=1e-6)
    assert np.all(hist[:, 2, 3:] == 0)
    assert alts[1][0] > 20000.0 and alts[1][1] < 20000.0
    # ground velocity: the uniform wind (6, 8) m/s = 10 m/s, blowing away from home once drifted
    toward, across = hist[:, :2, 3] * 30.0, hist[:, :2, 4] * 30.0
    np.testing.assert_allclose(np.hypot(toward, across), 10.0, rtol=1e-3)
    assert np.all(toward < -9.9)
    # a branch restores the history too: the same step from a restored state gives the same observation
    state = sim.get_state()
    first, *_ = sim.step(np.array([0, 2]))
    sim.set_state(state)
    again, *_ = sim.step(np.array([0, 2]))
    np.testing.assert_array_equal(first, again)
    sim.set_state(state)
    # the paper's entries are unchanged by the extension
    paper = BatchSimulator(*winds, sim_cfg.with_("observation", "paper"), 2, np.random.default_rng(0))
    paper.reset(episodes=ep)
    for a in ([2, 0], [2, 0], [1, 0], [1, 0]):
        po, *_ = paper.step(np.array(a))
    np.testing.assert_array_equal(po, obs[:, :base])
    # a fresh reset clears the history
    assert np.all(sim.reset(idx=[0], episodes=ep.take([0]))[0, base:] == 0)
    full = cfg.with_("sim", sim_cfg)
    env = gymnasium.make("hab/StationKeeping-v0", month="2023-07", config=full, winds=winds)
    assert env.observation_space.shape == (base + 6 * k,)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check(env.unwrapped)
        sb3_check(env.unwrapped, warn=True)


def _history_numpy(sim: BatchSimulator, past: np.ndarray, interval: int) -> np.ndarray:
    """The history entries (N, 6 k) composed in numpy from a memory kept apart from the simulator's:
    the composition the kernels replaced, kept as the reference they must equal bit for bit."""
    X = sim.X
    p1, p2 = np.radians(X[dyn.LAT]), np.radians(X[dyn.TLAT])
    dl = np.radians(X[dyn.TLON] - X[dyn.LON])
    east = np.sin(dl) * np.cos(p2)
    north = np.cos(p1) * np.sin(p2) - np.sin(p1) * np.cos(p2) * np.cos(dl)
    cols = past[:, :, ::interval]
    acts, u, v, alt = cols[0].astype(np.int8), cols[1], cols[2], cols[3]
    n, k = acts.shape
    out = np.zeros((n, k, 6), dtype=np.float32)
    made = acts >= 0
    rows, ks = np.nonzero(made)
    out[rows, ks, acts[rows, ks]] = 1.0
    norm = np.hypot(east, north)
    safe = np.where(norm > 0, norm, 1.0)
    ex = np.where(norm > 0, east / safe, 0.0)[:, None]
    ey = np.where(norm > 0, north / safe, 0.0)[:, None]
    mid, half = sim.par[dyn.P_ALT_MID], sim.par[dyn.P_ALT_HALF]
    out[..., 3] = np.where(made, np.clip((u * ex + v * ey) / 30.0, -4.0, 4.0), 0.0)
    out[..., 4] = np.where(made, np.clip((-u * ey + v * ex) / 30.0, -4.0, 4.0), 0.0)
    out[..., 5] = np.where(made, np.clip((alt - mid) / half, -1.0, 1.0), 0.0)
    return out.reshape(n, k * 6)


@pytest.mark.parametrize("hold", [1, 4])
def test_kernel_history_equals_the_numpy_composition_at_every_decision(hold: int) -> None:
    """The kernels compose the history observation; at every decision point it equals, bit for bit,
    the numpy composition from a memory the test keeps itself, step by step and with the action
    held for a decision (`step(hold=)`), across episode ends and resets."""
    k, interval, n = 4, 4, 6
    sim_cfg = SimConfig().with_({"steps": 30, "observation": "history", "history_steps": k,
                                 "control_interval_steps": interval})
    winds = cubes.random(n_times=12)
    sim = BatchSimulator(*winds, sim_cfg, n, np.random.default_rng(3))
    base = len(obs_names(sim.n_levels))
    span = (k - 1) * interval + 1
    past = np.zeros((4, n, span))
    past[0] = -1.0
    obs = sim.reset()
    np.testing.assert_array_equal(obs[:, base:], _history_numpy(sim, past, interval))
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(60 // hold):
        a = rng.integers(0, 3, n)
        steps_before = sim.steps.copy()
        obs, _, done, _ = sim.step(a, hold=hold)
        for _ in range(int((sim.steps - steps_before)[0])):  # every simulator step the hold took
            past[:, :, 1:] = past[:, :, :-1]
            past[0, :, 0] = a
        # the ground velocity and altitude of the steps inside a hold are the simulator's own state
        # only after the last one; compare the newest column and the decision ends we can know
        past[1, :, 0], past[2, :, 0], past[3, :, 0] = sim.wind_u, sim.wind_v, sim.alt
        if hold == 1:
            np.testing.assert_array_equal(obs[:, base:], _history_numpy(sim, past, interval))
            checked += 1
        else:
            np.testing.assert_array_equal(obs[:, base:], _history_numpy(sim, sim._past, interval))
            np.testing.assert_array_equal(sim._past[0], past[0])
            np.testing.assert_array_equal(sim._past[1:, :, 0], past[1:, :, 0])
            checked += 1
        if done.any():
            obs = sim.reset(done)
            past[:, done] = 0.0
            past[0, done] = -1.0
            np.testing.assert_array_equal(obs[:, base:], _history_numpy(sim, past if hold == 1 else sim._past, interval))
    assert checked >= 15


# ---- the observation's writers, called directly on hand-made rows ------------------------------


def test_names_and_bounds_of_the_paper_and_history_layouts() -> None:
    from hab.sim.observation import history_bounds, history_names, obs_bounds, observation_layout

    assert obs_names(2) == ("altitude", "distance", "bearing", "level0_altitude", "level0_speed",
                            "level0_bearing", "level1_altitude", "level1_speed", "level1_bearing")
    low, high = obs_bounds(2)
    assert low.dtype == high.dtype == np.float32
    assert low.tolist() == [-1, 0, 0, -4, 0, 0, -4, 0, 0]
    assert high.tolist() == [1, 4, 1, 4, 4, 1, 4, 4, 1]
    assert history_names(2) == tuple(f"decision{j}_{e}" for j in (1, 2) for e in (
        "descend", "stay", "ascend", "toward_home", "across_home", "altitude"))
    h_low, h_high = history_bounds(2)
    assert h_low.dtype == h_high.dtype == np.float32
    assert h_low.tolist() == [0, 0, 0, -4, -4, -1] * 2 and h_high.tolist() == [1, 1, 1, 4, 4, 1] * 2
    names, lo, hi = observation_layout(2, "paper", 3)
    assert names == obs_names(2) and lo.tolist() == low.tolist() and hi.tolist() == high.tolist()
    names, lo, hi = observation_layout(2, "history", 2)
    assert names == obs_names(2) + history_names(2)
    assert lo.tolist() == low.tolist() + h_low.tolist() and hi.tolist() == high.tolist() + h_high.tolist()


def test_write_obs_of_hand_made_rows() -> None:
    from hab.sim.observation import write_obs

    # two levels; altitudes scaled by mid 20 km and half 5 km, distances by half an arena of 75 km
    col = np.zeros((3, 2, 2))
    col[:, 1, 0] = (3.0, 4.0, 30000.0)  # 5 m/s toward 36.87 deg east of north; 2 half-ranges up
    col[:, 1, 1] = (-150.0, 0.0, -10000.0)  # 150 m/s due west (clipped to 4); 6 half-ranges down (-4)
    obs = np.full((2, 9), 9.0)
    # balloon 1 at 27 km (clipped to 1), 30 km from home, home due east, moving due north
    write_obs(obs, 1, 27000.0, 30.0, 1.0, 0.0, 0.0, 2.0, col, 20000.0, 5000.0, 75.0)
    assert obs[0].tolist() == [9.0] * 9  # only row i is written
    want = [1.0, 0.4, 0.5, 2.0, 5.0 / 30.0, math.degrees(math.atan2(4.0, 3.0)) / 180.0, -4.0, 4.0, 1.0]
    np.testing.assert_allclose(obs[1], want, atol=1e-7)
    # below the range (clipped to -1), 400 km away (4 half-arenas, the clip), moving straight home
    write_obs(obs, 1, 10000.0, 400.0, 0.6, 0.8, 3.0, 4.0, col, 20000.0, 5000.0, 75.0)
    np.testing.assert_allclose(obs[1, :3], [-1.0, 4.0, 0.0], atol=1e-7)
    write_obs(obs, 1, 18500.0, 37.5, 0.6, 0.8, -3.0, -4.0, col, 20000.0, 5000.0, 75.0)  # straight away
    np.testing.assert_allclose(obs[1, :3], [-0.3, 0.5, 1.0], atol=1e-7)
    # level 0's wind (3, 4) against home (0.6, 0.8): straight home; level 1's due west: 180 - 53.13 deg
    np.testing.assert_allclose(obs[1, [5, 8]], [0.0, (180.0 - math.degrees(math.atan2(4.0, 3.0))) / 180.0],
                               atol=1e-7)


def test_write_history_of_hand_made_memories() -> None:
    from hab.sim.observation import write_history

    # memory (4, N=2, span 5), newest first; decisions of interval 2 end at columns 0, 2, 4
    past = np.full((4, 2, 5), -1.0)
    past[:, 1, 0] = (0, 3.0, 6.0, 19000.0)  # descend, ground velocity (3, 6) m/s, 1 half-range up
    past[:, 1, 2] = (2, -200.0, 150.0, 30000.0)  # ascend; beyond every clip
    past[:, 1, 1] = (1, 99.0, 99.0, 99.0)  # inside a decision: never read
    obs = np.full((2, 20), 7.0)
    # balloon 1 on the equator at lon 0, home due north (lat 1): toward = v, across = -u (left of north is west)
    write_history(obs, 1, past, 3, 2, 0.0, 0.0, 1.0, 0.0, 17000.0, 2000.0, 2)
    assert obs[0].tolist() == [7.0] * 20 and obs[1, :2].tolist() == [7.0, 7.0]
    np.testing.assert_allclose(obs[1, 2:8], [1, 0, 0, 6.0 / 30.0, -3.0 / 30.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(obs[1, 8:14], [0, 0, 1, 4.0, 4.0, 1.0], atol=1e-12)  # clipped (toward 150, across 200)
    np.testing.assert_array_equal(obs[1, 14:20], 0.0)  # column 4: no decision yet
    # home due east: toward = u, across = v
    write_history(obs, 1, past, 1, 2, 0.0, 0.0, 0.0, 1.0, 17000.0, 2000.0, 2)
    np.testing.assert_allclose(obs[1, 2:8], [1, 0, 0, 3.0 / 30.0, 6.0 / 30.0, 1.0], atol=1e-12)
    # home due south-west, and clips below
    past[:, 1, 0] = (1, 200.0, 200.0, 1000.0)
    write_history(obs, 1, past, 1, 2, 0.0, 0.0, -1.0, -1.0, 17000.0, 2000.0, 2)
    lat_home = _xyz_bearing(0.0, 0.0, -1.0, -1.0)
    toward = (200.0 * lat_home[0] + 200.0 * lat_home[1]) / 30.0
    across = (-200.0 * lat_home[1] + 200.0 * lat_home[0]) / 30.0
    np.testing.assert_allclose(obs[1, 2:8], [0, 1, 0, max(toward, -4.0), across, -1.0], atol=1e-12)
    assert toward < -4.0
    # on the target: no direction home, so no component toward it or across
    past[:, 1, 0] = (2, 3.0, 6.0, 17000.0)
    write_history(obs, 1, past, 1, 2, 33.0, -111.0, 33.0, -111.0, 17000.0, 2000.0, 2)
    np.testing.assert_allclose(obs[1, 2:8], [0, 0, 1, 0.0, 0.0, 0.0], atol=1e-12)


def _xyz_bearing(lat1: float, lon1: float, lat2: float, lon2: float) -> tuple[float, float]:
    """The unit (east, north) of the initial great-circle bearing, from 3-D unit vectors."""
    def xyz(lat: float, lon: float) -> np.ndarray:
        p, q = math.radians(lat), math.radians(lon)
        return np.array([math.cos(p) * math.cos(q), math.cos(p) * math.sin(q), math.sin(p)])
    a, b = xyz(lat1, lon1), xyz(lat2, lon2)
    p, q = math.radians(lat1), math.radians(lon1)
    t = b - (a @ b) * a
    e = float(t @ np.array([-math.sin(q), math.cos(q), 0.0]))
    n = float(t @ np.array([-math.sin(p) * math.cos(q), -math.sin(p) * math.sin(q), math.cos(p)]))
    return e / math.hypot(e, n), n / math.hypot(e, n)


def test_remember_shifts_one_balloons_memory_back_a_step() -> None:
    from hab.sim.observation import remember

    past = np.arange(4 * 2 * 3, dtype=float).reshape(4, 2, 3)
    before = past.copy()
    remember(past, 1, 2.0, 5.0, -6.0, 18000.0)
    np.testing.assert_array_equal(past[:, 0], before[:, 0])  # the other balloon untouched
    np.testing.assert_array_equal(past[:, 1, 0], [2.0, 5.0, -6.0, 18000.0])
    np.testing.assert_array_equal(past[:, 1, 1:], before[:, 1, :2])
    one = np.zeros((4, 1, 1))
    remember(one, 0, 1.0, 2.0, 3.0, 4.0)
    np.testing.assert_array_equal(one[:, 0, 0], [1.0, 2.0, 3.0, 4.0])
    none = np.zeros((4, 1, 0))
    remember(none, 0, 1.0, 2.0, 3.0, 4.0)  # no memory (the paper's observation): nothing to do
    assert none.shape == (4, 1, 0)
