"""A plain scalar simulator: one balloon, scipy interpolation every step, as such envs are usually written.

It implements the same model as `BatchSimulator` (docs/simulator.md) independently (numpy and
`hab.core.geo` on scalars, angles by atan2 differences instead of the kernels' arccos), so it serves
both as the speed baseline of the benchmark and as a test oracle for the fused kernels.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import RegularGridInterpolator

from hab.core import geo
from hab.core.config import SimConfig
from hab.sim.observation import DISTANCE_CLIP, LEVEL_ALT_CLIP, SPEED_CLIP, SPEED_SCALE_MS
from hab.sim.reward import cliff_tau_km, reward
from hab.winds.lookup import ForecastWinds, SyntheticWinds


def _angle(a_deg: NDArray | float, b_deg: NDArray | float) -> NDArray:
    """|a - b| folded into [0, 180] (deg)."""
    d = np.abs((np.asarray(a_deg) - np.asarray(b_deg) + 180.0) % 360.0 - 180.0)
    return d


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
        d = float(geo.haversine_km(self.lat, self.lon, *self.target))
        home = float(geo.bearing_deg(self.lat, self.lon, *self.target))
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

        head = [np.clip((self.alt - mid) / half, -1, 1), min(d / (cfg.arena_km / 2), DISTANCE_CLIP),
                float(rel(self.u, self.v)) / 180.0]
        lev = np.stack([np.clip((ca - mid) / half, -LEVEL_ALT_CLIP, LEVEL_ALT_CLIP),
                        np.minimum(np.hypot(cu, cv) / SPEED_SCALE_MS, SPEED_CLIP), rel(cu, cv) / 180.0], axis=1)
        self.distance_km = d
        return np.concatenate([head, lev.reshape(-1)]).astype(np.float32)

    def step(self, action: int) -> tuple[NDArray[np.float32], float, bool, dict[str, float]]:
        """One step of `dt_s`: (obs, reward, done, info with distance_km)."""
        cfg = self.cfg
        w = self._means[action] + (0.0 if self.deterministic else self._sds[action] * self.rng.standard_normal())
        dt = cfg.dt_s
        self.alt = min(max(self.alt + w * dt, cfg.altitude_min_m), cfg.altitude_max_m)
        r_m = geo.EARTH_RADIUS_KM * 1000.0
        dlat = math.degrees(self.v * dt / r_m)
        dlon = math.degrees(self.u * dt / (r_m * math.cos(math.radians(self.lat + 0.5 * dlat))))
        self.lat, self.lon = self.lat + dlat, self.lon + dlon
        self.t += dt
        self.u, self.v = self._wind(self.t, self.alt, self.lat, self.lon)
        obs = self.observe()
        r = float(reward(self.distance_km, cfg.reward, cfg.c_cliff, cliff_tau_km(cfg.tau_km, cfg.cliff_base),
                          cfg.inner_radius_km, cfg.radius_km))
        self.steps += 1
        self.total += r
        return obs, r, self.steps >= cfg.steps, {"distance_km": self.distance_km}
