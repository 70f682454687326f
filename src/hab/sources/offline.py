"""The offline source: the ERA5 and sounding products of the nature run, in the real formats.

Two products are sampled from `hab.sources.nature.NatureRun` (the observing-system
simulation described in docs/offline-source.md):

- `write_era5_month`: a netCDF file in the new CDS layout (valid_time, pressure_level,
  latitude descending, longitude; coords number and expver; u, v, z float32), made from the
  reanalysis-like view of the nature run (smoothed, own errors, a bias);
- `sounding_csv_text`: one ascent as the text of the current University of Wyoming CSV
  service (m/s, blank = missing, `time` = launch time), or None for a missing ascent.

Both are deterministic from the config's seed: the same config gives byte-identical output.
A share `offline.sounding_quirk_rate` of the ascents carries one flaw of real archives
(`add_quirk`), so that the offline pipeline runs the level QC that real data need.

Why one module of ~390 lines: each product is the nature run written in one real service's
format, and the soundings' quirks edit that format's text; splitting them would spread one
format over several modules.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import NDArray

from hab.core.config import Config, OfflineConfig, Region, Station
from hab.core.geo import G0, wind_direction_from_deg
from hab.core.io import atomic_path
from hab.core.months import month_times
from hab.core.rng import generator
from hab.sources.nature import M_PER_DEG, NatureRun

UWYO_CSV_HEADER = (
    "time,longitude,latitude,pressure_hPa,geopotential height_m,temperature_C,"
    "dew point temperature_C,ice point temperature_C,relative humidity_%,humidity wrt ice_%,"
    "mixing ratio_g/kg,wind direction_degree,wind speed_m/s"
)
MANDATORY_HPA = (1000, 925, 850, 700, 500, 400, 300, 250, 200, 150, 100, 70, 50, 30, 20, 10, 7, 5, 3, 2, 1)
FOOT_M = 0.3048
# Shape of the reported levels (calibrated on the TUS September 2019 fixture: ~140 levels per
# ascent, ~41 between 15 and 25 km, median spacing ~200 m there).
FOOT_LEVEL_KEEP = 0.55  # share of the 1000-ft wind levels that an ascent reports
SIGNIFICANT_LEVEL_SPACING_M = 450.0  # mean distance between significant levels (Poisson)
LAUNCH_OFFSET_MIN = (-60.0, 6.0)  # launch time relative to nominal: mean, sd (minutes)
ASCENT_RATE_SD_MS = 0.4
TEMPERATURE_NOISE_K = 0.2
TOP_WIND_MISSING_PROB = 0.3  # UWyo often reports no wind at the last level


# --- the nature run and its reanalysis view, cached per month ------------------------------
@lru_cache(maxsize=8)
def _nature(seed: int, month: str, region: Region, anomaly_scale_ms: float, n_modes: int) -> NatureRun:
    return NatureRun.for_month(seed, month, region, anomaly_scale_ms, n_modes)


def nature_run(cfg: Config, month: str) -> NatureRun:
    """The (cached) nature run of `month` for this config."""
    return _nature(cfg.seed, month, cfg.region, cfg.offline.anomaly_scale_ms, cfg.offline.n_modes)


@lru_cache(maxsize=8)
def _reanalysis(seed: int, month: str, region: Region, anomaly_scale_ms: float, n_modes: int,
                era5_items: tuple[tuple[str, float], ...]) -> NatureRun:
    offline = OfflineConfig(anomaly_scale_ms=anomaly_scale_ms, n_modes=n_modes, **dict(era5_items))
    return _nature(seed, month, region, anomaly_scale_ms, n_modes).reanalysis(seed, offline)


def era5_view(cfg: Config, month: str) -> NatureRun:
    """The (cached) reanalysis-like view of the nature run of `month`."""
    o = cfg.offline
    items = (("era5_bias_ms", o.era5_bias_ms), ("era5_error_ms", o.era5_error_ms),
             ("era5_vertical_cutoff_m", o.era5_vertical_cutoff_m),
             ("era5_horizontal_cutoff_km", o.era5_horizontal_cutoff_km))
    return _reanalysis(cfg.seed, month, cfg.region, o.anomaly_scale_ms, o.n_modes, items)


# --- ERA5 -----------------------------------------------------------------------------------
def grid_axis(lo: float, hi: float, step: float) -> NDArray[np.float64]:
    """Ascending grid lo, lo + step, ... <= hi (deg), rounded to 6 decimals."""
    n = int(np.floor((hi - lo) / step + 1e-9))
    return np.round(lo + step * np.arange(n + 1), 6)


_VAR_ATTRS = {
    "z": {"GRIB_paramId": 129, "GRIB_shortName": "z", "GRIB_name": "Geopotential", "GRIB_units": "m**2 s**-2",
          "GRIB_cfName": "geopotential", "GRIB_cfVarName": "z", "long_name": "Geopotential",
          "units": "m**2 s**-2", "standard_name": "geopotential"},
    "u": {"GRIB_paramId": 131, "GRIB_shortName": "u", "GRIB_name": "U component of wind", "GRIB_units": "m s**-1",
          "GRIB_cfName": "eastward_wind", "GRIB_cfVarName": "u", "long_name": "U component of wind",
          "units": "m s**-1", "standard_name": "eastward_wind"},
    "v": {"GRIB_paramId": 132, "GRIB_shortName": "v", "GRIB_name": "V component of wind", "GRIB_units": "m s**-1",
          "GRIB_cfName": "northward_wind", "GRIB_cfVarName": "v", "long_name": "V component of wind",
          "units": "m s**-1", "standard_name": "northward_wind"},
}


def era5_dataset(cfg: Config, month: str) -> xr.Dataset:
    """The offline ERA5 month as an xarray Dataset in the new CDS layout (not yet written).

    Dims (valid_time, pressure_level, latitude, longitude): pressure levels (hPa) decreasing,
    latitude decreasing (deg N), longitude increasing (deg E), every day of the month at the
    sounding hours (UTC); u, v (m s**-1) and z (m**2 s**-2) float32.
    """
    view = era5_view(cfg, month)
    r = cfg.region
    levels = np.array(sorted(set(cfg.era5.pressure_levels_hpa), reverse=True), dtype=np.float64)
    lats = grid_axis(r.lat_min, r.lat_max, cfg.era5.grid_deg)[::-1]
    lons = grid_axis(r.lon_min, r.lon_max, cfg.era5.grid_deg)
    times = month_times(month, cfg.soundings.hours_utc)
    f = view.on_pressure_grid(levels, lats, lons, view.seconds(times))
    dims = ("valid_time", "pressure_level", "latitude", "longitude")
    data = {
        "z": (f["height_m"] * G0).astype(np.float32),
        "u": f["u"].astype(np.float32),
        "v": f["v"].astype(np.float32),
    }
    ds = xr.Dataset(
        {k: (dims, a, _VAR_ATTRS[k]) for k, a in data.items()},
        coords={
            "number": ((), np.int64(0), {"long_name": "ensemble member numerical id", "units": "1",
                                         "standard_name": "realization"}),
            "valid_time": ("valid_time", times.values.astype("datetime64[ns]"),
                           {"long_name": "time", "standard_name": "time"}),
            "pressure_level": ("pressure_level", levels,
                               {"long_name": "pressure", "units": "hPa", "positive": "down",
                                "stored_direction": "decreasing", "standard_name": "air_pressure"}),
            "latitude": ("latitude", lats, {"units": "degrees_north", "standard_name": "latitude",
                                            "long_name": "latitude", "stored_direction": "decreasing"}),
            "longitude": ("longitude", lons, {"units": "degrees_east", "standard_name": "longitude",
                                              "long_name": "longitude"}),
            "expver": ("valid_time", np.array(["0001"] * len(times), dtype=object), {}),
        },
        attrs={
            "Conventions": "CF-1.7",
            "institution": "hab offline observing-system simulation (ERA5-like, not ECMWF data)",
            "source": "hab.sources.offline",
            "history": (f"hab offline ERA5-like product of the nature run, month {month}, seed {cfg.seed}, "
                        f"config {cfg.hash('seed', 'region', 'era5', 'soundings', 'offline')}"),
        },
    )
    return ds


def write_era5_month(cfg: Config, month: str, path: str | Path) -> None:
    """Write the offline ERA5 month (new CDS layout netCDF-4) to `path`, atomically.

    Byte-identical for the same config (no timestamps are stored).
    """
    ds = era5_dataset(cfg, month)
    shape = tuple(ds.sizes[d] for d in ("valid_time", "pressure_level", "latitude", "longitude"))
    chunks = (1, *shape[1:])
    enc: dict[str, dict] = {
        k: {"dtype": "float32", "zlib": True, "complevel": 1, "shuffle": True, "chunksizes": chunks,
            "_FillValue": np.float32(np.nan)}
        for k in ("z", "u", "v")
    }
    enc["valid_time"] = {"dtype": "int64", "units": "seconds since 1970-01-01", "calendar": "proleptic_gregorian"}
    for c in ("pressure_level", "latitude", "longitude", "number"):
        enc[c] = {"_FillValue": None}
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=enc)


# --- soundings ------------------------------------------------------------------------------
def missing_fraction(offline: OfflineConfig, station_id: str) -> float:
    """Share of missing ascents of a station (per-station override, else the default)."""
    return float(offline.station_missing_fraction.get(station_id, offline.missing_ascent_fraction))


@dataclass(frozen=True, eq=False)
class Ascent:
    """One simulated ascent, a row per reported level (heights strictly increasing)."""

    launch_time: pd.Timestamp
    lat: float  # of the station (deg)
    lon: float
    pressure_hpa: NDArray[np.float64]
    height_m: NDArray[np.int64]
    temperature_c: NDArray[np.float64]
    dewpoint_c: NDArray[np.float64]
    frostpoint_c: NDArray[np.float64]
    rh_pct: NDArray[np.float64]
    rh_ice_pct: NDArray[np.float64]
    mixing_ratio_gkg: NDArray[np.float64]
    u_ms: NDArray[np.float64]
    v_ms: NDArray[np.float64]
    wind_missing: NDArray[np.bool_]


def _report_heights(rng: np.random.Generator, z0: float, top: float, mandatory_m: NDArray) -> NDArray[np.int64]:
    """Heights (m, integers, strictly increasing) of the levels an ascent from z0 to top reports:
    the surface, mandatory levels, a share of the 1000-ft levels, random significant levels, the top."""
    mand = mandatory_m[(mandatory_m > z0) & (mandatory_m < top)]
    kft = 1000.0 * FOOT_M
    feet = kft * np.arange(np.ceil(z0 / kft), np.floor(top / kft) + 1)
    feet = feet[rng.random(len(feet)) < FOOT_LEVEL_KEEP]
    n_sig = rng.poisson((top - z0) / SIGNIFICANT_LEVEL_SPACING_M)
    sig = rng.uniform(z0, top, n_sig)
    others = np.concatenate([feet, sig])
    if len(mand):  # nothing within 5 m of a mandatory level, whose pressure is reported exactly
        others = others[np.min(np.abs(others[:, None] - mand[None, :]), axis=1) >= 5.0]
    z = np.concatenate([[z0], mand, others, [top]])
    return np.unique(np.round(z).astype(np.int64))


def _sat_vapour_hpa(t_c: NDArray, ice: bool = False) -> NDArray:
    """Saturation vapour pressure (hPa) over water (Bolton 1980) or ice (Magnus, Alduchov-Eskridge)."""
    a, b = (22.46, 272.62) if ice else (17.67, 243.5)
    return 6.112 * np.exp(a * t_c / (b + t_c))


def _saturation_point_c(e_hpa: NDArray, ice: bool = False) -> NDArray:
    """Dew point (over water) or frost point (over ice) in deg C of vapour pressure e (hPa)."""
    a, b = (22.46, 272.62) if ice else (17.67, 243.5)
    x = np.log(e_hpa / 6.112)
    return b * x / (a - x)


def _relative_humidity(rng: np.random.Generator, z: NDArray, tropopause_m: float) -> NDArray:
    """A random but smooth relative-humidity profile (%): moist troposphere, dry stratosphere."""
    l1, l2 = rng.uniform(3000, 8000), rng.uniform(800, 2000)
    p1, p2 = rng.uniform(0, 2 * np.pi, 2)
    trop = 45 + 25 * np.sin(2 * np.pi * z / l1 + p1) + 15 * np.sin(2 * np.pi * z / l2 + p2)
    strat = rng.uniform(1.0, 4.0)
    w = np.clip((z - tropopause_m) / 1500.0, 0.0, 1.0)
    return np.clip((1 - w) * trop + w * strat, 1.0, 98.0)


def simulate_ascent(nature: NatureRun, station: Station, time: pd.Timestamp, offline: OfflineConfig,
                    rng: np.random.Generator) -> Ascent:
    """Sample the nature run along one radiosonde ascent from `station` for nominal `time` (UTC).

    The balloon is launched about an hour before the nominal time, rises at ~ascent_rate_ms
    to a burst height drawn from N(burst_height_mean_m, burst_height_sd_m), drifts with the
    wind, and reports winds with noise of `sounding_noise_ms` per component.
    """
    launch = time + pd.Timedelta(minutes=float(np.clip(np.round(rng.normal(*LAUNCH_OFFSET_MIN)), -90, -35)))
    t_launch = float(nature.seconds(launch)[0])
    z0 = float(station.elevation_m)
    top = float(np.clip(rng.normal(offline.burst_height_mean_m, offline.burst_height_sd_m), z0 + 2000.0, 40000.0))
    rate = max(2.0, rng.normal(offline.ascent_rate_ms, ASCENT_RATE_SD_MS))
    mandatory_m = nature.geopotential_height(np.array(MANDATORY_HPA, dtype=float), station.lat, station.lon, t_launch)
    z = _report_heights(rng, z0, top, mandatory_m).astype(float)
    t = t_launch + (z - z0) / rate
    # drift: winds along the vertical at the station, then once more along the displaced path
    zeta, st = nature.at_heights(z, station.lat, station.lon, t)
    dt = np.diff(t)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (st.u[1:] + st.u[:-1]) * dt)])
    y = np.concatenate([[0.0], np.cumsum(0.5 * (st.v[1:] + st.v[:-1]) * dt)])
    lat = station.lat + y / M_PER_DEG
    lon = station.lon + x / (M_PER_DEG * np.cos(np.radians(lat)))
    zeta, st = nature.at_heights(z, lat, lon, t)
    p = nature.climate.pressure_of_zeta(zeta)
    # a mandatory level is reported at its exact pressure
    mand = np.array(MANDATORY_HPA, dtype=float)
    i_m = np.searchsorted(z, np.round(mandatory_m))
    ok = (i_m < len(z)) & (z[np.minimum(i_m, len(z) - 1)] == np.round(mandatory_m))
    p[i_m[ok]] = mand[ok]
    temp_c = nature.temperature(zeta, lat, lon, t, st) - 273.15 + rng.normal(0.0, TEMPERATURE_NOISE_K, len(z))
    rh = _relative_humidity(rng, z, nature.climate.tropopause_m)
    e = rh / 100.0 * _sat_vapour_hpa(temp_c)
    noise = rng.normal(0.0, offline.sounding_noise_ms, (2, len(z)))
    wind_missing = np.zeros(len(z), dtype=bool)
    wind_missing[-1] = rng.random() < TOP_WIND_MISSING_PROB
    return Ascent(
        launch_time=launch,
        lat=station.lat,
        lon=station.lon,
        pressure_hpa=p,
        height_m=z.astype(np.int64),
        temperature_c=temp_c,
        dewpoint_c=_saturation_point_c(e),
        frostpoint_c=_saturation_point_c(e, ice=True),
        rh_pct=rh,
        rh_ice_pct=100.0 * e / _sat_vapour_hpa(temp_c, ice=True),
        mixing_ratio_gkg=622.0 * e / (p - e),
        u_ms=st.u + noise[0],
        v_ms=st.v + noise[1],
        wind_missing=wind_missing,
    )


def _r(a: NDArray, decimals: int) -> list[float]:
    """Rounded values as Python floats, without negative zeros."""
    return (np.round(a, decimals) + 0.0).tolist()


def format_uwyo_csv(ascent: Ascent) -> str:
    """The ascent as the text of the current UWyo CSV service (header + one line per level)."""
    speed = np.round(np.hypot(ascent.u_ms, ascent.v_ms), 1)
    direction = np.round(wind_direction_from_deg(ascent.u_ms, ascent.v_ms)).astype(np.int64) % 360
    direction[speed == 0.0] = 0
    prefix = f"{ascent.launch_time:%Y-%m-%d %H:%M:%S},{ascent.lon:.4f},{ascent.lat:.4f},"
    cols = zip(
        _r(ascent.pressure_hpa, 1), ascent.height_m.tolist(), _r(ascent.temperature_c, 1),
        _r(ascent.dewpoint_c, 1), _r(ascent.frostpoint_c, 1),
        np.round(ascent.rh_pct).astype(np.int64).tolist(), np.round(ascent.rh_ice_pct).astype(np.int64).tolist(),
        _r(ascent.mixing_ratio_gkg, 2), direction.tolist(), (speed + 0.0).tolist(), ascent.wind_missing.tolist(),
    )
    lines = [UWYO_CSV_HEADER]
    for p, h, t, td, tf, rh, rhi, w, d, s, miss in cols:
        wind = "   ,    " if miss else "%3d,%4.1f" % (d, s)
        lines.append(prefix + "%6.1f,%5d,%5.1f,%5.1f,%5.1f,%3d,%3d,%5.2f," % (p, h, t, td, tf, rh, rhi, w) + wind)
    return "\n".join(lines) + "\n"


# --- quirks: the flaws of real archives, so that the offline demo runs the level QC ---------
QUIRKS = ("duplicate", "step_back", "descent", "sentinel", "wind_spike", "early_burst")
SENTINEL_PRESSURE_HPA = 9999.9  # the pressure Iowa State's bulk responses give a wind-only level
SPIKE_SPEED_MS = 199.9  # a telemetry glitch: faster than any upper-air wind
EARLY_BURST_M = 12000.0  # the balloon bursts below the flight layer


def _with_height(line: str, height_m: int) -> str:
    """A UWyo CSV data line with its height field (the 5th) replaced, in the service's width."""
    fields = line.split(",")
    fields[4] = "%5d" % height_m
    return ",".join(fields)


def add_quirk(text: str, kind: str, rng: np.random.Generator) -> str:
    """The UWyo CSV text of one ascent with one flaw of a real archive (`QUIRKS`), placed by `rng`.

    Every flaw leaves the other levels as they were, and the level QC (`hab.sources.qc`) undoes
    it: ``duplicate`` repeats a level (merged); ``step_back`` adds, near the top, a level at the
    previous pressure 10-60 m lower (not rising); ``descent`` appends 3-8 levels of the descent
    after burst; ``sentinel`` adds a wind-only level with the pressure `SENTINEL_PRESSURE_HPA`;
    ``wind_spike`` sets one level's speed to `SPIKE_SPEED_MS` (wind blanked); ``early_burst`` cuts
    the ascent at `EARLY_BURST_M` (rejected: its top is below the flight layer).
    """
    header, *rows = text.rstrip("\n").split("\n")
    n = len(rows)
    heights = [int(r.split(",")[4]) for r in rows]
    if kind == "duplicate":
        k = int(rng.integers(1, n - 1))
        rows.insert(k + 1, rows[k])
    elif kind == "step_back":
        k = int(rng.integers(max(1, int(0.8 * n)), n - 1))
        rows.insert(k + 1, _with_height(rows[k], heights[k] - int(rng.integers(10, 61))))
    elif kind == "descent":
        m = int(rng.integers(3, 9))
        rows.extend(_with_height(rows[n - 1 - j], heights[n - 1 - j] - 7) for j in range(1, m + 1))
    elif kind == "sentinel":
        k = int(rng.integers(1, n - 2))
        fields = rows[k].split(",")
        fields[3] = "%6.1f" % SENTINEL_PRESSURE_HPA
        fields[4] = "%5d" % ((heights[k] + heights[k + 1]) // 2)
        fields[5:11] = [""] * 6
        rows.insert(k + 1, ",".join(fields))
    elif kind == "wind_spike":
        k = int(rng.integers(1, n - 1))
        fields = rows[k].split(",")
        fields[12] = "%4.1f" % SPIKE_SPEED_MS
        rows[k] = ",".join(fields)
    elif kind == "early_burst":
        rows = [r for r, h in zip(rows, heights, strict=True) if h < EARLY_BURST_M] or rows[:2]
    else:
        raise ValueError(f"unknown sounding quirk {kind!r}; choose one of {', '.join(QUIRKS)}")
    return "\n".join([header, *rows]) + "\n"


def sounding_quirk(rate: float, rng: np.random.Generator) -> str | None:
    """The quirk of one ascent (a `QUIRKS` name) with probability `rate`, else None; no draw at rate 0."""
    if rate <= 0.0 or rng.random() >= rate:
        return None
    return QUIRKS[int(rng.integers(len(QUIRKS)))]


def sounding_csv_text(cfg: Config, station: Station, time: pd.Timestamp) -> str | None:
    """One offline ascent of `station` at nominal `time` (UTC) as UWyo CSV text; None if missing.

    Deterministic from (cfg.seed, station id, time): the same config gives the same text. A share
    `offline.sounding_quirk_rate` of the ascents gets one quirk (`add_quirk`), drawn from a
    generator of its own, so the ascent itself is the same with or without it.
    """
    time = pd.Timestamp(time)
    if time.tzinfo is not None:
        time = time.tz_convert("UTC").tz_localize(None)
    rng = generator(cfg.seed, "sounding", station.id, time.isoformat())
    if rng.random() < missing_fraction(cfg.offline, station.id):
        return None
    month = f"{time.year:04d}-{time.month:02d}"
    text = format_uwyo_csv(simulate_ascent(nature_run(cfg, month), station, time, cfg.offline, rng))
    quirk_rng = generator(cfg.seed, "sounding quirk", station.id, time.isoformat())
    kind = sounding_quirk(cfg.offline.sounding_quirk_rate, quirk_rng)
    return text if kind is None else add_quirk(text, kind, quirk_rng)


def ascent_frames(cfg: Config, station: Station, times: Sequence[pd.Timestamp]) -> list[pd.DataFrame]:
    """The offline ascents of `station` at nominal `times` (UTC) as canonical frames, through the same
    parser and level QC as a downloaded response (`hab.sources.uwyo.parse_csv_text`); the ascents the
    source leaves missing or the QC rejects are left out."""
    from hab.sources.soundings import RejectedAscent
    from hab.sources.uwyo import parse_csv_text

    out = []
    for t in times:
        text = sounding_csv_text(cfg, station, t)
        if text is None:
            continue
        try:
            out.append(parse_csv_text(text, station, t))
        except RejectedAscent:
            continue
    return out
