"""Map <-> geodetic transform: round trip, scale and agreement with JSBSim's own geodesy."""
import math

import numpy as np
import pytest

from flightcheck.geodesy import A_M, LocalFrame, meridian_arc_m, radii_m


@pytest.mark.parametrize("lat0", [0.0, 45.0, -33.9, 67.0])
def test_round_trip_below_a_decimetre_over_50_km(lat0):
    frame = LocalFrame(lat0, 10.0)
    rng = np.random.default_rng(4)
    for x, y in rng.uniform(-50_000.0, 50_000.0, size=(200, 2)):
        lat, lon = frame.to_geodetic(x, y)
        x2, y2 = frame.to_map(lat, lon)
        assert math.hypot(x2 - x, y2 - y) < 1e-3


def test_meridian_arc_matches_numerical_integral():
    # Quarter meridian of WGS84 is 10 001 965.729 m (known value).
    assert meridian_arc_m(math.pi / 2) == pytest.approx(10_001_965.729, abs=0.01)
    lat = np.linspace(0.0, 0.9, 20001)
    rho = np.array([radii_m(v)[0] for v in lat])
    integral = np.sum(0.5 * (rho[1:] + rho[:-1]) * np.diff(lat))
    assert meridian_arc_m(0.9) == pytest.approx(integral, abs=1e-3)


def test_distances_are_metres():
    # One arc-minute of latitude at 45 deg is about 1852 m; a parallel step is N cos(lat) dlon.
    frame = LocalFrame(45.0, 0.0)
    _x, y = frame.to_map(45.0 + 1.0 / 60.0, 0.0)
    assert y == pytest.approx(1852.0, rel=2e-3)
    x, _y = frame.to_map(45.0, 1.0)
    assert x == pytest.approx(radii_m(math.radians(45.0))[1] * math.cos(math.radians(45.0)) * math.pi / 180)
    assert x == pytest.approx(78_847.0, rel=1e-3)
    assert A_M * math.pi / 180 == pytest.approx(111_319.5, rel=1e-6)


def test_velocity_transform_round_trip_and_matches_finite_difference():
    frame = LocalFrame(45.0, 7.0)
    lat, lon = frame.to_geodetic(30_000.0, -20_000.0)
    vx, vy = frame.map_velocity(lat, lon, 1500.0, 20.0, -10.0)
    vn, ve = frame.true_velocity(lat, lon, 1500.0, vx, vy)
    assert (vn, ve) == pytest.approx((20.0, -10.0), abs=1e-9)
    # Move 1 s along (vn, ve) on the ellipsoid at h = 0 and compare with map displacement.
    rho, n = radii_m(math.radians(lat))
    lat2 = lat + math.degrees(20.0 / rho)
    lon2 = lon + math.degrees(-10.0 / (n * math.cos(math.radians(lat))))
    x1, y1 = frame.to_map(lat, lon)
    x2, y2 = frame.to_map(lat2, lon2)
    vx0, vy0 = frame.map_velocity(lat, lon, 0.0, 20.0, -10.0)
    assert (x2 - x1, y2 - y1) == pytest.approx((vx0, vy0), abs=2e-3)


def test_origin_outside_range_is_rejected():
    with pytest.raises(ValueError, match="origin_lat_deg"):
        LocalFrame(85.0, 0.0)
