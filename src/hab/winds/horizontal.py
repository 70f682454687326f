"""Horizontal nearest-neighbour interpolation of station values onto the regular grid.

Distances are great-circle distances: points are mapped to 3-D unit vectors, where the chord
length is a monotonic function of the great-circle angle, so a k-d tree on the unit vectors gives
exactly the nearest station on the sphere.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from hab.core.config import Region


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


def station_order(
    station_lat: ArrayLike, station_lon: ArrayLike, grid_lat: NDArray[np.float64], grid_lon: NDArray[np.float64]
) -> NDArray[np.intp]:
    """For every grid point (row-major lat, lon), all station indices sorted by great-circle distance.

    Shape (n_lat * n_lon, n_stations). Stations are fixed for a month, so this is computed once.
    """
    stations = unit_vectors(station_lat, station_lon).reshape(-1, 3)
    grid = unit_vectors(*np.meshgrid(grid_lat, grid_lon, indexing="ij")).reshape(-1, 3)
    n = stations.shape[0]
    if n == 0:
        raise ValueError("no stations")
    _, order = cKDTree(stations).query(grid, k=n)
    return np.asarray(order, dtype=np.intp).reshape(grid.shape[0], n)


def nearest_from_order(
    values: NDArray[np.floating], order: NDArray[np.intp], grid_shape: tuple[int, int]
) -> NDArray[np.float64]:
    """Nearest-station fields given `station_order`; see `nearest_fields` for `values`."""
    vals = np.asarray(values, dtype=np.float64)
    n_st, n_lev = vals.shape[:2]
    trailing = vals.shape[2:]
    if order.shape[1] != n_st:
        raise ValueError(f"station order is for {order.shape[1]} stations, values for {n_st}")
    flat = vals.reshape(n_st, n_lev, -1)
    have = np.isfinite(flat).all(axis=2)  # (station, level)
    empty = ~have.any(axis=0)
    if empty.any():
        raise ValueError(f"no station has a value at level index(es) {np.flatnonzero(empty).tolist()}")
    # Per distinct set of available stations (levels share a few), the first station in each
    # point's distance order that belongs to the set.
    nearest = np.empty((n_lev, order.shape[0]), dtype=np.intp)  # (level, point) station index
    patterns, inverse = np.unique(have.T, axis=0, return_inverse=True)
    rows = np.arange(order.shape[0])
    for p, mask in enumerate(patterns):
        first = np.argmax(mask[order], axis=1)
        nearest[inverse.ravel() == p] = order[rows, first]
    flat_index = nearest + n_st * np.arange(n_lev)[:, None]  # into a (level, station) raveled array
    n_c = flat.shape[2]
    out = np.empty((n_lev, n_c, order.shape[0]))
    for c in range(n_c):  # 1-D takes are much faster than fancy indexing rows of n_c values
        out[:, c, :] = np.take(np.ascontiguousarray(flat[:, :, c].T).ravel(), flat_index)
    return out.reshape((n_lev, *trailing, *grid_shape))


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
    order = station_order(station_lat, station_lon, grid_lat, grid_lon)
    return nearest_from_order(values, order, (grid_lat.size, grid_lon.size))
