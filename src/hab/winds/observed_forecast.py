"""The observed forecast where no ERA5 exists: built from the month's soundings and truth cube alone.

A forecast cube (`hab.winds.cube`, kind forecast: u, v and each level's altitude on the configured
pressure levels `era5.pressure_levels_hpa`) made of what a station's radiosondes do give, in one of
two modes (`real_winds.forecast`, docs/real-winds.md):

- `synthetic`, the paper's perfect forecast: at snapshot k, the truth cube's winds at the altitude
  of each pressure level in ascent k (the observed column read from the true winds at the
  forecast levels). Both cubes keep every snapshot.
- `persistence`: the forecast at snapshot k is snapshot k - 1's synthetic column, i.e. the previous
  00Z/12Z ascent (12 h of real time earlier; 24 h or more where the truth cube repeated a snapshot
  for a missing ascent), levels at that ascent's heights. The month's first usable ascent has no
  predecessor inside the month, so both cubes start at the snapshot after it: the first 12 h of
  real time (one warped snapshot step; more when the month's first ascents are missing, which the
  truth cube fills from a later one) are no episode start, and the cubes' time axis begins there.

Between snapshots the simulator reads both cubes as `winds.time_interpolation` says, as for ERA5.
The level altitudes come from the ascents' own pressure-height pairs (linear in log pressure); a
level an ascent did not reach takes the month's median height of that level, and a level no ascent
of the month reached is extrapolated from the highest reached one with a 7 km scale height.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import NDArray

from hab.core.config import Config
from hab.winds.synthetic import CF_CONVENTIONS, cube_coords, read_manifest, resolve_ascent_path

log = logging.getLogger(__name__)

MODES: tuple[str, ...] = ("synthetic", "persistence")
SCALE_HEIGHT_M = 7000.0  # extrapolation of a level above every ascent of the month


def ascent_days(manifest: pd.DataFrame) -> int:
    """The number of distinct UTC days holding at least one `ok` ascent in a month's manifest."""
    ok = manifest[manifest["status"].astype(str) == "ok"]
    return int(pd.to_datetime(ok["time"]).dt.normalize().nunique())


def check_ascent_days(manifest_path: str | Path, month: str, min_days: int = 2) -> int:
    """The month's days with an `ok` ascent; ValueError naming the manifest when fewer than
    `min_days` (one day of ascents holds no 20 h episode with a change of weather in it)."""
    days = ascent_days(read_manifest(manifest_path))
    if days < min_days:
        raise ValueError(f"{manifest_path}: month {month} has usable ascents on {days} day(s), fewer than the "
                         f"{min_days} a real-winds month needs; add the month's page or drop {month} from months")
    return days


def pressure_heights(pressure_hpa: NDArray[np.floating], height_m: NDArray[np.floating],
                     levels_hpa: Sequence[float]) -> NDArray[np.float64]:
    """Height (m) of each of `levels_hpa` in one ascent (linear in log pressure between its levels);
    NaN for a level outside the ascent's pressure range."""
    p = np.asarray(pressure_hpa, dtype=np.float64)
    h = np.asarray(height_m, dtype=np.float64)
    ok = np.isfinite(p) & np.isfinite(h) & (p > 0)
    p, h = p[ok], h[ok]
    out = np.full(len(levels_hpa), np.nan)
    if p.size < 2:
        return out
    order = np.argsort(-p)  # decreasing pressure = increasing log-height axis
    x = -np.log(p[order])
    y = h[order]
    keep = np.concatenate([[True], np.diff(x) > 0])
    x, y = x[keep], y[keep]
    want = -np.log(np.asarray(levels_hpa, dtype=np.float64))
    inside = (want >= x[0]) & (want <= x[-1])
    out[inside] = np.interp(want[inside], x, y)
    return out


def fill_level_heights(heights: NDArray[np.float64], levels_hpa: Sequence[float]) -> NDArray[np.float64]:
    """(time, level) heights (m) with every NaN filled: the level's median over the month, or for a
    level no time has, the highest level that has one plus 7 km * ln(p_ref / p)."""
    out = np.array(heights, dtype=np.float64)
    med = np.array([np.median(col[np.isfinite(col)]) if np.isfinite(col).any() else np.nan for col in out.T])
    lv = np.asarray(levels_hpa, dtype=np.float64)
    have = np.flatnonzero(np.isfinite(med))
    if have.size == 0:
        raise ValueError("no ascent of the month reaches any forecast pressure level")
    for j in np.flatnonzero(~np.isfinite(med)):
        ref = have[np.argmin(lv[have])] if lv[j] < lv[have].min() else have[np.argmax(lv[have])]
        med[j] = med[ref] + SCALE_HEIGHT_M * np.log(lv[ref] / lv[j])
    rows, cols = np.nonzero(~np.isfinite(out))
    out[rows, cols] = med[cols]
    return out


def level_heights(manifest_path: str | Path, real_times: pd.DatetimeIndex,
                  levels_hpa: Sequence[float]) -> NDArray[np.float64]:
    """(time, level) heights (m) of the pressure levels at each of `real_times` (UTC), from the
    month's `ok` ascents of the manifest (a single station's; several stations: their mean);
    a time without an ascent repeats the previous one (the truth cube's rule), then
    `fill_level_heights`."""
    manifest = Path(manifest_path)
    df = read_manifest(manifest)
    ok = df[df["status"].astype(str) == "ok"]
    index = {pd.Timestamp(t): i for i, t in enumerate(real_times)}
    acc = np.zeros((len(real_times), len(levels_hpa)))
    cnt = np.zeros_like(acc)
    for time, file in zip(ok["time"], ok["file"].astype(str), strict=True):
        i = index.get(pd.Timestamp(time))
        if i is None:
            continue
        path = resolve_ascent_path(manifest, file)
        a = pd.read_csv(path, usecols=["pressure_hpa", "height_m"])
        h = pressure_heights(a["pressure_hpa"].to_numpy(), a["height_m"].to_numpy(), levels_hpa)
        good = np.isfinite(h)
        acc[i, good] += h[good]
        cnt[i, good] += 1
    with np.errstate(invalid="ignore"):
        heights = np.where(cnt > 0, acc / np.maximum(cnt, 1), np.nan)
    for i in range(1, heights.shape[0]):  # a time without an ascent: the previous one's heights
        row = ~np.isfinite(heights[i])
        heights[i, row] = heights[i - 1, row]
    return fill_level_heights(heights, levels_hpa)


def sample_at_heights(truth: xr.Dataset, heights: NDArray[np.float64]) -> tuple[NDArray[np.float32], ...]:
    """u, v (time, level, lat, lon; m/s) of the truth cube at each time's level heights (m), linear
    in altitude, clamped to the cube's altitude range."""
    alt = truth["altitude"].to_numpy().astype(np.float64)
    u = truth["u"].to_numpy()
    v = truth["v"].to_numpy()
    nt, nl = heights.shape
    out_u = np.empty((nt, nl, *u.shape[2:]), dtype=np.float32)
    out_v = np.empty_like(out_u)
    for k in range(nt):
        h = np.clip(heights[k], alt[0], alt[-1])
        j = np.clip(np.searchsorted(alt, h, side="right") - 1, 0, alt.size - 2)
        w = ((h - alt[j]) / (alt[j + 1] - alt[j]))[:, None, None]
        out_u[k] = (1 - w) * u[k, j] + w * u[k, j + 1]
        out_v[k] = (1 - w) * v[k, j] + w * v[k, j + 1]
    return out_u, out_v


def persistence_skip(truth: xr.Dataset) -> int:
    """Snapshots a persistence forecast cannot serve at the start of a month: those before the first
    usable ascent (the truth cube filled them from a later one, `filled_from_next`) and that ascent."""
    import json

    return len(json.loads(truth.attrs.get("filled_from_next", "[]"))) + 1


def observed_forecast(truth: xr.Dataset, heights: NDArray[np.float64], cfg: Config, mode: str
                      ) -> tuple[xr.Dataset, xr.Dataset]:
    """The (truth, forecast) cube pair that `mode` (synthetic | persistence) flies, from the month's
    truth cube and its (time, level) pressure-level heights (m). See the module docstring."""
    if mode not in MODES:
        raise ValueError(f"real_winds.forecast: unknown mode {mode!r}; choose one of {', '.join(MODES)}")
    nt = truth.sizes["time"]
    if heights.shape[0] != nt:
        raise ValueError(f"level heights for {heights.shape[0]} times, the truth cube has {nt}")
    month = truth.attrs.get("month", "")
    u, v = sample_at_heights(truth, heights)
    levels = sorted((float(x) for x in cfg.era5.pressure_levels_hpa), reverse=True)
    real = pd.DatetimeIndex(truth["real_time"].to_numpy())
    alt = heights.astype(np.float32)
    if mode == "persistence":
        skip = persistence_skip(truth)
        if nt <= skip:
            raise ValueError(f"{month}: a persistence forecast needs an ascent after the month's first usable one; "
                             f"the truth cube has {nt} snapshot(s), the first usable at {real[skip - 1]}")
        log.info("%s: persistence forecast: the first usable ascent (%s) has no earlier one in the month; both cubes "
                 "start at the next snapshot, %s: the month's first %d snapshot(s) (%g h of real time) are no "
                 "episode start", month, real[skip - 1], real[skip], skip, 12.0 * skip)
        u, v, alt = u[skip - 1:-1], v[skip - 1:-1], alt[skip - 1:-1]  # snapshot k's forecast: snapshot k - 1
        truth = truth.isel(time=slice(skip, None))
        real = real[skip:]
    coords = cube_coords(real, float(truth.attrs["timewarp_hours"]), truth["latitude"].to_numpy(),
                         truth["longitude"].to_numpy())
    truth = truth.assign_coords({k: coords[k] for k in ("time", "real_time")})
    truth.attrs["real_winds_forecast"] = mode
    shape = (len(real), len(levels), truth.sizes["latitude"], truth.sizes["longitude"])
    alt4 = np.broadcast_to(alt[:, :, None, None], shape).astype(np.float32)
    dims = ("time", "level", "latitude", "longitude")
    attrs = {
        "Conventions": CF_CONVENTIONS,
        "title": f"hab forecast cube without ERA5: {mode} forecast from the month's soundings",
        "source": truth.attrs.get("source", cfg.source),
        "stations_used": truth.attrs["stations_used"],
        "filled_from_previous": truth.attrs["filled_from_previous"],
        "timewarp_hours": float(truth.attrs["timewarp_hours"]),
        "config_hash": truth.attrs["config_hash"],
        "synthetic_config_hash": truth.attrs["config_hash"],
        "real_winds_forecast": mode,
    }
    if month:
        attrs["month"] = month
    forecast = xr.Dataset(
        data_vars={
            "u": (dims, u, {"units": "m s-1", "standard_name": "eastward_wind"}),
            "v": (dims, v, {"units": "m s-1", "standard_name": "northward_wind"}),
            "altitude": (dims, alt4, {"units": "m", "long_name": "height of the pressure level in the ascent"}),
        },
        coords=coords | {"level": ("level", np.asarray(levels, dtype=np.float64),
                                   {"units": "hPa", "standard_name": "air_pressure", "axis": "Z", "positive": "down"})},
        attrs=attrs,
    )
    return truth, forecast


def build_observed_forecast(truth_path: str | Path, manifest_path: str | Path, cfg: Config, mode: str
                            ) -> tuple[xr.Dataset, xr.Dataset]:
    """`observed_forecast` of the truth cube at `truth_path` and its month's manifest."""
    from hab.winds.cube import open_cube

    truth = open_cube(truth_path, kind="synthetic")
    real = pd.DatetimeIndex(truth["real_time"].to_numpy())
    levels = sorted((float(x) for x in cfg.era5.pressure_levels_hpa), reverse=True)
    return observed_forecast(truth, level_heights(manifest_path, real, levels), cfg, mode)
