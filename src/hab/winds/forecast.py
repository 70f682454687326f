"""The forecast cube of one month: ERA5 on the configured pressure levels, at the synthetic cube's
times and grid, with the altitude of every level at every point and time (z / g0)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import NDArray

from hab.core.config import Config
from hab.core.geo import G0
from hab.winds.cube import open_cube
from hab.winds.synthetic import CF_CONVENTIONS, SYNTHETIC_HASH_SECTIONS, cube_coords, iso

FORECAST_HASH_SECTIONS = (*SYNTHETIC_HASH_SECTIONS, "era5")
_TOL_DEG = 1e-6


def geopotential_altitude_m(z_m2s2: NDArray[np.floating]) -> NDArray[np.float32]:
    """Geopotential height (m) of geopotential `z` (m2 s-2): z / 9.80665, as float32."""
    return (np.asarray(z_m2s2, dtype=np.float64) / G0).astype(np.float32)


def _match_axis(have: NDArray, want: NDArray, name: str, where: str) -> NDArray[np.intp]:
    """Indices into `have` (ascending) of every value of `want` (within 1e-6 deg)."""
    idx = np.clip(np.searchsorted(have, want - _TOL_DEG), 0, have.size - 1)
    bad = np.abs(have[idx] - want) > _TOL_DEG
    if bad.any():
        raise ValueError(
            f"{where}: ERA5 {name} does not contain the synthetic grid's {name}(s) "
            f"{np.round(want[bad][:5], 4).tolist()}{' ...' if bad.sum() > 5 else ''} "
            f"(ERA5 has {have[0]:.2f}..{have[-1]:.2f} deg)"
        )
    return idx


def forecast_cube(era5: xr.Dataset, synthetic: xr.Dataset, cfg: Config, where: str = "ERA5") -> xr.Dataset:
    """The forecast cube from canonical ERA5 (docs/formats.md) and the month's synthetic cube.

    Takes the configured pressure levels (hPa, by decreasing pressure), the synthetic cube's real
    times and grid, and relabels time exactly as the synthetic cube does. ValueError (naming
    `where`) when a level, a time or a grid point is missing, or a value is not finite.
    """
    levels = sorted(cfg.era5.pressure_levels_hpa, reverse=True)
    have_levels = era5["level"].values.astype(float)
    missing = [lv for lv in levels if not np.any(np.isclose(have_levels, lv))]
    if missing:
        raise ValueError(f"{where}: ERA5 lacks pressure level(s) {missing} hPa")
    real = pd.DatetimeIndex(synthetic["real_time"].values)
    era_times = pd.DatetimeIndex(era5["time"].values)
    absent = real.difference(era_times)
    if len(absent):
        raise ValueError(
            f"{where}: ERA5 lacks {len(absent)} time(s) of the synthetic cube, e.g. {[iso(t) for t in absent[:3]]}"
        )
    lat = synthetic["latitude"].values
    lon = synthetic["longitude"].values
    ilat = _match_axis(era5["latitude"].values, lat, "latitude", where)
    ilon = _match_axis(era5["longitude"].values, lon, "longitude", where)
    ilev = [int(np.flatnonzero(np.isclose(have_levels, lv))[0]) for lv in levels]
    itime = era_times.get_indexer(real)
    sub = era5[["u", "v", "z"]].isel(time=itime, level=ilev, latitude=ilat, longitude=ilon)
    arrays = {name: np.asarray(sub[name].transpose("time", "level", "latitude", "longitude").values) for name in ("u", "v", "z")}
    for name, arr in arrays.items():
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        if bad:
            raise ValueError(f"{where}: {bad} non-finite value(s) of {name!r} in the forecast subset")
    dims = ("time", "level", "latitude", "longitude")
    attrs = {
        "Conventions": CF_CONVENTIONS,
        "title": "hab forecast cube from ERA5 pressure levels",
        "source": synthetic.attrs.get("source", cfg.source),
        "stations_used": synthetic.attrs["stations_used"],
        "filled_from_previous": synthetic.attrs["filled_from_previous"],
        "timewarp_hours": float(synthetic.attrs["timewarp_hours"]),
        "config_hash": cfg.hash(*FORECAST_HASH_SECTIONS),
        "synthetic_config_hash": synthetic.attrs["config_hash"],
    }
    if "month" in synthetic.attrs:
        attrs["month"] = synthetic.attrs["month"]
    return xr.Dataset(
        data_vars={
            "u": (dims, arrays["u"].astype(np.float32),
                  {"units": "m s-1", "standard_name": "eastward_wind", "long_name": "eastward wind component"}),
            "v": (dims, arrays["v"].astype(np.float32),
                  {"units": "m s-1", "standard_name": "northward_wind", "long_name": "northward wind component"}),
            "altitude": (
                dims,
                geopotential_altitude_m(arrays["z"]),
                {"units": "m", "standard_name": "geopotential_height",
                 "long_name": "geopotential height of the pressure level (z / 9.80665)"},
            ),
        },
        coords=cube_coords(real, float(synthetic.attrs["timewarp_hours"]), lat, lon)
        | {"level": ("level", np.asarray(levels, dtype=np.float64),
                     {"units": "hPa", "standard_name": "air_pressure", "long_name": "pressure level", "axis": "Z",
                      "positive": "down"})},
        attrs=attrs,
    )


def build_forecast_cube(era5_path: str | Path, synthetic_path: str | Path, cfg: Config) -> xr.Dataset:
    """The forecast cube from `data/raw/era5/{month}.nc` and `results/winds/synthetic/{month}.zarr`."""
    from hab.sources.era5 import open_canonical

    synthetic = open_cube(synthetic_path, kind="synthetic", load=False)
    era5 = open_canonical(era5_path, levels_hpa=list(cfg.era5.pressure_levels_hpa))
    try:
        return forecast_cube(era5, synthetic, cfg, where=str(era5_path))
    finally:
        era5.close()
        synthetic.close()
