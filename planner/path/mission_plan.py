"""The whole mission around a planned path: climb-out from the launch, the path, and an end.

* Climb-out.  The launch (not simulated) ends ``launch_height_agl_m`` over home.  With home
  under the start, the start cannot be reached by a straight climb: the aircraft loiters to
  altitude on a circle of the loiter radius, first the two through the start tangent to the
  path's first leg (whole turns at most the climb limit, so it leaves the circle at the start on
  the path's heading), then circles moved away, from which it leaves on the tangent towards the
  waypoint it joins.  The circle's altitude is the joined waypoint's, raised where the terrain
  around the circle needs it (the leg from it then descends within the limit).  Where no circle
  joins the path at the start (a start nearer the area's edge than a turn needs, terrain rising
  around it), the climb-out joins the path at a later waypoint, the first that works within
  half its length; the path before it is not flown and the phase's note says so.  With home
  elsewhere, a straight climb leg to the start when it is within the climb limit and clear,
  else the loiter.
* End.  ``loiter``: one turn of a circle through the goal tangent to the last leg (the autopilot
  goes on circling), at the goal's altitude or, where the terrain around the circle needs it,
  climbing on it at the climb limit to the altitude that clears it (:func:`loiter_climbing`).
  ``rtl``: the autopilot's own return is a straight line at the altitude it
  holds; it is taken only when that line is clear, else a return is planned over the planner's
  lattice (:mod:`planner.optimize.lattice`: every edge clear, within the climb/descent limits);
  it ends over home, where the autopilot circles.  ``land``: to the start of a straight approach
  along ``landing_heading``, down at the glide angle to the decision height over the landing
  point (flare and touchdown are left to the autopilot).  Both leave the goal along an arc of
  the loiter circle, turning towards where they go.
* Every phase is checked like the path: exact clearance above the bilinear terrain (the
  planner's kernel) against the planned clearance, the planned ceiling, the area; each problem
  is named.  Rally points are checked likewise on their loiter circle.

The same circles are what :mod:`plan_then_fly.missionfile` flies for the loiter and return
items, so an exported mission read back is this mission (:func:`loiter_to_altitude`, :func:`home_ring`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.evaluate.kernels import min_clearance
from planner.optimize.lattice import LatticeLimits, LatticeSettings, build_lattice, route
from planner.path.mission import (SAME_POINT_M, Mission, Phase, aligned_circles, circle, circle_candidates, densified,
                                  exit_arc, home_ring, loiter_climbing, loiter_to_altitude, tangent_circles, turn_deg)


@dataclass(frozen=True)
class MissionPlanSettings:
    """The resolved ``[mission]`` of one scenario (local metres, z AMSL; angles in degrees)."""

    home_xyz_m: tuple[float, float, float]
    launch_height_agl_m: float
    end: str
    loiter_radius_m: float
    climb_angle_deg: float
    descent_angle_deg: float
    landing_xyz_m: tuple | None = None
    landing_heading_deg: float = 0.0
    decision_height_agl_m: float = 0.0
    approach_length_m: float = 0.0
    glide_angle_deg: float = 3.0
    rally_xyz_m: tuple = ()
    #: the launch height was left to the planner: the lowest at least ``launch_height_agl_m``
    #: from which the climb-out keeps the planned clearance
    launch_auto: bool = False

    def landing_approach(self) -> tuple[np.ndarray, np.ndarray]:
        """(where the approach starts, the decision point) of a ``land`` end, (3,) each: the
        decision point ``decision_height_agl_m`` over the landing point, the approach
        ``approach_length_m`` before it on the landing heading, up the glide angle."""
        land = np.asarray(self.landing_xyz_m, float)
        u = np.array([math.sin(math.radians(self.landing_heading_deg)), math.cos(math.radians(self.landing_heading_deg))])
        decision = np.r_[land[:2], land[2] + self.decision_height_agl_m]
        return np.r_[decision[:2] - self.approach_length_m * u,
                     decision[2] + self.approach_length_m * math.tan(math.radians(self.glide_angle_deg))], decision


@dataclass(frozen=True)
class Item:
    """One exported mission item in local metres: MAVLink ``command``, ``xyz_m`` (z AMSL),
    ``params`` param1-4 (None: unchanged)."""

    command: int
    xyz_m: tuple[float, float, float]
    params: tuple = (0.0, 0.0, 0.0, None)


@dataclass(frozen=True, eq=False)
class PlannedMission:
    """A candidate's whole mission, its exported ``items`` and the ``problems`` found."""

    mission: Mission
    items: tuple[Item, ...]
    problems: tuple[str, ...]


def _problems(name: str, xyz, terrain, lim: LatticeLimits) -> list[str]:
    xyz = np.asarray(xyz, float)
    out = []
    if len(xyz) >= 2:
        c = float(min_clearance(np.ascontiguousarray(xyz[None]), terrain.x_m, terrain.y_m, terrain.z_m)[0])
        if c < lim.clearance_m - 1e-6:
            out.append(f"{name}: clearance {c:.1f} m < {lim.clearance_m:g} m")
    if xyz[:, 2].max() > lim.ceiling_m + 1e-6:
        out.append(f"{name}: altitude {xyz[:, 2].max():.1f} m > ceiling {lim.ceiling_m:g} m")
    x0, x1, y0, y1 = lim.box_m
    ref = densified(xyz)
    if np.any((ref[:, 0] < x0) | (ref[:, 0] > x1) | (ref[:, 1] < y0) | (ref[:, 1] > y1)) or \
            not np.all(lim.in_polygon(ref[:, :2])):
        out.append(f"{name}: leaves the flyable area")
    return out


def _sharpness(xyz, heading_xy) -> float:
    """The sharpest heading change along ``xyz`` and into ``heading_xy`` after it (deg)."""
    d = np.diff(np.asarray(xyz, float)[:, :2], axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-6]
    dirs = list(d) + [np.asarray(heading_xy, float)[:2]]
    return max((turn_deg(a, b) for a, b in zip(dirs[:-1], dirs[1:])), default=0.0)


def _turn_problems(name: str, xyz, before_xy, after_xy, lim: LatticeLimits) -> list[str]:
    """A turn tighter than the turn radius allows where ``xyz`` joins the legs around it (the
    autopilot's fillets shrink to half of the shorter leg: :func:`planner.path.waypoints.fillet_radius_m`)."""
    from planner.path.waypoints import fillet_radius_m

    if lim.turn_radius_m <= 0:
        return []
    pts = np.vstack([p for p in (before_xy, xyz, after_xy) if p is not None])
    pts = pts[np.r_[True, np.hypot(*np.diff(pts[:, :2], axis=0).T) > 1e-6]]
    r = fillet_radius_m(pts)
    # circles of 12 points fly fillets 3 % tighter than themselves (a loiter radius above the turn radius)
    return [f"{name}: a turn of radius {r:.0f} m < {lim.turn_radius_m:.0f} m"] if r < 0.95 * lim.turn_radius_m else []


def _best(tries):
    """The clear try with the gentlest turns (in 15 deg steps; the first of equals); when none is
    clear, the better of the two tangent circles (the first two tries: the fewest problems, a
    turn too tight for the aircraft counting double): a circle moved away is only worth its
    extra legs and turns when it clears every check."""
    def weight(problems):
        return sum(2 if "a turn of radius" in p else 1 for p in problems)

    clear = [t for t in tries if not t[2]]
    if clear:
        return min(clear, key=lambda t: round(t[3] / 15.0))[:3]
    return min(tries[:2], key=lambda t: (weight(t[2]), round(t[3] / 15.0)))[:3]


#: How far along the path the climb-out may join it: the first waypoints within this share of its length.
JOIN_SHARE = 0.5


def _join_indices(path_xyz) -> list[int]:
    """The waypoints the climb-out may join the path at: the start, then the following ones within
    :data:`JOIN_SHARE` of the path's horizontal length (the last leg always left to fly)."""
    w = np.asarray(path_xyz, float)
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(w[:, :2], axis=0).T))]
    return [k for k in range(len(w) - 1) if k == 0 or s[k] <= JOIN_SHARE * s[-1]]


def climb_out(path_xyz, terrain, lim: LatticeLimits, s: MissionPlanSettings):
    """(climb-out waypoints from the launch to where it joins the path, exported items, problems,
    the index of the path's waypoint it joins).

    A straight climb leg to the start when home is elsewhere and the leg is clear and within the
    limits.  Else a loiter to altitude on a circle near the start: the two through it tangent to
    the first leg first, then circles moved away (:func:`planner.path.mission.circle_candidates`);
    its altitude the joined waypoint's, raised until the circle keeps the planned clearance (the
    leg from the circle then descends within the descent limit).  Where no circle joins the path
    at the start without leaving the area, hitting the terrain or turning tighter than the
    aircraft can, the climb-out joins it at a later waypoint (the first that works, within
    :data:`JOIN_SHARE` of its length): the path before it is not flown.
    """
    w = np.asarray(path_xyz, float)
    home, start = np.asarray(s.home_xyz_m, float), w[0]
    launch = np.r_[home[:2], home[2] + s.launch_height_agl_m]
    takeoff = Item(22, tuple(launch), (15.0, 0.0, 0.0, None))
    if np.hypot(*(start[:2] - launch[:2])) >= 1.0:
        leg = np.array([launch, start])
        gamma = math.degrees(math.atan2(start[2] - launch[2], float(np.hypot(*(start[:2] - launch[:2])))))
        if -s.descent_angle_deg <= gamma <= s.climb_angle_deg and not _problems("climb-out leg", leg, terrain, lim):
            return leg, (takeoff,), [], 0
    elif abs(start[2] - launch[2]) < 1e-6:
        return start[None], (takeoff,), [], 0
    first = []
    for k in _join_indices(w):
        tries = [_loiter_try(w, k, radius, centre, launch, takeoff, terrain, lim, s)
                 for radius, centre in aligned_circles(w[k], w[k + 1] - w[k], s.loiter_radius_m)]
        first = first or tries
        clear = [t for t in tries if not t[2]]
        if clear:   # the shortest (to the metre, the first of equals); a turn onto the path
            # sharper than a 12-point circle's own last counts against it
            xyz, items, problems, _ = min(clear, key=lambda t: (t[3] > 30.0 + 1e-6, round(_length(t[0]))))
            return xyz, items, problems, k
    return _best(first) + (0,)


def _length(xyz) -> float:
    return float(np.sum(np.linalg.norm(np.diff(np.asarray(xyz, float), axis=0), axis=1)))


def _loiter_try(w, k: int, radius: float, centre, launch, takeoff: Item, terrain, lim: LatticeLimits,
                s: MissionPlanSettings):
    """One climb-out loiter: (waypoints, items, problems, sharpest turn) on the circle of
    ``centre`` (x, y) and signed ``radius`` joining the path at its waypoint ``k``."""
    target, heading = w[k], w[k + 1] - w[k]
    z_c = _circle_z(centre, radius, float(target[2]), terrain, lim)
    top = np.r_[centre[:2], z_c]
    z0 = _launch_z(top, radius, launch, z_c, terrain, lim, s)
    helix = loiter_to_altitude(top, radius, np.r_[launch[:2], z0], s.climb_angle_deg, s.descent_angle_deg,
                               exit_towards=target[:2])
    xyz = [np.r_[launch[:2], z0]]
    for p in helix:                # a point the one before already is (the launch on the circle) once
        if np.linalg.norm(p - xyz[-1]) > SAME_POINT_M:
            xyz.append(p)
    if np.linalg.norm(xyz[-1] - target) <= SAME_POINT_M:
        xyz[-1] = target           # the circle through it ends there: exactly
    else:
        xyz.append(target)
    xyz = np.array(xyz)
    items = (Item(22, (launch[0], launch[1], z0), takeoff.params), Item(31, tuple(top), (0.0, radius, 0.0, 0.0)))
    problems = _problems("climb-out loiter", xyz, terrain, lim) + \
        _turn_problems("climb-out", xyz, None, np.r_[target[:2] + heading[:2], target[2]], lim)
    h = float(np.hypot(*(target[:2] - helix[-1, :2])))
    gamma = math.degrees(math.atan2(z_c - float(target[2]), max(h, 1e-9)))
    if gamma > s.descent_angle_deg + 1e-6:
        problems.append(f"climb-out: the leg down from the circle at {gamma:.1f} deg > {s.descent_angle_deg:.1f} deg")
    return xyz, items, problems, _sharpness(xyz, heading)


def _circle_z(centre, radius: float, z_m: float, terrain, lim: LatticeLimits, ceiling_m: float | None = None) -> float:
    """A circle's altitude: ``z_m``, raised until the circle keeps the planned clearance (at most to
    ``ceiling_m``; None: the planned ceiling)."""
    top = float(lim.ceiling_m if ceiling_m is None else ceiling_m)
    for _ in range(6):
        ring = circle(np.r_[centre[:2], z_m], radius, np.asarray(centre[:2]) + [1.0, 0.0], 1.0, z_m, z_m)
        c = float(min_clearance(np.ascontiguousarray(ring[None]), terrain.x_m, terrain.y_m, terrain.z_m)[0])
        if c >= lim.clearance_m - 1e-6 or z_m >= top:
            break
        z_m = min(z_m + lim.clearance_m - c + 0.5, top)
    return float(z_m)


def _launch_z(centre, radius, launch, z_top: float, terrain, lim: LatticeLimits, s: MissionPlanSettings) -> float:
    """The launch altitude: ``launch``'s, raised (when the planner chooses it) until the climb-out
    circle from there keeps the planned clearance (terrain rising around home), at most to ``z_top``."""
    z0 = float(launch[2])
    if not s.launch_auto:
        return z0
    for _ in range(6):
        ring = loiter_to_altitude(centre, radius, np.r_[launch[:2], z0], s.climb_angle_deg, s.descent_angle_deg)
        c = float(min_clearance(np.ascontiguousarray(np.vstack([np.r_[launch[:2], z0], ring])[None]),
                                terrain.x_m, terrain.y_m, terrain.z_m)[0])
        if c >= lim.clearance_m - 1e-6 or z0 >= z_top:
            break
        z0 = min(z0 + lim.clearance_m - c + 0.5, z_top)
    return z0


def _ring_height(home, z_m: float, terrain, lim: LatticeLimits, s: MissionPlanSettings) -> float:
    """The return's altitude: ``z_m``, raised until the circle over home keeps the planned clearance
    (not held to the ceiling: what it must reach is listed as a problem)."""
    return _circle_z(home, s.loiter_radius_m, z_m, terrain, lim, ceiling_m=math.inf)


def _goal_arc(goal, heading_xy, target_xyz, radius_m: float) -> np.ndarray:
    """From the goal along the loiter circle tangent to the last leg, turning towards the
    target, to where it heads there (the whole turn when the target is inside the circle)."""
    u = np.asarray(heading_xy, float)[:2]
    to_target = np.asarray(target_xyz, float)[:2] - np.asarray(goal, float)[:2]
    cross = u[0] * to_target[1] - u[1] * to_target[0]
    radius, centre = tangent_circles(goal, heading_xy, radius_m)[0 if cross < 0 else 1]
    if np.hypot(*(np.asarray(target_xyz, float)[:2] - centre[:2])) <= radius_m:
        return circle(centre, radius, goal, 1.0, goal[2], goal[2])
    return exit_arc(centre, radius, goal, target_xyz)


def _straight_or_planned(a, b, terrain, lim: LatticeLimits, what: str):
    """(polyline a -> b, note, problems): the straight leg when it is clear and within the
    limits, else a lattice route (collinear steps merged)."""
    leg = np.array([a, b], float)
    h = float(np.hypot(*(leg[1, :2] - leg[0, :2])))
    gamma = math.degrees(math.atan2(leg[1, 2] - leg[0, 2], max(h, 1e-9)))
    problems = _problems(f"straight {what}", leg, terrain, lim)
    within = -math.degrees(lim.descent_rad or math.pi) <= gamma <= math.degrees(lim.climb_rad or math.pi)
    if not problems and within:
        return leg, f"straight {what}", []
    found = route(build_lattice(terrain, leg[0], leg[1], lim, LatticeSettings()), lim.clearance_m, 15.0)
    why = "; ".join(problems) if problems else f"straight {what}: path angle {gamma:.1f} deg beyond the limits"
    if found is None:
        return leg, f"straight {what} (no planned one found)", [why, f"no planned {what} on the lattice"]
    return _merged(found), f"planned {what} (refused: {why})", []


def _merged(xyz: np.ndarray) -> np.ndarray:
    """A polyline without its interior points that lie on the line of their neighbours."""
    keep = [0]
    for i in range(1, len(xyz) - 1):
        a, b = xyz[i] - xyz[keep[-1]], xyz[i + 1] - xyz[i]
        if np.linalg.norm(np.cross(a, b)) > 1e-6 * np.linalg.norm(a) * np.linalg.norm(b):
            keep.append(i)
    return xyz[keep + [len(xyz) - 1]]


def _arc_items(xyz) -> tuple[Item, ...]:
    return tuple(Item(16, tuple(float(v) for v in p)) for p in xyz)


def end_phase(path_xyz, terrain, lim: LatticeLimits, s: MissionPlanSettings, heading_xy=None):
    """(end waypoints from the goal on, exported items, problems, how it was made)."""
    w = np.asarray(path_xyz, float)
    goal = w[-1]
    heading = w[-1] - w[-2] if heading_xy is None else np.r_[np.asarray(heading_xy, float)[:2], 0.0]
    if s.end == "loiter":
        tries = []
        for radius, centre in circle_candidates(goal, heading, s.loiter_radius_m):
            # at the goal's altitude, raised (climbing on the circle) where the terrain around it needs it
            top = np.r_[centre[:2], _circle_z(centre, radius, float(goal[2]), terrain, lim)]
            ring = loiter_climbing(top, radius, goal, s.climb_angle_deg, s.descent_angle_deg)
            xyz = np.vstack([goal, ring]) if np.linalg.norm(ring[0] - goal) > SAME_POINT_M else ring
            problems = _problems("end loiter", xyz, terrain, lim) + _turn_problems("end loiter", xyz, w[-2], None, lim)
            tries.append((xyz, (Item(17, tuple(top), (0.0, 0.0, radius, None)),), problems,
                          _sharpness(np.vstack([w[-2], xyz]), xyz[-1] - xyz[-2])))
            if not tries[-1][2] and tries[-1][3] < 15.0:
                break
        xyz, items, problems = _best(tries)
        note = "loiter at the goal" if np.linalg.norm(xyz[0] - goal) <= SAME_POINT_M and \
            abs(np.hypot(*(goal[:2] - np.asarray(items[0].xyz_m[:2]))) - s.loiter_radius_m) < 1e-6 \
            else "loiter near the goal (inside the area)"
        if items[0].xyz_m[2] > goal[2] + 1e-6:
            note += f", climbing on it to {items[0].xyz_m[2]:.0f} m above sea level to clear the terrain around it"
        return xyz, items, problems, note
    home = np.asarray(s.home_xyz_m, float)
    if s.end == "rtl":
        z_r = _ring_height(home, goal[2], terrain, lim, s)     # the autopilot holds its altitude
        target = np.r_[home[:2], z_r]
    else:
        target, decision = s.landing_approach()
    arc = _goal_arc(goal, heading, target, s.loiter_radius_m)
    way, note, problems = _straight_or_planned(arc[-1], target, terrain, lim, "return" if s.end == "rtl" else
                                               "way to the approach")
    problems = _problems("end: arc from the goal", arc, terrain, lim) + problems
    if s.end == "rtl":   # the return's last waypoint 2 radii before home; the RTL joins its circle from there
        d = way[-1, :2] - way[-2, :2]
        length = float(np.hypot(*d))
        kept = way[1:-1]
        if length > 2 * s.loiter_radius_m or not len(kept):
            last = np.r_[way[-1, :2] - 2 * s.loiter_radius_m * d / max(length, 1e-9), z_r]
            kept = np.vstack([kept, last]) if len(kept) else last[None]
        way = np.vstack([way[:1], kept])
        ring = home_ring(home[:2], float(way[-1, 2]), way[-1, :2], s.loiter_radius_m)
        xyz = np.vstack([arc, way[1:], ring])
        problems += _problems("end: circle over home", ring, terrain, lim)
        return xyz, _arc_items(arc[1:]) + _arc_items(way[1:]) + (Item(20, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)),), \
            problems, note
    xyz = np.vstack([arc, way[1:], decision])
    problems += _problems("end: approach", xyz[-2:], terrain, lim)
    # DO_LAND_START at the goal: where the landing sequence (the end phase) begins
    return xyz, (Item(189, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)),) + _arc_items(arc[1:]) + _arc_items(way[1:]) + \
        (Item(21, tuple(np.asarray(s.landing_xyz_m, float)), (0.0, 0.0, 0.0, None)),), \
        problems, note + f"; approach {s.approach_length_m:g} m at {s.glide_angle_deg:g} deg to " \
        f"{s.decision_height_agl_m:g} m over the landing point"


def plan_mission(label: str, waypoints_xyz, track_xyz, terrain, lim: LatticeLimits,
                 s: MissionPlanSettings) -> PlannedMission:
    """The whole mission of one candidate (waypoints ``(k, 3)`` of its planned ``track``)."""
    w = np.asarray(waypoints_xyz, float)
    climb, c_items, c_problems, k = climb_out(w, terrain, lim, s)
    # the circles after the goal are tangent to the curve's end (what the planner's end_turn holds
    # clear), the last leg being its chord
    tangent = None if track_xyz is None or len(track_xyz) < 2 else np.subtract(track_xyz[-1], track_xyz[-2])
    end, e_items, e_problems, note = end_phase(w, terrain, lim, s, tangent)
    how = "loiter to altitude" if len(c_items) > 1 else "climb leg"
    track = None if track_xyz is None else np.asarray(track_xyz, float)
    if k:      # the en-route phase from the joined waypoint on, its curve from the nearest point on
        along = float(np.sum(np.hypot(*np.diff(w[:k + 1, :2], axis=0).T)))
        how += f", joining the path at its waypoint {k} ({along:.0f} m along: the path before it is not flown)"
        if track is not None:
            j = int(np.argmin(np.linalg.norm(track - w[k], axis=1)))
            track = np.vstack([w[k], track[j + 1:]])
    phases = ([Phase("climb_out", climb, note=how)] if len(climb) > 1 else []) + \
        [Phase("enroute", w[k:], track, "planned"), Phase("end", end, note=note)]
    rally = np.asarray(s.rally_xyz_m, float).reshape(-1, 3)
    r_problems = []
    for i, p in enumerate(rally):
        ring = circle(p, s.loiter_radius_m, p + [s.loiter_radius_m, 0.0, 0.0], 1.0, p[2], p[2])
        r_problems += _problems(f"rally point {i + 1} (its loiter circle)", ring, terrain, lim)
    launch_h = float(c_items[0].xyz_m[2] - s.home_xyz_m[2])
    mission = Mission(label, np.asarray(s.home_xyz_m, float), tuple(phases), launch_h, rally, s.end)
    items = c_items + _arc_items(w[k:]) + e_items
    return PlannedMission(mission, items, tuple(c_problems + e_problems + r_problems))
