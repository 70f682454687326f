"""Geodesy on a spherical Earth: distances, bearings and moves (km, deg, radians inside).

Radius 6371.0088 km (the IUGG mean radius). All functions are vectorised over numpy arrays.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

EARTH_RADIUS_KM = 6371.0088
G0 = 9.80665  # standard gravity (m/s2): geopotential height = z / G0
KM_PER_DEG_LAT = np.pi * EARTH_RADIUS_KM / 180.0


def haversine_km(lat1: ArrayLike, lon1: ArrayLike, lat2: ArrayLike, lon2: ArrayLike) -> NDArray[np.float64]:
    """Great-circle distance (km) between points given in degrees."""
    p1, p2 = np.radians(lat1), np.radians(lat2)
    dphi = p2 - p1
    dlmb = np.radians(np.asarray(lon2) - np.asarray(lon1))
    a = np.sin(dphi / 2) ** 2 + np.cos(p1) * np.cos(p2) * np.sin(dlmb / 2) ** 2
    return 2 * EARTH_RADIUS_KM * np.arcsin(np.sqrt(np.clip(a, 0.0, 1.0)))


def bearing_deg(lat1: ArrayLike, lon1: ArrayLike, lat2: ArrayLike, lon2: ArrayLike) -> NDArray[np.float64]:
    """Initial great-circle bearing (deg clockwise from north, [0, 360)) from point 1 to point 2."""
    p1, p2 = np.radians(lat1), np.radians(lat2)
    dlmb = np.radians(np.asarray(lon2) - np.asarray(lon1))
    y = np.sin(dlmb) * np.cos(p2)
    x = np.cos(p1) * np.sin(p2) - np.sin(p1) * np.cos(p2) * np.cos(dlmb)
    return np.degrees(np.arctan2(y, x)) % 360.0


def destination(lat: ArrayLike, lon: ArrayLike, bearing: ArrayLike, distance_km: ArrayLike) -> tuple[NDArray, NDArray]:
    """Point reached from (lat, lon) (deg) along a great circle with initial `bearing` (deg)."""
    p1 = np.radians(lat)
    l1 = np.radians(lon)
    th = np.radians(bearing)
    d = np.asarray(distance_km) / EARTH_RADIUS_KM
    p2 = np.arcsin(np.sin(p1) * np.cos(d) + np.cos(p1) * np.sin(d) * np.cos(th))
    l2 = l1 + np.arctan2(np.sin(th) * np.sin(d) * np.cos(p1), np.cos(d) - np.sin(p1) * np.sin(p2))
    return np.degrees(p2), (np.degrees(l2) + 180.0) % 360.0 - 180.0


def wrap_lon(lon: ArrayLike) -> NDArray[np.float64]:
    """Longitude (deg) wrapped into [-180, 180)."""
    return (np.asarray(lon, dtype=np.float64) + 180.0) % 360.0 - 180.0


def wind_direction_from_deg(u: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
    """Meteorological direction (deg, the direction the wind blows FROM) of (u, v) in m/s."""
    return np.degrees(np.arctan2(-np.asarray(u), -np.asarray(v))) % 360.0


def wind_components(speed: ArrayLike, direction_from_deg: ArrayLike) -> tuple[NDArray, NDArray]:
    """(u, v) in the unit of `speed` from a meteorological direction (deg, blowing FROM)."""
    th = np.radians(direction_from_deg)
    s = np.asarray(speed, dtype=np.float64)
    return -s * np.sin(th), -s * np.cos(th)
