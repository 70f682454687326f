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

The algorithms are pure numpy, vectorised over samples, snapshots and levels; the functions at
the end of the module are the thin file I/O of the Snakemake stage.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from hab.config import Config, ScoreConfig
from hab.geo import EARTH_RADIUS_KM, KM_PER_DEG_LAT, wrap_lon
from hab.io import atomic_path, write_table_atomic
from hab.rng import generator
from hab.winds.cube import open_cube

SCORE_COLUMNS = ("lat", "lon", "start_time", "fs_forecast", "fs_synthetic")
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


# --------------------------------------------------------------------------------------------
# Sampling
# --------------------------------------------------------------------------------------------


def _edge_distance_km(lat: NDArray, lon: NDArray, bounds: tuple[float, float, float, float]) -> NDArray:
    """Great-circle distance (km) of each point to the nearest edge of a lat/lon box (deg)."""
    lat_min, lat_max, lon_min, lon_max = bounds
    to_parallel = np.minimum(lat - lat_min, lat_max - lat) * KM_PER_DEG_LAT
    dlon = np.radians(np.minimum(lon - lon_min, lon_max - lon))
    # distance to a meridian plane: asin(sin(dlon) cos(lat)), for dlon <= 90 deg
    to_meridian = EARTH_RADIUS_KM * np.arcsin(np.sin(np.minimum(dlon, np.pi / 2)) * np.cos(np.radians(lat)))
    return np.minimum(to_parallel, to_meridian)


def sampling_bounds(ds: xr.Dataset, cfg: Config) -> tuple[float, float, float, float]:
    """The lat/lon box (deg) samples are drawn in: the config region within the dataset's grid."""
    r = cfg.region
    lat = ds["latitude"].to_numpy()
    lon = ds["longitude"].to_numpy()
    bounds = (
        max(r.lat_min, float(lat.min())),
        min(r.lat_max, float(lat.max())),
        max(r.lon_min, float(lon.min())),
        min(r.lon_max, float(lon.max())),
    )
    if not (bounds[0] < bounds[1] and bounds[2] < bounds[3]):
        raise ValueError(f"the grid of the dataset does not overlap the config region {r}")
    return bounds


def sample_windows(ds: xr.Dataset, n: int, cfg: Config, rng: np.random.Generator) -> pd.DataFrame:
    """`n` random (lat, lon, start_time) windows of `cfg.score.window_hours` h in `ds`.

    Coordinates (deg) are uniform by area over the part of the config region (within the grid)
    that lies at least `cfg.score.edge_km` km from its edges; start times (UTC, on `ds.time`,
    whole seconds) are uniform such that the window fits inside the time axis.
    """
    if n < 0:
        raise ValueError(f"number of samples must be >= 0, got {n}")
    bounds = sampling_bounds(ds, cfg)
    edge_km = cfg.score.edge_km
    lat_min, lat_max, lon_min, lon_max = bounds
    if (lat_max - lat_min) * KM_PER_DEG_LAT <= 2 * edge_km:
        raise ValueError(f"region {bounds} is too small for an edge of {edge_km} km")
    sin_lo, sin_hi = np.sin(np.radians(lat_min)), np.sin(np.radians(lat_max))
    lats: list[np.ndarray] = []
    lons: list[np.ndarray] = []
    have, tries = 0, 0
    while have < n:
        m = max(2 * (n - have), 64)
        la = np.degrees(np.arcsin(rng.uniform(sin_lo, sin_hi, m)))
        lo = rng.uniform(lon_min, lon_max, m)
        keep = _edge_distance_km(la, lo, bounds) >= edge_km
        lats.append(la[keep])
        lons.append(lo[keep])
        have += int(keep.sum())
        tries += 1
        if tries > 1000:
            raise ValueError(f"region {bounds} leaves (almost) no room {edge_km} km from its edges")
    times = ds["time"].to_numpy().astype("datetime64[ns]")
    window_s = cfg.score.window_hours * 3600.0
    span_s = (times[-1] - times[0]) / np.timedelta64(1, "s")
    if span_s < window_s:
        raise ValueError(
            f"the time axis spans {span_s / 3600:.1f} h, shorter than a window of {cfg.score.window_hours} h"
        )
    offset_s = np.floor(rng.uniform(0.0, span_s - window_s, n))
    start = times[0] + (offset_s * 1e9).astype("timedelta64[ns]")
    return pd.DataFrame(
        {
            "lat": np.concatenate(lats)[:n] if n else np.empty(0),
            "lon": np.concatenate(lons)[:n] if n else np.empty(0),
            "start_time": pd.DatetimeIndex(start),
        }
    )


def score_month(
    forecast_ds: xr.Dataset, synthetic_ds: xr.Dataset, cfg: Config, rng: np.random.Generator
) -> pd.DataFrame:
    """`cfg.score.samples` windows scored in both cubes at the same coordinates and times.

    Returns columns lat, lon (deg), start_time (warped UTC), fs_forecast, fs_synthetic.
    The two cubes must share their time axis (docs/formats.md).
    """
    tf = forecast_ds["time"].to_numpy().astype("datetime64[ns]")
    ts = synthetic_ds["time"].to_numpy().astype("datetime64[ns]")
    if tf.shape != ts.shape or not (tf == ts).all():
        raise ValueError(
            f"forecast and synthetic cubes have different time axes "
            f"({tf.size} snapshots {tf[0]}..{tf[-1]} vs {ts.size} snapshots {ts[0]}..{ts[-1]})"
        )
    samples = sample_windows(forecast_ds, cfg.score.samples, cfg, rng)
    args = (samples["lat"].to_numpy(), samples["lon"].to_numpy(), samples["start_time"].to_numpy())
    out = samples.copy()
    out["fs_forecast"] = sample_scores(forecast_ds, *args, cfg.score.window_hours, cfg.score)
    out["fs_synthetic"] = sample_scores(synthetic_ds, *args, cfg.score.window_hours, cfg.score)
    return out


# --------------------------------------------------------------------------------------------
# Tables (Tables 3 and 4 of the paper)
# --------------------------------------------------------------------------------------------


def _sd(x: pd.Series) -> float:
    return float(x.std(ddof=1)) if len(x) > 1 else float("nan")


def zero_table(scores: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """Per month, the percent (0-100) of samples with a score of exactly 0, for each cube.

    Samples without a score (NaN: no data) are left out of the percentages.
    """
    rows = []
    for month, df in scores.items():
        row: dict[str, object] = {"month": month, "samples": len(df)}
        for cube in ("forecast", "synthetic"):
            s = df[f"fs_{cube}"].dropna()
            row[f"{cube}_zero_pct"] = 100.0 * float((s == 0).mean()) if len(s) else float("nan")
        rows.append(row)
    return pd.DataFrame(rows, columns=["month", "samples", "forecast_zero_pct", "synthetic_zero_pct"])


def mean_table(scores: Mapping[str, pd.DataFrame], table_filter: str = "each") -> pd.DataFrame:
    """Per month, mean and SD (ddof=1) of each score and of the difference fs_synthetic - fs_forecast
    over the samples that pass the filter (the paper's Table 4).

    `table_filter` "each" (hab's default): each score over the samples where it is above 0, the
    difference where both are; "forecast" (the authors' code): all three over the samples whose
    forecast score is above 0. `difference_of_means` (synthetic_mean - forecast_mean) is given too:
    it is what the paper's "score difference" mean equals.
    """
    if table_filter not in ("each", "forecast"):
        raise ValueError(f"unknown table filter {table_filter!r}; choose each or forecast")
    rows = []
    for month, df in scores.items():
        f, s = df["fs_forecast"], df["fs_synthetic"]
        if table_filter == "each":
            fp, sp = f[f > 0], s[s > 0]
            both = (f > 0) & (s > 0)
        else:
            both = f > 0
            fp, sp = f[both], s[both]
        d = (s - f)[both]
        rows.append(
            {
                "month": month,
                "forecast_n": len(fp),
                "forecast_mean": float(fp.mean()),
                "forecast_sd": _sd(fp),
                "synthetic_n": len(sp),
                "synthetic_mean": float(sp.mean()),
                "synthetic_sd": _sd(sp),
                "difference_n": len(d),
                "difference_mean": float(d.mean()),
                "difference_sd": _sd(d),
                "difference_of_means": float(sp.mean() - fp.mean()),
            }
        )
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------------
# File I/O of the stage
# --------------------------------------------------------------------------------------------


def write_scores(df: pd.DataFrame, path: str | Path) -> None:
    """Write a month's samples to CSV (atomic); start_time as ISO 8601 UTC."""
    write_table_atomic(df, path, SCORE_COLUMNS, "scores", float_format="%.6f")


def read_scores(path: str | Path) -> pd.DataFrame:
    """Read a month's samples written by `write_scores` (columns checked, times parsed)."""
    df = pd.read_csv(path)
    missing = [c for c in SCORE_COLUMNS if c not in df]
    if missing:
        raise ValueError(f"score file {path} lacks columns {missing} (has {list(df.columns)})")
    df["start_time"] = pd.to_datetime(df["start_time"]).astype("datetime64[ns]")
    return df


def run_score_month(
    forecast_path: str | Path, synthetic_path: str | Path, out_path: str | Path, cfg: Config, month: str
) -> pd.DataFrame:
    """Score `cfg.score.samples` windows of a month's two cubes and write `out_path` (CSV)."""
    forecast = open_cube(forecast_path, kind="forecast")
    synthetic = open_cube(synthetic_path, kind="synthetic")
    try:
        df = score_month(forecast, synthetic, cfg, generator_for(cfg, month))
    except ValueError as exc:
        raise ValueError(f"scoring {forecast_path} and {synthetic_path}: {exc}") from None
    write_scores(df, out_path)
    return df


def generator_for(cfg: Config, month: str) -> np.random.Generator:
    """The seeded generator of a month's score samples."""
    return generator(cfg.seed, "score", month)


def run_tables(
    score_paths: Mapping[str, str | Path], zero_path: str | Path, mean_path: str | Path, table_filter: str = "each"
) -> None:
    """Write the zero-score (Table 3) and mean-score (Table 4, filtered by `table_filter`) tables
    from monthly score CSVs."""
    scores = {month: read_scores(p) for month, p in score_paths.items()}
    for table, path in ((zero_table(scores), zero_path), (mean_table(scores, table_filter), mean_path)):
        with atomic_path(path) as tmp:
            table.to_csv(tmp, index=False, float_format="%.4f")


def open_for_scoring(path: str | Path, cfg: Config, levels_hpa: Sequence[float] | None = None) -> xr.Dataset:
    """A wind cube (`.zarr`) or a canonical ERA5 netCDF, holding only the levels to score, loaded.

    For ERA5 (either CDS layout) the levels are `levels_hpa` (all must be present) or else the
    configured `cfg.era5.pressure_levels_hpa` that the file holds. For a cube every level is
    kept unless `levels_hpa` picks pressure levels of a forecast cube.
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p} does not exist")
    if p.suffix == ".zarr" or p.is_dir():
        ds = open_cube(p)
        if levels_hpa is None:
            return ds
        if "level" not in ds.dims:
            raise ValueError(f"{p}: levels in hPa apply to pressure-level data; this cube is on altitude")
        return _select_levels(ds, levels_hpa, str(p))
    from hab.sources.era5 import open_canonical

    if levels_hpa is not None:
        return _select_levels(open_canonical(p, levels_hpa=list(levels_hpa)), levels_hpa, str(p)).load()
    ds = open_canonical(p)
    present = [lv for lv in cfg.era5.pressure_levels_hpa if np.isclose(ds["level"].values, lv).any()]
    if not present:
        raise ValueError(
            f"{p}: holds none of the configured pressure levels {list(cfg.era5.pressure_levels_hpa)} hPa "
            f"(has {ds['level'].values.tolist()}); pick levels with levels_hpa"
        )
    return _select_levels(ds, present, str(p)).load()


def _select_levels(ds: xr.Dataset, levels_hpa: Sequence[float], where: str) -> xr.Dataset:
    have = ds["level"].values.astype(np.float64)
    idx = []
    for lv in levels_hpa:
        hit = np.flatnonzero(np.isclose(have, float(lv)))
        if hit.size == 0:
            raise ValueError(f"{where}: no pressure level {lv} hPa (has {have.tolist()})")
        idx.append(int(hit[0]))
    # keep the file's order (decreasing pressure), each level once
    return ds.isel(level=sorted(set(idx)))
