"""The Forecast Score: the paper's wind-diversity classifier of a forecast column (section 4.1).

For one column (a grid point) at one time, each level's wind direction goes into one of
`n_bins` bins of 360/n_bins deg centred on N, NE, E, ... (north covers [-22.5, 22.5) deg for
8 bins). A level *counts* when the bin opposite its own holds at least one level of the same
column; `T_opposing` is the number of levels that count. The Forecast Score of a column over a
window is the mean of `T_opposing / L` over the window's snapshots, in [0, 1].

Conventions (see docs/forecast-score.md):

- direction is the bearing the wind blows TOWARD (deg clockwise from north); opposing pairs
  are the same for the "from" convention, so the score does not depend on it;
- `L` is the number of levels of the column, missing ones included: a missing level (NaN u or
  v) and a level slower than `min_speed_ms` count for nothing and make no other level count,
  but stay in the denominator. A snapshot whose levels are all missing has no score (NaN) and
  is left out of the window's mean; a window with no data at all scores NaN;
- a window starting at `start` holds the snapshots with `start <= time <= start + window`
  (both ends included), on the dataset's own `time` axis (the warped time of a wind cube).

The algorithms are pure numpy, vectorised over samples, snapshots and levels. Sampling a month's
windows, Tables 3 and 4 and the stage's files are in `hab.score.tables`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from hab.core.config import ScoreConfig
from hab.core.geo import wrap_lon

VERTICAL_DIMS = ("level", "altitude")
# Directions are rounded to this many decimals (deg) before binning, so that a wind built at a
# bin edge (e.g. 22.5 deg) is binned by its nominal angle rather than by float noise.
_DIRECTION_DECIMALS = 9
_SAMPLE_CHUNK = 4096


# --------------------------------------------------------------------------------------------
# One column
# --------------------------------------------------------------------------------------------


def direction_toward_deg(u: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
    """Bearing (deg clockwise from north, [0, 360)) the wind (u east, v north; m/s) blows toward."""
    d = np.degrees(np.arctan2(np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64)))
    return np.round(d, _DIRECTION_DECIMALS) % 360.0


def direction_bins(direction_deg: ArrayLike, n_bins: int = 8) -> NDArray[np.int64]:
    """Bin index of each direction (deg): bin i is centred on i * 360/n_bins deg (0 = north).

    Bin i covers [i*w - w/2, i*w + w/2) with w = 360/n_bins, so for 8 bins north is
    [-22.5, 22.5) and 22.5 deg is NE. NaN directions get -1.
    """
    _check_n_bins(n_bins)
    d = np.asarray(direction_deg, dtype=np.float64)
    width = 360.0 / n_bins
    finite = np.isfinite(d)
    idx = np.floor((np.where(finite, d, 0.0) % 360.0 + width / 2.0) / width).astype(np.int64) % n_bins
    return np.where(finite, idx, -1)


def column_scores(
    u: ArrayLike, v: ArrayLike, n_bins: int = 8, min_speed_ms: float = 0.0
) -> NDArray[np.float64]:
    """`T_opposing / L` of each column of winds `u`, `v` (m/s) shaped (..., L); result shape (...).

    The last axis holds the L levels of a column. A level counts when the bin opposite its own
    holds at least one level of the column. NaN levels and levels with speed < `min_speed_ms`
    count for nothing and make no other level count, but are part of L. A column whose levels
    are all NaN gives NaN (no data); one with data but no opposing pair gives 0.
    """
    _check_n_bins(n_bins)
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    if u.shape != v.shape:
        raise ValueError(f"u and v have different shapes {u.shape} and {v.shape}")
    if u.ndim == 0 or u.shape[-1] == 0:
        raise ValueError(f"a column needs at least one level (last axis), got shape {u.shape}")
    present = np.isfinite(u) & np.isfinite(v)
    usable = present & (np.hypot(u, v) >= min_speed_ms)
    bins = direction_bins(direction_toward_deg(u, v), n_bins)
    bins = np.where(usable, bins, 0).astype(np.uint64)
    # Occupied bins of each column as a bit mask; the opposite mask is that rotated by half a turn.
    bits = np.where(usable, np.left_shift(np.uint64(1), bins), np.uint64(0))
    occupied = np.bitwise_or.reduce(bits, axis=-1)
    half = np.uint64(n_bins // 2)
    full = np.uint64((1 << n_bins) - 1) if n_bins < 64 else np.uint64(0xFFFFFFFFFFFFFFFF)
    opposite = ((occupied >> half) | (occupied << half)) & full
    counts = usable & ((np.right_shift(opposite[..., None], bins) & np.uint64(1)) == 1)
    score = counts.sum(axis=-1) / u.shape[-1]
    return np.where(present.any(axis=-1), score, np.nan)


def _check_n_bins(n_bins: int) -> None:
    if not (isinstance(n_bins, (int, np.integer)) and 2 <= n_bins <= 64 and n_bins % 2 == 0):
        raise ValueError(f"n_bins must be an even integer in [2, 64], got {n_bins!r}")


# --------------------------------------------------------------------------------------------
# Windows of a dataset
# --------------------------------------------------------------------------------------------


def vertical_dim(ds: xr.Dataset) -> str:
    """The vertical dimension of a cube or canonical ERA5 dataset (`level` or `altitude`)."""
    for name in VERTICAL_DIMS:
        if name in ds["u"].dims:
            return name
    raise ValueError(f"dataset variable u has dims {ds['u'].dims}; expected one of {VERTICAL_DIMS}")


def _wind_arrays(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """u, v as numpy arrays shaped (time, level, latitude, longitude)."""
    for name in ("u", "v"):
        if name not in ds:
            raise ValueError(f"dataset has no variable {name!r} (has {sorted(map(str, ds.data_vars))})")
    dims = ("time", vertical_dim(ds), "latitude", "longitude")
    missing = [d for d in dims if d not in ds["u"].dims]
    if missing:
        raise ValueError(f"dataset variable u lacks dims {missing} (has {ds['u'].dims})")
    return (ds["u"].transpose(*dims).to_numpy(), ds["v"].transpose(*dims).to_numpy())


def nearest_index(coord: ArrayLike, values: ArrayLike, name: str) -> NDArray[np.intp]:
    """Index of the nearest point of a monotonic 1-D `coord` to each value.

    A value farther outside the axis than half its spacing raises ValueError naming `name`.
    """
    c = np.asarray(coord, dtype=np.float64)
    x = np.atleast_1d(np.asarray(values, dtype=np.float64))
    if c.ndim != 1 or c.size == 0:
        raise ValueError(f"coordinate {name} must be a non-empty 1-D axis")
    descending = c.size > 1 and c[0] > c[-1]
    asc = c[::-1] if descending else c
    half_step = 0.5 * float(np.median(np.diff(asc))) if c.size > 1 else 1e-6
    bad = ~np.isfinite(x) | (x < asc[0] - half_step) | (x > asc[-1] + half_step)
    if bad.any():
        raise ValueError(
            f"{int(bad.sum())} {name} value(s) outside the grid [{asc[0]}, {asc[-1]}], e.g. {x[bad][0]}"
        )
    j = np.clip(np.searchsorted(asc, x), 1, max(asc.size - 1, 1))
    if asc.size > 1:
        j = np.where(np.abs(x - asc[j - 1]) <= np.abs(asc[j] - x), j - 1, j)
    else:
        j = np.zeros_like(j)
    return (asc.size - 1 - j) if descending else j


def window_indices(
    times: ArrayLike, start_time: ArrayLike, window_hours: float
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """First index and count of the snapshots of `times` with start <= t <= start + window (h).

    Every window must lie inside the time axis and hold at least one snapshot (ValueError).
    """
    t = np.asarray(times).astype("datetime64[ns]")
    start = np.atleast_1d(np.asarray(start_time).astype("datetime64[ns]"))
    if window_hours < 0:
        raise ValueError(f"window_hours must be >= 0, got {window_hours}")
    end = start + np.timedelta64(int(round(window_hours * 3600e9)), "ns")
    outside = np.isnat(start) | (start < t[0]) | (end > t[-1])
    if outside.any():
        raise ValueError(
            f"{int(outside.sum())} window(s) of {window_hours} h not inside the time axis "
            f"[{t[0]}, {t[-1]}], e.g. one starting {start[outside][0]}"
        )
    first = np.searchsorted(t, start, side="left")
    count = np.searchsorted(t, end, side="right") - first
    if (count < 1).any():
        raise ValueError(
            f"{int((count < 1).sum())} window(s) of {window_hours} h hold no snapshot, "
            f"e.g. one starting {start[count < 1][0]}"
        )
    return first, count


def window_scores(
    ds: xr.Dataset,
    lat: ArrayLike,
    lon: ArrayLike,
    start_time: ArrayLike,
    window_hours: float,
    cfg: ScoreConfig,
) -> NDArray[np.float64]:
    """Forecast Score of the nearest grid column to each (lat, lon) (deg) over its window.

    `ds` holds `u`, `v` (m/s) on dims (time, level|altitude, latitude, longitude): a wind cube
    (whose `time` is the warped simulation time) or canonical ERA5. `lat`, `lon` and
    `start_time` (datetime64, UTC, on `ds.time`) are broadcast to N samples; each window holds
    the snapshots with start <= time <= start + `window_hours` (h). Every level of `ds` is used.
    Returns N scores in [0, 1] (NaN where the window has no data at all). Load a lazy dataset
    (`ds.load()`) before calling this repeatedly: each call reads u and v whole.
    """
    lat_a, lon_a, start_a = np.broadcast_arrays(
        np.asarray(lat, dtype=np.float64),
        np.asarray(lon, dtype=np.float64),
        np.asarray(start_time).astype("datetime64[ns]"),
    )
    lat_a, lon_a, start_a = lat_a.ravel(), lon_a.ravel(), start_a.ravel()
    u, v = _wind_arrays(ds)
    grid_lon = ds["longitude"].to_numpy()
    if grid_lon.max() < 180.0:
        lon_a = wrap_lon(lon_a)
    ilat = nearest_index(ds["latitude"].to_numpy(), lat_a, "latitude")
    ilon = nearest_index(grid_lon, lon_a, "longitude")
    first, count = window_indices(ds["time"].to_numpy(), start_a, window_hours)
    out = np.empty(lat_a.size, dtype=np.float64)
    last_time = u.shape[0] - 1
    for lo in range(0, lat_a.size, _SAMPLE_CHUNK):
        sl = slice(lo, lo + _SAMPLE_CHUNK)
        k = np.arange(int(count[sl].max()))
        tidx = np.minimum(first[sl, None] + k, last_time)  # (n, K)
        inside = k < count[sl, None]
        cols = (tidx, slice(None), ilat[sl, None], ilon[sl, None])
        s = column_scores(u[cols], v[cols], cfg.n_bins, cfg.min_speed_ms)  # (n, K)
        s = np.where(inside, s, np.nan)
        valid = np.isfinite(s)
        n_valid = valid.sum(axis=1)
        total = np.where(valid, s, 0.0).sum(axis=1)
        out[sl] = np.where(n_valid > 0, total / np.maximum(n_valid, 1), np.nan)
    return out


def snapshot_in_effect(times: ArrayLike, t: ArrayLike) -> NDArray[np.datetime64]:
    """The snapshot of `times` in effect at each `t` (the last one at or before it; the first for
    times before the axis)."""
    ax = np.asarray(times).astype("datetime64[ns]")
    tt = np.asarray(t).astype("datetime64[ns]")
    return ax[np.clip(np.searchsorted(ax, tt, side="right") - 1, 0, ax.size - 1)]


def lookup_scores(
    ds: xr.Dataset,
    lat: ArrayLike,
    lon: ArrayLike,
    start_time: ArrayLike,
    offsets_h: Sequence[float],
    cfg: ScoreConfig,
) -> NDArray[np.float64]:
    """Forecast Score as the mean of single-snapshot scores looked up at `start + offset` for each
    of `offsets_h` (h), each lookup taking the snapshot in effect (piecewise constant in time).

    This is the authors' sampling (lookups at 0, 6, 12 and 18 h of an episode, the total of
    opposing levels divided by levels x lookups); a snapshot hit by two lookups counts twice.
    Returns N scores in [0, 1] (NaN where every lookup has no data).
    """
    if len(offsets_h) == 0:
        raise ValueError("lookup_scores: offsets_h must hold at least one offset (h)")
    start = np.atleast_1d(np.asarray(start_time).astype("datetime64[ns]"))
    times = ds["time"].to_numpy()
    total = np.zeros(np.broadcast(np.asarray(lat), start).shape, dtype=np.float64).ravel()
    n_valid = np.zeros_like(total)
    for off in offsets_h:
        t = start + np.timedelta64(int(round(float(off) * 3600e9)), "ns")
        s = window_scores(ds, lat, lon, snapshot_in_effect(times, t), 0.0, cfg)
        ok = np.isfinite(s)
        total += np.where(ok, s, 0.0)
        n_valid += ok
    return np.where(n_valid > 0, total / np.maximum(n_valid, 1), np.nan)


def sample_scores(
    ds: xr.Dataset, lat: ArrayLike, lon: ArrayLike, start_time: ArrayLike, window_hours: float, cfg: ScoreConfig
) -> NDArray[np.float64]:
    """Forecast Score of sampled windows (Tables 3 and 4): every snapshot of the window
    (`window_scores`) or, with `cfg.lookup_hours`, the authors' lookups (`lookup_scores`)."""
    if cfg.lookup_hours is not None:
        return lookup_scores(ds, lat, lon, start_time, cfg.lookup_hours, cfg)
    return window_scores(ds, lat, lon, start_time, window_hours, cfg)


def episode_scores(
    ds: xr.Dataset,
    lat: ArrayLike,
    lon: ArrayLike,
    start_time: ArrayLike,
    episode_hours: float,
    cfg: ScoreConfig,
) -> NDArray[np.float64]:
    """The Forecast Score of episodes: the one definition that training pools and evaluation use.

    Episodes start at `start_time` (datetime64 on `ds.time`) at target (`lat`, `lon`) (deg) and
    last `episode_hours` (h). With `cfg.lookup_hours` unset, the score is the mean over every
    snapshot from the one in effect at the start (the last one at or before it) to the episode's
    end (`window_scores`), so an episode shorter than the snapshot spacing is still scored on the
    forecast it flies in. With `cfg.lookup_hours` (e.g. the authors' 0, 6, 12, 18 h) it is the
    mean of lookups at those offsets (`lookup_scores`). Returns N scores in [0, 1].
    """
    if cfg.lookup_hours is not None:
        return lookup_scores(ds, lat, lon, start_time, cfg.lookup_hours, cfg)
    lat_a, lon_a, start = np.broadcast_arrays(
        np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64),
        np.asarray(start_time).astype("datetime64[ns]"),
    )
    lat_a, lon_a, start = lat_a.ravel(), lon_a.ravel(), start.ravel()
    times = ds["time"].to_numpy()
    first = snapshot_in_effect(times, start)
    end = start + np.timedelta64(int(round(episode_hours * 3600e9)), "ns")
    span_h = (snapshot_in_effect(times, end) - first) / np.timedelta64(1, "h")
    out = np.empty(start.size, dtype=np.float64)
    for h in np.unique(span_h):  # window_scores takes one length: one call per distinct span
        sel = span_h == h
        out[sel] = window_scores(ds, lat_a[sel], lon_a[sel], first[sel], float(h), cfg)
    return out
