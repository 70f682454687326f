"""University of Wyoming soundings: the current CSV service, legacy TEXT:LIST pages, RadioWinds tables.

One code path for downloads and the offline source
--------------------------------------------------
A real download fetches the body of the service's ``/wsgi/sounding?type=TEXT:CSV`` response --
the very URL ``siphon.simplewebservice.wyoming.WyomingUpperAir.request_data`` asks for, built
by siphon's endpoint and sent through siphon's HTTP session (its User-Agent and session
options) -- and hands the text to `parse_csv_text`, the same parser that reads the offline
source's text (which is written in this format) and imported CSV responses. We do not take
siphon's DataFrame because `request_data` (a) turns every HTTP error, a 503 as much as the
404 that means "no sounding", into one ``ValueError``, so a transient outage would be recorded
as a missing ascent, (b) sets no timeout, and (c) asserts "m/s" in ``df.units`` whatever the
server sent, while the response header itself (``wind speed_m/s``) says the unit; we read the
unit from that header, so a service change to knots is converted, not silently mixed up.
`tests/test_uwyo.py` replays the recorded cassettes through both siphon's `request_data` and
our fetch and checks that they agree level by level.

Units: the current service and the offline source are m/s; legacy pages (``SKNT``) and the
RadioWinds tables are knots; everything is m/s once canonical (see `hab.sources.soundings`).

Why one module of ~510 lines: the three formats are one service's (the same station block,
the same level names, the same "no sounding" markers), `parse_file` must see all three to detect
which a file holds, and the fetcher writes what the CSV parser reads. Importing held files into
a month folder lives apart, in `hab.sources.sounding_import`.
"""

from __future__ import annotations

import gzip
import re
import time as _time
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np
import pandas as pd
import requests

from hab.core.config import SoundingsConfig, Station
from hab.sources.retry import with_retries
from hab.sources.soundings import (
    NoSounding,
    RejectedAscent,
    ServiceFormatError,
    SoundingError,
    canonical_frame,
    station_frame,
)
from hab.sources.stations import UNKNOWN_WMO, resolve_station

# Header of the current service's CSV (wind speed column: "wind speed_m/s").
CSV_COLUMNS = [
    "time", "longitude", "latitude", "pressure_hPa", "geopotential height_m", "temperature_C",
    "dew point temperature_C", "ice point temperature_C", "relative humidity_%",
    "humidity wrt ice_%", "mixing ratio_g/kg", "wind direction_degree", "wind speed_m/s",
]
MISSING_COORD = -99.99  # the service's "no station location"
_CSV_LEVELS = {
    "pressure_hPa": "pressure_hpa", "geopotential height_m": "height_m",
    "temperature_C": "temperature_c", "dew point temperature_C": "dewpoint_c",
    "wind direction_degree": "direction_deg",
}
_SPEED_UNITS = {"m/s": "m/s", "knot": "knot", "knots": "knot", "kt": "knot"}
_WIDTH = 7  # column width of the legacy TEXT:LIST table
_LEGACY_LEVELS = {"PRES": "pressure_hpa", "HGHT": "height_m", "TEMP": "temperature_c",
                  "DWPT": "dewpoint_c", "DRCT": "direction_deg"}
_TITLE = re.compile(
    r"^\s*(?P<wmo>\d{5})\s+(?:(?P<id>[A-Z0-9]{3,4})\s+)?(?P<name>.*?)\s*Observations at\s+"
    r"(?P<hh>\d{2})Z\s+(?P<dd>\d{1,2})\s+(?P<mon>[A-Za-z]{3})\s+(?P<yyyy>\d{4})",
    re.MULTILINE,
)
_TAG = re.compile(r"<[^>]*>")


def _looks_like_html(text: str) -> bool:
    head = text.lstrip()[:500].lower()
    return head.startswith("<") and ("<html" in head or "<!doctype" in head or "<body" in head)


def _html_summary(text: str) -> str:
    words = " ".join(_TAG.sub(" ", text).split())
    return words[:160]


def nominal_time(launch_time: pd.Timestamp) -> pd.Timestamp:
    """The synoptic time (00, 06, 12, 18 UTC) nearest a launch time (launches are ~1 h early)."""
    return pd.Timestamp(launch_time).round("6h")


# --------------------------------------------------------------------------- current CSV


def split_csv(text: str, where: str) -> dict[str, list[str]]:
    """The columns of a plain comma-separated table (no quoting, as UWyo writes it), stripped strings.

    A row with the wrong number of fields or a header without rows is a `SoundingError`.
    (A hand-rolled split: `pandas.read_csv` costs ~20x more per small file, and a month is
    over a thousand of them.)
    """
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    header = [c.strip() for c in lines[0].split(",")]
    if len(lines) < 2:
        raise SoundingError(f"{where}: header only, no data rows")
    rows = []
    for k, ln in enumerate(lines[1:], start=1):
        fields = ln.split(",")
        if len(fields) != len(header):
            raise SoundingError(f"{where}: data row {k} has {len(fields)} fields, the header {len(header)}")
        rows.append([f.strip() for f in fields])
    return {name: list(col) for name, col in zip(header, zip(*rows))}


def _launch_time(value: str, where: str) -> pd.Timestamp:
    try:
        return pd.Timestamp(datetime.strptime(value, "%Y-%m-%d %H:%M:%S"))
    except ValueError:
        raise SoundingError(f"{where}: bad launch time {value!r} in column 'time'") from None


def _coordinate(value: str) -> float:
    try:
        x = float(value)
    except ValueError:
        return float("nan")
    return float("nan") if abs(x - MISSING_COORD) < 1e-6 else x


def parse_csv_text(
    text: str, station: Station, time: pd.Timestamp | None, source: str | None = None
) -> pd.DataFrame:
    """Parse a body of the current UWyo CSV service (or the offline source) into a canonical ascent.

    `station` gives the id and WMO number (the body has neither) and the coordinates used when
    the body has none (``-99.9900``); `time` is the nominal UTC time (None: the launch time
    rounded to the nearest synoptic hour). The wind unit is read from the header
    (``wind speed_m/s``; knots are converted). Blank fields are missing values. Errors name
    `source` (default: station and time).
    """
    where = source or f"UWyo CSV {station.id} {'' if time is None else f'{pd.Timestamp(time):%Y-%m-%d %HZ}'}".strip()
    if not text.strip():
        raise ServiceFormatError(f"{where}: empty response (no header, no data)")
    if _looks_like_html(text):
        raise ServiceFormatError(f"{where}: an HTML page where CSV was expected: {_html_summary(text)!r}")
    header = [c.strip() for c in text.lstrip().splitlines()[0].split(",")]
    speed_cols = [c for c in header if c.startswith("wind speed_")]
    required = ["time", "latitude", "longitude", *_CSV_LEVELS]
    absent = [c for c in required if c not in header]
    if absent or len(speed_cols) != 1:
        raise ServiceFormatError(
            f"{where}: not a UWyo CSV sounding: header lacks {absent or ['wind speed_<unit>']} "
            f"(got {header[:6]}...)"
        )
    unit = _SPEED_UNITS.get(speed_cols[0].split("_", 1)[1])
    if unit is None:
        raise ServiceFormatError(f"{where}: unknown wind speed unit in column {speed_cols[0]!r}")
    cols = split_csv(text, where)
    levels = {new: cols[old] for old, new in _CSV_LEVELS.items()}
    levels["speed"] = cols[speed_cols[0]]
    launch_time = _launch_time(cols["time"][0], where)
    lat, lon = _coordinate(cols["latitude"][0]), _coordinate(cols["longitude"][0])
    if not (np.isfinite(lat) and np.isfinite(lon)):
        lat, lon = station.lat, station.lon
    return station_frame(levels, station, nominal_time(launch_time) if time is None else time, unit, where,
                         latitude=lat, longitude=lon, launch_time=launch_time)


# --------------------------------------------------------------------------- legacy TEXT:LIST


def _legacy_table(lines: list[str], where: str) -> tuple[pd.DataFrame, str]:
    """The fixed-width table of one legacy ascent: (levels, speed unit)."""
    hdr = next((i for i, ln in enumerate(lines) if ln.split()[:2] == ["PRES", "HGHT"]), None)
    if hdr is None:
        raise SoundingError(f"{where}: no PRES HGHT table")
    names = lines[hdr].split()
    units = lines[hdr + 1] if hdr + 1 < len(lines) else ""
    # columns are right-aligned in fields of _WIDTH characters
    spans = {n: (i * _WIDTH, (i + 1) * _WIDTH) for i, n in enumerate(names)}
    if "SKNT" in spans:
        speed_col = "SKNT"
    elif "SPED" in spans:
        speed_col = "SPED"
    else:
        raise SoundingError(f"{where}: table has no wind speed column (SKNT or SPED)")
    a, b = spans[speed_col]
    unit = _SPEED_UNITS.get(units[a:b].strip().lower(), "knot" if speed_col == "SKNT" else "m/s")
    rows = []
    start = hdr + 2
    while start < len(lines) and set(lines[start].strip()) <= {"-"}:
        start += 1
    data = []
    for ln in lines[start:]:
        first = ln[:_WIDTH].strip()
        try:
            float(first)
        except ValueError:
            break
        data.append(ln.rstrip("\r"))
    _check_row_widths(data, names, where)
    for ln in data:
        rows.append({n: ln[a0:b0].strip() for n, (a0, b0) in spans.items()})
    table = pd.DataFrame(rows, columns=names, dtype=str).replace("", np.nan)
    levels = table.rename(columns={**_LEGACY_LEVELS, speed_col: "speed"})
    return levels, unit


def _check_row_widths(rows: list[str], names: list[str], where: str) -> None:
    """Refuse a table row that was cut short: it would read a truncated field (e.g. 25 kt as 2 kt).

    The service pads every row to the full width of the header's columns (blank = missing). In a
    padded table a shorter row is cut; in a table whose trailing blanks were stripped (an editor's
    doing), a row that ends inside a column (not on a column boundary) is cut.
    """
    full = len(names) * _WIDTH
    padded = any(r != r.rstrip() for r in rows)  # trailing blanks kept: every row should be full width
    for k, r in enumerate(rows, start=1):
        if len(r) >= full:
            continue
        end = len(r.rstrip())
        cut_inside = end % _WIDTH != 0
        if padded or cut_inside:
            col = names[min(end // _WIDTH, len(names) - 1)]
            raise SoundingError(
                f"{where}: table row {k} ({r.strip()[:40]!r}) ends after {end} characters, "
                f"{'inside' if cut_inside else 'before'} column {col}; the header's {len(names)} columns need "
                f"{full}: the row was cut short (a truncated download or copy?)"
            )


def _check_given_station(station: Station | None, page_id: str | None, page_wmo: int, where: str) -> None:
    """Refuse a page that names another station than the one given (``--station``)."""
    if station is None:
        return
    same_wmo = station.wmo != UNKNOWN_WMO and station.wmo == page_wmo
    same_id = bool(page_id) and str(page_id).upper() == station.id.upper()
    if not (same_wmo or same_id):
        raise SoundingError(
            f"{where}: the page holds an ascent of station {page_wmo}{' ' + page_id if page_id else ''}, not of the "
            f"given --station {station.id}{f' ({station.wmo})' if station.wmo != UNKNOWN_WMO else ''}: leave out "
            "--station (a TEXT:LIST page names its stations) or import that station's page")


def _station_block(lines: list[str]) -> dict[str, str]:
    """The ``key: value`` station-information lines of one legacy ascent."""
    out = {}
    for ln in lines:
        if ":" in ln:
            k, v = ln.split(":", 1)
            out[k.strip()] = v.strip()
    return out


def _number(info: dict[str, str], key: str) -> float | None:
    try:
        return float(info[key])
    except (KeyError, ValueError):
        return None


def parse_text_list(
    text: str,
    source: str,
    stations: Sequence[Station] = (),
    station: Station | None = None,
    rejected: list[RejectedAscent] | None = None,
) -> list[pd.DataFrame]:
    """Parse a legacy TEXT:LIST page -- HTML or tag-stripped, one or many ascents -- into canonical ascents.

    Wind speeds are knots (``SKNT``) and converted to m/s. The station is the page's
    identifier/number (and coordinates), matched against `stations` (the config's sites); a
    given `station` (``--station``) labels a page that names no identifier, and a page that
    names another station than it is an error naming both. A page without any ascent (the
    service's "Can't get ...") is an error. The last ascent of a page cut short (no
    station-information block after its table) is a `RejectedAscent` (``truncated``): the
    complete ascents before it are kept. With `rejected`, an unusable ascent (`RejectedAscent`)
    is appended there and the others parsed.
    """
    plain = _TAG.sub("\n", text) if "<" in text else text
    titles = list(_TITLE.finditer(plain))
    if not titles:
        reason = next((ln.strip() for ln in plain.splitlines() if ln.strip().startswith("Can't get")), "")
        first = next((ln.strip() for ln in plain.splitlines() if ln.strip()), "")
        raise SoundingError(
            f"{source}: no sounding in this page: "
            + (f"{reason} (the service's answer when it holds no ascent for the request)" if reason
               else f"no 'NNNNN XXX Name Observations at HHZ DD Mon YYYY' title (first line {first[:80]!r})"))
    out = []
    for k, m in enumerate(titles):
        end = titles[k + 1].start() if k + 1 < len(titles) else len(plain)
        lines = plain[m.end():end].splitlines()
        when = pd.Timestamp(f"{m['yyyy']}-{m['mon']}-{m['dd']} {m['hh']}:00")
        where = f"{source} ({m.group(0).strip()})"
        info = _station_block(lines)
        page_id, page_wmo = info.get("Station identifier") or m["id"], int(info.get("Station number") or m["wmo"])
        _check_given_station(station, page_id, page_wmo, where)
        lat, lon = _number(info, "Station latitude"), _number(info, "Station longitude")
        st = station or resolve_station(stations, station_id=page_id, wmo=page_wmo, lat=lat, lon=lon,
                                        elevation_m=_number(info, "Station elevation"))
        if "Station number" not in info and "Observation time" not in info:
            message = (f"{where}: the ascent ends before its station-information block (Station number, "
                       "Observation time, ...): the page was cut (an interrupted download or copy?), so its last "
                       "levels may be missing or incomplete")
            if k + 1 < len(titles):  # the next ascent follows: no cut file, a page put together wrongly
                raise SoundingError(message.replace("the page was cut (an interrupted download or copy?)",
                                                    "the page was put together wrongly"))
            if rejected is None:
                raise RejectedAscent("truncated", message, None, st.id, when)
            rejected.append(RejectedAscent("truncated", message, None, st.id, when))
            continue
        levels, unit = _legacy_table(lines, where)
        try:
            frame = canonical_frame(
                levels,
                station=st.id,
                wmo=None if st.wmo == UNKNOWN_WMO else st.wmo,
                latitude=st.lat if lat is None else lat,
                longitude=st.lon if lon is None else lon,
                time=when,
                launch_time=None,
                speed_unit=unit,
                source=where,
            )
        except RejectedAscent as exc:
            if rejected is None:
                raise
            rejected.append(exc)
            continue
        out.append(frame)
    return out


# --------------------------------------------------------------------------- RadioWinds CSV

RADIOWINDS_COLUMNS = ["PRES", "HGHT", "TEMP", "DWPT", "RELH", "MIXR", "DRCT", "SKNT", "THTA", "THTE", "THTV"]
_RADIOWINDS_NAME = re.compile(r"(?P<mon>[A-Za-z]{3})-(?P<dd>\d{1,2})-(?P<yyyy>\d{4})-(?P<hh>\d{2})z", re.I)


def radiowinds_time(path: str | Path) -> pd.Timestamp | None:
    """The nominal time in a RadioWinds file name such as ``HILO-Nov-1-2023-00z-WYOMING.csv``."""
    m = _RADIOWINDS_NAME.search(Path(path).name)
    if m is None:
        return None
    return pd.Timestamp(f"{m['yyyy']}-{m['mon']}-{m['dd']} {m['hh']}:00")


def parse_radiowinds_csv(text: str, station: Station, time: pd.Timestamp, source: str) -> pd.DataFrame:
    """Parse a RadioWinds ``PRES,HGHT,...,DRCT,SKNT,...`` table (knots) into a canonical ascent.

    The table has no station or time: both are given (the CLI takes them from --station and
    the file name or --time).
    """
    if not text.strip():
        raise SoundingError(f"{source}: empty file")
    if _looks_like_html(text):
        raise SoundingError(f"{source}: an HTML page where CSV was expected: {_html_summary(text)!r}")
    header = [c.strip() for c in text.strip().splitlines()[0].split(",")]
    absent = [c for c in ("PRES", "HGHT", "DRCT", "SKNT") if c not in header]
    if absent:
        raise SoundingError(f"{source}: not a RadioWinds table: missing column(s) {absent}")
    cols = split_csv(text, source)
    levels = {new: cols[old] for old, new in {**_LEGACY_LEVELS, "SKNT": "speed"}.items() if old in cols}
    return station_frame(levels, station, time, "knot", source)


# --------------------------------------------------------------------------- import


GZIP_MAGIC = b"\x1f\x8b"


def read_text_maybe_gzip(path: Path) -> str:
    """The text of a sounding file, gunzipped when it is gzip (detected by its magic bytes, not
    its name); a gzip stream cut short or corrupt is a `SoundingError` naming the file."""
    data = path.read_bytes()
    if data[:2] == GZIP_MAGIC:
        try:
            data = gzip.decompress(data)
        except (EOFError, OSError, zlib.error) as exc:
            raise SoundingError(f"{path}: a gzip file that cannot be read to its end (cut short by an interrupted "
                                f"download or copy?): {exc}") from None
    return data.decode("utf-8", errors="replace")


def detect_format(text: str) -> str:
    """``"uwyo-csv"``, ``"radiowinds"`` or ``"text-list"`` from a file's content (SoundingError if none)."""
    first = text.lstrip().split("\n", 1)[0].strip()
    if first.startswith("time,") and "pressure_hPa" in first:
        return "uwyo-csv"
    if first.replace(" ", "").startswith("PRES,HGHT"):
        return "radiowinds"
    if "Observations at" in text or "Can't get" in text:
        return "text-list"
    if _looks_like_html(text):
        raise SoundingError(f"an HTML page without a sounding: {_html_summary(text)!r}")
    raise SoundingError(f"unrecognised sounding format (first line {first[:80]!r})")


def parse_file(
    path: str | Path,
    stations: Sequence[Station] = (),
    station: Station | None = None,
    time: pd.Timestamp | None = None,
    rejected: list[RejectedAscent] | None = None,
) -> list[pd.DataFrame]:
    """Every ascent in a sounding file of any supported format, as canonical frames.

    `station` (e.g. from --station) overrides the page's; the current CSV and RadioWinds tables
    have no station and need it. `time` (nominal UTC) overrides the file's own. With
    `rejected`, unusable ascents (`RejectedAscent`) are appended there instead of raised.
    """
    path = Path(path)
    text = read_text_maybe_gzip(path)
    try:
        fmt = detect_format(text)
    except SoundingError as exc:
        raise SoundingError(f"{path}: {exc}") from None
    if fmt == "text-list":
        frames = parse_text_list(text, str(path), stations, station, rejected)
        if time is not None:
            if len(frames) != 1:
                raise SoundingError(f"{path}: --time given but the file holds {len(frames)} ascents")
            frames[0]["time"] = pd.Timestamp(time)
        return frames
    if not text.endswith("\n"):  # both services end every row with one: a file without it was cut in its last row
        raise SoundingError(
            f"{path}: line {text.count(chr(10)) + 1} is cut short (the {fmt} file does not end with a line end: "
            f"{text.rsplit(chr(10), 1)[-1][-40:]!r}); truncated by an interrupted download or copy? (If the file is "
            "whole, add the line end.)")
    if station is None:
        raise SoundingError(f"{path}: a {fmt} file names no station: give --station")
    when = time if fmt == "uwyo-csv" else time or radiowinds_time(path)
    if fmt == "radiowinds" and when is None:
        raise SoundingError(f"{path}: no time in the file name (like Nov-1-2023-00z): give --time")
    try:
        if fmt == "uwyo-csv":
            return [parse_csv_text(text, station, when, source=str(path))]
        return [parse_radiowinds_csv(text, station, when, str(path))]
    except RejectedAscent as exc:
        if rejected is None:
            raise
        rejected.append(exc)
        return []


# --------------------------------------------------------------------------- download


def request_url(site_id: str, time: pd.Timestamp) -> str:
    """The URL siphon's `WyomingUpperAir.request_data(time, site_id)` requests (no recalc)."""
    from siphon.simplewebservice.wyoming import WyomingUpperAir

    path = f"sounding?type=TEXT%3ACSV&datetime={pd.Timestamp(time):%Y-%m-%d %H:%M:%S}&id={site_id}"
    return WyomingUpperAir().url_path(path)


def _default_session() -> requests.Session:
    from siphon.http_util import session_manager

    return session_manager.create_session()


@dataclass
class UwyoFetcher:
    """Download ascents from the UWyo service: ``fetcher(station, time) -> canonical DataFrame``.

    Requests are spaced by at least `config.request_delay_s`; connection errors, timeouts and
    HTTP 408/429/5xx are retried `config.retries` times with exponential backoff from
    `config.backoff_s` (then `DownloadError` naming station and time); HTTP 404 raises
    `NoSounding` with the service's reason. `sleep` and `clock` are injectable for tests.
    """

    config: SoundingsConfig
    session: requests.Session = field(default_factory=_default_session)
    timeout_s: float = 60.0
    sleep: Callable[[float], None] = _time.sleep
    clock: Callable[[], float] = _time.monotonic
    _last: float | None = field(default=None, init=False, repr=False)

    def _get(self, url: str) -> requests.Response:
        if self._last is not None:
            wait = self.config.request_delay_s - (self.clock() - self._last)
            if wait > 0:
                self.sleep(wait)
        self._last = self.clock()
        resp = self.session.get(url, timeout=self.timeout_s)
        if resp.status_code == 404:
            return resp
        resp.raise_for_status()
        return resp

    def fetch_text(self, station: Station, time: pd.Timestamp) -> str:
        """The CSV body for `station` at nominal `time` (UTC); NoSounding on the service's 404."""
        what = f"UWyo sounding {station.id} {pd.Timestamp(time):%Y-%m-%d %HZ}"
        url = request_url(station.id, time)
        resp = with_retries(lambda: self._get(url), what=what, retries=self.config.retries,
                            backoff_s=self.config.backoff_s, sleep=self.sleep)
        if resp.status_code == 404:
            reason = " ".join(_TAG.sub(" ", resp.text).split())[:200] or "HTTP 404"
            raise NoSounding(f"UWyo has no data (HTTP 404): {reason}")
        return resp.text

    def __call__(self, station: Station, time: pd.Timestamp) -> pd.DataFrame:
        """The canonical ascent of `station` at nominal `time` (UTC)."""
        text = self.fetch_text(station, time)
        return parse_csv_text(text, station, time,
                              source=f"UWyo response {station.id} {pd.Timestamp(time):%Y-%m-%d %HZ}")
