"""The synthetic wind cube of one month, built from the month's canonical sounding CSVs.

Pipeline (docs/synthetic-winds.md): bin every ascent onto the altitude levels
(hab.winds.binning), nearest-station fields per level and time (hab.winds.horizontal), Gaussian
smoothing per level (hab.winds.smoothing), then the time axis: one snapshot per nominal sounding
time, relabelled `timewarp_hours` apart, a time without any usable ascent repeating the previous
snapshot.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from numpy.typing import NDArray

from hab.core.config import Config
from hab.core.io import check_file_not_cut
from hab.core.months import month_times
from hab.core.progress import progress as progress_bar
from hab.winds.binning import altitude_levels, bin_ascent
from hab.winds.horizontal import grid_axes, nearest_from_order, station_order
from hab.winds.smoothing import sigma_cells, smooth_fields

log = logging.getLogger(__name__)

# The config sections a synthetic cube depends on (its `config_hash` attribute).
SYNTHETIC_HASH_SECTIONS = ("source", "seed", "region", "stations", "soundings", "offline", "winds")
ASCENT_COLUMNS = ("height_m", "u_ms", "v_ms")


@dataclass(frozen=True)
class Ascent:
    """One ascent's wind profile: heights (m), u and v (m/s); `where` names its file."""

    station: str
    time: pd.Timestamp
    height_m: NDArray[np.float64]
    u_ms: NDArray[np.float64]
    v_ms: NDArray[np.float64]
    where: str = ""


def iso(t: pd.Timestamp | np.datetime64) -> str:
    """A UTC time as `YYYY-MM-DDTHH:MM:SS` (the keys of the JSON attributes)."""
    return pd.Timestamp(t).strftime("%Y-%m-%dT%H:%M:%S")


CF_CONVENTIONS = "CF-1.10"


def warped_times(real_times: pd.DatetimeIndex, timewarp_hours: float) -> pd.DatetimeIndex:
    """Simulation times: the first real time plus k * `timewarp_hours` (h) for snapshot k."""
    if len(real_times) == 0:
        return pd.DatetimeIndex([])
    step = pd.Timedelta(hours=timewarp_hours)
    return pd.DatetimeIndex(real_times[0] + step * np.arange(len(real_times)))


def fill_missing_snapshots(usable: NDArray[np.bool_]) -> tuple[NDArray[np.intp], list[int], list[int]]:
    """Source snapshot index for every time, given which times have a usable ascent.

    A time without one takes the previous usable snapshot; leading times before the first usable
    one take the first usable snapshot (there is no previous one). Returns (source index per time,
    times filled from a previous snapshot, times filled from a later one). ValueError when no time
    is usable.
    """
    usable = np.asarray(usable, dtype=bool)
    if not usable.any():
        raise ValueError("no time has a usable ascent")
    idx = np.where(usable, np.arange(usable.size), -1)
    prev = np.maximum.accumulate(idx)
    first = int(np.flatnonzero(usable)[0])
    src = np.where(prev >= 0, prev, first)
    from_prev = [int(i) for i in np.flatnonzero(~usable & (prev >= 0))]
    from_next = [int(i) for i in np.flatnonzero(~usable & (prev < 0))]
    return src.astype(np.intp), from_prev, from_next


def extend_to_empty_levels(have_level: NDArray[np.bool_]) -> NDArray[np.intp]:
    """For each level, the nearest level (by index; lower on ties) that has any station value."""
    good = np.flatnonzero(have_level)
    if good.size == 0:
        raise ValueError("no level has a value")
    pos = np.searchsorted(good, np.arange(have_level.size))
    lo = good[np.clip(pos - 1, 0, good.size - 1)]
    hi = good[np.clip(pos, 0, good.size - 1)]
    k = np.arange(have_level.size)
    return np.where(np.abs(k - lo) <= np.abs(hi - k), lo, hi).astype(np.intp)


def synthetic_cube(ascents: Iterable[Ascent], times: pd.DatetimeIndex, cfg: Config) -> xr.Dataset:
    """The synthetic cube (u, v in m/s) from binned ascents, for the nominal `times` (UTC).

    Stations are those of `cfg.stations` (their configured coordinates). Raises ValueError for an
    ascent of an unknown station or at a time not in `times`, and when no ascent is usable.
    """
    w = cfg.winds
    levels = altitude_levels(w)
    lat, lon = grid_axes(cfg.region, w.grid_deg)
    st_ids = [s.id for s in cfg.stations]
    st_index = {s: i for i, s in enumerate(st_ids)}
    t_index = {pd.Timestamp(t): i for i, t in enumerate(times)}
    binned = np.full((len(times), len(st_ids), levels.size, 2), np.nan)
    for a in ascents:
        if a.station not in st_index:
            raise ValueError(f"{a.where or a.station}: station {a.station!r} is not in the config's stations")
        ti = t_index.get(pd.Timestamp(a.time))
        if ti is None:
            raise ValueError(f"{a.where or a.station}: time {a.time} is not a nominal sounding time of the month")
        u, v = bin_ascent(a.height_m, a.u_ms, a.v_ms, levels, where=a.where or f"{a.station} {a.time}")
        binned[ti, st_index[a.station], :, 0] = u
        binned[ti, st_index[a.station], :, 1] = v
    return _cube_from_binned(binned, times, levels, lat, lon, cfg)


def _cube_from_binned(
    binned: NDArray[np.float64],
    times: pd.DatetimeIndex,
    levels: NDArray[np.float64],
    lat: NDArray[np.float64],
    lon: NDArray[np.float64],
    cfg: Config,
) -> xr.Dataset:
    """Horizontal fill, smoothing and time axis from binned profiles (time, station, level, 2)."""
    w = cfg.winds
    st_ids = [s.id for s in cfg.stations]
    st_lat = np.array([s.lat for s in cfg.stations])
    st_lon = np.array([s.lon for s in cfg.stations])
    have = np.isfinite(binned).all(axis=3)  # (time, station, level)
    usable = have.any(axis=(1, 2))
    if not usable.any():
        raise ValueError(
            f"no usable ascent in {len(times)} times from {iso(times[0])} to {iso(times[-1])}: "
            "no station has a wind measurement inside "
            f"{w.altitude_min_m:.0f}..{w.altitude_max_m:.0f} m"
        )
    src, from_prev, from_next = fill_missing_snapshots(usable)
    if w.smoothing_sigma_cells is not None:  # the authors' form: the same number of cells on both axes
        sig = (float(w.smoothing_sigma_cells), float(w.smoothing_sigma_cells))
    else:
        sig = sigma_cells(w.smoothing_sigma_km, w.grid_deg, 0.5 * (cfg.region.lat_min + cfg.region.lat_max))

    order = station_order(st_lat, st_lon, lat, lon)
    shape = (len(times), levels.size, lat.size, lon.size)
    u_out = np.empty(shape, dtype=np.float32)
    v_out = np.empty(shape, dtype=np.float32)
    stations_used: dict[str, list[str]] = {}
    extrapolated: dict[str, list[float]] = {}
    for ti in np.flatnonzero(usable):
        key = iso(times[ti])
        used = np.flatnonzero(have[ti].any(axis=1))
        stations_used[key] = [st_ids[i] for i in used]
        have_level = have[ti][used].any(axis=0)
        fields = np.empty((levels.size, 2, lat.size, lon.size))
        good = np.flatnonzero(have_level)
        fields[good] = nearest_from_order(binned[ti][:, good], order, (lat.size, lon.size))
        if not have_level.all():
            # Levels above (below) every station's ascent take the nearest level with data.
            nearest = extend_to_empty_levels(have_level)
            fields = fields[nearest]
            extrapolated[key] = [float(levels[i]) for i in np.flatnonzero(~have_level)]
        smooth = smooth_fields(fields, sig)
        u_out[ti] = smooth[:, 0]
        v_out[ti] = smooth[:, 1]
    for ti in from_prev + from_next:
        u_out[ti] = u_out[src[ti]]
        v_out[ti] = v_out[src[ti]]
        stations_used[iso(times[ti])] = []
    if from_prev or from_next:
        log.warning(
            "%d time(s) without a usable ascent repeat the previous snapshot: %s",
            len(from_prev) + len(from_next),
            [iso(times[i]) for i in from_prev + from_next],
        )
    if not (np.isfinite(u_out).all() and np.isfinite(v_out).all()):  # pragma: no cover - invariant
        raise AssertionError("synthetic cube has non-finite values")

    attrs = {
        "Conventions": CF_CONVENTIONS,
        "title": "hab synthetic wind cube from radiosonde ascents",
        "source": cfg.source,
        "stations_used": json.dumps(dict(sorted(stations_used.items()))),
        "filled_from_previous": json.dumps([iso(times[i]) for i in from_prev]),
        "filled_from_next": json.dumps([iso(times[i]) for i in from_next]),
        "levels_extrapolated": json.dumps(extrapolated),
        "timewarp_hours": float(w.timewarp_hours),
        "smoothing_sigma_km": float(w.smoothing_sigma_km),
        "smoothing_sigma_cells": json.dumps([float(sig[0]), float(sig[1])]),
        "config_hash": cfg.hash(*SYNTHETIC_HASH_SECTIONS),
    }
    return xr.Dataset(
        data_vars={
            "u": (("time", "altitude", "latitude", "longitude"), u_out, _wind_attrs("eastward")),
            "v": (("time", "altitude", "latitude", "longitude"), v_out, _wind_attrs("northward")),
        },
        coords=cube_coords(times, w.timewarp_hours, lat, lon)
        | {"altitude": ("altitude", levels, {"units": "m", "standard_name": "altitude", "axis": "Z",
                                             "long_name": "altitude above mean sea level", "positive": "up"})},
        attrs=attrs,
    )


def _wind_attrs(direction: str) -> dict[str, str]:
    return {"units": "m s-1", "standard_name": f"{direction}_wind", "long_name": f"{direction} wind component"}


def cube_coords(
    real_times: pd.DatetimeIndex | Sequence[np.datetime64], timewarp_hours: float, lat: NDArray, lon: NDArray
) -> dict[str, tuple]:
    """The time (warped), real_time, latitude and longitude coordinates shared by both cubes."""
    real = pd.DatetimeIndex(real_times)
    warped = {"standard_name": "time", "axis": "T", "long_name": "simulation time (warped)", "warped": 1,
              "comment": f"warped simulation time, not real time: snapshot k is at the first real time plus "
                         f"k * {timewarp_hours:g} h (timewarp_hours); its real UTC time is the coordinate real_time"}
    return {
        "time": ("time", warped_times(real, timewarp_hours).values, warped),
        "real_time": ("time", real.values, {"standard_name": "time", "long_name": "real UTC time of the snapshot"}),
        "latitude": ("latitude", np.asarray(lat, dtype=np.float64),
                     {"units": "degrees_north", "standard_name": "latitude", "long_name": "latitude", "axis": "Y"}),
        "longitude": ("longitude", np.asarray(lon, dtype=np.float64),
                      {"units": "degrees_east", "standard_name": "longitude", "long_name": "longitude", "axis": "X"}),
    }


# --- I/O edge: the month's canonical CSVs -------------------------------------------------------


def read_manifest(path: str | Path) -> pd.DataFrame:
    """The month's manifest (hab.sources.soundings.read_manifest), times tz-naive UTC."""
    from hab.sources.soundings import read_manifest as read_sources_manifest

    df = read_sources_manifest(path)
    if getattr(df["time"].dt, "tz", None) is not None:
        df["time"] = df["time"].dt.tz_convert(None)
    return df


def resolve_ascent_path(manifest: Path, file: str) -> Path:
    """The CSV named in a manifest row: absolute, or relative to the manifest's folder."""
    p = Path(file)
    if p.is_absolute():
        return p
    beside = manifest.parent / p
    if beside.exists():
        return beside
    return p if p.exists() else beside


def read_ascent_columns(path: Path) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Height (m), u and v (m/s) of a canonical sounding CSV (only those columns are parsed).

    The raw stage validated the file when it wrote it (hab.sources.soundings.write_canonical);
    parsing only three columns is ~9x faster than the full validated read, which matters for the
    ~1 200 ascents of a month. bin_ascent still checks that heights strictly increase.
    """
    check_file_not_cut(path, "canonical sounding")  # a cut last row would read as a wrong value
    try:
        df = pd.read_csv(path, usecols=list(ASCENT_COLUMNS), dtype=dict.fromkeys(ASCENT_COLUMNS, "float64"),
                         engine="c")
    except ValueError as exc:
        raise ValueError(f"{path}: not a canonical sounding CSV ({exc})") from None
    return (df["height_m"].to_numpy(), df["u_ms"].to_numpy(), df["v_ms"].to_numpy())


def load_ascents(manifest_path: str | Path, progress: bool = True) -> list[Ascent]:
    """Every `ok` ascent listed in the manifest, as wind profiles."""
    manifest = Path(manifest_path)
    df = read_manifest(manifest)
    ok = df[df["status"].astype(str) == "ok"]
    for station, g in df.groupby("station", sort=False):
        status = g["status"].astype(str).value_counts()
        log.info("%s: %s ascents of station %s used, %s rejected, %s missing (of %s)", manifest.parent.name,
                 status.get("ok", 0), station, status.get("rejected", 0), status.get("missing", 0), len(g))
    out = []
    rows = zip(ok["station"].astype(str), ok["time"], ok["file"].astype(str), strict=True)
    listed = list(rows)
    for station, time, file in (progress_bar(listed, desc=f"read {manifest.parent.name}", unit="ascent")
                                if progress else listed):
        path = resolve_ascent_path(manifest, file)
        if not path.exists():
            raise FileNotFoundError(f"{manifest}: listed ascent {station} {time} file {path} does not exist")
        h, u, v = read_ascent_columns(path)
        out.append(Ascent(station, pd.Timestamp(time), h, u, v, where=str(path)))
    return out


def build_synthetic_cube(manifest_path: str | Path, month: str, cfg: Config, progress: bool = True) -> xr.Dataset:
    """The synthetic cube of `month` (YYYY-MM) from `data/raw/soundings/{month}/manifest.csv`."""
    ascents = load_ascents(manifest_path, progress=progress)
    times = month_times(month, cfg.soundings.hours_utc)
    try:
        ds = synthetic_cube(ascents, times, cfg)
    except ValueError as exc:
        raise ValueError(f"{manifest_path}: {exc}") from None
    ds.attrs["month"] = month
    return ds
