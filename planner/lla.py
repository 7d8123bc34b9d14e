"""Scenario points given as ``[lat_deg, lon_deg, alt_m]``: ``start_lla``, ``goal_lla``,
``via_points_lla`` of the ``[path]`` table, turned into the local ``_m`` fields.

The altitude is above mean sea level (the DEM's vertical datum), so it is z unchanged;
latitude and longitude are in the datum of the terrain's CRS (:mod:`planner.geodesy`).
"""

from __future__ import annotations

import math

from planner.config import ScenarioError
from planner.terrain import Terrain

LLA_FIELDS = (("start_lla", "start_m"), ("goal_lla", "goal_m"), ("via_points_lla", "via_points_m"))


def resolve_lla(table, terrain: Terrain):
    """The ``[path]`` table with every ``*_lla`` field replaced by its ``*_m`` field.

    Errors name the field: both forms given, a terrain without a CRS, a malformed point, a
    point outside the terrain.
    """
    if not isinstance(table, dict):
        return table
    out = dict(table)
    for lla, metres in LLA_FIELDS:
        if lla not in table:
            continue
        if metres in table:
            raise ScenarioError(f"path.{lla}", f"give {lla} or {metres}, not both")
        if terrain.crs is None:
            raise ScenarioError(f"path.{lla}", f"the terrain has no CRS ({terrain.crs_description}); "
                                f"give {metres}")
        many = lla == "via_points_lla"
        points = table[lla] if many else [table[lla]]
        if not isinstance(points, list):
            raise ScenarioError(f"path.{lla}", "must be an array of [lat_deg, lon_deg, alt_m]")
        converted = [_to_local(p, f"path.{lla}[{i}]" if many else f"path.{lla}", terrain)
                     for i, p in enumerate(points)]
        out[metres] = converted if many else converted[0]
        del out[lla]
    return out


def _to_local(point, where: str, terrain: Terrain) -> list[float]:
    ok = (isinstance(point, list) and len(point) == 3
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                  for v in point))
    if not ok:
        raise ScenarioError(where, f"must be [lat_deg, lon_deg, alt_m] (3 finite numbers), got {point!r}")
    lat, lon, alt = (float(v) for v in point)
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise ScenarioError(where, f"latitude {lat:g} / longitude {lon:g} out of range")
    x, y = (float(v) for v in terrain.crs.from_latlon(lat, lon))
    if not (math.isfinite(x) and math.isfinite(y) and terrain.contains(x, y)):
        raise ScenarioError(where, f"({lat:.7f}, {lon:.7f}) is outside the terrain ({terrain.name}: "
                            f"{_extent_latlon(terrain)})")
    return [x, y, alt]


def _extent_latlon(terrain: Terrain) -> str:
    lat, lon = terrain.crs.to_latlon([terrain.x_min_m, terrain.x_max_m], [terrain.y_min_m, terrain.y_max_m])
    return f"lat {lat[0]:.5f} to {lat[1]:.5f}, lon {lon[0]:.5f} to {lon[1]:.5f} at its corners"
