"""Episodes: the station to keep, the start time and the initial altitude of each balloon."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from hab.core.config import SimConfig
from hab.core.geo import KM_PER_DEG_LAT
from hab.winds.lookup import ForecastWinds, SyntheticWinds

WindsArg = SyntheticWinds | tuple[SyntheticWinds, ForecastWinds]


@dataclass(frozen=True)
class Extent:
    """The box (s since cube start, deg) that both cubes cover."""

    t_s: tuple[float, float]
    lat: tuple[float, float]
    lon: tuple[float, float]


def extent(winds: WindsArg) -> Extent:
    """The intersection of the time, latitude and longitude ranges of one or two cubes."""
    cubes = winds if isinstance(winds, tuple) else (winds,)

    def inter(name: str) -> tuple[float, float]:
        lo = max(float(getattr(c, name)[0]) for c in cubes)
        hi = min(float(getattr(c, name)[-1]) for c in cubes)
        return lo, hi

    return Extent(inter("t_s"), inter("lat"), inter("lon"))


def lon_margin_deg(lat: ArrayLike, km: float) -> NDArray[np.float64]:
    """Degrees of longitude that span `km` km along the parallel at `lat` (deg)."""
    return km / (KM_PER_DEG_LAT * np.cos(np.radians(np.asarray(lat, dtype=np.float64))))


@dataclass(frozen=True)
class Episodes:
    """N episodes as arrays: target (deg N, deg E), start (s since cube start), initial altitude (m)."""

    target_lat: NDArray[np.float64]
    target_lon: NDArray[np.float64]
    t0_s: NDArray[np.float64]
    alt0_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        arrays = [np.atleast_1d(np.asarray(getattr(self, k), dtype=np.float64)) for k in _FIELDS]
        n = {a.shape for a in arrays}
        if len(n) != 1 or arrays[0].ndim != 1:
            raise ValueError(f"Episodes: fields must be 1-D arrays of one length, got shapes {sorted(n)}")
        for k, a in zip(_FIELDS, arrays, strict=True):
            if not np.all(np.isfinite(a)):
                raise ValueError(f"Episodes: field {k!r} has non-finite values")
            object.__setattr__(self, k, a)

    def __len__(self) -> int:
        return int(self.target_lat.shape[0])

    def take(self, idx: ArrayLike) -> Episodes:
        """The episodes at positions `idx` (ints or a boolean mask)."""
        i = np.asarray(idx)
        return Episodes(*(getattr(self, k)[i] for k in _FIELDS))

    @classmethod
    def concat(cls, parts: list[Episodes]) -> Episodes:
        """The episodes of `parts`, in order (ValueError for no part)."""
        if not parts:
            raise ValueError("Episodes.concat: nothing to concatenate")
        return cls(*(np.concatenate([getattr(p, k) for p in parts]) for k in _FIELDS))

    def to_frame(self) -> pd.DataFrame:
        """One row per episode, columns named as the fields."""
        return pd.DataFrame({k: getattr(self, k) for k in _FIELDS})

    @classmethod
    def from_frame(cls, df: pd.DataFrame) -> Episodes:
        """Inverse of `to_frame` (a missing column is a clear error)."""
        missing = [k for k in _FIELDS if k not in df.columns]
        if missing:
            raise ValueError(f"Episodes.from_frame: missing column(s) {missing}")
        return cls(*(df[k].to_numpy(dtype=np.float64) for k in _FIELDS))

    @classmethod
    def sample(cls, winds: WindsArg, cfg: SimConfig, n: int, rng: np.random.Generator) -> Episodes:
        """`n` episodes drawn uniformly inside the cubes.

        The target is at least half an arena (`arena_km / 2`) from every edge of the cubes'
        common box (latitude uniform, then longitude uniform within the margin at that
        latitude); the start time is uniform so that `steps * dt_s` fits in the cubes' time;
        the initial altitude is uniform in [altitude_min_m, altitude_max_m].
        """
        ext = extent(winds)
        half = cfg.arena_km / 2.0
        dlat = half / KM_PER_DEG_LAT
        lat_lo, lat_hi = ext.lat[0] + dlat, ext.lat[1] - dlat
        # The narrowest longitude span is at the latitude farthest from the equator.
        worst = max(abs(lat_lo), abs(lat_hi))
        dlon_worst = float(lon_margin_deg(worst, half)) if lat_lo <= lat_hi else np.inf
        duration = cfg.steps * cfg.dt_s
        t_hi = ext.t_s[1] - duration
        name = getattr(winds[0] if isinstance(winds, tuple) else winds, "source", "cube")
        if lat_lo > lat_hi or ext.lon[1] - ext.lon[0] < 2 * dlon_worst:
            raise ValueError(f"{name}: the cubes' box {ext.lat} x {ext.lon} deg is smaller than one "
                             f"arena of {cfg.arena_km} km")
        if t_hi < ext.t_s[0]:
            raise ValueError(f"{name}: the cubes span {ext.t_s[1] - ext.t_s[0]:.0f} s, less than one "
                             f"episode of {duration:.0f} s")
        lat = rng.uniform(lat_lo, lat_hi, n)
        dlon = lon_margin_deg(lat, half)
        lon = rng.uniform(ext.lon[0] + dlon, ext.lon[1] - dlon)
        t0 = rng.uniform(ext.t_s[0], t_hi, n)
        alt0 = rng.uniform(cfg.altitude_min_m, cfg.altitude_max_m, n)
        return cls(lat, lon, t0, alt0)


_FIELDS = ("target_lat", "target_lon", "t0_s", "alt0_m")
