"""Horizontal nearest-neighbour interpolation of station values onto the regular grid.

Distances are great-circle distances: points are mapped to 3-D unit vectors, where the chord
length is a monotonic function of the great-circle angle, so a k-d tree on the unit vectors gives
exactly the nearest station on the sphere.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from hab.config import Region


def grid_axes(region: Region, grid_deg: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Latitudes and longitudes (deg, ascending) of the grid over `region`, bounds included."""

    def axis(lo: float, hi: float, name: str) -> NDArray[np.float64]:
        n = int(round((hi - lo) / grid_deg))
        if not np.isclose(lo + n * grid_deg, hi):
            raise ValueError(f"region {name} span {hi - lo} deg is not a multiple of grid_deg = {grid_deg}")
        return np.round(lo + grid_deg * np.arange(n + 1), 6)

    return axis(region.lat_min, region.lat_max, "latitude"), axis(region.lon_min, region.lon_max, "longitude")


def unit_vectors(lat_deg: ArrayLike, lon_deg: ArrayLike) -> NDArray[np.float64]:
    """3-D unit vectors (..., 3) of points given in degrees."""
    la = np.radians(np.asarray(lat_deg, dtype=np.float64))
    lo = np.radians(np.asarray(lon_deg, dtype=np.float64))
    return np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], axis=-1)


def nearest_fields(
    values: NDArray[np.floating],
    station_lat: ArrayLike,
    station_lon: ArrayLike,
    grid_lat: NDArray[np.float64],
    grid_lon: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Nearest-station fields on the grid, level by level.

    `values` is (n_stations, n_levels, ...) with NaN where a station has no value at a level (the
    trailing axes, e.g. u/v, share the station's availability: a station counts at a level only
    where all its trailing values are finite). Returns (n_levels, ..., n_lat, n_lon). At each
    level, each grid point takes the value of the nearest station (great circle) that has one.
    A level where no station has a value raises ValueError.
    """
    vals = np.asarray(values, dtype=np.float64)
    n_st, n_lev = vals.shape[:2]
    trailing = vals.shape[2:]
    have = np.isfinite(vals).reshape(n_st, n_lev, -1).all(axis=2)  # (station, level)
    empty = ~have.any(axis=0)
    if empty.any():
        raise ValueError(f"no station has a value at level index(es) {np.flatnonzero(empty).tolist()}")
    grid = unit_vectors(*np.meshgrid(grid_lat, grid_lon, indexing="ij")).reshape(-1, 3)
    stations = unit_vectors(station_lat, station_lon)
    nearest = np.empty((n_lev, grid.shape[0]), dtype=np.intp)
    # Levels sharing the same set of available stations share one tree (usually few patterns).
    patterns, inverse = np.unique(have.T, axis=0, return_inverse=True)
    for p, mask in enumerate(patterns):
        ids = np.flatnonzero(mask)
        _, j = cKDTree(stations[ids]).query(grid, k=1)
        nearest[inverse.ravel() == p] = ids[j]
    # out[level, ..., point] = vals[nearest[level, point], level, ...]
    picked = vals[nearest, np.arange(n_lev)[:, None]]  # (level, point, *trailing)
    picked = np.moveaxis(picked, 1, -1)
    return picked.reshape((n_lev, *trailing, grid_lat.size, grid_lon.size))
