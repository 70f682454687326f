"""The simulator's scalar spherical geometry (`hab.sim.geometry`) against references written apart.

The references here use their own Earth radius, unit vectors in 3-D for great-circle distances and
bearings, `math.acos` for angles and the rhumb line (Mercator's isometric latitude) for a move at a
constant velocity; none of them shares a formula or constant with the module.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hab.sim.geometry import acos_deg, angle_to_deg, move, range_home

R_KM = 6371.0088  # the IUGG mean Earth radius, written here apart from hab.core.geo


def _xyz(lat: float, lon: float) -> np.ndarray:
    p, q = math.radians(lat), math.radians(lon)
    return np.array([math.cos(p) * math.cos(q), math.cos(p) * math.sin(q), math.sin(p)])


def _reference_range_home(lat1: float, lon1: float, lat2: float, lon2: float) -> tuple[float, float, float]:
    """Distance (km, the central angle of two 3-D unit vectors) and the unit (east, north) of the
    initial bearing: the part of point 2 across point 1, on point 1's local east and north axes."""
    a, b = _xyz(lat1, lon1), _xyz(lat2, lon2)
    angle = math.atan2(np.linalg.norm(np.cross(a, b)), float(a @ b))
    p, q = math.radians(lat1), math.radians(lon1)
    east = np.array([-math.sin(q), math.cos(q), 0.0])
    north = np.array([-math.sin(p) * math.cos(q), -math.sin(p) * math.sin(q), math.cos(p)])
    t = b - (a @ b) * a
    e, n = float(t @ east), float(t @ north)
    h = math.hypot(e, n)
    return R_KM * angle, e / h, n / h


CASES = [  # (lat1, lon1, lat2, lon2): all four quadrants, long and short, across the date line
    (33.0, -111.0, 35.5, -108.0), (33.0, -111.0, 31.2, -113.9), (40.0, -100.0, 41.0, -103.0),
    (-20.0, 30.0, -25.0, 33.0), (10.0, 170.0, 12.0, -175.0), (60.0, 5.0, 60.0, 25.0),
    (0.0, 0.0, 45.0, 90.0), (51.5, -0.1, 40.7, -74.0), (33.0, -111.0, 33.001, -111.002),
]


@pytest.mark.parametrize("case", CASES)
def test_range_home_is_the_great_circle_distance_and_initial_bearing(case) -> None:  # noqa: ANN001
    d, e, n = range_home(*case)
    want_d, want_e, want_n = _reference_range_home(*case)
    assert d == pytest.approx(want_d, rel=1e-9, abs=1e-9)
    assert (e, n) == pytest.approx((want_e, want_n), abs=1e-9)
    assert math.hypot(e, n) == pytest.approx(1.0, abs=1e-12)


def test_range_home_hand_cases() -> None:
    arc = R_KM * math.pi / 180.0  # one degree of a great circle, by hand: 111.195 km
    assert range_home(0.0, 10.0, 0.0, 11.0) == pytest.approx((arc, 1.0, 0.0), abs=1e-9)  # due east
    assert range_home(0.0, 10.0, 0.0, 9.0) == pytest.approx((arc, -1.0, 0.0), abs=1e-9)  # due west
    assert range_home(10.0, 10.0, 9.0, 10.0) == pytest.approx((arc, 0.0, -1.0), abs=1e-9)  # due south
    # the same point: no bearing (on the equator, where the compiled kernel's contracted
    # arithmetic leaves no rounding residue either; see docs/testing.md)
    assert range_home(0.0, -111.0, 0.0, -111.0) == (0.0, 0.0, 0.0)
    # the antipode is half a great circle away, whatever the rounding of the haversine (here 1 + 2e-16)
    d, _, _ = range_home(-15.899692856776909, -120.16449031138276, 15.899692856776909, 59.835509688617236)
    assert d == pytest.approx(math.pi * R_KM, rel=1e-9)


def test_acos_deg_is_arccos_in_degrees_to_its_stated_accuracy() -> None:
    xs = np.concatenate([np.linspace(-1.0, 1.0, 2001), [-1.0, -0.5, 0.0, 0.5, 1.0, 1e-9, -1e-9]])
    for x in xs:
        assert abs(acos_deg(float(x)) - math.degrees(math.acos(x))) < 1.3e-6, x
    assert acos_deg(1.0) == 0.0 and acos_deg(-1.0) == pytest.approx(180.0, abs=1e-12)
    assert acos_deg(0.5) == pytest.approx(60.0, abs=1.3e-6) and acos_deg(-0.5) == pytest.approx(120.0, abs=1.3e-6)


def test_angle_to_deg_against_math_acos() -> None:
    rng = np.random.default_rng(0)
    for _ in range(500):
        u, v = rng.uniform(-40.0, 40.0, 2)
        t = rng.uniform(0.0, 2.0 * math.pi)
        e, n = math.sin(t), math.cos(t)
        want = math.degrees(math.acos(max(-1.0, min(1.0, (u * e + v * n) / math.hypot(u, v)))))
        assert angle_to_deg(u, v, e, n) == pytest.approx(want, abs=2e-6)
    # hand cases: 45 deg off due north, square, straight away; either vector zero: the neutral 90
    assert angle_to_deg(1.0, 1.0, 0.0, 1.0) == pytest.approx(45.0, abs=2e-6)
    assert angle_to_deg(1.0, 1.0, 1.0, 0.0) == pytest.approx(45.0, abs=2e-6)
    assert angle_to_deg(0.0, 5.0, 1.0, 0.0) == pytest.approx(90.0, abs=2e-6)
    assert angle_to_deg(-2.0, 0.0, 1.0, 0.0) == pytest.approx(180.0, abs=2e-6)
    assert angle_to_deg(3.0, -4.0, 0.0, -1.0) == pytest.approx(math.degrees(math.acos(0.8)), abs=2e-6)
    assert angle_to_deg(0.0, 0.0, 0.0, 1.0) == 90.0
    assert angle_to_deg(3.0, 4.0, 0.0, 0.0) == 90.0


def test_angle_to_deg_of_aligned_vectors_whose_cosine_rounds_past_one() -> None:
    # (u e + v n) / |(u, v)| is 1 + 2e-16 (and -1 - 2e-16) in floats for these: 0 and 180 deg, not NaN
    u, v = 15.826477138596843, -14.6958584556347
    e, n = 0.7327970939725069, -0.6804472198969211
    assert angle_to_deg(u, v, e, n) == pytest.approx(0.0, abs=1e-6)
    assert angle_to_deg(u, v, -e, -n) == pytest.approx(180.0, abs=1e-6)


def _rhumb(lat: float, lon: float, u: float, v: float, dt: float) -> tuple[float, float]:
    """The exact move at a constant heading and speed on the sphere (a rhumb line)."""
    dist = math.hypot(u, v) * dt / (R_KM * 1000.0)  # rad
    heading = math.atan2(u, v)
    p1 = math.radians(lat)
    p2 = p1 + dist * math.cos(heading)
    dpsi = math.log(math.tan(math.pi / 4 + p2 / 2) / math.tan(math.pi / 4 + p1 / 2))
    q = (p2 - p1) / dpsi if abs(dpsi) > 1e-12 else math.cos(p1)
    return math.degrees(p2), lon + math.degrees(dist * math.sin(heading) / q)


@pytest.mark.parametrize(("lat", "u", "v", "dt"), [
    (33.0, 20.0, 20.0, 3600.0), (60.0, 20.0, 20.0, 3600.0), (-45.0, -15.0, 25.0, 3600.0),
    (10.0, 30.0, -10.0, 7200.0), (0.0, 0.0, 25.0, 3600.0), (50.0, 25.0, 0.0, 3600.0), (33.0, 12.0, -7.0, 60.0),
])
def test_move_follows_the_rhumb_line(lat: float, u: float, v: float, dt: float) -> None:
    got = move(lat, -111.0, u, v, dt)
    want = _rhumb(lat, -111.0, u, v, dt)
    # metres on the ground between the two: the midpoint latitude is within a few metres of the
    # rhumb line over 72-216 km, while a move at the start latitude is hundreds of metres off
    km_per_deg = R_KM * math.pi / 180.0
    north_m = (got[0] - want[0]) * km_per_deg * 1000.0
    east_m = (got[1] - want[1]) * km_per_deg * math.cos(math.radians(want[0])) * 1000.0
    assert math.hypot(north_m, east_m) < 20.0


def test_move_hand_cases() -> None:
    km_per_deg = R_KM * math.pi / 180.0
    # 25 m/s north for an hour: 90 km, in degrees of latitude; no change of longitude
    assert move(33.0, -111.0, 0.0, 25.0, 3600.0) == pytest.approx((33.0 + 90.0 / km_per_deg, -111.0), abs=1e-12)
    # 25 m/s east on the equator for an hour: 90 km of longitude
    assert move(0.0, 10.0, 25.0, 0.0, 3600.0) == pytest.approx((0.0, 10.0 + 90.0 / km_per_deg), abs=1e-12)
    # east at 60 deg: a degree of longitude is half as long
    assert move(60.0, 10.0, 25.0, 0.0, 3600.0) == pytest.approx((60.0, 10.0 + 180.0 / km_per_deg), abs=1e-9)
    assert move(33.0, -111.0, 5.0, -7.0, 0.0) == (33.0, -111.0)
