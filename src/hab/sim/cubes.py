"""Analytic and random wind cubes in memory, for tests, benchmarks and demos without built data.

They follow the layout of the real cubes (docs/formats.md): a synthetic cube on 250 m altitude
bins from 15 000 m, a forecast with the configured pressure levels whose altitude is a standard-
atmosphere height per level, both on one 0.25 deg grid and 3-hourly warped times.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from hab.winds.lookup import ForecastWinds, SyntheticWinds

LEVELS_HPA = (150.0, 125.0, 100.0, 70.0, 50.0, 30.0, 20.0)
START = np.datetime64("2023-07-01T00:00", "ns")


def level_altitude_m(level_hpa: NDArray | float) -> NDArray[np.float64]:
    """Standard-atmosphere geopotential altitude (m) of a pressure level (hPa) in the lower stratosphere."""
    p = np.asarray(level_hpa, dtype=np.float64)
    return 11000.0 - 6341.6 * np.log(p / 226.32)  # isothermal layer 11-20 km, T = 216.65 K


def grid(
    n_times: int = 9,
    n_alt: int = 46,
    lat: tuple[float, float] = (30.0, 36.0),
    lon: tuple[float, float] = (-115.0, -107.0),
    grid_deg: float = 0.25,
    dt_hours: float = 3.0,
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Axes (t s, altitude m, lat deg, lon deg) of a cube."""
    t = np.arange(n_times) * dt_hours * 3600.0
    z = 15000.0 + 250.0 * np.arange(n_alt)
    y = np.arange(lat[0], lat[1] + grid_deg / 2, grid_deg)
    x = np.arange(lon[0], lon[1] + grid_deg / 2, grid_deg)
    return t, z, y, x


WindFn = Callable[[NDArray, NDArray, NDArray, NDArray], tuple[NDArray, NDArray]]


def from_function(fn: WindFn, levels_hpa: tuple[float, ...] = LEVELS_HPA, **grid_kw: float) -> tuple[SyntheticWinds, ForecastWinds]:
    """Cubes whose winds are `fn(t_s, alt_m, lat, lon) -> (u, v)` (m/s) on both grids."""
    t, z, y, x = grid(**grid_kw)
    T, Z, Y, X = np.meshgrid(t, z, y, x, indexing="ij")
    u, v = fn(T, Z, Y, X)
    syn = SyntheticWinds(t, z, y, x, np.broadcast_to(u, T.shape), np.broadcast_to(v, T.shape),
                         start_time=START, source="analytic synthetic")
    lev = np.asarray(levels_hpa, dtype=np.float64)
    alt = level_altitude_m(lev)
    T, A, Y, X = np.meshgrid(t, alt, y, x, indexing="ij")
    fu, fv = fn(T, A, Y, X)
    fc = ForecastWinds(t, lev, y, x, np.broadcast_to(fu, T.shape), np.broadcast_to(fv, T.shape), A,
                       start_time=START, source="analytic forecast")
    return syn, fc


def uniform(u_ms: float, v_ms: float, **grid_kw: float) -> tuple[SyntheticWinds, ForecastWinds]:
    """Cubes with the same wind (u, v) m/s everywhere."""
    return from_function(lambda t, z, y, x: (np.full(t.shape, u_ms), np.full(t.shape, v_ms)), **grid_kw)


def shear(speed_ms: float = 10.0, **grid_kw: float) -> tuple[SyntheticWinds, ForecastWinds]:
    """Cubes whose wind turns with altitude: eastward at 15 km, through north, westward at 25 km."""
    def fn(t: NDArray, z: NDArray, y: NDArray, x: NDArray) -> tuple[NDArray, NDArray]:
        ang = np.pi * np.clip((z - 15000.0) / 10000.0, 0.0, 1.0)
        return speed_ms * np.cos(ang), speed_ms * np.sin(ang)

    return from_function(fn, **grid_kw)


def random(seed: int = 0, sd_ms: float = 10.0, **grid_kw: float) -> tuple[SyntheticWinds, ForecastWinds]:
    """Cubes of independent N(0, sd) winds per grid point (worst case for memory locality)."""
    rng = np.random.default_rng(seed)
    t, z, y, x = grid(**grid_kw)
    shape = (t.size, z.size, y.size, x.size)
    syn = SyntheticWinds(t, z, y, x, rng.normal(0, sd_ms, shape).astype(np.float32),
                         rng.normal(0, sd_ms, shape).astype(np.float32), start_time=START, source="random synthetic")
    lev = np.asarray(LEVELS_HPA)
    fshape = (t.size, lev.size, y.size, x.size)
    alt = np.broadcast_to(level_altitude_m(lev)[None, :, None, None], fshape) + rng.normal(0, 50, fshape)
    fc = ForecastWinds(t, lev, y, x, rng.normal(0, sd_ms, fshape).astype(np.float32),
                       rng.normal(0, sd_ms, fshape).astype(np.float32), alt, start_time=START, source="random forecast")
    return syn, fc
