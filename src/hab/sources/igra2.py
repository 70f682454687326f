"""NOAA's Integrated Global Radiosonde Archive v2 (IGRA2): one period-of-record download per station.

IGRA2 serves each station's whole history as one zip (``data/data-por/{ID}-data.txt.zip``,
the path siphon's `IGRAUpperAir` requests; tens of MB for a long-running US site). The file
is downloaded once into the download store (`hab.sources.store`, never deleted by a rerun)
and every month is read from it. Station ids are 11 characters, ``USM000`` + the WMO number
for US sites (``USM00072274`` is Tucson), or `SoundingsConfig.igra2_ids`.

The text format (IGRA2 "igra2-data-format.txt"; the column specs siphon uses): a header line
``#ID YYYY MM DD HH RELT NUML ... LAT LON`` then NUML level lines with, by column,
pressure (Pa, 10-15), geopotential height (m, 17-21), temperature (tenths of deg C, 23-27),
dewpoint depression (tenths of deg C, 35-39), wind direction (deg, 41-45) and wind speed
(**tenths of m/s**, 47-51); -9999 missing, -8888 removed by quality control (`qc.SENTINELS`). So ``51`` is
5.1 m/s (siphon divides by 10 as we do; `tests/test_igra2.py` checks both against the fixture).
Levels without a pressure (wind levels reported by height only, listed after the pressure
levels) get one interpolated in log-pressure between the pressure levels around them, inside
the ascent only, and all levels are sorted by height; levels without a height are dropped by
the level QC of `canonical_frame` (`hab.sources.qc`), and an ascent without wind is rejected.
HOUR 99 (unknown nominal hour) ascents are not used. A download that is not a zip file is a
`ServiceFormatError` (it stops the month); a truncated ascent is rejected.
"""

from __future__ import annotations

import io
import sys
import zipfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from hab.core.config import SoundingsConfig, Station
from hab.core.errors import ConfigError
from hab.core.months import parse_month
from hab.sources import store
from hab.sources.http import SpacedGetter
from hab.sources.qc import SENTINELS
from hab.sources.soundings import NoSounding, ServiceFormatError, SoundingError, station_frame
from hab.sources.stations import UNKNOWN_WMO

SERVICE = "NOAA IGRA2"
MISSING = tuple(int(x) for x in SENTINELS["igra2"])  # -9999 missing, -8888 removed by NOAA QC
# (start, end) character columns of a level line, 0-based half-open (the format's 1-based ranges)
_LEVEL_COLUMNS = {"pressure_pa": (9, 15), "height_m": (16, 21), "temperature_dc": (22, 27),
                  "depression_dc": (34, 39), "direction_deg": (40, 45), "speed_dms": (46, 51)}


def igra2_id(station: Station, ids: Mapping[str, str] | None = None) -> str:
    """The IGRA2 id of `station`: from `ids` (ICAO id -> IGRA2 id), else ``USM000`` + WMO number."""
    if ids and station.id in ids:
        return ids[station.id]
    if station.wmo == UNKNOWN_WMO or not 0 < station.wmo < 100000:
        raise ConfigError(f"station {station.id}: no WMO number to derive its IGRA2 id from; "
                            "set soundings.igra2_ids")
    return f"USM000{station.wmo:05d}"


def por_path(site_id: str) -> str:
    """The period-of-record file of `site_id`, relative to siphon's IGRA2 endpoint."""
    return f"data/data-por/{site_id}-data.txt.zip"


def por_url(site_id: str) -> str:
    """The URL siphon's `IGRAUpperAir.request_data(time, site_id)` downloads."""
    from siphon.simplewebservice.igra2 import IGRAUpperAir

    return IGRAUpperAir().url_path(por_path(site_id))


def _int(line: str, span: tuple[int, int], where: str, level: int) -> float:
    """The integer in columns `span` of a level line; NaN when blank, -9999 or -8888."""
    text = line[span[0]:span[1]].strip()
    if not text:
        return np.nan
    try:
        x = int(text)
    except ValueError:
        raise SoundingError(f"{where}: level {level}: {text!r} in columns {span[0] + 1}-{span[1]} "
                            "is not a number") from None
    return np.nan if x in MISSING else float(x)


@dataclass(frozen=True)
class Ascent:
    """One IGRA2 sounding: nominal time, release time, position and its level lines."""

    time: pd.Timestamp
    launch_time: pd.Timestamp | None
    latitude: float
    longitude: float
    declared_levels: int
    lines: tuple[str, ...]
    problem: str = ""  # why the ascent cannot be used (e.g. truncated), "" when it can


def _header(line: str, where: str) -> tuple[pd.Timestamp | None, pd.Timestamp | None, float, float, int]:
    try:
        year, month, day, hour = int(line[13:17]), int(line[18:20]), int(line[21:23]), int(line[24:26])
        rel, numlev = int(line[27:31]), int(line[32:36])
        lat, lon = int(line[55:62]) / 1e4, int(line[63:71]) / 1e4
    except ValueError:
        raise ServiceFormatError(f"{where}: bad IGRA2 header line {line.rstrip()!r}") from None
    if hour == 99:
        return None, None, lat, lon, numlev
    time = pd.Timestamp(year=year, month=month, day=day, hour=hour)
    launch = None
    if rel not in (9999, -9999) and rel // 100 < 24 and rel % 100 < 60:
        launch = pd.Timestamp(year=year, month=month, day=day) + pd.Timedelta(hours=rel // 100, minutes=rel % 100)
        if launch - time > pd.Timedelta(hours=12):  # released late the day before (23:03 for 00Z)
            launch -= pd.Timedelta(days=1)
    return time, launch, lat, lon, numlev


def month_ascents(lines: Iterator[str], month: str, where: str) -> dict[pd.Timestamp, Ascent]:
    """The ascents of `month` (by nominal time, UTC) among the lines of a period-of-record file.

    The file is read once, in order, and only the month's blocks are kept. An ascent with fewer
    level lines than its header declares (a truncated download) is kept with its `problem`,
    a `SoundingError` when that ascent is used.
    """
    start, end = parse_month(month)
    out: dict[pd.Timestamp, Ascent] = {}
    current: list | None = None

    def close() -> None:
        if current is None:
            return
        time, launch, lat, lon, numlev, body = current
        problem = ""
        if len(body) != numlev:
            problem = (f"{where}: ascent {time:%Y-%m-%d %HZ} declares {numlev} levels, the file has "
                       f"{len(body)} (a truncated download? move the file away to download it again)")
        if time not in out or numlev > out[time].declared_levels:
            out[time] = Ascent(time, launch, lat, lon, numlev, tuple(body), problem)

    for line in lines:
        if line.startswith("#"):
            close()
            current = None
            year = line[13:17]
            if year.strip().isdigit() and int(year) > end.year:
                break
            time, launch, lat, lon, numlev = _header(line, where)
            if time is not None and start <= time < end:
                current = [time, launch, lat, lon, numlev, []]
        elif current is not None and line.strip():
            current[5].append(line)
    close()
    return out


def ascent_frame(ascent: Ascent, station: Station, where: str) -> pd.DataFrame:
    """One IGRA2 ascent as a canonical frame (Pa -> hPa, tenths -> deg C and m/s)."""
    if ascent.problem:
        raise SoundingError(ascent.problem)
    cols = {name: np.array([_int(ln, span, where, k + 1) for k, ln in enumerate(ascent.lines)])
            for name, span in _LEVEL_COLUMNS.items()}
    p = cols["pressure_pa"] / 100.0
    h = cols["height_m"]
    known = ~np.isnan(p) & ~np.isnan(h)
    fill = np.isnan(p) & ~np.isnan(h)
    if fill.any() and known.sum() >= 2:
        order = np.argsort(h[known])
        hk, lpk = h[known][order], np.log(p[known][order])
        inside = fill & (h >= hk[0]) & (h <= hk[-1])
        p[inside] = np.exp(np.interp(h[inside], hk, lpk))
    levels = {
        "pressure_hpa": p,
        "height_m": np.where(np.isnan(p), np.nan, h),  # a level with neither is dropped
        "temperature_c": cols["temperature_dc"] / 10.0,
        "dewpoint_c": (cols["temperature_dc"] - cols["depression_dc"]) / 10.0,
        "direction_deg": cols["direction_deg"],
        "speed": cols["speed_dms"] / 10.0,
    }
    # IGRA2 lists the pressure levels first, then the wind levels reported by height (type 3)
    order = np.argsort(np.where(np.isnan(levels["height_m"]), np.inf, levels["height_m"]), kind="stable")
    levels = {k: v[order] for k, v in levels.items()}
    return station_frame(levels, station, ascent.time, "m/s", where, latitude=ascent.latitude,
                         longitude=ascent.longitude, launch_time=ascent.launch_time)


def _zip_lines(path: Path) -> Iterator[str]:
    try:
        with zipfile.ZipFile(path) as zf:
            names = [n for n in zf.namelist() if n.endswith(".txt")]
            if not names:
                raise ServiceFormatError(f"{path}: IGRA2 zip without a .txt file ({zf.namelist()[:3]})")
            with zf.open(names[0]) as raw:
                for line in io.TextIOWrapper(raw, encoding="ascii", errors="replace"):
                    yield line
    except zipfile.BadZipFile as exc:
        raise ServiceFormatError(f"{path}: not a zip file ({exc}); delete it to download it again") from None


@dataclass
class Igra2Fetcher:
    """``fetcher(station, time) -> canonical ascent`` from each station's period-of-record file.

    The file is downloaded once per station into ``{store_root}/igra2/{ID}-data.txt.zip``
    (an existing one is used as it is: it covers the archive up to the day it was downloaded;
    move it away to get a newer one) and read once per station and month. A station that
    IGRA2 does not have (HTTP 404) or a time without an ascent is `NoSounding`.
    """

    config: SoundingsConfig
    store_root: str | Path = store.STORE_DIR
    getter: SpacedGetter | None = None
    _months: dict[tuple[str, str], dict[pd.Timestamp, Ascent]] = field(default_factory=dict, init=False, repr=False)
    _absent: dict[str, str] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.getter is None:
            self.getter = SpacedGetter(self.config)

    def entry(self, site_id: str) -> Path:
        """The store path of `site_id`'s period-of-record zip."""
        return store.entry_path("igra2", f"{site_id}-data", ".txt.zip", self.store_root)

    def download(self, site_id: str) -> Path | None:
        """The station's zip in the store, downloaded when absent; None when IGRA2 has no such station."""
        if site_id in self._absent:
            return None
        path = self.entry(site_id)
        if path.is_file():
            return path
        url = por_url(site_id)
        resp = self.getter.get(url, what=f"{SERVICE} {site_id} period of record")
        if resp is None:
            self._absent[site_id] = url
            return None

        def write(tmp: Path) -> None:
            tmp.write_bytes(resp.content)
            if not zipfile.is_zipfile(tmp):
                raise ServiceFormatError(f"{url}: the response is not a zip file ({resp.content[:60]!r})")

        store.fetch_once(path, write, request={"url": url})
        print(f"{SERVICE}: stored {path} ({path.stat().st_size / 1e6:.1f} MB)", file=sys.stderr)
        return path

    def ascents(self, site_id: str, month: str) -> dict[pd.Timestamp, Ascent] | None:
        """The ascents of `site_id` in `month` by nominal time; None when IGRA2 lacks the station."""
        key = (site_id, month)
        if key not in self._months:
            path = self.download(site_id)
            if path is None:
                return None
            self._months = {k: v for k, v in self._months.items() if k[0] != site_id}  # one month per station
            self._months[key] = month_ascents(_zip_lines(path), month, str(path))
        return self._months[key]

    def __call__(self, station: Station, time: pd.Timestamp) -> pd.DataFrame:
        """The canonical ascent of `station` at nominal `time` (UTC)."""
        time = pd.Timestamp(time)
        site_id = igra2_id(station, self.config.igra2_ids)
        ascents = self.ascents(site_id, f"{time:%Y-%m}")
        if ascents is None:
            raise NoSounding(f"{SERVICE} has no station {site_id} (HTTP 404 for {self._absent[site_id]})")
        if time not in ascents:
            entry = self.entry(site_id)
            why = f"{len(ascents)} in {time:%Y-%m} in {entry}"
            if not ascents:
                stored = pd.Timestamp(entry.stat().st_mtime, unit="s")
                why += f", stored {stored:%Y-%m-%d}: for a later month move it away to download a newer copy"
            raise NoSounding(f"{SERVICE} {site_id} has no ascent at {time:%Y-%m-%d %HZ} ({why})")
        return ascent_frame(ascents[time], station, f"{SERVICE} {site_id} {time:%Y-%m-%d %HZ}")
