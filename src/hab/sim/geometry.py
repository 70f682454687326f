"""Scalar spherical geometry for the numba kernels (deg, km, m/s), the same formulas as `hab.core.geo`.

Positions live on the sphere (radius `hab.core.geo.EARTH_RADIUS_KM`). A step moves a balloon by
`v * dt` north and `u * dt` east along the local east/north axes at the step's mid-latitude; for
a 60 s step this differs from the exact rhumb-line move by far less than a metre
(docs/simulator.md). Distances to the target are great-circle (haversine) distances, exact on
the sphere at any range, unlike a flat tangent plane.
"""

from __future__ import annotations

import math

from hab.core.geo import EARTH_RADIUS_KM
from hab.core.jit import cached_njit
from hab.winds.lookup import FASTMATH

R_M = EARTH_RADIUS_KM * 1000.0
DEG = 180.0 / math.pi
RAD = math.pi / 180.0


@cached_njit(inline="always", fastmath=FASTMATH)
def range_home(lat1: float, lon1: float, lat2: float, lon2: float) -> tuple[float, float, float]:
    """Great-circle distance (km) from point 1 to point 2 (deg) and the unit vector (east, north)
    of the initial bearing toward point 2; (0, 0) when the points coincide."""
    p1 = lat1 * RAD
    p2 = lat2 * RAD
    half_dl = 0.5 * (lon2 - lon1) * RAD
    c1 = math.cos(p1)
    c2 = math.cos(p2)
    s1 = math.sin(p1)
    s2 = math.sin(p2)
    sh = math.sin(0.5 * (p2 - p1))
    sl = math.sin(half_dl)
    cl = math.cos(half_dl)
    a = min(max(sh * sh + c1 * c2 * sl * sl, 0.0), 1.0)
    d = 2.0 * EARTH_RADIUS_KM * math.asin(math.sqrt(a))
    y = 2.0 * sl * cl * c2  # sin(dl) cos(p2)
    x = c1 * s2 - s1 * c2 * (1.0 - 2.0 * sl * sl)  # ... cos(dl)
    h = math.sqrt(x * x + y * y)
    if h > 0.0:
        return d, y / h, x / h
    return d, 0.0, 0.0


# Abramowitz & Stegun 4.4.46: acos(x) = sqrt(1 - x) * poly(x) on [0, 1], |error| <= 2e-8 rad.
_ACOS = (1.5707963050, -0.2145988016, 0.0889789874, -0.0501743046, 0.0308918810, -0.0170881256,
         0.0066700901, -0.0012624911)


@cached_njit(inline="always", fastmath=FASTMATH)
def acos_deg(x: float) -> float:
    """arccos(x) in degrees for x in [-1, 1], to 1.2e-6 deg (a polynomial: no libm call)."""
    ax = abs(x)
    p = _ACOS[7]
    for k in range(6, -1, -1):
        p = p * ax + _ACOS[k]
    r = math.sqrt(1.0 - ax) * p
    if x < 0.0:
        r = math.pi - r
    return r * DEG


@cached_njit(inline="always", fastmath=FASTMATH)
def angle_to_deg(u: float, v: float, east: float, north: float) -> float:
    """Angle (deg, 0-180) between the vector (u, v) and the unit vector (east, north); 90 if either is zero."""
    s = math.sqrt(u * u + v * v)
    if s == 0.0 or (east == 0.0 and north == 0.0):
        return 90.0
    c = min(max((u * east + v * north) / s, -1.0), 1.0)
    return acos_deg(c)


@cached_njit(inline="always", fastmath=FASTMATH)
def move(lat: float, lon: float, u: float, v: float, dt: float) -> tuple[float, float]:
    """Position (deg) after moving `dt` seconds with velocity (u east, v north) in m/s."""
    dlat = v * dt / R_M * DEG
    mid = (lat + 0.5 * dlat) * RAD
    dlon = u * dt / (R_M * math.cos(mid)) * DEG
    return lat + dlat, lon + dlon
