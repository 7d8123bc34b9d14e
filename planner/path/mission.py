"""A mission: what an autopilot flies from the end of the launch to its last item, in phases.

A mission is a sequence of :class:`Phase` in flight order, each the waypoints an autopilot flies
(local metres, z above mean sea level) and the curve those waypoints stand for (the planned
B-spline for the en-route phase, the legs themselves for the others): ``climb_out`` from the
end of the launch to the start point, ``enroute`` along the planned path, ``end`` (a loiter, a
return to home or a landing approach).  Consecutive phases share their junction waypoint.

The flight check flies :attr:`Mission.waypoints_xyz_m` and measures its errors against
:attr:`Mission.reference_xyz_m`; the phase of every flown row follows from its along-track
distance on that reference (:meth:`Mission.phase_of_along_m`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

PHASES = ("climb_out", "enroute", "end")
#: How a mission finishes: at the goal (the en-route phase's last waypoint), or its end phase.
ENDS = ("goal", "loiter", "rtl", "land")
#: Positions closer than this are one (mission files round positions to 0.1 mm, altitudes to 1 mm).
SAME_POINT_M = 0.01
#: A target this near a circle is on it (a position computed on it, or a file's rounding of one).
ON_CIRCLE_M = 0.5
#: Spacing of a phase's reference when it is its own legs (the planned track's, ~10 m).
REFERENCE_SPACING_M = 10.0


def densified(xyz_m: np.ndarray, spacing_m: float = REFERENCE_SPACING_M) -> np.ndarray:
    """A polyline ``(k, 3)`` with points at most ``spacing_m`` apart horizontally, its vertices kept."""
    w = np.asarray(xyz_m, float)
    out = [w[:1]]
    for p, q in zip(w[:-1], w[1:]):
        n = max(1, int(math.ceil(math.hypot(*(q[:2] - p[:2])) / spacing_m)))
        out.append(p + (q - p) * np.linspace(0.0, 1.0, n + 1)[1:, None])
    return np.concatenate(out)


def horizontal_length_m(xyz_m: np.ndarray) -> float:
    d = np.diff(np.asarray(xyz_m, float)[:, :2], axis=0)
    return float(np.sum(np.hypot(d[:, 0], d[:, 1])))


@dataclass(frozen=True, eq=False)
class Phase:
    """One phase: ``xyz_m (k, 3)`` the waypoints flown in order, ``reference_xyz_m (m, 3)`` the
    curve they stand for (None: the legs themselves, densified), ``note`` how it was made."""

    name: str
    xyz_m: np.ndarray
    reference_xyz_m: np.ndarray | None = None
    note: str = ""

    def __post_init__(self):
        if self.name not in PHASES:
            raise ValueError(f"phase: {self.name!r} is not one of {PHASES}")
        xyz = np.array(self.xyz_m, float).reshape(-1, 3)
        if len(xyz) < 1 or not np.all(np.isfinite(xyz)):
            raise ValueError(f"phase {self.name}: needs finite waypoints (k, 3), got {np.shape(self.xyz_m)}")
        ref = densified(xyz) if self.reference_xyz_m is None else np.array(self.reference_xyz_m, float)
        object.__setattr__(self, "xyz_m", xyz)
        object.__setattr__(self, "reference_xyz_m", ref.reshape(-1, 3))


@dataclass(frozen=True, eq=False)
class Mission:
    """A whole mission: ``home_xyz_m (3,)`` on the ground, ``phases`` in flight order (one of
    them ``enroute``), ``launch_height_agl_m`` the launch item's height above home (0: none),
    ``rally_xyz_m (r, 3)`` rally points, ``end`` one of :data:`ENDS`, ``source`` "planned" or the
    mission file it was read from."""

    label: str
    home_xyz_m: np.ndarray
    phases: tuple[Phase, ...]
    launch_height_agl_m: float = 0.0
    rally_xyz_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    end: str = "goal"
    source: str = "planned"

    def __post_init__(self):
        names = [p.name for p in self.phases]
        if names.count("enroute") != 1 or names != sorted(names, key=PHASES.index) or len(set(names)) != len(names):
            raise ValueError(f"mission {self.label}: phases must be in {PHASES} order, one enroute, "
                             f"each at most once; got {names}")
        if self.end not in ENDS:
            raise ValueError(f"mission {self.label}: end must be one of {ENDS}, got {self.end!r}")
        object.__setattr__(self, "home_xyz_m", np.array(self.home_xyz_m, float).reshape(3))
        object.__setattr__(self, "rally_xyz_m", np.array(self.rally_xyz_m, float).reshape(-1, 3))
        object.__setattr__(self, "phases", tuple(self.phases))

    @classmethod
    def enroute_only(cls, label: str, waypoints_xyz_m, track_xyz_m=None, home_xyz_m=None) -> "Mission":
        """The en-route phase alone (the planned candidate as flown from start to goal)."""
        w = np.asarray(waypoints_xyz_m, float)
        home = w[0] if home_xyz_m is None else home_xyz_m
        return cls(label, home, (Phase("enroute", w, track_xyz_m),))

    def phase(self, name: str) -> Phase | None:
        return next((p for p in self.phases if p.name == name), None)

    @property
    def phase_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.phases)

    @property
    def waypoints_xyz_m(self) -> np.ndarray:
        """Every phase's waypoints in order, a junction shared with the phase before once."""
        return _joined([p.xyz_m for p in self.phases])

    @property
    def waypoint_phase(self) -> np.ndarray:
        """``(n,)`` index into :attr:`phases` of each of :attr:`waypoints_xyz_m` (a junction
        belongs to the phase it ends)."""
        out = [np.zeros(len(self.phases[0].xyz_m), int)]
        for i, p in enumerate(self.phases[1:], 1):
            skip = 1 if _same(self.phases[i - 1].xyz_m[-1], p.xyz_m[0]) else 0
            out.append(np.full(len(p.xyz_m) - skip, i))
        return np.concatenate(out)

    @property
    def waypoint_phase_names(self) -> np.ndarray:
        """``(n,)`` the phase name of each of :attr:`waypoints_xyz_m`."""
        return np.asarray(self.phase_names, dtype=object)[self.waypoint_phase]

    @property
    def reference_xyz_m(self) -> np.ndarray:
        """Every phase's reference curve in order (what the flight's errors are measured against)."""
        return _joined([p.reference_xyz_m for p in self.phases])

    @property
    def phase_start_along_m(self) -> np.ndarray:
        """Horizontal distance along :attr:`reference_xyz_m` where each phase starts."""
        ref = self.reference_xyz_m
        s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(ref[:, :2], axis=0).T))]
        starts, n = [], 0
        for i, p in enumerate(self.phases):
            shared = i > 0 and _same(self.phases[i - 1].reference_xyz_m[-1], p.reference_xyz_m[0])
            starts.append(s[n - 1] if shared else s[n])
            n += len(p.reference_xyz_m) - shared
        return np.array(starts)

    def phase_of_along_m(self, along_m) -> np.ndarray:
        """The phase name of each along-track distance (e.g. a flight's ``along_track_m``)."""
        i = np.searchsorted(self.phase_start_along_m, np.asarray(along_m, float), side="right") - 1
        return np.asarray(self.phase_names, dtype=object)[np.clip(i, 0, len(self.phases) - 1)]


def circle(centre_xyz, radius_m: float, from_xy, turns: float, z0: float, z1: float,
           points_per_turn: int = 12) -> np.ndarray:
    """Waypoints around a circle of centre ``centre_xyz`` (x, y used): from its point nearest
    ``from_xy``, ``turns`` turns, clockwise for ``radius_m`` > 0 (as a MAVLink loiter's radius
    sign), anticlockwise for < 0, heights linear from ``z0`` to ``z1``; ``(ceil(turns *
    points_per_turn) + 1, 3)``, at least 3 points."""
    c = np.asarray(centre_xyz, float)
    r = abs(float(radius_m))
    d = np.asarray(from_xy, float)[:2] - c[:2]
    phi0 = math.atan2(d[1], d[0]) if math.hypot(*d) > 1e-6 else 0.0
    n = max(2, int(math.ceil(turns * points_per_turn - 1e-9)))
    phi = phi0 - math.copysign(1.0, radius_m) * np.linspace(0.0, 2.0 * math.pi * turns, n + 1)
    return np.c_[c[0] + r * np.cos(phi), c[1] + r * np.sin(phi), np.linspace(z0, z1, n + 1)]


def loiter_to_altitude(centre_xyz, radius_m: float, from_xyz, climb_deg: float, descent_deg: float,
                       exit_towards=None) -> np.ndarray:
    """Whole turns around ``centre_xyz`` from where ``from_xyz`` joins it (:func:`entry_point`), climbing or
    descending linearly to the centre's height at most the limit (at least one turn), then
    (``exit_towards`` (x, y) outside the circle) on along it to where it heads there, as an
    autopilot leaves a loiter for its next waypoint."""
    dz = float(centre_xyz[2] - from_xyz[2])
    angle = climb_deg if dz > 0 else descent_deg
    r = abs(radius_m)
    turns = abs(dz) / (2 * math.pi * r * math.tan(math.radians(angle))) if angle > 0 and dz else 0.0
    ring = circle(centre_xyz, radius_m, entry_point(centre_xyz, radius_m, from_xyz), max(math.ceil(turns - 1e-9), 1),
                  float(from_xyz[2]), float(centre_xyz[2]))
    if exit_towards is None:
        return ring
    return np.vstack([ring, exit_arc(centre_xyz, radius_m, ring[-1], exit_towards)[1:]])


def loiter_climbing(centre_xyz, radius_m: float, from_xyz, climb_deg: float, descent_deg: float,
                    points_per_turn: int = 12) -> np.ndarray:
    """A loiter entered at ``from_xyz`` (:func:`entry_point`) whose altitude is the centre's: along
    the circle climbing (descending) at the limit until it is reached, then one level turn, as an
    autopilot holding a loiter climbs to its altitude at its limits; ``(k, 3)``, one turn when the
    altitudes are the same."""
    c, p = np.asarray(centre_xyz, float), np.asarray(from_xyz, float)
    r, dz = abs(float(radius_m)), float(c[2] - p[2])
    angle = climb_deg if dz > 0 else descent_deg
    reach = abs(dz) / math.tan(math.radians(angle)) if dz and angle > 0 else 0.0
    turns = 1.0 + reach / (2 * math.pi * r)
    ring = circle(c, radius_m, entry_point(c, radius_m, p), turns, 0.0, 0.0, points_per_turn)
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(ring[:, :2], axis=0).T))]
    ring[:, 2] = c[2] if not reach else p[2] + math.copysign(1.0, dz) * np.minimum(s, reach) * abs(dz) / reach
    return ring


def home_ring(home_xy, z_m: float, prev_xy, radius_m: float) -> np.ndarray:
    """Where an autopilot's return ends: one turn of its loiter circle around home (clockwise for
    a positive radius), joined on the tangent from ``prev_xy`` (:func:`entry_point`); ``(13, 3)``."""
    c = np.array([home_xy[0], home_xy[1], z_m], float)
    return circle(c, radius_m, entry_point(c, radius_m, prev_xy), 1.0, z_m, z_m)


def entry_point(centre_xy, radius_m: float, prev_xy) -> np.ndarray:
    """Where an aircraft coming from ``prev_xy`` joins a loiter circle (clockwise for a positive
    radius): on the tangent from it, as a loiter is captured; from inside the circle or on it
    (within :data:`ON_CIRCLE_M`: a file's rounding), ``prev_xy`` itself (:func:`circle` starts at
    its nearest point)."""
    c = np.asarray(centre_xy, float)[:2]
    p = np.asarray(prev_xy, float)[:2]
    d = p - c
    dist, r = float(np.hypot(*d)), abs(float(radius_m))
    if dist > r + ON_CIRCLE_M:
        sense = -math.copysign(1.0, radius_m)            # +1 anticlockwise
        for sign in (1.0, -1.0):
            phi = math.atan2(d[1], d[0]) + sign * math.acos(r / dist)
            t = c + r * np.array([math.cos(phi), math.sin(phi)])
            along = sense * np.array([-math.sin(phi), math.cos(phi)])    # the direction of travel there
            if float(along @ (t - p)) > 0:
                return t
    return p


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float)[:2]
    return v / max(float(np.hypot(*v)), 1e-12)


def tangent_circles(point, heading_xy, radius_m: float):
    """The two circles through ``point`` tangent to ``heading_xy`` there: (signed radius, centre)."""
    u = _unit(heading_xy)
    right = np.array([u[1], -u[0]])
    p = np.asarray(point, float)
    return [(radius_m, np.r_[p[:2] + radius_m * right, p[2]]), (-radius_m, np.r_[p[:2] - radius_m * right, p[2]])]


def exit_arc(centre_xyz, radius_m: float, from_xyz, target_xy, points_per_turn: int = 12) -> np.ndarray:
    """From ``from_xyz`` on the circle along it (clockwise for a positive radius) to the point
    whose tangent heads for ``target_xy``, at the same height (to the target itself when it is on
    the circle); just ``from_xyz`` when the target is inside the circle or already headed for."""
    c, p = np.asarray(centre_xyz, float), np.asarray(from_xyz, float)
    r = abs(float(radius_m))
    d = np.asarray(target_xy, float)[:2] - c[:2]
    dist = float(np.hypot(*d))
    if dist < r - ON_CIRCLE_M:
        return p[None].copy()
    sense = -math.copysign(1.0, radius_m)          # +1 anticlockwise
    phi_from = math.atan2(p[1] - c[1], p[0] - c[0])
    if dist <= r + ON_CIRCLE_M:            # a target on the circle is its own tangent point
        phi_e = math.atan2(d[1], d[0])
    else:
        phi_e = math.atan2(d[1], d[0]) - sense * math.acos(r / dist)
    sweep = ((phi_e - phi_from) * sense) % (2 * math.pi)
    if min(sweep, 2 * math.pi - sweep) * r < ON_CIRCLE_M:     # already there or heading there
        return p[None].copy()
    n = max(1, int(math.ceil(sweep / (2 * math.pi) * points_per_turn)))
    phi = phi_from + sense * np.linspace(0.0, sweep, n + 1)
    return np.c_[c[0] + r * np.cos(phi), c[1] + r * np.sin(phi), np.full(n + 1, p[2])]


def turn_deg(a_xy, b_xy) -> float:
    """The heading change from direction ``a_xy`` to ``b_xy`` (deg, 0..180)."""
    a, b = _unit(a_xy), _unit(b_xy)
    return math.degrees(math.atan2(abs(a[0] * b[1] - a[1] * b[0]), float(a @ b)))


#: How far behind the joined waypoint, in loiter radii, a climb-out circle meets the path's line.
ALIGNED_SETBACKS = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0)


def aligned_circles(point_xyz, heading_xy, radius_m: float):
    """Loiter circles from which an aircraft reaches ``point_xyz`` on ``heading_xy`` without a
    turn: tangent to the line through it along the heading, at :data:`ALIGNED_SETBACKS` radii
    behind it (0: through it), both senses, nearest first ((signed radius, centre) each; centres
    at the point's height).  Left on its tangent towards the point, such a circle flies the last
    stretch along the line."""
    u = _unit(heading_xy)
    p = np.asarray(point_xyz, float)
    out = []
    for back in ALIGNED_SETBACKS:
        out += tangent_circles(np.r_[p[:2] - back * abs(radius_m) * u, p[2]], u, radius_m)
    return out


def circle_candidates(point_xyz, heading_xy, radius_m: float):
    """Loiter circles to try near ``point_xyz``, best first: the two through it tangent to
    ``heading_xy``, then centres 1.5, 2 and 3 radii away in 16 directions, both senses
    ((signed radius, centre) each; centres at the point's height)."""
    out = tangent_circles(point_xyz, heading_xy, radius_m)
    u = _unit(heading_xy)
    p = np.asarray(point_xyz, float)
    for dist in (1.5, 2.0, 3.0):
        for k in range(16):
            a = 2 * math.pi * k / 16
            v = np.array([u[0] * math.cos(a) - u[1] * math.sin(a), u[0] * math.sin(a) + u[1] * math.cos(a)])
            for sign in (1.0, -1.0):
                out.append((sign * radius_m, np.r_[p[:2] + dist * radius_m * v, p[2]]))
    return out


def _same(a, b) -> bool:
    return bool(np.allclose(a, b, rtol=0.0, atol=1e-6))


def _joined(parts: list[np.ndarray]) -> np.ndarray:
    out = [parts[0]]
    for prev, p in zip(parts[:-1], parts[1:]):
        out.append(p[1:] if _same(prev[-1], p[0]) else p)
    return np.concatenate(out)
