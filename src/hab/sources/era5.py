"""ERA5 on pressure levels: the monthly CDS request, its download, and the canonical reader.

`open_canonical` reads every layout in which ERA5 netCDF files exist -- the old CDS
(``time``, ``level``), the new CDS (``valid_time``, ``pressure_level``, ``expver``,
``number``) and the offline product (new layout) -- into the one form of docs/formats.md.
"""

from __future__ import annotations

import os
import sys
import time as _time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from hab.core.config import Config, ConfigError
from hab.core.io import atomic_path
from hab.core.months import days_in_month, parse_month
from hab.sources import netcdf_size
from hab.sources.retry import with_retries

CDS_HOWTO = "https://cds.climate.copernicus.eu/how-to-api"
VARIABLES = ["u_component_of_wind", "v_component_of_wind", "geopotential"]
UNITS = {"u": "m s-1", "v": "m s-1", "z": "m2 s-2"}
# spellings of those units found in CDS files (cfgrib writes "m s**-1", "m**2 s**-2")
_ACCEPTED_UNITS = {
    "u": {"m s-1", "m s**-1", "m/s", "m s^-1"},
    "v": {"m s-1", "m s**-1", "m/s", "m s^-1"},
    "z": {"m2 s-2", "m**2 s**-2", "m^2/s^2", "m2/s2", "m^2 s^-2"},
}
_RENAMES = {"valid_time": "time", "pressure_level": "level", "isobaricInhPa": "level",
            "lat": "latitude", "lon": "longitude"}


class Era5Error(ValueError):
    """An ERA5 file that cannot be used (the message names the file)."""


class CdsCredentialsError(ConfigError):
    """No CDS API key is configured (a configuration problem: the message says how to get one)."""


class CdsClient(Protocol):
    """What we use of `cdsapi.Client`."""

    def retrieve(self, name: str, request: dict[str, Any], target: str | None = None) -> object: ...


# --------------------------------------------------------------------------- request and download


def request_for_month(cfg: Config, month: str) -> dict[str, Any]:
    """The CDS request (for dataset `cfg.era5.dataset`) of one month of ERA5 pressure levels.

    u, v and geopotential on the configured levels (hPa), the configured region as the CDS
    ``area`` [N, W, S, E] (deg), every day of `month` at the sounding hours (UTC), netCDF.
    """
    start, _ = parse_month(month)
    r = cfg.region
    return {
        "product_type": ["reanalysis"],
        "variable": list(VARIABLES),
        "pressure_level": [str(p) for p in sorted(cfg.era5.pressure_levels_hpa)],
        "year": [f"{start.year:04d}"],
        "month": [f"{start.month:02d}"],
        "day": [f"{d:02d}" for d in range(1, days_in_month(month) + 1)],
        "time": [f"{h:02d}:00" for h in sorted(cfg.soundings.hours_utc)],
        "area": [r.lat_max, r.lon_min, r.lat_min, r.lon_max],
        "grid": [cfg.era5.grid_deg, cfg.era5.grid_deg],
        "data_format": "netcdf",
        "download_format": "unarchived",
    }


def cds_credentials() -> tuple[str, str]:
    """(url, key) of the CDS API from CDSAPI_URL/CDSAPI_KEY or ~/.cdsapirc (CdsCredentialsError if none)."""
    from cdsapi.api import get_url_key_verify

    try:
        url, key, _verify = get_url_key_verify(None, None, None)
    except Exception as exc:  # cdsapi raises a bare Exception for a missing/incomplete ~/.cdsapirc
        rc = os.environ.get("CDSAPI_RC", "~/.cdsapirc")
        raise CdsCredentialsError(
            f"ERA5 download needs a Copernicus Climate Data Store API key, and none is configured "
            f"({exc}). Register at https://cds.climate.copernicus.eu, accept the ERA5 licence, "
            f"then write 'url: https://cds.climate.copernicus.eu/api' and 'key: <your key>' to {rc} "
            f"or set CDSAPI_URL and CDSAPI_KEY; see {CDS_HOWTO}. (Or set `source: offline`.)"
        ) from None
    return url, key


def _cds_transient(exc: BaseException) -> bool:
    from hab.sources.retry import is_transient

    if is_transient(exc):
        return True
    # cdsapi (legacy client) reports server-side trouble as a bare Exception with the reason
    msg = str(exc).lower()
    return type(exc) is Exception and any(w in msg for w in ("timed out", "temporar", "try again", "503", "502"))


def download_month(
    cfg: Config,
    month: str,
    out_path: str | Path,
    client: CdsClient | None = None,
    sleep: Callable[[float], None] = _time.sleep,
) -> Path:
    """Download one month of ERA5 (see `request_for_month`) to `out_path` (netCDF).

    Transient failures are retried `cfg.era5.retries` times with exponential backoff from
    `cfg.era5.backoff_s`. The file is written under a temporary name, checked with
    `open_canonical` (all configured levels present) and only then renamed, so an interrupted
    or bad download never leaves a file that looks complete. `client` defaults to a
    `cdsapi.Client` (CdsCredentialsError, saying how to get a key, when none is configured).
    """
    out_path = Path(out_path)
    if client is None:
        import cdsapi

        url, key = cds_credentials()
        client = cdsapi.Client(url=url, key=key, progress=False)
    request = request_for_month(cfg, month)
    with atomic_path(out_path) as tmp:

        def attempt() -> None:
            if tmp.exists():
                tmp.unlink()
            client.retrieve(cfg.era5.dataset, request, str(tmp))

        with_retries(attempt, what=f"ERA5 {month} from the CDS", retries=cfg.era5.retries,
                     backoff_s=cfg.era5.backoff_s, transient=_cds_transient, sleep=sleep)
        if not tmp.exists():
            raise Era5Error(f"ERA5 {month}: the CDS client returned without writing {out_path}")
        open_canonical(tmp, cfg.era5.pressure_levels_hpa, name=str(out_path)).close()
    print(f"ERA5 {month}: wrote {out_path} ({out_path.stat().st_size / 1e6:.1f} MB)", file=sys.stderr)
    return out_path


# --------------------------------------------------------------------------- canonical reader


def _sniff(path: Path, name: str) -> None:
    """Refuse, with a clear reason, a file that is not netCDF at all."""
    with open(path, "rb") as f:
        head = f.read(8)
    if head.startswith(b"CDF") or head.startswith(b"\x89HDF"):
        return
    if head.startswith(b"GRIB"):
        why = "it is GRIB; request data_format netcdf"
    elif head.startswith(b"PK"):
        why = "it is a zip archive; request download_format unarchived (or unzip it)"
    elif head.lstrip().startswith(b"<"):
        why = "it looks like an HTML/XML page (an error page saved as the download?)"
    elif not head:
        why = "it is empty"
    else:
        why = f"it starts with {head!r}"
    raise Era5Error(f"{name}: not a netCDF file: {why}")


def _combine_expver(ds: xr.Dataset) -> xr.Dataset:
    """Merge the ERA5 / ERA5T (expver 1 / 5) halves: at each time take the first non-missing value."""
    if "expver" in ds.dims:
        out = ds.isel(expver=0, drop=True)
        for i in range(1, ds.sizes["expver"]):
            out = out.combine_first(ds.isel(expver=i, drop=True))
        ds = out
    return ds.drop_vars("expver", errors="ignore")


def _squeeze_number(ds: xr.Dataset, name: str) -> xr.Dataset:
    if "number" in ds.dims:
        if ds.sizes["number"] != 1:
            raise Era5Error(f"{name}: {ds.sizes['number']} ensemble members; expected the reanalysis (one)")
        ds = ds.isel(number=0, drop=True)
    return ds.drop_vars("number", errors="ignore")


def _check_units(ds: xr.Dataset, name: str) -> None:
    for var, ok in _ACCEPTED_UNITS.items():
        unit = ds[var].attrs.get("units")
        if unit is None or str(unit).strip() not in ok:
            raise Era5Error(f"{name}: variable {var} has units {unit!r}; expected {UNITS[var]}")


def canonicalize(ds: xr.Dataset, levels_hpa: Sequence[float] | None = None, name: str = "dataset") -> xr.Dataset:
    """The canonical form (docs/formats.md) of an ERA5 dataset in either CDS layout.

    Dims (time, level, latitude, longitude); level in hPa sorted by decreasing pressure;
    latitude ascending; longitude ascending in [-180, 180); u, v (m s-1), z (m2 s-2) float32.
    With `levels_hpa` exactly those levels are kept, and a missing one is an error.
    """
    ds = ds.rename({k: v for k, v in _RENAMES.items() if k in ds.variables or k in ds.dims})
    ds = _squeeze_number(ds, name)
    ds = _combine_expver(ds)
    absent = [v for v in ("u", "v", "z") if v not in ds.data_vars]
    if absent:
        raise Era5Error(f"{name}: missing variable(s) {absent} (has {sorted(map(str, ds.data_vars))})")
    ds = ds[["u", "v", "z"]]
    dims = ("time", "level", "latitude", "longitude")
    for var in ("u", "v", "z"):
        if set(ds[var].dims) != set(dims):
            raise Era5Error(f"{name}: variable {var} has dims {ds[var].dims}; expected {dims}")
    _check_units(ds, name)
    have = ds["level"].to_numpy().astype(float)
    if levels_hpa is not None:
        want = np.asarray(sorted(levels_hpa), dtype=float)
        missing = [f"{w:g}" for w in want if not np.isclose(have, w).any()]
        if missing:
            raise Era5Error(f"{name}: missing pressure level(s) {missing} hPa (has {sorted(have.tolist())})")
        idx = [int(np.flatnonzero(np.isclose(have, w))[0]) for w in want]
        ds = ds.isel(level=idx)
    lon = ds["longitude"].to_numpy().astype(float)
    ds = ds.assign_coords(longitude=((lon + 180.0) % 360.0) - 180.0)
    ds = ds.sortby("time").sortby("latitude").sortby("longitude").sortby("level", ascending=False)
    for coord in ("time", "latitude", "longitude", "level"):
        if ds.indexes[coord].has_duplicates:
            raise Era5Error(f"{name}: duplicated {coord} values")
    ds = ds.transpose(*dims)
    out = xr.Dataset(
        {v: (dims, ds[v].to_numpy().astype(np.float32),
             {"units": UNITS[v], "long_name": ds[v].attrs.get("long_name", v)}) for v in ("u", "v", "z")},
        coords={
            "time": ("time", ds["time"].to_numpy().astype("datetime64[ns]"), {"long_name": "time (UTC)"}),
            "level": ("level", ds["level"].to_numpy().astype(float), {"units": "hPa", "long_name": "pressure level"}),
            "latitude": ("latitude", ds["latitude"].to_numpy().astype(float), {"units": "degrees_north"}),
            "longitude": ("longitude", ds["longitude"].to_numpy().astype(float), {"units": "degrees_east"}),
        },
        attrs={k: v for k, v in ds.attrs.items() if isinstance(v, (str, int, float))},
    )
    out["u"].attrs["standard_name"] = "eastward_wind"
    out["v"].attrs["standard_name"] = "northward_wind"
    out["z"].attrs["standard_name"] = "geopotential"
    check_plausible(out, name)
    return out


# --------------------------------------------------------------------------- plausibility

G0 = 9.80665  # m s-2, standard gravity: geopotential height = z / G0
MAX_WIND_MS = 150.0  # |u|, |v| above this are no upper-air wind (jet cores reach ~110 m/s)
FILL_THRESHOLD = 1e19  # netCDF/GRIB fill values (9.999e20) that no _FillValue attribute masked
# The ICAO standard atmosphere: geopotential height (m) at pressure (hPa), interpolated in log p.
_ISA_HPA = np.array([1013.25, 898.75, 795.0, 701.1, 616.4, 540.2, 472.2, 411.05, 356.5, 308.0, 265.0,
                     226.32, 193.99, 165.8, 141.7, 121.1, 103.5, 88.5, 75.65, 64.67, 55.29, 47.29, 40.47,
                     34.67, 29.72, 25.49, 21.88, 18.8, 16.16, 13.9, 11.97, 10.2, 5.75, 2.87, 1.49, 1.0])
_ISA_M = np.array([0, 1000, 2000, 3000, 4000, 5000, 6000, 7000, 8000, 9000, 10000, 11000, 12000, 13000, 14000,
                   15000, 16000, 17000, 18000, 19000, 20000, 21000, 22000, 23000, 24000, 25000, 26000, 27000,
                   28000, 29000, 30000, 31000, 35000, 40000, 45000, 47800], dtype=float)


def standard_height_m(pressure_hpa: ArrayLike) -> NDArray[np.float64]:
    """Geopotential height (m) of pressure levels (hPa) in the ICAO standard atmosphere (to 1 hPa)."""
    lp = np.log(np.asarray(pressure_hpa, dtype=float))
    return np.interp(-lp, -np.log(_ISA_HPA), _ISA_M)


def plausible_height_range_m(pressure_hpa: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bounds (m) of any real geopotential height at pressure levels (hPa): the standard height +-25 % +-1.5 km.

    Real heights stay within a few per cent of the standard (50 hPa: 19.5-21 km); a z written in
    metres but labelled m2 s-2 is 9.8 times too small (50 hPa: ~2.1 km) and falls far outside.
    """
    h = standard_height_m(pressure_hpa)
    return 0.75 * h - 1500.0, 1.25 * h + 1500.0


def check_plausible(ds: xr.Dataset, name: str = "dataset") -> None:
    """Refuse a canonical ERA5 dataset whose values cannot be real; `Era5Error` names file, variable and level.

    Checked: no fill values left unmasked (9.999e20 without a `_FillValue` attribute), no missing
    (NaN) values, |u| and |v| below `MAX_WIND_MS`, z / 9.80665 within `plausible_height_range_m`
    of each level (catches z in metres labelled m2 s-2), and z rising as pressure falls.
    """
    levels = ds["level"].to_numpy().astype(float)
    for var in ("u", "v", "z"):
        a = ds[var].to_numpy()
        for k, lev in enumerate(levels):
            x = a[:, k]
            fill = np.abs(x) > FILL_THRESHOLD
            if fill.any():
                raise Era5Error(
                    f"{name}: variable {var} at {lev:g} hPa holds {int(fill.sum())} fill value(s) "
                    f"({float(x[fill][0]):.4g}) that no _FillValue attribute marks as missing; the file is "
                    "incomplete or was written without its missing-value attributes")
            nan = np.isnan(x)
            if nan.any():
                raise Era5Error(f"{name}: variable {var} at {lev:g} hPa has {int(nan.sum())} missing value(s) "
                                f"of {x.size}; ERA5 on pressure levels has none (a partial download?)")
            if var in ("u", "v"):
                big = np.abs(x) >= MAX_WIND_MS
                if big.any():
                    raise Era5Error(
                        f"{name}: variable {var} at {lev:g} hPa reaches {float(x[big][0]):.4g} m/s "
                        f"({int(big.sum())} value(s) beyond +-{MAX_WIND_MS:g} m/s): no upper-air wind is that "
                        "fast (wrong unit or a corrupt file?)")
    lo, hi = plausible_height_range_m(levels)
    h = ds["z"].to_numpy() / G0
    for k, lev in enumerate(levels):
        x = h[:, k]
        bad = (x < lo[k]) | (x > hi[k])
        if bad.any():
            raise Era5Error(
                f"{name}: variable z at {lev:g} hPa gives geopotential heights {float(x.min()):.0f}..{float(x.max()):.0f} m "
                f"(z / {G0}); real ones lie in {lo[k]:.0f}..{hi[k]:.0f} m (standard {standard_height_m(lev):.0f} m). "
                "Is z in metres (geopotential height) while labelled m2 s-2? It must be geopotential (m2 s-2)")
    if levels.size > 1:
        rise = np.diff(h, axis=1) > 0  # levels by decreasing pressure: height must increase
        if not rise.all():
            k = int(np.flatnonzero(~rise.all(axis=(0, 2, 3)))[0])
            raise Era5Error(
                f"{name}: variable z does not rise from {levels[k]:g} hPa to {levels[k + 1]:g} hPa at "
                f"{int((~rise[:, k]).sum())} point(s): lower pressure must be higher up (levels mislabelled?)")


def open_canonical(
    path: str | Path, levels_hpa: Sequence[float] | None = None, name: str | None = None
) -> xr.Dataset:
    """Read an ERA5 netCDF file (old or new CDS layout) into the canonical Dataset, loaded in memory.

    `levels_hpa`: the levels (hPa) that must be present and are kept. Errors (`Era5Error`)
    name the file (`name`, default the path): not netCDF, truncated (the size its header or
    superblock implies, `hab.sources.netcdf_size`, checked before any value is read), missing
    u/v/z or levels.
    """
    path = Path(path)
    name = name or str(path)
    if not path.is_file():
        raise FileNotFoundError(f"{name}: no such ERA5 file")
    cut = netcdf_size.problem(path)  # before any value is read: a cut classic file reads as zeros
    if cut:
        raise Era5Error(f"{name}: truncated netCDF file: {cut}")
    _sniff(path, name)
    try:
        with xr.open_dataset(path, engine="netcdf4") as raw:
            raw.load()
    except (OSError, RuntimeError, ValueError, KeyError, IndexError) as exc:
        raise Era5Error(f"{name}: cannot read the netCDF file (truncated or corrupt download?): {exc}") from None
    return canonicalize(raw, levels_hpa, name)
