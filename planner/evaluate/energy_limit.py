"""The predicted energy the derived energy limit holds a path to: the worst steady case of the
declared wind, with the whole mission's parts around the path.

The limit itself (:func:`planner.limit_terms.energy_limit`) is what the battery may give down to
the verdict's reserve, less the turbulence's measured excess.  What it is held against is the
prediction of :mod:`planner.evaluate.energy` in the declared wind's strongest speed from each of
:data:`WORST_DIRECTIONS` directions ("any"; the one given otherwise), the largest: on the day the
wind blows from one direction, which the plan does not know.  A path's flight time is convex in
the wind vector (1 / ground speed, the ground speed concave in it), so over a declared range of
speeds the worst case is at the strongest.  With ``[mission] flight = "whole"`` the flight also
draws the climb-out from the launch and the end after the goal, which the planner's curve (start
to goal) leaves out: :func:`mission_extras` stands for them, added in each wind case.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from planner.evaluate.energy import G0_MPS2, PowerModel, distinct, energy_per_wind, isa_density_kgm3, wind_cases
from planner.path.mission import circle

#: directions of the worst case for ``from_deg = "any"``: a straight track's worst is its exact
#: headwind, and the nearest of 16 directions is at most 11.25 deg off it, 0.8 % less time at
#: 10 m/s against 25 m/s (0.2 % at 5 m/s)
WORST_DIRECTIONS = 16
#: points per turn of the extras' circles: a 12-point turn is 1.1 % shorter than its circle, 72: 0.03 %
POINTS_PER_TURN = 72


@dataclass(frozen=True, eq=False)
class WorstEnergy:
    """The worst-case prediction of one scenario: ``model``, the steady ``winds`` (k, 2) and the
    energy of the mission's parts around the path in each (``extras_wh`` (k,), 0 en route); the
    bounds' constants are worked out once."""

    model: PowerModel
    winds: np.ndarray
    extras_wh: np.ndarray

    def __post_init__(self):
        for name, value in (("strongest_mps", float(np.hypot(*self.winds[0])) if len(self.winds) else 0.0),
                            ("climb_j_per_m", climb_j_per_m(self.model)), ("turn_max_w", max(self.model.turn_w)),
                            ("extra_max_wh", float(self.extras_wh.max(initial=0.0)))):
            object.__setattr__(self, name, value)

    def __call__(self, tracks_xyz_m, whole: bool = False) -> np.ndarray:
        """The largest over the winds of each track's energy (Wh) + the extras (none when the
        ``tracks_xyz_m`` (..., n, 3) are ``whole`` missions already) -> (...)."""
        energy = energy_per_wind(tracks_xyz_m, self.model, self.winds)[0]
        if not whole:
            energy = energy + self.extras_wh.reshape((-1,) + (1,) * (energy.ndim - 1))
        return energy.max(axis=0)

    def screened(self, tracks_xyz_m, limit_wh: float) -> np.ndarray:
        """:meth:`__call__` of the tracks (n, m, 3) -> (n,) where no bound settles it (above
        ``limit_wh``), else the first bound that does: a path within the limit by a bound is within
        it (a constraint is only read for its sign where it is met).  First :meth:`quick_bound_wh`,
        then :meth:`bound_wh` (1/16 of the exact worst case's cost)."""
        p = np.asarray(tracks_xyz_m, float)
        out = self.quick_bound_wh(p)
        for bound in (self.bound_wh, self):
            over = np.flatnonzero(out > limit_wh)
            if not len(over):
                break
            out[over] = bound(p[over])
        return out

    def quick_bound_wh(self, tracks_xyz_m) -> np.ndarray:
        """A bound of :meth:`bound_wh` per track (n, m, 3) -> (n,) from a few sums
        (:func:`_quick_bound_wh`): its whole horizontal length flown into the headwind at its
        steepest segment's slowest ground speed, at the most level power of its heights
        (``a rho + b / rho`` is convex in rho: at its lowest or highest point) + the most turn power
        of the model; the climbs as in :meth:`bound_wh`; + the largest extra."""
        p = np.ascontiguousarray(tracks_xyz_m, dtype=np.float64)
        m = self.model
        return _quick_bound_wh(p, m.speed_mps, self.strongest_mps, m.level_a, m.level_b, self.turn_max_w,
                               self.climb_j_per_m, self.extra_max_wh)

    def bound_wh(self, tracks_xyz_m) -> np.ndarray:
        """An upper bound of :meth:`__call__` (Wh) per track (n, m, 3) -> (n,), from one pass: every
        segment flown into a headwind of the strongest speed, at its steepest air-relative angle
        over the ground speed's range, for the time; the level and turn power at that segment's
        height and bank at the fastest ground speed; the climbs' power as energy per metre of
        ascent (at most ``climb_j_per_m``), the descents' saving left out; + the largest extra."""
        m, w = self.model, self.strongest_mps
        v = m.speed_mps
        p = np.asarray(tracks_xyz_m, float)
        d = np.diff(p, axis=-2)
        ds = np.hypot(d[..., 0], d[..., 1])
        sin_air = np.minimum(np.abs(d[..., 2]) / np.maximum(ds, 1e-9) * (v + w) / v, 1.0)
        slowest = v * np.sqrt(1.0 - sin_air ** 2) - w
        heading = np.arctan2(d[..., 0], d[..., 1])
        turn = np.abs((np.diff(heading, axis=-1) + math.pi) % (2.0 * math.pi) - math.pi)
        kappa = turn / np.maximum(0.5 * (ds[..., 1:] + ds[..., :-1]), 1e-9)
        kappa = np.concatenate([kappa[..., :1], np.maximum(kappa[..., 1:], kappa[..., :-1]), kappa[..., -1:]], axis=-1)
        rho = isa_density_kgm3(0.5 * (p[..., 1:, 2] + p[..., :-1, 2]))
        tan2 = (v * (v + w) * kappa / G0_MPS2) ** 2
        power = m.level_a * rho + m.level_b / rho + np.interp(tan2, np.tan(np.asarray(m.bank_rad)) ** 2, m.turn_w)
        with np.errstate(divide="ignore"):
            t = np.where(ds == 0, 0.0, np.where(slowest > 0, ds / np.maximum(slowest, 1e-9), np.inf))
        ascent = np.maximum(d[..., 2], 0.0)
        return (np.sum(power * t, axis=-1) + self.climb_j_per_m * np.sum(ascent, axis=-1)) / 3600.0 + \
            self.extra_max_wh


@nb.njit(cache=True)
def _quick_bound_wh(p, v, w, level_a, level_b, turn_max_w, climb_j_per_m, extra_wh):
    """:meth:`WorstEnergy.quick_bound_wh` over ``p`` (n, m, 3): one loop per track (a dozen numpy
    calls cost 0.2 ms on the local search's single paths, more than their evaluation's share)."""
    n, k = p.shape[0], p.shape[1]
    out = np.empty(n)
    for i in range(n):
        length = steepest = ascent = 0.0
        lo = hi = p[i, 0, 2]
        for j in range(1, k):
            dx, dy, dz = p[i, j, 0] - p[i, j - 1, 0], p[i, j, 1] - p[i, j - 1, 1], p[i, j, 2] - p[i, j - 1, 2]
            ds = math.sqrt(dx * dx + dy * dy)
            length += ds
            if ds > 0.0:
                steepest = max(steepest, abs(dz) / ds)
            ascent += max(dz, 0.0)
            lo, hi = min(lo, p[i, j, 2]), max(hi, p[i, j, 2])
        sin_air = min(steepest * (v + w) / v, 1.0)
        slowest = v * math.sqrt(1.0 - sin_air * sin_air) - w
        level = 0.0
        for z in (lo, hi):
            rho = 1.225 * (1.0 - 2.25577e-5 * z) ** 4.25588
            level = max(level, level_a * rho + level_b / rho)
        t = length / slowest if slowest > 0.0 else math.inf
        out[i] = (t * (level + turn_max_w) + climb_j_per_m * ascent) / 3600.0 + extra_wh
    return out


def climb_j_per_m(model: PowerModel) -> float:
    """The most energy the model's climb power costs per metre of ascent (J/m): climb(g) / (V sin g)
    over the climb angles (the table is linear between its angles; beyond the last it stays, so the
    ratio falls), and no less than 0 (a descent's power below level is not counted)."""
    g = np.linspace(1e-4, max(model.gamma_rad[-1], 1e-3), 2001)
    return max(float(np.max(np.interp(g, model.gamma_rad, model.climb_w) / (model.speed_mps * np.sin(g)))), 0.0)


def worst_energy(scenario) -> WorstEnergy:
    """:class:`WorstEnergy` of ``scenario`` (it needs its power model)."""
    w, model = scenario.wind, scenario.power_model
    strongest = float(w.speed_range_mps[1])
    winds = wind_cases((strongest, strongest), w.from_deg, 1, WORST_DIRECTIONS)
    extras = np.zeros(len(winds))
    for track in mission_extras(scenario):
        extras += energy_per_wind(distinct(track), model, winds)[0]
    return WorstEnergy(model, winds, extras)


def mission_extras(scenario) -> tuple[np.ndarray, ...]:
    """The whole mission's parts before and after the planned curve, as tracks (m, 3) (none en
    route): the climb-out from the launch to the start (a straight leg from a home elsewhere within
    the climb limit, else whole turns of a loiter circle through the start climbing at the limit),
    and the end: one turn of the goal's loiter circle; the return to home at the goal's altitude and
    one turn over it; or the way to the approach and down it to the decision height.  The planned
    mission (:mod:`planner.path.mission_plan`) orients its circles on the path and raises them over
    terrain; a whole turn's energy in a steady wind does not depend on where it starts."""
    if scenario.mission.flight != "whole":
        return ()
    from planner.scenario.mission import mission_settings

    s = mission_settings(scenario)
    r = s.loiter_radius_m
    start, goal, home = (np.asarray(p, float) for p in (scenario.path.start_m, scenario.path.goal_m, s.home_xyz_m))
    launch = np.r_[home[:2], home[2] + s.launch_height_agl_m]
    h = float(np.hypot(*(start[:2] - launch[:2])))
    dz = float(start[2] - launch[2])
    if h >= 1.0 and math.degrees(math.atan2(dz, h)) <= s.climb_angle_deg:
        climb = np.array([launch, start])
    else:       # whole turns at most the climb (descent) limit, as planner.path.mission.loiter_to_altitude
        angle = math.radians(s.climb_angle_deg if dz > 0 else s.descent_angle_deg)
        turns = max(math.ceil(abs(dz) / (2 * math.pi * r * math.tan(angle)) - 1e-9), 1) if angle > 0 else 1
        climb = circle(start + [r, 0.0, 0.0], r, start[:2], turns, float(launch[2]), float(start[2]), POINTS_PER_TURN)
    if s.end == "loiter":
        end = circle(goal + [r, 0.0, 0.0], r, goal[:2], 1.0, goal[2], goal[2], POINTS_PER_TURN)
    elif s.end == "rtl":
        ring = circle(np.r_[home[:2], goal[2]], r, goal[:2], 1.0, goal[2], goal[2], POINTS_PER_TURN)
        end = np.vstack([goal, ring])
    else:
        approach, decision = s.landing_approach()
        end = np.array([goal, approach, decision])
    return climb, end
