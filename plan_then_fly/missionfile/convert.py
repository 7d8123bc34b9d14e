"""A mission file's items -> the :class:`~planner.path.mission.Mission` the flight check flies.

Positions: latitude/longitude to the terrain's local metres (its CRS); an item outside the DEM is
an error.  Altitudes, per item by its frame: absolute (AMSL) as given, relative to home + the
home altitude, above terrain + the DEM height under the item.  Between items the legs are
straight in AMSL, as the items were converted (an autopilot's terrain following from its own
terrain database is not modelled: a terrain-relative leg that sags below its end heights is
marked instead, :mod:`.leg_checks`).

Commands: ``NAV_TAKEOFF`` is the launch (the flight starts at its altitude over its position, or
over home when it has none: the launch itself is not flown); ``NAV_WAYPOINT`` a waypoint; the
loiters a circle of waypoints (12 a turn; radius param3, param2 for ``LOITER_TO_ALT``, 0: the
turn radius; negative: anticlockwise) flown ``param1`` turns (``LOITER_TURNS``), ``param1``
seconds at cruise speed (``LOITER_TIME``), once and the mission ends (``LOITER_UNLIM``), or
until its altitude is reached climbing or descending at the scenario's limits, then on along
the circle to where it heads for the next item (``LOITER_TO_ALT``); ``NAV_RETURN_TO_LAUNCH`` towards home at the altitude held before it
(ArduPlane with ``ALT_HOLD_RTL = -1``), joining its loiter circle there on the tangent, one turn; ``NAV_LAND`` the approach
to the decision height over the landing point (flare and touchdown are not flown).  Commands
that do not move the aircraft are listed and skipped, any other is refused by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plan_then_fly.missionfile import items as it
from plan_then_fly.missionfile.items import MissionFileError
from planner.path.mission import Mission, Phase, circle, home_ring, loiter_climbing, loiter_to_altitude

#: ArduPlane's WP_LOITER_RAD default, for a loiter of radius 0 without a turn radius to use
DEFAULT_LOITER_RADIUS_M = 60.0
#: consecutive positions closer than this (each axis) are one waypoint (files round altitudes to mm)
SAME_POINT_M = 0.01


@dataclass(frozen=True)
class Settings:
    """What the conversion takes from the scenario: the loiter radius when an item gives none,
    cruise speed (loiter time -> turns), the climb / descent angle a loiter-to-altitude keeps,
    the height over the landing point where an approach ends."""

    turn_radius_m: float
    cruise_speed_mps: float
    max_climb_angle_deg: float
    max_descent_angle_deg: float
    decision_height_m: float


@dataclass(frozen=True, eq=False)
class Imported:
    """One mission file flown: the :class:`Mission`, and per waypoint of
    ``mission.waypoints_xyz_m``: ``item`` (index in the file), ``reference`` (its frame's
    altitude reference), ``asked_agl_m`` (a terrain-relative item's height above terrain, else
    NaN); ``ignored`` (index, command name) of the items skipped, ``unreached`` those after the
    mission's end item."""

    mission: Mission
    item: np.ndarray
    reference: tuple[str, ...]
    asked_agl_m: np.ndarray
    ignored: tuple[tuple[int, str], ...]
    unreached: tuple[tuple[int, str], ...]


def _local(terrain, path, item_field: str, lat: float, lon: float) -> tuple[float, float]:
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise MissionFileError(item_field, f"latitude/longitude ({lat:g}, {lon:g}) out of range", path)
    x, y = (float(v) for v in terrain.crs.from_latlon(lat, lon))
    if not (terrain.x_min_m <= x <= terrain.x_max_m and terrain.y_min_m <= y <= terrain.y_max_m):
        raise MissionFileError(item_field, f"latitude/longitude ({lat:.7f}, {lon:.7f}) is outside the terrain "
                               f"(DEM {terrain.name}: it is {x:.0f}, {y:.0f} m on its map, the DEM spans "
                               f"x {terrain.x_min_m:.0f}..{terrain.x_max_m:.0f}, y {terrain.y_min_m:.0f}.."
                               f"{terrain.y_max_m:.0f} m)", path)
    return x, y


def item_xyz(terrain, path, item: it.MissionItem, home_alt_m: float) -> tuple[np.ndarray, float]:
    """(x, y, z AMSL) of a positioned item, and its asked height above terrain (NaN unless its
    frame is terrain-relative)."""
    x, y = _local(terrain, path, item.field, item.lat_deg, item.lon_deg)
    ground = float(terrain.height_m(x, y))
    ref = item.reference
    if ref == "none":
        raise MissionFileError(f"{item.field}.frame", f"{item.name} needs a global frame (0, 3, 10), got 2", path)
    z = item.alt_m + {"amsl": 0.0, "home": home_alt_m, "terrain": ground}[ref]
    return np.array([x, y, z]), (item.alt_m if ref == "terrain" else math.nan)


def _loiter(item, centre, prev, s: Settings, next_xy=None) -> tuple[np.ndarray, bool]:
    """(waypoints of a loiter item after ``prev``, whether the mission ends there); a loiter to
    altitude leaves its circle heading for ``next_xy``, the next item's position."""
    radius = item.params[1] if item.command == it.NAV_LOITER_TO_ALT else item.params[2]
    radius = radius or s.turn_radius_m or DEFAULT_LOITER_RADIUS_M
    r = abs(radius)
    if item.command == it.NAV_LOITER_TURNS:
        return circle(centre, radius, prev, max(item.params[0], 1.0 / 12), centre[2], centre[2]), False
    if item.command == it.NAV_LOITER_TIME:
        turns = max(item.params[0] * s.cruise_speed_mps / (2 * math.pi * r), 1.0 / 12)
        return circle(centre, radius, prev, turns, centre[2], centre[2]), False
    if item.command == it.NAV_LOITER_UNLIM:   # one turn; reaching its altitude first, at the limits
        if abs(centre[2] - prev[2]) > SAME_POINT_M:
            return loiter_climbing(centre, radius, prev, s.max_climb_angle_deg, s.max_descent_angle_deg), True
        return circle(centre, radius, prev, 1.0, centre[2], centre[2]), True
    # LOITER_TO_ALT: whole turns climbing or descending at the limit, then on to the exit
    return loiter_to_altitude(centre, radius, prev, s.max_climb_angle_deg, s.max_descent_angle_deg, next_xy), False


def _next_xy(terrain, path, items, k: int):
    """The map position of the first item after ``items[k]`` that has one (None: none)."""
    for item in items[k + 1:]:
        if item.command in it.FLOWN and item.command not in (it.NAV_TAKEOFF, it.NAV_RETURN_TO_LAUNCH):
            return np.array(_local(terrain, path, item.field, item.lat_deg, item.lon_deg))
    return None


def convert(mf: it.MissionFile, terrain, s: Settings) -> Imported:
    """The :class:`Imported` mission of a :class:`~.items.MissionFile` over ``terrain``."""
    path = Path(mf.path)
    if terrain.crs is None:
        raise MissionFileError(None, "the scenario's terrain is not georeferenced (no CRS): mission files "
                               "in latitude/longitude cannot be placed on it", path)
    hx, hy = _local(terrain, path, "home", mf.home[0], mf.home[1])
    home = np.array([hx, hy, mf.home[2]])
    pts, owner, refs, agl, ignored, unreached = [], [], [], [], [], []
    phase_at = {"climb_out": None, "enroute": None, "end": None, "kind": "goal"}   # where phases start; the end

    def add(xyz, item, ref, asked):
        xyz = np.asarray(xyz, float)
        if pts and np.all(np.abs(xyz - pts[-1]) < SAME_POINT_M):
            return      # a loiter starting where the aircraft is, a waypoint where a loiter ends
        pts.append(xyz)
        owner.append(item.index)
        refs.append(ref)
        agl.append(asked)

    ended = False
    for k, item in enumerate(mf.items):
        if ended:
            unreached.append((item.index, item.name))
            continue
        if item.command in it.NO_MOTION:
            ignored.append((item.index, item.name))
            if item.command == it.DO_LAND_START and pts and phase_at["end"] is None:
                phase_at["end"] = len(pts) - 1       # the landing sequence (the end phase) starts here
            continue
        if item.command not in it.FLOWN:
            raise MissionFileError(item.field, f"item {item.index}: {item.name} changes what the aircraft flies "
                                   "and is not simulated; remove it to check the rest", path)
        if item.command == it.NAV_TAKEOFF:
            if pts:
                raise MissionFileError(item.field, f"item {item.index}: NAV_TAKEOFF after other waypoints", path)
            has_position = abs(item.lat_deg) > 0 or abs(item.lon_deg) > 0
            xyz, asked = item_xyz(terrain, path, item, home[2]) if has_position else (None, math.nan)
            if xyz is None:     # a plane's takeoff without a position climbs out over home
                z = item.alt_m + {"amsl": 0.0, "home": home[2], "terrain": float(terrain.height_m(hx, hy)),
                                  "none": home[2]}[item.reference]
                xyz = np.array([hx, hy, z])
            add(xyz, item, item.reference, asked)
            phase_at["climb_out"] = 0
            continue
        if item.command == it.NAV_RETURN_TO_LAUNCH:
            if not pts:
                raise MissionFileError(item.field, f"item {item.index}: RTL before any waypoint", path)
            phase_at["end"] = phase_at["end"] if phase_at["end"] is not None else len(pts) - 1
            z = pts[-1][2]
            ring = home_ring((hx, hy), z, pts[-1][:2], s.turn_radius_m or DEFAULT_LOITER_RADIUS_M)
            for p in ring:
                add(p, item, "amsl", math.nan)
            ended, phase_at["kind"] = True, "rtl"
            continue
        xyz, asked = item_xyz(terrain, path, item, home[2])
        if item.command == it.NAV_LAND:
            if not pts:
                raise MissionFileError(item.field, f"item {item.index}: NAV_LAND before any waypoint", path)
            phase_at["end"] = phase_at["end"] if phase_at["end"] is not None else len(pts) - 1
            xyz[2] = float(terrain.height_m(xyz[0], xyz[1])) + s.decision_height_m
            add(xyz, item, "terrain", s.decision_height_m)
            ended, phase_at["kind"] = True, "land"
            continue
        if item.command == it.NAV_WAYPOINT:
            add(xyz, item, item.reference, asked)
            if phase_at["climb_out"] is not None and phase_at["enroute"] is None:
                phase_at["enroute"] = len(pts) - 1     # the climb-out ends at the first waypoint
            continue
        if not pts:
            raise MissionFileError(item.field, f"item {item.index}: a loiter as the first item (no way to it)", path)
        ahead = _next_xy(terrain, path, mf.items, k) if item.command == it.NAV_LOITER_TO_ALT else None
        ring, ended = _loiter(item, xyz, pts[-1], s, ahead)
        if ended:
            phase_at["end"] = phase_at["end"] if phase_at["end"] is not None else len(pts) - 1
            phase_at["kind"] = "loiter"
        add(ring[0], item, item.reference, asked)
        for p in ring[1:]:
            add(p, item, item.reference, asked)
    if len(pts) < 2:
        raise MissionFileError("mission", "fewer than two positions to fly between", path)
    return Imported(_phased(path.name, home, np.array(pts), phase_at), np.array(owner),
                    tuple(refs), np.array(agl, float), tuple(ignored), tuple(unreached))


def _phased(label: str, home, xyz: np.ndarray, phase_at: dict) -> Mission:
    """Climb-out from the launch to the first waypoint after it, en route, end from the waypoint
    before the end item on (each phase shares its first waypoint with the one before)."""
    a = 0
    if phase_at["climb_out"] is not None and len(xyz) > 2:
        a = phase_at["enroute"] if phase_at["enroute"] else 1
    b = phase_at["end"] if phase_at["end"] is not None and phase_at["end"] > a else len(xyz) - 1
    phases = ([Phase("climb_out", xyz[:a + 1], note="as imported")] if a else []) + \
        [Phase("enroute", xyz[a:b + 1], note="as imported")] + \
        ([Phase("end", xyz[b:], note="as imported")] if b < len(xyz) - 1 else [])
    launch = float(xyz[0, 2] - home[2]) if a else 0.0
    end = phase_at["kind"] if b < len(xyz) - 1 else "goal"
    return Mission(label, home, tuple(phases), launch_height_agl_m=launch, end=end, source=label)
