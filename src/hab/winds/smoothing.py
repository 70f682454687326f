"""Gaussian smoothing of horizontal wind fields, with the width given in kilometres."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter

from hab.core.geo import KM_PER_DEG_LAT


def sigma_cells(sigma_km: float, grid_deg: float, mean_lat_deg: float) -> tuple[float, float]:
    """Gaussian sigma in grid cells (latitude axis, longitude axis) for `sigma_km` (km).

    A cell is `grid_deg` of latitude (111.2 km per degree) by `grid_deg` of longitude, whose
    length is taken at `mean_lat_deg` (deg N).
    """
    if sigma_km < 0:
        raise ValueError(f"smoothing sigma must be >= 0 km, got {sigma_km}")
    cell_lat_km = grid_deg * KM_PER_DEG_LAT
    cell_lon_km = cell_lat_km * np.cos(np.radians(mean_lat_deg))
    return sigma_km / cell_lat_km, sigma_km / cell_lon_km


def smooth_fields(fields: NDArray[np.floating], sigma: tuple[float, float]) -> NDArray[np.float64]:
    """Gaussian-filter the last two axes (lat, lon) of `fields`, each 2-D field on its own.

    `sigma` in cells (lat, lon), boundaries by `mode="nearest"` (edge values repeated), so a
    constant field stays constant. sigma (0, 0) returns a copy.
    """
    arr = np.asarray(fields, dtype=np.float64)
    if arr.ndim < 2:
        raise ValueError("fields need at least two (lat, lon) axes")
    if not np.all(np.isfinite(arr)):
        raise ValueError("cannot smooth fields that contain NaN or inf")
    if sigma[0] == 0 and sigma[1] == 0:
        return arr.copy()
    full = (0.0,) * (arr.ndim - 2) + (float(sigma[0]), float(sigma[1]))
    return gaussian_filter(arr, sigma=full, mode="nearest")
