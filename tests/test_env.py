"""The Gymnasium env `hab/StationKeeping-v0`: checkers, seeding, the core's trajectory, rendering."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest

import hab.sim
from hab.core.config import load_config
from hab.sim import BatchSimulator, Episodes, cubes

WINDS = cubes.shear(n_times=12)


@pytest.fixture(scope="module")
def small_cfg(cfg):  # noqa: ANN001, ANN201
    return cfg.with_("sim.steps", 40)


def _make(cfg, **kw):  # noqa: ANN001, ANN003, ANN202
    return gymnasium.make("hab/StationKeeping-v0", month="2023-07", config=cfg, winds=WINDS, **kw)


def test_registered_on_import() -> None:
    assert "hab/StationKeeping-v0" in gymnasium.registry
    assert hab.sim.BatchSimulator is BatchSimulator


def test_import_hab_registers_by_entry_point_and_stays_light() -> None:
    code = ("import sys, hab, gymnasium; spec = gymnasium.spec('hab/StationKeeping-v0'); "
            "print(spec.entry_point, spec.vector_entry_point, spec.max_episode_steps, "
            "[m for m in ('hab.sim', 'numba', 'torch', 'stable_baselines3') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split(maxsplit=3)
    assert out[:2] == ["hab.sim.env:StationKeepingEnv", "hab.sim.gym_vector:make_gym_vector_env"]
    assert int(out[2]) == load_config().sim.steps  # the packaged config's episode length
    assert out[3].strip() == "[]"  # nothing heavy imported


def test_both_env_checkers_pass_with_warnings_as_errors(small_cfg) -> None:  # noqa: ANN001
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = _make(small_cfg, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check(env.unwrapped, skip_render_check=False)
        sb3_check(env.unwrapped, warn=True)
        gym_check(_make(small_cfg).unwrapped)


def test_time_limit_is_the_registered_sim_steps(small_cfg) -> None:  # noqa: ANN001
    env = _make(small_cfg)
    assert env.spec.max_episode_steps == load_config().sim.steps
    short = _make(small_cfg, max_episode_steps=10)
    short.reset(seed=0)
    steps = 0
    truncated = False
    while not truncated:
        *_, truncated, _ = short.step(1)
        steps += 1
    assert steps == 10  # the TimeLimit wins when it is shorter than sim.steps


def test_make_vec_uses_the_batched_vector_env(small_cfg) -> None:  # noqa: ANN001
    from hab.sim.gym_vector import HabGymVectorEnv

    venv = gymnasium.make_vec("hab/StationKeeping-v0", num_envs=5, month="2023-07", config=small_cfg, winds=WINDS)
    assert isinstance(venv.unwrapped, HabGymVectorEnv) and venv.num_envs == 5
    obs, _ = venv.reset(seed=7)
    assert obs.shape == (5, venv.single_observation_space.shape[0]) and venv.observation_space.contains(obs)
    for k in range(small_cfg.sim.steps):
        obs, rew, term, trunc, infos = venv.step(venv.action_space.sample())
        assert not term.any() and infos["distance_km"].shape == (5,)
        assert trunc.all() == (k == small_cfg.sim.steps - 1)
    assert infos["_final_obs"].all() and infos["final_obs"][0].shape == obs[0].shape
    assert np.all((infos["final_info"]["twr50"] >= 0) & (infos["final_info"]["twr50"] <= 1))
    assert np.all(infos["final_info"]["l"] == small_cfg.sim.steps)
    # The same seed flies the same first observations; the single env's checker-level contract holds per row.
    again, _ = venv.reset(seed=7)
    np.testing.assert_array_equal(again, venv.reset(seed=7)[0])
    assert venv.single_observation_space.contains(again[0])


def test_env_and_core_fly_the_same_trajectory(small_cfg) -> None:  # noqa: ANN001
    env = _make(small_cfg)
    obs_env = [env.reset(seed=123)[0]]
    core = BatchSimulator(*WINDS, small_cfg.sim, 1, np.random.default_rng(123))
    obs_core = [core.reset()[0]]
    actions = np.random.default_rng(0).integers(0, 3, small_cfg.sim.steps)
    truncated = False
    for a in actions:
        o, r, terminated, truncated, info = env.step(int(a))
        oc, rc, dc, ic = core.step(np.array([a]))
        obs_env.append(o)
        obs_core.append(oc[0])
        assert r == rc[0] and not terminated and truncated == dc[0]
        assert info["distance_km"] == ic["distance_km"][0]
    np.testing.assert_array_equal(np.array(obs_env), np.array(obs_core))
    assert truncated and 0 <= info["twr50"] <= 1
    # Same seed, same episode; another seed, another one.
    again, _ = env.reset(seed=123)
    np.testing.assert_array_equal(again, obs_env[0])
    other, _ = env.reset(seed=124)
    assert not np.array_equal(other, obs_env[0])


def test_reset_with_a_given_episode(small_cfg) -> None:  # noqa: ANN001
    env = _make(small_cfg)
    ep = Episodes([33.0], [-111.0], [3600.0], [18000.0])
    obs, info = env.reset(seed=0, options={"episode": ep})
    assert info == {"target_lat": 33.0, "target_lon": -111.0, "t0_s": 3600.0, "alt0_m": 18000.0}
    assert obs[1] == 0.0


def test_rgb_array_render(small_cfg) -> None:  # noqa: ANN001
    env = _make(small_cfg, render_mode="rgb_array")
    env.reset(seed=1)
    for _ in range(5):
        env.step(2)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 10  # something was drawn
    assert env.unwrapped.trajectory().shape == (6, 4)
    env.close()


def test_missing_cubes_name_the_path(tmp_path, small_cfg) -> None:  # noqa: ANN001
    with pytest.raises(FileNotFoundError, match="synthetic/2023-07.zarr"):
        gymnasium.make("hab/StationKeeping-v0", month="2023-07", config=small_cfg, results_dir=tmp_path)


def _write_north_wind_cubes(results, month: str, levels_hpa, v_ms: float) -> None:  # noqa: ANN001
    """Synthetic and forecast cubes of `month` under `results/winds/`, written by the pipeline's
    `write_cube` in its layout (docs/formats.md), on a 0.5 deg grid over the config's region: the
    wind blows due north at `v_ms` everywhere."""
    import pandas as pd
    import xarray as xr

    from hab.sim.loading import cube_paths
    from hab.winds.cube import write_cube

    start = pd.Timestamp(f"{month}-01")
    time = pd.date_range(start, periods=13, freq="3h").to_numpy().astype("datetime64[ns]")
    real = pd.date_range(start, periods=13, freq="12h").to_numpy().astype("datetime64[ns]")
    lat, lon = np.arange(29.0, 46.01, 0.5), np.arange(-126.0, -98.99, 0.5)
    alt = np.arange(14000.0, 26001.0, 250.0)
    coords = {"time": time, "real_time": ("time", real), "latitude": ("latitude", lat, {"units": "degrees_north"}),
              "longitude": ("longitude", lon, {"units": "degrees_east"})}
    attrs = {"source": "offline", "stations_used": "{}", "filled_from_previous": "[]", "timewarp_hours": 3.0,
             "config_hash": "test"}
    shape = (time.size, alt.size, lat.size, lon.size)
    dims = ("time", "altitude", "latitude", "longitude")
    syn = xr.Dataset({"u": (dims, np.zeros(shape, np.float32), {"units": "m s-1"}),
                      "v": (dims, np.full(shape, v_ms, np.float32), {"units": "m s-1"})},
                     coords={**coords, "altitude": ("altitude", alt, {"units": "m"})}, attrs=attrs)
    level = np.asarray(sorted(levels_hpa, reverse=True), dtype=float)
    fshape = (time.size, level.size, lat.size, lon.size)
    fdims = ("time", "level", "latitude", "longitude")
    level_alt = np.linspace(15500.0, 24500.0, level.size)
    fc = xr.Dataset({"u": (fdims, np.zeros(fshape, np.float32), {"units": "m s-1"}),
                     "v": (fdims, np.full(fshape, v_ms, np.float32), {"units": "m s-1"}),
                     "altitude": (fdims, np.broadcast_to(level_alt[None, :, None, None], fshape).astype(np.float32),
                                  {"units": "m"})},
                    coords={**coords, "level": ("level", level, {"units": "hPa"})}, attrs=attrs)
    syn_path, fc_path = cube_paths(month, results)
    write_cube(syn, syn_path)
    write_cube(fc, fc_path)


def test_default_make_on_the_built_cubes(tmp_path, monkeypatch) -> None:  # noqa: ANN001
    """`gymnasium.make` with every default (the packaged config, its first month, `results/` of the
    working directory) on cubes written where and as the pipeline writes them: a due-north wind of
    10 m/s carries the balloon from its target 6 km per decision (10 steps of 60 s), and the
    observation, distance and reward say so."""
    cfg = load_config()
    _write_north_wind_cubes(tmp_path / "results", cfg.months[0], cfg.era5.pressure_levels_hpa, 10.0)
    monkeypatch.chdir(tmp_path)
    env = gymnasium.make("hab/StationKeeping-v0")
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert (cfg.sim.dt_s, cfg.sim.control_interval_steps, cfg.sim.reward) == (60.0, 10, "piecewise")
    n_levels = len(cfg.era5.pressure_levels_hpa)
    for k in range(1, 9):
        obs, reward, terminated, truncated, step_info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and not terminated and not truncated
        # along a meridian the great-circle distance is the distance flown, whatever the Earth's radius
        assert step_info["distance_km"] == pytest.approx(6.0 * k, abs=1e-6)
        # the paper's piecewise reward summed over the decision's 10 steps at 0.6 km each:
        # 2 within 25 km, 1 within 50 km
        d = 0.6 * np.arange(10 * (k - 1) + 1, 10 * k + 1)
        assert reward == pytest.approx(float(np.where(d <= 25.0, 2.0, 1.0).sum()))
        assert obs[1] == pytest.approx(6.0 * k / (cfg.sim.arena_km / 2), abs=1e-5)
    assert obs[2] == pytest.approx(1.0, abs=1e-5)  # moving straight away from home
    np.testing.assert_allclose(obs[4:3 + 3 * n_levels:3], 10.0 / 30.0, atol=1e-6)  # every level's speed
    np.testing.assert_allclose(obs[5:3 + 3 * n_levels:3], 1.0, atol=1e-5)  # every level blows away from home
