"""Finding a radiosonde site of the config by ICAO id or WMO number."""

from __future__ import annotations

import math
from collections.abc import Sequence

from hab.core.config import Station

UNKNOWN_WMO = 0  # a Station's wmo when the number is not known (written as an empty field)


def find_station(stations: Sequence[Station], key: str | int | None) -> Station | None:
    """The station whose ICAO id (case-insensitive) or WMO number is `key`, or None."""
    if key is None or str(key).strip() == "":
        return None
    k = str(key).strip().upper()
    for s in stations:
        if s.id.upper() == k or (k.isdigit() and s.wmo == int(k)):
            return s
    return None


def resolve_station(
    stations: Sequence[Station],
    *,
    station_id: str | None = None,
    wmo: int | None = None,
    lat: float | None = None,
    lon: float | None = None,
    elevation_m: float | None = None,
) -> Station:
    """The config station matching `station_id` or `wmo`; else one built from what is given.

    A configured station wins (its id, WMO number and coordinates are the reference); an
    unknown site keeps the given values, its id falling back to the WMO number, coordinates
    to NaN and the WMO number to `UNKNOWN_WMO`.
    """
    found = find_station(stations, station_id) or find_station(stations, wmo)
    if found is not None:
        return found
    if not station_id and not wmo:
        raise ValueError("a sounding without a station identifier or number: give --station")
    return Station(
        id=(station_id or str(wmo)).upper(),
        wmo=int(wmo) if wmo else UNKNOWN_WMO,
        name="",
        lat=math.nan if lat is None else float(lat),
        lon=math.nan if lon is None else float(lon),
        elevation_m=math.nan if elevation_m is None else float(elevation_m),
    )
