"""Iowa State's RAOB archive (``mesonet.agron.iastate.edu/json/raob.py``): one request per ascent time.

The service answers the query siphon's `IAStateUpperAir` sends -- ``ts=YYYYMMDDHH00`` plus
``station=OUN`` for one site, or without a station for *every* station at that time (the bulk
form of `request_all_data`; ``pressure=500`` would cut it to one mandatory level) -- with JSON::

    {"profiles": [{"station": "KOUN", "valid": "1999-05-04T00:00:00Z",
                   "profile": [{"pres": 959.0, "hght": 362.0, "tmpc": 22.3, "dwpc": 19.1,
                                "drct": 160.0, "sknt": 18.0}, ...]}, ...]}

Wind speed ``sknt`` is in **knots**; missing values are ``null`` or bare ``NaN`` tokens (not
valid JSON, but Python's parser reads them). Station codes are 4-letter ICAO (``KOUN`` for the
config's ``OUN``). We fetch the bulk form once per ascent time and split it into the configured
stations (`IastateFetcher`): a month of two sounding hours is ~62 requests for any number of
stations. A configured station absent from a response, or with an empty profile, is a missing
ascent (`NoSounding`, recorded as ``.missing``); a profile whose levels all fail the level QC
(`hab.sources.qc`: the sentinels `qc.SENTINELS["iastate"]`, step-backs, the descent) or that
has no wind is a rejected one (``.rejected``). A body that is not the service's JSON is a
`ServiceFormatError`, which stops the month naming the request.
We parse the body ourselves rather than through siphon's `_get_data`, which concatenates the
profiles of a bulk response into one table and cuts it at the first level with a temperature.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from hab.core.config import SoundingsConfig, Station
from hab.sources.http import SpacedGetter
from hab.sources.qc import SENTINELS
from hab.sources.soundings import NoSounding, ServiceFormatError, SoundingError, station_frame

_FIELDS = {"pres": "pressure_hpa", "hght": "height_m", "tmpc": "temperature_c", "dwpc": "dewpoint_c",
           "drct": "direction_deg", "sknt": "speed"}
SERVICE = "Iowa State RAOB archive"


def endpoint_url() -> str:
    """The URL of the service, as siphon's `IAStateUpperAir` builds it."""
    from siphon.simplewebservice.iastate import IAStateUpperAir

    return IAStateUpperAir().url_path("raob.py")


def request_query(time: pd.Timestamp, station: str | None = None, pressure_hpa: float | None = None) -> dict[str, str]:
    """The query of siphon's `IAStateUpperAir._get_data_raw`: every station at `time` (UTC) when `station` is None."""
    query = {"ts": pd.Timestamp(time).strftime("%Y%m%d%H00")}
    if station is not None:
        query["station"] = station
    if pressure_hpa is not None:
        query["pressure"] = str(pressure_hpa)  # as requests formats siphon's value: 500 -> "500", 850.0 -> "850.0"
    return query


def parse_profiles(text: str, where: str) -> dict[str, dict[str, Any]]:
    """The profiles of a response body by station code (``KOUN``); an empty body holds none.

    A body that is not JSON or lacks ``profiles`` is a `ServiceFormatError` naming `where`. When a
    station appears twice, its profile with more levels is kept.
    """
    if not text.strip():
        return {}
    try:
        data = json.loads(text)  # accepts the bare NaN tokens of bulk responses
    except json.JSONDecodeError as exc:
        raise ServiceFormatError(f"{where}: not JSON ({exc}): {text[:120]!r}") from None
    if not isinstance(data, dict) or not isinstance(data.get("profiles"), list):
        raise ServiceFormatError(f"{where}: JSON without a 'profiles' list (keys {sorted(data)[:6] if isinstance(data, dict) else type(data).__name__})")
    out: dict[str, dict[str, Any]] = {}
    for k, prof in enumerate(data["profiles"]):
        if not isinstance(prof, dict) or "station" not in prof or not isinstance(prof.get("profile"), list):
            raise ServiceFormatError(f"{where}: profile {k + 1} lacks 'station' or a 'profile' list")
        code = str(prof["station"]).strip().upper()
        if code not in out or len(prof["profile"]) > len(out[code]["profile"]):
            out[code] = prof
    return out


def match_code(station: Station, codes: Sequence[str] | Mapping[str, Any]) -> str | None:
    """The service's code of `station`: its id itself, ``K`` + a 3-letter id, or the one 4-letter code ending in it."""
    sid = station.id.upper()
    if sid in codes:
        return sid
    if len(sid) != 3:
        return None
    if f"K{sid}" in codes:
        return f"K{sid}"
    ends = [c for c in codes if len(c) == 4 and c.endswith(sid)]
    return ends[0] if len(ends) == 1 else None


def profile_frame(profile: dict[str, Any], station: Station, time: pd.Timestamp, where: str) -> pd.DataFrame:
    """One station's profile as a canonical ascent (knots converted to m/s), after level QC.

    NoSounding when it has no level; `RejectedAscent` (from `canonical_frame`) when no level,
    or no level with both a wind direction and a speed, is left (such an ascent cannot tell a
    balloon anything).
    """
    points = profile.get("profile") or []
    if not points:
        raise NoSounding(f"{SERVICE} has no levels for {profile.get('station', station.id)} at {time:%Y-%m-%d %HZ}")
    levels = {}
    for key, col in _FIELDS.items():
        values = np.full(len(points), np.nan)
        for i, pt in enumerate(points):
            x = pt.get(key)
            if x is not None:
                try:
                    values[i] = float(x)
                except (TypeError, ValueError):
                    raise SoundingError(f"{where}: non-numeric {key} {x!r} in level {i + 1}") from None
        levels[col] = values
    valid = profile.get("valid")
    if valid:
        got = pd.Timestamp(str(valid))
        if got.tzinfo is not None:
            got = got.tz_convert("UTC").tz_localize(None)
        if got != pd.Timestamp(time):
            raise SoundingError(f"{where}: profile {profile.get('station')} is valid at {valid}, not {time:%Y-%m-%d %HZ}")
    return station_frame(levels, station, time, "knot", where, sentinels=SENTINELS["iastate"])


@dataclass
class IastateFetcher:
    """``fetcher(station, time) -> canonical ascent`` from one bulk request per ascent time.

    The response of the last time asked for is kept, so the stations of one time cost one
    request (`hab.sources.raw.build_soundings_month` asks time by time). With `bulk` False the
    request names the station (``station=OUN``, siphon's `request_data`): the same one request
    per time when a single station is configured, at about 1/100 of the bulk body.
    `pressure_hpa` restricts the request to one mandatory level (siphon's
    `request_all_data(time, pressure)`); None, the default, asks for every level. Spacing and
    retries: `SpacedGetter`.
    """

    config: SoundingsConfig
    getter: SpacedGetter | None = None
    bulk: bool = True
    pressure_hpa: float | None = None
    _time: tuple[pd.Timestamp, str | None] | None = field(default=None, init=False, repr=False)
    _profiles: dict[str, dict[str, Any]] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.getter is None:
            self.getter = SpacedGetter(self.config)

    def profiles(self, time: pd.Timestamp, station: str | None = None) -> dict[str, dict[str, Any]]:
        """The profiles at nominal `time` (UTC) by station code: all stations, or `station`'s only."""
        key = (pd.Timestamp(time), station)
        if self._time != key:
            what = f"{SERVICE} {key[0]:%Y-%m-%d %HZ}" + (f" {station}" if station else " (all stations)")
            resp = self.getter.get(endpoint_url(), request_query(key[0], station, self.pressure_hpa), what=what)
            self._profiles = {} if resp is None else parse_profiles(resp.text, f"{what} ({endpoint_url()})")
            self._time = key
        return self._profiles

    def __call__(self, station: Station, time: pd.Timestamp) -> pd.DataFrame:
        """The canonical ascent of `station` at nominal `time`; NoSounding when the response lacks it."""
        time = pd.Timestamp(time)
        profiles = self.profiles(time, None if self.bulk else station.id)
        code = match_code(station, profiles)
        if code is None:
            raise NoSounding(f"{SERVICE} response for {time:%Y-%m-%d %HZ} has no station {station.id} "
                             f"({len(profiles)} stations in it)")
        return profile_frame(profiles[code], station, time, f"{SERVICE} {code} {time:%Y-%m-%d %HZ}")
