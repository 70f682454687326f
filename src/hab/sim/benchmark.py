"""Speed of the wind lookup and of the simulator (balloon-steps/s), beside plain baselines.

Measured in one process, single-threaded: each rate is the best of `repeats` runs (the least
disturbed by other load on the machine), both per second of wall-clock time (`per_s`) and per
second of this process' CPU time (`per_cpu_s`, which other processes on a shared machine disturb
far less). Used by `hab bench` and `benchmarks/`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np
import pandas as pd
from scipy.interpolate import RegularGridInterpolator

from hab.core.config import Config, SimConfig
from hab.sim import cubes
from hab.sim.core import BatchSimulator
from hab.sim.episodes import Episodes
from hab.sim.loading import cube_paths, load_winds
from hab.sim.reference import ScalarReference
from hab.winds.lookup import ForecastWinds, SyntheticWinds

SIM_SIZES = (1, 64, 1024, 16384)
LOOKUP_SIZES = (1, 1024, 16384)
Winds = tuple[SyntheticWinds, ForecastWinds]


def bench_winds(cfg: Config, month: str | None = None, results_dir: str | Path = "results") -> tuple[Winds, str]:
    """The month's built cubes when they exist, else random cubes of a real month's size (and a label)."""
    if month is not None and all(p.exists() for p in cube_paths(month, results_dir)):
        return load_winds(month, cfg, results_dir), f"cubes of {month}"
    r = cfg.region
    winds = cubes.random(n_times=62, lat=(r.lat_min, r.lat_max), lon=(r.lon_min, r.lon_max))
    return winds, f"random cubes {winds[0].u.shape}"


def _best_rate(fn: Callable[[], int], repeats: int, min_s: float) -> dict[str, float]:
    """Items per wall-clock second and per CPU second of `fn` (which returns how many items it did),
    each the best of `repeats` runs of at least `min_s` wall-clock seconds."""
    fn()  # warm-up (JIT, caches)
    wall = cpu = 0.0
    for _ in range(repeats):
        done, t0, c0 = 0, time.perf_counter(), time.process_time()
        while True:
            done += fn()
            dt = time.perf_counter() - t0
            if dt >= min_s:
                break
        wall = max(wall, done / dt)
        cpu = max(cpu, done / max(time.process_time() - c0, 1e-9))
    return {"per_s": wall, "per_cpu_s": cpu}


def bench_lookup(winds: Winds, sizes: tuple[int, ...] = LOOKUP_SIZES, repeats: int = 3, min_s: float = 0.3) -> pd.DataFrame:
    """Lookups/s of the synthetic wind and the forecast column: numba kernels, plain numpy, scipy."""
    syn, fc = winds
    rng = np.random.default_rng(0)
    rgi_u = RegularGridInterpolator((syn.t_s, syn.alt_m, syn.lat, syn.lon), syn.u)
    rows = []
    for n in sizes:
        t = rng.uniform(syn.t_s[0], syn.t_s[-1], n)
        z = rng.uniform(syn.alt_m[0], syn.alt_m[-1], n)
        y = rng.uniform(syn.lat[0], syn.lat[-1], n)
        x = rng.uniform(syn.lon[0], syn.lon[-1], n)
        pts = np.stack([t, z, y, x], axis=1)
        cases = {
            ("synthetic u,v", "numba"): lambda: (syn.wind(t, z, y, x), n)[1],
            ("synthetic u,v", "numpy"): lambda: (syn.wind_numpy(t, z, y, x), n)[1],
            ("synthetic u", "scipy RGI"): lambda: (rgi_u(pts), n)[1],
            ("forecast column", "numba"): lambda: (fc.column(t, y, x), n)[1],
            ("forecast column", "numpy"): lambda: (fc.column_numpy(t, y, x), n)[1],
        }
        for (what, impl), fn in cases.items():
            rows.append({"benchmark": "lookup", "what": what, "impl": impl, "n": n, **_best_rate(fn, repeats, min_s)})
    return pd.DataFrame(rows)


def _core_rate(winds: Winds, cfg: SimConfig, n: int, repeats: int, min_s: float,
               parallel: bool = False) -> dict[str, float]:
    sim = BatchSimulator(*winds, cfg, n, np.random.default_rng(0), parallel=parallel)
    sim.reset()
    actions = np.random.default_rng(1).integers(0, 3, (64, n))

    def run() -> int:
        for a in actions:
            _, _, done, _ = sim.step(a)
            if done.any():
                sim.reset(done)
        return n * len(actions)

    return _best_rate(run, repeats, min_s)


def _reference_rate(winds: Winds, cfg: SimConfig, repeats: int, min_s: float) -> dict[str, float]:
    ref = ScalarReference(*winds, cfg, np.random.default_rng(0))
    e = Episodes.sample(winds, cfg, 1, np.random.default_rng(0))
    actions = np.random.default_rng(1).integers(0, 3, 200)

    def run() -> int:
        ref.reset(e.target_lat[0], e.target_lon[0], e.t0_s[0], e.alt0_m[0])
        for a in actions:
            ref.step(int(a))
        return len(actions)

    return _best_rate(run, repeats, min_s)


def _vec_env_rate(winds: Winds, cfg: Config, n: int, threads: int, repeats: int, min_s: float) -> dict[str, float]:
    """Balloon-steps/s of the SB3 VecEnv (step_async + step_wait: infos and auto-reset included);
    each decision is `sim.control_interval_steps` simulator steps."""
    from hab.sim.vec_env import make_vec_env

    env = make_vec_env(cfg.months[0] if cfg.months else "2023-07", n, config=cfg, seed=0, winds=winds,
                       threads=threads)
    env.reset()
    actions = np.random.default_rng(1).integers(0, 3, (16, n))
    interval = cfg.sim.control_interval_steps

    def run() -> int:
        for a in actions:
            env.step_async(a)
            env.step_wait()
        return n * len(actions) * interval

    return _best_rate(run, repeats, min_s)


def _gym_rate(winds: Winds, cfg: Config, repeats: int, min_s: float) -> dict[str, float]:
    """Simulator steps/s of the Gymnasium env (each `env.step` is one decision of
    `sim.control_interval_steps` simulator steps)."""
    import gymnasium

    import hab.sim  # noqa: F401  (registers the env)

    env = gymnasium.make("hab/StationKeeping-v0", month=cfg.months[0] if cfg.months else "2023-07",
                         config=cfg, winds=winds)
    env.reset(seed=0)
    actions = [int(a) for a in np.random.default_rng(1).integers(0, 3, 1000)]
    interval = cfg.sim.control_interval_steps

    def run() -> int:
        for a in actions:
            _, _, _, truncated, _ = env.step(a)
            if truncated:
                env.reset()
        return len(actions) * interval

    return _best_rate(run, repeats, min_s)


def bench_sim(winds: Winds, cfg: Config, sizes: tuple[int, ...] = SIM_SIZES, repeats: int = 3,
              min_s: float = 0.5, threads: int = 2,
              observations: tuple[str, ...] = ("paper", "history")) -> pd.DataFrame:
    """Simulator speed for each observation of `observations` (sim.observation): balloon-steps/s
    (`per_s`, simulator steps x balloons, the observation included) of the core for each N, the
    scalar scipy reference, the core on `threads` numba threads at the largest N (skipped for 1),
    the SB3 VecEnv that users train on at the largest N on 1 and `threads` threads
    (`make_vec_env(..., threads=)`, config sim.threads), and the Gymnasium env (N = 1).

    `decisions_per_s` is the learner's rate (env steps of the VecEnv and the Gymnasium env, each
    `sim.control_interval_steps` simulator steps; the core's rows decide every step); `speedup` is
    relative to the reference. The steps are counted as decisions x interval, exact when
    `sim.steps` is a multiple of the interval (the episodes then never end inside a decision).
    """
    interval = cfg.sim.control_interval_steps
    rows = [{"benchmark": "sim", "observation": "paper", "what": "scalar reference (scipy RGI per step)",
             "impl": "python", "n": 1, **_reference_rate(winds, cfg.sim, repeats, min_s), "interval": 1}]
    for obs in observations:
        c = cfg.with_("sim.observation", obs)
        for n in sizes:
            rows.append({"benchmark": "sim", "observation": obs, "what": "BatchSimulator.step + obs", "impl": "numba",
                         "n": n, **_core_rate(winds, c.sim, n, repeats, min_s), "interval": 1})
        if threads > 1:
            numba.set_num_threads(threads)
            rows.append({"benchmark": "sim", "observation": obs, "what": "BatchSimulator.step + obs",
                         "impl": f"numba {threads} threads", "n": sizes[-1],
                         **_core_rate(winds, c.sim, sizes[-1], repeats, min_s, parallel=True), "interval": 1})
        for th in sorted({1, threads}):
            rows.append({"benchmark": "sim", "observation": obs, "what": "HabVecEnv step_async + step_wait",
                         "impl": f"numba {th} thread" + ("s" if th > 1 else ""), "n": sizes[-1],
                         **_vec_env_rate(winds, c, sizes[-1], th, repeats, min_s), "interval": interval})
        rows.append({"benchmark": "sim", "observation": obs, "what": "gymnasium.make env.step", "impl": "numba",
                     "n": 1, **_gym_rate(winds, c, repeats, min_s), "interval": interval})
    df = pd.DataFrame(rows)
    df["decisions_per_s"] = df["per_s"] / df["interval"]
    df["speedup"] = df["per_s"] / df["per_s"].iloc[0]
    df["speedup_cpu"] = df["per_cpu_s"] / df["per_cpu_s"].iloc[0]
    return df.drop(columns="interval")


def format_table(df: pd.DataFrame) -> str:
    """A plain-text table of benchmark rows."""
    out = df.copy()
    for c in ("per_s", "per_cpu_s", "decisions_per_s"):
        if c in out:
            out[c] = out[c].map(lambda v: "" if pd.isna(v) else f"{v:,.0f}")
    for c in ("speedup", "speedup_cpu"):
        if c in out:
            out[c] = out[c].map(lambda v: "" if pd.isna(v) else f"{v:,.0f}x")
    return out.to_string(index=False)
