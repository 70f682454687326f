"""The score stage: a month's sampled windows, the paper's Tables 3 and 4, and their files.

`score_month` draws `cfg.score.samples` (lat, lon, start) windows uniformly by area at least
`cfg.score.edge_km` from the region's edges and scores each in the forecast and the synthetic
cube with `hab.score.algorithm.sample_scores` (the algorithm lives there); `zero_table` and `mean_table`
are Tables 3 and 4; the functions at the end are the thin file I/O of the Snakemake rules.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import NDArray

from hab.core.config import Config
from hab.core.geo import EARTH_RADIUS_KM, KM_PER_DEG_LAT
from hab.core.io import atomic_path, read_table_checked, write_table_atomic
from hab.core.rng import generator
from hab.score.algorithm import sample_scores
from hab.winds.cube import open_cube

SCORE_COLUMNS = ("lat", "lon", "start_time", "fs_forecast", "fs_synthetic")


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
    return read_table_checked(path, SCORE_COLUMNS, "score file")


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
