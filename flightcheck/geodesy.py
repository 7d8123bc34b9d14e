"""Scenario metres (x east, y north, z up ASL) <-> WGS84 geodetic latitude, longitude, height.

The map is the ellipsoidal sinusoidal projection about the scenario origin: y is the
meridian arc length from the origin's latitude and x is the distance along the parallel
from the origin's meridian, x = N(lat) cos(lat) (lon - lon0).  It is exact to invert
(Newton on the meridian arc), has unit scale along every parallel and along the central
meridian, and over 50 km at 45 deg its angular distortion is below 0.5 deg, which the
velocity transform below accounts for.  Heights are not projected: z is JSBSim's
`h-sl` directly, so terrain heights in the DEM and in JSBSim agree.
JSBSim's `lat-geod` is geodetic; `lat-gc` (geocentric) differs by up to 11.5' and is not used.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

A_M = 6378137.0                    # WGS84 semi-major axis
F = 1.0 / 298.257223563            # WGS84 flattening
E2 = F * (2.0 - F)                 # first eccentricity squared
_E4, _E6 = E2 * E2, E2 * E2 * E2
# Meridian arc series coefficients (Snyder 1987, eq. 3-21).
_M0 = 1.0 - E2 / 4.0 - 3.0 * _E4 / 64.0 - 5.0 * _E6 / 256.0
_M2 = 3.0 * E2 / 8.0 + 3.0 * _E4 / 32.0 + 45.0 * _E6 / 1024.0
_M4 = 15.0 * _E4 / 256.0 + 45.0 * _E6 / 1024.0
_M6 = 35.0 * _E6 / 3072.0


def meridian_arc_m(lat_rad: float) -> float:
    """Distance along the meridian from the equator to `lat_rad`, m."""
    s = math.sin
    return A_M * (_M0 * lat_rad - _M2 * s(2 * lat_rad) + _M4 * s(4 * lat_rad) - _M6 * s(6 * lat_rad))


def radii_m(lat_rad: float) -> tuple[float, float]:
    """Meridian radius rho and prime-vertical radius N at `lat_rad`, m."""
    w2 = 1.0 - E2 * math.sin(lat_rad) ** 2
    n = A_M / math.sqrt(w2)
    return n * (1.0 - E2) / w2, n


@dataclass(frozen=True)
class LocalFrame:
    """Map frame about (origin_lat_deg, origin_lon_deg); see module docstring."""

    origin_lat_deg: float
    origin_lon_deg: float

    def __post_init__(self):
        if not -80.0 <= self.origin_lat_deg <= 80.0:
            raise ValueError(f"origin_lat_deg must be within +-80 deg, got {self.origin_lat_deg}")
        if not -180.0 <= self.origin_lon_deg <= 180.0:
            raise ValueError(f"origin_lon_deg must be within +-180 deg, got {self.origin_lon_deg}")

    @property
    def _arc0_m(self) -> float:
        return meridian_arc_m(math.radians(self.origin_lat_deg))

    def to_geodetic(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Map (x, y) in m -> (geodetic latitude, longitude) in degrees."""
        target = self._arc0_m + y_m
        lat = math.radians(self.origin_lat_deg) + y_m / A_M
        for _ in range(8):
            rho, _n = radii_m(lat)
            step = (target - meridian_arc_m(lat)) / rho
            lat += step
            if abs(step) < 1e-13:
                break
        _rho, n = radii_m(lat)
        lon = math.radians(self.origin_lon_deg) + x_m / (n * math.cos(lat))
        return math.degrees(lat), math.degrees(lon)

    def to_map(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """(Geodetic latitude, longitude) in degrees -> map (x, y) in m."""
        lat = math.radians(lat_deg)
        _rho, n = radii_m(lat)
        dlon = math.radians(lon_deg - self.origin_lon_deg)
        return n * math.cos(lat) * dlon, meridian_arc_m(lat) - self._arc0_m

    def map_velocity(self, lat_deg, lon_deg, h_m, v_north, v_east) -> tuple[float, float]:
        """Ground velocity in local north/east (m/s) -> rate of change of map (x, y), m/s."""
        lat = math.radians(lat_deg)
        rho, n = radii_m(lat)
        dlon = math.radians(lon_deg - self.origin_lon_deg)
        vy = v_north * rho / (rho + h_m)
        return v_east * n / (n + h_m) - math.sin(lat) * dlon * vy, vy

    def true_velocity(self, lat_deg, lon_deg, h_m, vx, vy) -> tuple[float, float]:
        """Inverse of `map_velocity`: map rates -> (v_north, v_east) in m/s."""
        lat = math.radians(lat_deg)
        rho, n = radii_m(lat)
        dlon = math.radians(lon_deg - self.origin_lon_deg)
        return vy * (rho + h_m) / rho, (vx + math.sin(lat) * dlon * vy) * (n + h_m) / n
