"""Does an ERA5 file cover a month? The check of files the user already holds (`era5.files`).

`gaps` compares a canonical ERA5 dataset (`hab.sources.era5.canonicalize`) with what the
month's CDS request would have given -- the configured pressure levels, every day of the month
at the sounding hours, the configured region on the configured grid -- and says, in words,
everything that is missing, so one error message tells the user what to download again.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import xarray as xr

from hab.core.config import Region

_TOL_DEG = 1e-3  # a grid coordinate this close to a region edge counts as on it


def _day_ranges(days: Sequence[pd.Timestamp]) -> str:
    """``2022-10-01..12, 2022-10-18..31`` for a sorted list of days."""
    days = sorted({pd.Timestamp(d).normalize() for d in days})
    parts, start, prev = [], None, None
    for d in days:
        if start is None:
            start = prev = d
        elif d - prev == pd.Timedelta(days=1):
            prev = d
        else:
            parts.append((start, prev))
            start = prev = d
    if start is not None:
        parts.append((start, prev))
    return ", ".join(f"{a:%Y-%m-%d}" if a == b else f"{a:%Y-%m-%d}..{b:%d}" for a, b in parts)


def time_gaps(have: Sequence[np.datetime64], want: pd.DatetimeIndex) -> list[str]:
    """The days, and the hours of partly covered days, of `want` (UTC) that are not in `have`."""
    have_set = set(pd.DatetimeIndex(have))
    lacking = [t for t in want if t not in have_set]
    if not lacking:
        return []
    by_day: dict[pd.Timestamp, list[int]] = {}
    for t in lacking:
        by_day.setdefault(t.normalize(), []).append(t.hour)
    per_day = pd.Series(want.normalize()).value_counts()
    whole = [d for d, hours in by_day.items() if len(hours) == per_day[d]]
    partial = {d: h for d, h in by_day.items() if len(h) < per_day[d]}
    out = []
    if whole:
        out.append(f"{len(whole)} of {len(per_day)} days: {_day_ranges(whole)}")
    for d, hours in sorted(partial.items()):
        out.append(f"{d:%Y-%m-%d} at {', '.join(f'{h:02d}Z' for h in sorted(hours))}")
    return out


def region_gaps(lat: np.ndarray, lon: np.ndarray, region: Region, grid_deg: float) -> list[str]:
    """The parts of `region` (deg) outside the file's latitudes and longitudes, and a grid mismatch."""
    out = []
    lat0, lat1, lon0, lon1 = float(lat.min()), float(lat.max()), float(lon.min()), float(lon.max())
    if lat1 < region.lat_max - _TOL_DEG:
        out.append(f"north of {lat1:g} N (region to {region.lat_max:g} N)")
    if lat0 > region.lat_min + _TOL_DEG:
        out.append(f"south of {lat0:g} N (region from {region.lat_min:g} N)")
    if lon0 > region.lon_min + _TOL_DEG:
        out.append(f"west of {lon0:g} E (region from {region.lon_min:g} E)")
    if lon1 < region.lon_max - _TOL_DEG:
        out.append(f"east of {lon1:g} E (region to {region.lon_max:g} E)")
    for name, axis in (("latitude", lat), ("longitude", lon)):
        steps = np.diff(np.sort(axis))
        if steps.size and not np.allclose(steps, grid_deg, atol=_TOL_DEG):
            out.append(f"{name} spacing {np.median(steps):g} deg, not era5.grid_deg {grid_deg:g}")
    return out


def gaps(ds: xr.Dataset, region: Region, levels_hpa: Sequence[float], times: pd.DatetimeIndex,
         grid_deg: float) -> dict[str, list[str]]:
    """What `ds` (canonical ERA5) lacks of levels (hPa), times (UTC) and region (deg): {aspect: [what]}.

    Empty lists everywhere mean the dataset covers the month. A level or time present with any
    missing (NaN) value in the region counts as missing.
    """
    have_levels = ds["level"].to_numpy().astype(float)
    missing_levels = [f"{p:g} hPa" for p in sorted(levels_hpa) if not np.isclose(have_levels, p).any()]
    lat, lon = ds["latitude"].to_numpy(), ds["longitude"].to_numpy()
    out = {"levels": missing_levels, "times": time_gaps(ds["time"].to_numpy(), times),
           "region": region_gaps(lat, lon, region, grid_deg), "values": []}
    if not any(out.values()):
        sub = select(ds, region, levels_hpa, times)
        for var in ("u", "v", "z"):
            nan = np.isnan(sub[var].to_numpy())
            if nan.any():
                t = pd.Timestamp(sub["time"].to_numpy()[np.argwhere(nan)[0][0]])
                out["values"].append(f"{int(nan.sum())} missing {var} values (first at {t:%Y-%m-%d %HZ})")
    return out


def select(ds: xr.Dataset, region: Region, levels_hpa: Sequence[float], times: pd.DatetimeIndex) -> xr.Dataset:
    """The month's part of a covering canonical dataset: those levels and times, the region's grid points."""
    idx = [int(np.flatnonzero(np.isclose(ds["level"].to_numpy(), p))[0]) for p in sorted(levels_hpa, reverse=True)]
    lat, lon = ds["latitude"], ds["longitude"]
    inside = ((lat >= region.lat_min - _TOL_DEG) & (lat <= region.lat_max + _TOL_DEG))
    east = ((lon >= region.lon_min - _TOL_DEG) & (lon <= region.lon_max + _TOL_DEG))
    return ds.isel(level=idx).sel(time=times).isel(latitude=np.flatnonzero(inside.to_numpy()),
                                                   longitude=np.flatnonzero(east.to_numpy()))
