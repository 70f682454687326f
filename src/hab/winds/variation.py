"""ERA5 versus synthetic winds: angular and speed differences at the forecast pressure levels.

For each forecast level, the synthetic cube is interpolated linearly in altitude to the level's
own altitude (z / g0) at every grid point and time; points whose level altitude lies outside the
synthetic cube's altitude range are left out of the statistics and counted (`n_outside`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import ArrayLike, NDArray

TABLE_COLUMNS = (
    "month",
    "level_hpa",
    "altitude_mean_m",
    "mean_angle_deg",
    "sd_angle_deg",
    "mean_speed_diff_ms",
    "sd_speed_diff_ms",
    "n",
    "n_outside",
)


def angular_difference_deg(u1: ArrayLike, v1: ArrayLike, u2: ArrayLike, v2: ArrayLike) -> NDArray[np.float64]:
    """Angle (deg, 0..180) between wind vectors (u1, v1) and (u2, v2) (m/s).

    atan2(|cross|, dot): exact near 0 and 180 deg; a zero vector gives 0.
    """
    u1, v1, u2, v2 = (np.asarray(x, dtype=np.float64) for x in (u1, v1, u2, v2))
    cross = u1 * v2 - v1 * u2
    dot = u1 * u2 + v1 * v2
    return np.degrees(np.arctan2(np.abs(cross), dot))


def interp_altitude(
    field: NDArray[np.floating], altitude_m: NDArray[np.floating], target_m: NDArray[np.floating]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Linear interpolation of `field` (time, altitude, lat, lon) to `target_m` (time, k, lat, lon).

    `altitude_m` (m) is the ascending altitude axis of `field`. Returns the values (time, k, lat,
    lon) and a mask of the targets inside [altitude_m[0], altitude_m[-1]]; outside targets get
    the clamped edge value and mask False.
    """
    alt = np.asarray(altitude_m, dtype=np.float64)
    tgt = np.asarray(target_m, dtype=np.float64)
    f = np.asarray(field)
    if f.ndim != 4 or tgt.ndim != 4 or f.shape[1] != alt.size:
        raise ValueError("field must be (time, altitude, lat, lon) and target (time, k, lat, lon)")
    if alt.size < 2 or not np.all(np.diff(alt) > 0):
        raise ValueError("altitude axis must be ascending with at least two levels")
    inside = (tgt >= alt[0]) & (tgt <= alt[-1])
    t = np.clip(tgt, alt[0], alt[-1])
    i = np.clip(np.searchsorted(alt, t, side="right") - 1, 0, alt.size - 2)
    w = (t - alt[i]) / (alt[i + 1] - alt[i])
    lo = np.take_along_axis(f, i, axis=1).astype(np.float64)
    hi = np.take_along_axis(f, i + 1, axis=1).astype(np.float64)
    return lo + w * (hi - lo), inside


@dataclass(frozen=True)
class LevelComparison:
    """Synthetic winds at the forecast levels' altitudes beside the forecast's winds (m/s)."""

    u_syn: NDArray[np.float64]
    v_syn: NDArray[np.float64]
    u_fc: NDArray[np.float64]
    v_fc: NDArray[np.float64]
    inside: NDArray[np.bool_]
    angle_deg: NDArray[np.float64]
    speed_diff_ms: NDArray[np.float64]  # synthetic speed minus forecast speed


def check_same_grid(synthetic: xr.Dataset, forecast: xr.Dataset) -> None:
    """ValueError unless both cubes share real times, latitudes and longitudes."""
    for name in ("real_time", "latitude", "longitude"):
        a, b = synthetic[name].values, forecast[name].values
        if a.shape != b.shape or not np.all(a == b):
            raise ValueError(f"synthetic and forecast cubes differ in {name!r}; build the forecast from this synthetic cube")


def compare_levels(synthetic: xr.Dataset, forecast: xr.Dataset) -> LevelComparison:
    """Per (time, level, lat, lon): both winds, angle (deg) and speed difference (m/s)."""
    check_same_grid(synthetic, forecast)
    alt = synthetic["altitude"].values
    target = forecast["altitude"].values
    u_syn, inside = interp_altitude(synthetic["u"].values, alt, target)
    v_syn, _ = interp_altitude(synthetic["v"].values, alt, target)
    u_fc = forecast["u"].values.astype(np.float64)
    v_fc = forecast["v"].values.astype(np.float64)
    return LevelComparison(
        u_syn,
        v_syn,
        u_fc,
        v_fc,
        inside,
        angular_difference_deg(u_syn, v_syn, u_fc, v_fc),
        np.hypot(u_syn, v_syn) - np.hypot(u_fc, v_fc),
    )


def variation_stats(angle: NDArray, speed_diff: NDArray, inside: NDArray) -> dict[str, float | int]:
    """Mean and SD (population, ddof=0) of angle (deg) and speed difference (m/s) inside the mask."""
    n = int(np.count_nonzero(inside))
    a, s = angle[inside], speed_diff[inside]
    return {
        "mean_angle_deg": float(a.mean()) if n else float("nan"),
        "sd_angle_deg": float(a.std()) if n else float("nan"),
        "mean_speed_diff_ms": float(s.mean()) if n else float("nan"),
        "sd_speed_diff_ms": float(s.std()) if n else float("nan"),
        "n": n,
        "n_outside": int(inside.size - n),
    }


def month_variation(month: str, synthetic: xr.Dataset, forecast: xr.Dataset) -> pd.DataFrame:
    """One row per forecast level (columns TABLE_COLUMNS), statistics over the month's points.

    Levels with no point inside the synthetic altitude range are left out (never a NaN row).
    """
    cmp = compare_levels(synthetic, forecast)
    rows = []
    for k, level in enumerate(forecast["level"].values):
        sl = (slice(None), k)
        stats = variation_stats(cmp.angle_deg[sl], cmp.speed_diff_ms[sl], cmp.inside[sl])
        if stats["n"] == 0:
            continue
        rows.append(
            {
                "month": month,
                "level_hpa": float(level),
                "altitude_mean_m": float(forecast["altitude"].values[:, k].mean()),
                **stats,
            }
        )
    return pd.DataFrame(rows, columns=list(TABLE_COLUMNS))


def snapshot_index(ds: xr.Dataset, real_time: str | pd.Timestamp) -> int:
    """Index on `time` of the snapshot whose real UTC time is `real_time` (ValueError if absent)."""
    real = pd.DatetimeIndex(ds["real_time"].values)
    i = real.get_indexer([pd.Timestamp(real_time)])[0]
    if i < 0:
        raise ValueError(f"no snapshot at real time {real_time} (cube has {real[0]} .. {real[-1]})")
    return int(i)


def model_variation_table(
    months: list[str], synthetic_paths: list[str], forecast_paths: list[str]
) -> pd.DataFrame:
    """The model-variation table (TABLE_COLUMNS) of several months, from their cube stores."""
    from hab.winds.cube import open_cube

    if not (len(months) == len(synthetic_paths) == len(forecast_paths)):
        raise ValueError("months, synthetic and forecast paths must have one entry per month")
    frames = []
    for month, sp, fp in zip(months, synthetic_paths, forecast_paths, strict=True):
        syn = open_cube(sp, kind="synthetic")
        fc = open_cube(fp, kind="forecast")
        try:
            frames.append(month_variation(month, syn, fc))
        except ValueError as exc:
            raise ValueError(f"{sp} vs {fp}: {exc}") from None
    return pd.concat(frames, ignore_index=True)


def write_table(table: pd.DataFrame, path: str) -> None:
    """Write the model-variation table to CSV atomically (no NaN allowed)."""
    from hab.core.io import atomic_path

    if table.isna().any().any():
        raise ValueError(f"{path}: refusing to write a model-variation table with NaN")
    with atomic_path(path) as tmp:
        table.to_csv(tmp, index=False, float_format="%.4f", lineterminator="\n")
