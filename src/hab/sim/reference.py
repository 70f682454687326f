"""A plain scalar simulator: one balloon, scipy interpolation every step, as such envs are usually written.

It implements the model of `BatchSimulator` (docs/simulator.md, the paper's Eqs. 2-4 and Table 2)
written apart from it: no kernel, helper or constant of `hab.sim` or `hab.core.geo` is used, only
numpy, scipy's interpolator and the numbers of the model's specification, spelled out here (the
Earth radius, the observation's scales and clips, the rewards). Angles come from atan2
differences instead of the kernels' arccos, distances from the haversine formula on scalars. So it
serves both as the speed baseline of the benchmark and as a test oracle for the fused kernels: a
wrong constant or formula in either shows as a difference.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import RegularGridInterpolator

from hab.core.config import SimConfig
from hab.winds.lookup import ForecastWinds, SyntheticWinds

# The model's numbers (docs/simulator.md), written here on purpose rather than imported.
EARTH_RADIUS_M = 6371008.8  # mean Earth radius (IUGG), m
WIND_SCALE_MS = 30.0  # a level's wind speed is observed as speed / 30 m/s ...
SPEED_CAP = 4.0  # ... capped at 4
DISTANCE_CAP = 4.0  # distance / half the arena, capped at 4
LEVEL_ALTITUDE_CAP = 4.0  # a level's scaled altitude lies in [-4, 4]; the balloon's in [-1, 1]


def _angle(a_deg: NDArray | float, b_deg: NDArray | float) -> NDArray:
    """|a - b| folded into [0, 180] (deg)."""
    d = np.abs((np.asarray(a_deg) - np.asarray(b_deg) + 180.0) % 360.0 - 180.0)
    return d


def _great_circle_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Haversine distance (m) between two points (deg)."""
    p1, p2 = math.radians(lat1), math.radians(lat2)
    h = math.sin((p2 - p1) / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(math.radians(lon2 - lon1) / 2) ** 2
    return 2.0 * EARTH_RADIUS_M * math.asin(min(1.0, math.sqrt(h)))


def _initial_bearing_deg(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Initial great-circle bearing (deg clockwise from north) from point 1 toward point 2."""
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dl = math.radians(lon2 - lon1)
    y = math.sin(dl) * math.cos(p2)
    x = math.cos(p1) * math.sin(p2) - math.sin(p1) * math.cos(p2) * math.cos(dl)
    return math.degrees(math.atan2(y, x)) % 360.0


def _step_reward(d_km: float, cfg: SimConfig) -> float:
    """The paper's rewards (Eqs. 2-4) at distance `d_km` (km), with the cliff in `cfg.cliff_base`."""
    rho = cfg.radius_km
    if cfg.reward == "piecewise" and d_km <= cfg.inner_radius_km:
        return 2.0
    if cfg.reward == "piecewise" and d_km <= rho:
        return 1.0
    if cfg.reward == "google" and d_km < rho:
        return 1.0
    if cfg.reward == "euclidean" and d_km < rho:
        return 2.0 - d_km / rho
    return cfg.c_cliff * cfg.cliff_base ** (-(d_km - rho) / cfg.tau_km)


class ScalarReference:
    """One balloon; `reset(target_lat, target_lon, t0_s, alt0_m)` then `step(action)`."""

    def __init__(self, synthetic: SyntheticWinds, forecast: ForecastWinds, cfg: SimConfig,
                 rng: np.random.Generator, deterministic: bool = False) -> None:
        self.cfg = cfg
        self.rng = rng
        self.deterministic = deterministic
        s, f = synthetic, forecast
        self._lo = np.array([s.t_s[0], s.alt_m[0], s.lat[0], s.lon[0]])
        self._hi = np.array([s.t_s[-1], s.alt_m[-1], s.lat[-1], s.lon[-1]])
        grid = (s.t_s, s.alt_m, s.lat, s.lon)
        self._u = RegularGridInterpolator(grid, s.u.astype(np.float64))
        self._v = RegularGridInterpolator(grid, s.v.astype(np.float64))
        col = np.stack([f.u, f.v, f.altitude], axis=-1).transpose(0, 2, 3, 1, 4).astype(np.float64)
        self._col = RegularGridInterpolator((f.t_s, f.lat, f.lon), col)
        self._flo = np.array([f.t_s[0], f.lat[0], f.lon[0]])
        self._fhi = np.array([f.t_s[-1], f.lat[-1], f.lon[-1]])
        self._syn = synthetic
        self._means = {0: -cfg.descend_ms.mean, 1: cfg.stay_ms.mean, 2: cfg.ascend_ms.mean}
        self._sds = {0: cfg.descend_ms.sd, 1: cfg.stay_ms.sd, 2: cfg.ascend_ms.sd}

    def _wind(self, t: float, z: float, lat: float, lon: float) -> tuple[float, float]:
        p = np.clip([t, z, lat, lon], self._lo, self._hi)
        return float(self._u(p)[0]), float(self._v(p)[0])

    def reset(self, target_lat: float, target_lon: float, t0_s: float, alt0_m: float) -> NDArray[np.float32]:
        """Start on the target; the first observation."""
        self.target = (target_lat, target_lon)
        self.lat, self.lon, self.t, self.alt = target_lat, target_lon, t0_s, alt0_m
        self.steps = 0
        self.total = 0.0
        self.u, self.v = self._wind(self.t, self.alt, self.lat, self.lon)
        return self.observe()

    def observe(self) -> NDArray[np.float32]:
        """The observation vector (the layout of `hab.sim.observation`)."""
        cfg = self.cfg
        mid = 0.5 * (cfg.altitude_min_m + cfg.altitude_max_m)
        half = 0.5 * (cfg.altitude_max_m - cfg.altitude_min_m)
        d = _great_circle_m(self.lat, self.lon, *self.target) / 1000.0
        home = _initial_bearing_deg(self.lat, self.lon, *self.target)
        p = np.clip([self.t, self.lat, self.lon], self._flo, self._fhi)
        col = self._col(p)[0]  # (L, 3)
        cu, cv, ca = col[:, 0], col[:, 1], col[:, 2]
        if cfg.observe == "synthetic":
            pts = np.clip(np.stack([np.full(ca.size, self.t), ca, np.full(ca.size, self.lat),
                                    np.full(ca.size, self.lon)], axis=1), self._lo, self._hi)
            cu, cv = self._u(pts), self._v(pts)

        def rel(u: NDArray | float, v: NDArray | float) -> NDArray:
            u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
            r = _angle(np.degrees(np.arctan2(u, v)), home)
            return np.where((np.hypot(u, v) == 0) | (d <= 0), 90.0, r)

        head = [np.clip((self.alt - mid) / half, -1, 1), min(d / (cfg.arena_km / 2), DISTANCE_CAP),
                float(rel(self.u, self.v)) / 180.0]
        lev = np.stack([np.clip((ca - mid) / half, -LEVEL_ALTITUDE_CAP, LEVEL_ALTITUDE_CAP),
                        np.minimum(np.hypot(cu, cv) / WIND_SCALE_MS, SPEED_CAP), rel(cu, cv) / 180.0], axis=1)
        self.distance_km = d
        return np.concatenate([head, lev.reshape(-1)]).astype(np.float32)

    def step(self, action: int) -> tuple[NDArray[np.float32], float, bool, dict[str, float]]:
        """One step of `dt_s`: (obs, reward, done, info with distance_km)."""
        cfg = self.cfg
        w = self._means[action] + (0.0 if self.deterministic else self._sds[action] * self.rng.standard_normal())
        dt = cfg.dt_s
        self.alt = min(max(self.alt + w * dt, cfg.altitude_min_m), cfg.altitude_max_m)
        r_m = EARTH_RADIUS_M
        dlat = math.degrees(self.v * dt / r_m)
        dlon = math.degrees(self.u * dt / (r_m * math.cos(math.radians(self.lat + 0.5 * dlat))))
        self.lat, self.lon = self.lat + dlat, self.lon + dlon
        self.t += dt
        self.u, self.v = self._wind(self.t, self.alt, self.lat, self.lon)
        obs = self.observe()
        r = _step_reward(self.distance_km, cfg)
        self.steps += 1
        self.total += r
        return obs, r, self.steps >= cfg.steps, {"distance_km": self.distance_km}
