"""Scenario metres (x east, y north, z up ASL) <-> WGS84 geodetic latitude, longitude, height.

The horizontal map must be the one the DEM loaders use, `planner.geodesy`: the
orthographic projection onto the ellipsoid's tangent plane at the scenario origin, of the
point's foot on the ellipsoid.  This module is a scalar (``math``-only) version of it for
the flight loop, where a numpy call per step would cost more than the JSBSim step itself;
tests check it against `planner.geodesy`.  Heights are not projected: z is JSBSim's
`h-sl`.  JSBSim's `lat-geod` is geodetic; `lat-gc` (geocentric, up to 11.5' off) is not used.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

A_M = 6378137.0                    # WGS84 semi-major axis
F = 1.0 / 298.257223563            # WGS84 flattening
B_M = A_M * (1.0 - F)
E2 = F * (2.0 - F)                 # first eccentricity squared


def ecef_surface(lat_rad: float, lon_rad: float) -> tuple[float, float, float]:
    """ECEF (m) of the point on the ellipsoid at geodetic (lat, lon)."""
    sl, cl = math.sin(lat_rad), math.cos(lat_rad)
    n = A_M / math.sqrt(1.0 - E2 * sl * sl)
    return n * cl * math.cos(lon_rad), n * cl * math.sin(lon_rad), n * (1.0 - E2) * sl


def enu_axes(lat_rad: float, lon_rad: float):
    """East, north, up unit vectors (ECEF components) at geodetic (lat, lon)."""
    sl, cl, so, co = math.sin(lat_rad), math.cos(lat_rad), math.sin(lon_rad), math.cos(lon_rad)
    return (-so, co, 0.0), (-sl * co, -sl * so, cl), (cl * co, cl * so, sl)


def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@dataclass(frozen=True)
class LocalFrame:
    """Tangent-plane map about (origin_lat_deg, origin_lon_deg); see module docstring."""

    origin_lat_deg: float
    origin_lon_deg: float
    _p0: tuple = field(init=False, repr=False, compare=False)
    _axes: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not -89.0 <= self.origin_lat_deg <= 89.0:
            raise ValueError(f"origin_lat_deg must be within +-89 deg, got {self.origin_lat_deg}")
        if not -180.0 <= self.origin_lon_deg <= 180.0:
            raise ValueError(f"origin_lon_deg must be within +-180 deg, got {self.origin_lon_deg}")
        lat0, lon0 = math.radians(self.origin_lat_deg), math.radians(self.origin_lon_deg)
        object.__setattr__(self, "_p0", ecef_surface(lat0, lon0))
        object.__setattr__(self, "_axes", enu_axes(lat0, lon0))

    def to_map(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """(Geodetic latitude, longitude) in degrees -> map (x, y) in m."""
        p = ecef_surface(math.radians(lat_deg), math.radians(lon_deg))
        d = (p[0] - self._p0[0], p[1] - self._p0[1], p[2] - self._p0[2])
        return _dot(d, self._axes[0]), _dot(d, self._axes[1])

    def to_geodetic(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Map (x, y) in m -> (geodetic latitude, longitude) in degrees.

        The plane's normal through (x, y) meets the ellipsoid where a quadratic in the offset
        s along "up" vanishes; the root nearer the plane is taken in its stable form.
        """
        e, n, u = self._axes
        base = [self._p0[i] + x_m * e[i] + y_m * n[i] for i in range(3)]
        w = (1.0 / A_M**2, 1.0 / A_M**2, 1.0 / B_M**2)
        qa = sum(w[i] * u[i] * u[i] for i in range(3))
        qb = 2.0 * sum(w[i] * base[i] * u[i] for i in range(3))
        qc = sum(w[i] * base[i] * base[i] for i in range(3)) - 1.0
        s = -2.0 * qc / (qb + math.sqrt(qb * qb - 4.0 * qa * qc))
        p = [base[i] + s * u[i] for i in range(3)]
        lat = math.atan2(p[2], math.hypot(p[0], p[1]) * (1.0 - E2))
        return math.degrees(lat), math.degrees(math.atan2(p[1], p[0]))

    def velocity_matrix(self, lat_deg: float, lon_deg: float):
        """2x3 matrix taking local (north, east, down) velocity to map (vx, vy), m/s.

        The map is linear in ECEF, so map rates are the ECEF velocity projected on the
        origin's east and north axes (the foot-point projection drops the small change of
        the normal with height, < 1e-3 relative below 6 km).
        """
        e_l, n_l, u_l = enu_axes(math.radians(lat_deg), math.radians(lon_deg))
        e0, n0 = self._axes[0], self._axes[1]
        return ((_dot(n_l, e0), _dot(e_l, e0), -_dot(u_l, e0)),
                (_dot(n_l, n0), _dot(e_l, n0), -_dot(u_l, n0)))

    def map_velocity(self, lat_deg, lon_deg, v_north, v_east, v_down=0.0) -> tuple[float, float]:
        """Local NED ground velocity (m/s) -> map rates (vx, vy), m/s."""
        (a, b, c), (d, e, f) = self.velocity_matrix(lat_deg, lon_deg)
        return a * v_north + b * v_east + c * v_down, d * v_north + e * v_east + f * v_down

    def true_heading_rad(self, lat_deg: float, lon_deg: float, map_heading_rad: float) -> float:
        """True heading (from north, clockwise) of a horizontal map direction at a point."""
        (a, b, _c), (d, e, _f) = self.velocity_matrix(lat_deg, lon_deg)
        tx, ty = math.sin(map_heading_rad), math.cos(map_heading_rad)
        det = a * e - b * d
        v_north, v_east = (e * tx - b * ty) / det, (a * ty - d * tx) / det
        return math.atan2(v_east, v_north)

    def map_heading_rad(self, lat_deg: float, lon_deg: float, true_heading_rad: float) -> float:
        """Map heading (from +y, clockwise) of a true heading at a point."""
        vx, vy = self.map_velocity(lat_deg, lon_deg, math.cos(true_heading_rad), math.sin(true_heading_rad))
        return math.atan2(vx, vy)
