"""Local metres <-> WGS-84 geodetic coordinates about a scenario origin.

The horizontal map is the orthographic projection onto the tangent plane of the WGS-84
ellipsoid at the origin (local east/north of the point's foot on the ellipsoid), computed
exactly through ECEF; the vertical coordinate is height above sea level, unchanged.  Both
directions are closed-form, so a round trip is exact to rounding (~1e-9 m).

Against true distances on the ellipsoid the plane shortens a distance s from the origin by
about s^3 / (6 R^2): 0.04 m at 22 km (the corner of the Jacksboro DEM), 0.5 m at 50 km.
Heights are kept as heights above the ellipsoid-at-sea-level, never as tangent-plane "up",
which at 15 km would already be 18 m off.
"""

from __future__ import annotations

import numpy as np

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_B_M = WGS84_A_M * (1.0 - WGS84_F)
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)


def _ecef(lat_rad, lon_rad):
    """ECEF of points on the ellipsoid surface (height 0)."""
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * np.sin(lat_rad) ** 2)
    return np.stack(
        [
            n * np.cos(lat_rad) * np.cos(lon_rad),
            n * np.cos(lat_rad) * np.sin(lon_rad),
            n * (1.0 - WGS84_E2) * np.sin(lat_rad),
        ],
        axis=-1,
    )


def _enu_axes(lat0_rad: float, lon0_rad: float) -> np.ndarray:
    """Rows: east, north, up unit vectors at the origin, in ECEF."""
    sl, cl = np.sin(lat0_rad), np.cos(lat0_rad)
    so, co = np.sin(lon0_rad), np.cos(lon0_rad)
    return np.array([[-so, co, 0.0], [-sl * co, -sl * so, cl], [cl * co, cl * so, sl]])


def geodetic_to_local(lat_deg, lon_deg, origin_lat_deg: float, origin_lon_deg: float):
    """Geodetic latitude/longitude (deg) -> local (x east, y north) in metres."""
    lat0, lon0 = np.radians(origin_lat_deg), np.radians(origin_lon_deg)
    p = _ecef(np.radians(np.asarray(lat_deg, float)), np.radians(np.asarray(lon_deg, float)))
    d = p - _ecef(np.array(lat0), np.array(lon0))
    axes = _enu_axes(lat0, lon0)
    return d @ axes[0], d @ axes[1]


def local_to_geodetic(x_m, y_m, origin_lat_deg: float, origin_lon_deg: float):
    """Local (x east, y north) metres -> geodetic latitude/longitude in degrees.

    The point is where the tangent-plane normal through (x, y) meets the ellipsoid: a
    quadratic in the offset along "up", solved in closed form (the root nearer the plane).
    """
    lat0, lon0 = np.radians(origin_lat_deg), np.radians(origin_lon_deg)
    e, n, u = _enu_axes(lat0, lon0)
    base = _ecef(np.array(lat0), np.array(lon0)) + np.multiply.outer(np.asarray(x_m, float), e)
    base = base + np.multiply.outer(np.asarray(y_m, float), n)
    w = np.array([1.0 / WGS84_A_M**2, 1.0 / WGS84_A_M**2, 1.0 / WGS84_B_M**2])
    qa = np.sum(w * u * u)
    qb = 2.0 * np.sum(w * base * u, axis=-1)
    qc = np.sum(w * base * base, axis=-1) - 1.0
    # Stable root of qa s^2 + qb s + qc = 0 closest to s = 0 (qb > 0 near the origin).
    s = -2.0 * qc / (qb + np.sqrt(qb * qb - 4.0 * qa * qc))
    p = base + s[..., None] * u
    lon = np.arctan2(p[..., 1], p[..., 0])
    rho = np.hypot(p[..., 0], p[..., 1])
    # On the surface the geodetic latitude follows from the normal direction exactly.
    lat = np.arctan2(p[..., 2], rho * (1.0 - WGS84_E2))
    return np.degrees(lat), np.degrees(lon)
