"""Vertical binning of one radiosonde ascent onto the fixed altitude levels of the synthetic cube.

The rule (paper, "Synthetic Forecast Modeling"; edge cases in docs/synthetic-winds.md):

1. A bin centred at altitude `c` takes u and v of the measurement **nearest** `c` among those
   within `c +/- bin_m / 2` (boundary included). On an exact tie the lower measurement wins.
2. A bin with no measurement in its window, but with filled bins above and below it, is filled by
   linear interpolation (in altitude) between the nearest filled bins. The filled bins used for this
   include bins outside the configured range (the ascent is binned over its whole height on the same
   250 m lattice), so a gap that straddles the bottom or top of the range is still bridged.
3. Bins below the lowest or above the highest filled bin of the ascent stay NaN: they are filled
   horizontally from other stations later (hab.winds.horizontal).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hab.core.config import WindsConfig


def altitude_levels(winds: WindsConfig) -> NDArray[np.float64]:
    """Bin centres (m) from `altitude_min_m` to `altitude_max_m` inclusive, `bin_m` apart."""
    n = int(round((winds.altitude_max_m - winds.altitude_min_m) / winds.bin_m))
    levels = winds.altitude_min_m + winds.bin_m * np.arange(n + 1, dtype=np.float64)
    if not np.isclose(levels[-1], winds.altitude_max_m):
        raise ValueError(
            f"winds: altitude_max_m - altitude_min_m = {winds.altitude_max_m - winds.altitude_min_m} m "
            f"is not a multiple of bin_m = {winds.bin_m} m"
        )
    return levels


def nearest_in_window(
    heights_m: NDArray[np.float64], centres_m: NDArray[np.float64], half_width_m: float
) -> NDArray[np.intp]:
    """Index of the measurement nearest each centre within +/- `half_width_m` (-1 when none).

    `heights_m` must be strictly increasing. Ties go to the lower measurement.
    """
    n = heights_m.size
    if n == 0:
        return np.full(centres_m.shape, -1, dtype=np.intp)
    right = np.searchsorted(heights_m, centres_m, side="left")  # first height >= centre
    left = right - 1
    right_c = np.minimum(right, n - 1)
    left_c = np.maximum(left, 0)
    d_right = np.where(right < n, heights_m[right_c] - centres_m, np.inf)
    d_left = np.where(left >= 0, centres_m - heights_m[left_c], np.inf)
    pick = np.where(d_left <= d_right, left_c, right_c)
    dist = np.minimum(d_left, d_right)
    return np.where(dist <= half_width_m, pick, -1).astype(np.intp)


def bin_ascent(
    height_m: ArrayLike,
    u_ms: ArrayLike,
    v_ms: ArrayLike,
    levels_m: NDArray[np.float64],
    where: str = "ascent",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """u, v (m/s) of one ascent at the bin centres `levels_m` (m, ascending, evenly spaced).

    Rows whose height, u or v is missing (NaN) are dropped first. Returns two arrays of
    `len(levels_m)`, NaN below the ascent's lowest and above its highest filled bin.
    `where` names the ascent in error messages (e.g. the CSV path).
    """
    h = np.asarray(height_m, dtype=np.float64)
    u = np.asarray(u_ms, dtype=np.float64)
    v = np.asarray(v_ms, dtype=np.float64)
    if not (h.shape == u.shape == v.shape and h.ndim == 1):
        raise ValueError(f"{where}: height, u and v must be 1-D arrays of one length")
    levels = np.asarray(levels_m, dtype=np.float64)
    if levels.size < 2:
        raise ValueError(f"{where}: need at least two altitude levels")
    step = float(levels[1] - levels[0])
    if step <= 0 or not np.allclose(np.diff(levels), step):
        raise ValueError(f"{where}: altitude levels must be ascending and evenly spaced")
    ok = np.isfinite(h) & np.isfinite(u) & np.isfinite(v)
    h, u, v = h[ok], u[ok], v[ok]
    nan = np.full(levels.shape, np.nan)
    if h.size == 0:
        return nan, nan.copy()
    if np.any(np.diff(h) <= 0):
        raise ValueError(f"{where}: heights are not strictly increasing")

    # The same lattice as `levels`, extended to cover the whole ascent (so that gaps at the ends
    # of the configured range are interpolated from the ascent's bins just outside it).
    below = max(0, int(np.ceil((levels[0] - h[0]) / step)))
    above = max(0, int(np.ceil((h[-1] - levels[-1]) / step)))
    k = np.arange(-below, levels.size + above, dtype=np.float64)
    lattice = levels[0] + step * k
    idx = nearest_in_window(h, lattice, step / 2.0)
    filled = idx >= 0
    if not filled.any():
        return nan, nan.copy()
    fk = np.flatnonzero(filled)
    lo, hi = fk[0], fk[-1]
    ub = np.interp(lattice, lattice[fk], u[idx[fk]])
    vb = np.interp(lattice, lattice[fk], v[idx[fk]])
    outside = (np.arange(lattice.size) < lo) | (np.arange(lattice.size) > hi)
    ub[outside] = np.nan
    vb[outside] = np.nan
    sl = slice(below, below + levels.size)
    return ub[sl], vb[sl]
