"""Objectives and constraints for whole populations: ``X (n, n_var) -> F (n, 2), G (n, n_con)``.

f1 = length of the ``n_line``-point sampled curve (paper 4.1.1).
f2 = eq. (2): r_safe^2 * sum over every curve sample i and terrain node j of 1 / r_ij^2, the nodes
being those within ``risk_radius_m`` of sample i horizontally (``risk_model = "radius"``, default)
or every node of the map (``"paper"``).  Over the whole map, a path near the map's edge has half
its neighbours missing and looks safer; within a radius, and with paths kept in the flyable area
(the map inset by that radius), every sample sees complete terrain and f2 does not fall because
the data ends.

Constraints (feasible where ``G <= 0``), each scaled to be dimensionless and comparable:

* ``clearance``   (margin + allowance - min height above terrain) / L, with the minimum taken *exactly*
  along a dense polyline of the curve against the bilinear terrain (every grid-line crossing
  is examined, so no ridge between samples is missed; per-cell bounds rule out, unexamined, only
  segments that cannot hold the minimum: :func:`planner.evaluate.clearance.path_clearance`);
  L = max(margin, 1 m).
* ``turn_angle``  (min allowed - min angle between successive segments) / (180 - min allowed).
* ``ceiling``     (max altitude - (ceiling - allowance)) / L.  The tracking allowance keeps
  planned paths inside the limits by what the autopilot may deviate when flying them.
* ``extent``      largest horizontal distance outside the flyable area less the flight corridor
  (``Scenario.planned_extent_m``) / L (the curve can leave it between control points, and Type II
  control points are solved, not bounded).  For a box, the distance beyond the farthest side; for
  a polygon, its signed distance + the corridor (:func:`planner.path.area_kernel.dense_outside`: exact,
  so the corridor's disc around every dense sample stays inside the polygon).
* ``airspace``    (only with ``[[airspace]]`` volumes) the largest penetration (m) of any volume widened
  by the flight corridor and its vertical extent by the tracking allowance, along the dense polyline
  (exact segment by segment: > 0 exactly when it enters one, :mod:`planner.path.airspace_kernel`) / L.
  Obstacles (``[[obstacle]]``) lower ``clearance`` instead: the height above the obstacle's top
  where the polyline passes within its radius + the corridor, when that is below the terrain's.
* ``end_turn``    (only with ``[mission] flight = "whole"``) the loiter circle at the goal's
  altitude, tangent to the curve's last direction on the better side: the larger of how far it
  reaches outside the planned area (the flyable area less the corridor) and how far it passes
  below the planned clearance, / L.  Every mission end turns onto that circle after the goal
  (:mod:`planner.path.mission_plan`), so a goal approached facing the area's edge nearer than a
  turn needs, or rising ground beside it, would leave the area or hit the hill: the planner
  arrives from where the turn is clear instead.
* ``self_crossing`` number of crossings of the sampled ground track with itself (a loop), unless
  the scenario sets ``path.allow_loops``.
* optional envelope: ``turn_radius`` (R_min * max ground-track curvature - 1),
  ``climb_angle`` / ``descent_angle`` (steepest flight-path angle / limit - 1).
* optional ``energy`` (``limits.planned.max_energy_wh``): (predicted energy - limit) / limit, the
  energy of the n_line-point curve flown in the declared wind (:mod:`planner.evaluate.energy`):
  with ``[constraints] max_energy_wh`` the mean over ``ENERGY_WIND_CASES`` steady winds; with the
  limit derived from the battery the worst steady case of the declared wind, the whole mission's
  climb-out and end added (:mod:`planner.evaluate.energy_limit`).

``[optimizer] objectives = ["length", "risk", "energy"]`` (or ``"time"``) adds f3: that energy
(Wh) or the flight time (s) in the same winds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.path import area, area_kernel
from planner.path.airspace import Airspace

from planner.evaluate import kernels, risk_wide
from planner.evaluate.clearance import cell_bounds, clearance_bounds
from planner.evaluate.energy import energy_and_time, wind_cases
from planner.evaluate.energy_limit import worst_energy
from planner.path.bspline import PathEncoding
from planner.scenario.load import Scenario

R_MIN2_M2 = 1e-6  # guards 1/r^2 only against an exact hit on a node (1 mm)
#: the declared wind as (speeds, directions) steady cases for the energy objective and limit: 4
#: directions are within 1.4e-4 of 64 on random tracks in 5 m/s (8: 3e-5) at half the cost
ENERGY_WIND_CASES = (2, 4)


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Objectives, constraints and the physical quantities behind them, one row per path."""

    F: np.ndarray  # (n, n_obj): f1 length (m), f2 risk (dimensionless)[, f3 energy (Wh) or time (s)]
    G: np.ndarray  # (n, n_con), feasible where <= 0
    min_clearance_m: np.ndarray  # (n,)
    min_turn_angle_deg: np.ndarray  # (n,)
    max_altitude_m: np.ndarray  # (n,)
    min_turn_radius_m: np.ndarray  # (n,) of the ground track
    max_climb_angle_deg: np.ndarray  # (n,)
    max_descent_angle_deg: np.ndarray  # (n,) positive downwards

    @property
    def feasible(self) -> np.ndarray:
        return feasible(self.G)


def feasible(G: np.ndarray) -> np.ndarray:
    """Rows of ``G (n, n_con)`` that meet every constraint (all ``<= 0``; NaN fails) -> ``(n,)``
    bools; every row when there are no constraints."""
    return np.all(np.asarray(G, float) <= 0.0, axis=1)


def max_terrain_slope(terrain) -> float:
    """Bound on the bilinear terrain's steepest gradient (dimensionless, m/m): the largest of
    the per-cell bounds of :func:`planner.evaluate.clearance.cell_bounds`."""
    return float(cell_bounds(terrain.x_m, terrain.y_m, terrain.z_m)[1].max())


class Evaluator:
    """Batch evaluator for one scenario.  Holds the basis matrices and terrain arrays (state
    built once), so ``evaluate`` is pure in ``X``."""

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.terrain = scenario.terrain
        c = scenario.limits.planned
        self.encoding = PathEncoding.from_scenario(scenario)
        rt = scenario.risk_terrain()
        self._risk_grid = (rt.x_m, rt.y_m, rt.z_m)
        # a fine grid's single-precision heights for f2 (planner.evaluate.risk_wide), made once
        p = scenario.path
        self._risk_wide = (risk_wide.wide_heights(rt.z_m) if p.risk_model == "radius"
                           and risk_wide.is_wide(rt.x_m, rt.y_m, p.risk_radius_m) else None)
        self.flyable_extent_m = scenario.planned_extent_m   # less the corridor: see Scenario
        polygon = scenario.flyable_polygon_m
        self._polygon = None
        if polygon is not None:    # vertices, corridor and the bound raster of area_kernel.dense_outside
            v = np.asarray(polygon, float)
            self._polygon = (np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1]), c.corridor_m,
                             *area.bound_raster(v))
        self.airspace = Airspace.from_scenario(scenario)  # None: no volumes and no obstacles
        # per-cell highest node and slope bound (and on a large grid per-block tops): the
        # clearance check's branch and bound
        self._cell_bounds = clearance_bounds(self.terrain.x_m, self.terrain.y_m, self.terrain.z_m)
        self.max_slope = float(self._cell_bounds[1].max())    # max_terrain_slope, not computed twice
        self.length_scale_m = max(c.clearance_margin_m, 1.0)
        names = ["clearance", "turn_angle", "ceiling", "extent"]
        if not scenario.path.allow_loops:
            names.append("self_crossing")
        # None means "derived from the aircraft by the workflow", which fills it in before
        # planning; seen here, it is off like 0.
        if (c.min_turn_radius_m or 0.0) > 0:
            names.append("turn_radius")
        if (c.max_climb_angle_deg or 0.0) > 0:
            names.append("climb_angle")
        if (c.max_descent_angle_deg or 0.0) > 0:
            names.append("descent_angle")
        if scenario.airspace:
            names.append("airspace")
        self.end_loiter_radius_m = None     # the whole mission's turn after the goal (None: not flown)
        if scenario.mission.flight == "whole":
            from planner.scenario.mission import mission_settings

            self.end_loiter_radius_m = mission_settings(scenario).loiter_radius_m
            names.append("end_turn")
        self._energy = self._energy_model(scenario)
        # the energy limit derived from the battery is held by the worst case (energy_limit)
        self._worst = None
        if c.max_energy_wh > 0:
            names.append("energy")
            if scenario.constraints.max_energy_wh is None:
                self._worst = worst_energy(scenario)
        self.constraint_names = tuple(names)

    @staticmethod
    def _energy_model(scenario: Scenario):
        """(power model, wind cases) when a third objective or ``max_energy_wh`` needs the energy."""
        if len(scenario.optimizer.objectives) == 2 and scenario.constraints.max_energy_wh is None:
            return None
        if scenario.power_model is None:
            raise ValueError("optimizer.objectives / constraints.max_energy_wh: the energy needs the aircraft's "
                             "power model (Scenario.with_power_model; the workflow measures it)")
        w = scenario.wind
        return scenario.power_model, wind_cases(w.speed_range_mps, w.from_deg, *ENERGY_WIND_CASES)

    @property
    def n_obj(self) -> int:
        return len(self.scenario.optimizer.objectives)

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> "Evaluator":
        return cls(scenario)

    @property
    def n_con(self) -> int:
        return len(self.constraint_names)

    @property
    def n_var(self) -> int:
        return self.encoding.n_var

    def risk(self, samples: np.ndarray) -> np.ndarray:
        """f2 for sampled curves ``(n, n_line, 3)`` -> ``(n,)``: eq. (2) over the nodes within
        ``risk_radius_m`` of each sample (``risk_model = "radius"``) or over all (``"paper"``)."""
        n, m, _ = samples.shape
        p = self.scenario.path
        if p.risk_model == "radius":
            sums = kernels.inverse_square_sums_within(np.ascontiguousarray(samples), *self._risk_grid,
                                                      R_MIN2_M2, p.risk_radius_m, self._risk_wide)
        else:
            pts = np.ascontiguousarray(samples.reshape(n * m, 3))
            sums = kernels.inverse_square_sums(pts, *self._risk_grid, R_MIN2_M2).reshape(n, m)
        return p.r_safe_m**2 * sums.sum(axis=1)

    def evaluate(self, X: np.ndarray) -> Evaluation:
        """Objectives and constraints for decision vectors ``X (n, n_var)``."""
        X = np.atleast_2d(np.asarray(X, float))
        enc, t = self.encoding, self.terrain
        P = np.ascontiguousarray(enc.control_points(X))
        line, per_line = kernels.line_evaluate(P, enc.b_line, "self_crossing" in self.constraint_names)
        f1, angle, line_top, crossings = per_line.T
        f2 = self.risk(line)
        # energy and time on the n_line samples, as f1 (the dense track's in candidates.csv)
        energy, time_s = energy_and_time(line, *self._energy) if self._energy is not None else (None, None)
        box = self.flyable_extent_m if self._polygon is None else (-np.inf, np.inf, -np.inf, np.inf)
        clearance, max_alt, outside, kappa, climb, descent = kernels.dense_evaluate(
            P, enc.dense_first, enc.dense_weights, t.x_m, t.y_m, t.z_m, *self._cell_bounds, *box).T
        if self._polygon is not None:
            outside = area_kernel.dense_outside(P, enc.dense_first, enc.dense_weights, *self._polygon)
        max_alt = np.maximum(line_top, max_alt)
        airspace = None
        if self.airspace is not None:
            airspace, clearance = self.airspace.dense(P, enc.dense_first, enc.dense_weights, clearance).T
        end_turn = None
        if self.end_loiter_radius_m is not None:   # a clamped B-spline ends along its last control leg
            end_turn = self.end_turn_m(P[:, -1], P[:, -1, :2] - P[:, -2, :2])
        limited = self.limited_energy_wh(line, energy, screened=True)
        return self.assemble(f1, f2, clearance, angle, max_alt, outside, crossings, kappa, climb, descent,
                             airspace, energy_wh=energy, time_s=time_s, end_turn_m=end_turn, limited_wh=limited)

    def limited_energy_wh(self, tracks_xyz_m, mean_wh=None, whole: bool = False, screened: bool = False):
        """What the ``energy`` constraint holds to ``limits.planned.max_energy_wh``, per track of
        ``tracks_xyz_m`` (n, m, 3) -> (n,) (None without the constraint): the mean over the declared
        wind (``mean_wh`` when worked out already) for ``[constraints] max_energy_wh``, else the
        worst case (:class:`planner.evaluate.energy_limit.WorstEnergy`; ``whole``: the tracks are
        whole missions, nothing added; ``screened``: an upper bound where one is within the limit,
        as :meth:`evaluate` holds it)."""
        if "energy" not in self.constraint_names:
            return None
        if self._worst is not None:
            if screened and not whole:
                return self._worst.screened(tracks_xyz_m, self.scenario.limits.planned.max_energy_wh)
            return self._worst(tracks_xyz_m, whole)
        return mean_wh if mean_wh is not None else energy_and_time(tracks_xyz_m, *self._energy)[0]

    def end_turn_m(self, goal_xyz: np.ndarray, heading_xy: np.ndarray) -> np.ndarray:
        """Per path, the ``end_turn`` constraint's measure (m, <= 0: met) of the better of the two
        loiter circles through ``goal_xyz (n, 3)`` tangent to ``heading_xy (n, 2)``: the larger of
        how far it reaches outside the planned area (exact for a box, the circle's farthest point
        beyond each side; for a polygon the centre's distance + the radius, an upper bound) and how
        far the first turn from the goal, climbing at the climb limit, passes below the planned
        clearance (its 12 chords, exact, as the mission's own check)."""
        r = float(self.end_loiter_radius_m)
        goal = np.asarray(goal_xyz, float)
        u = np.asarray(heading_xy, float)[:, :2]
        u = u / np.maximum(np.hypot(u[:, 0], u[:, 1]), 1e-12)[:, None]
        normal = np.c_[u[:, 1], -u[:, 0]]
        c = self.scenario.limits.planned
        t, need = self.terrain, c.planned_clearance_m
        # the first turn from the goal, climbing at the limit (capped at the ceiling), as the
        # mission's loiter climbs where the ground around it needs it (mission.loiter_climbing)
        arc = np.linspace(0.0, 2.0 * np.pi, 13)
        z = np.minimum(goal[:, 2, None] + r * arc * np.tan(np.radians(c.max_climb_angle_deg or 0.0)),
                       max(c.planned_ceiling_m, float(goal[:, 2].max())))
        sides = []
        for sign in (1.0, -1.0):
            centre = goal[:, :2] + sign * r * normal
            # from the goal round the circle in the sense that carries on along the heading (a
            # centre on the right: clockwise)
            phi = np.arctan2(-sign * normal[:, 1], -sign * normal[:, 0])[:, None] - sign * arc
            ring = np.stack([centre[:, 0, None] + r * np.cos(phi), centre[:, 1, None] + r * np.sin(phi), z], axis=-1)
            low = need - kernels.min_clearance(np.ascontiguousarray(ring), t.x_m, t.y_m, t.z_m)
            sides.append(np.maximum(self.outside_m(centre) + r, low))
        return np.minimum(*sides)

    def outside_m(self, xy: np.ndarray) -> np.ndarray:
        """Per point ``xy (..., 2)``: the horizontal distance outside the planned area (the flyable
        area less the corridor; <= 0 inside), as the ``extent`` constraint measures it."""
        xy = np.asarray(xy, float)
        if self._polygon is None:
            x0, x1, y0, y1 = self.flyable_extent_m
            x, y = xy[..., 0], xy[..., 1]
            return np.max([x0 - x, x - x1, y0 - y, y - y1], axis=0)
        return area.signed_distance_m(xy, self.scenario.flyable_polygon_m) + self._polygon[2]

    def assemble(self, f1, f2, clearance, angle, max_alt, outside, crossings, kappa, climb_rad,
                 descent_rad, airspace_m=None, energy_wh=None, time_s=None, end_turn_m=None,
                 limited_wh=None) -> Evaluation:
        """The :class:`Evaluation` (scaled constraint columns in :attr:`constraint_names` order)
        from the per-path quantities, one value per path each (angles of climb/descent in rad;
        ``airspace_m``: the penetration, needed when the scenario has volumes; ``energy_wh``,
        ``time_s``: the predicted energy and time in the declared wind, needed for a third
        objective; ``end_turn_m``: :meth:`end_turn_m`, needed for a whole mission's flight;
        ``limited_wh``: :meth:`limited_energy_wh`, needed with an energy limit)."""
        c, L, on = self.scenario.limits.planned, self.length_scale_m, self.constraint_names
        climb, descent = np.degrees(climb_rad), np.degrees(descent_rad)
        cols = [(c.planned_clearance_m - clearance) / L,
                (c.min_segment_angle_deg - angle) / (180.0 - c.min_segment_angle_deg),
                (max_alt - c.planned_ceiling_m) / L, outside / L]
        if "self_crossing" in on:
            cols.append(crossings)
        if "turn_radius" in on:
            cols.append(c.min_turn_radius_m * kappa - 1.0)
        if "climb_angle" in on:
            cols.append(climb / c.max_climb_angle_deg - 1.0)
        if "descent_angle" in on:
            cols.append(descent / c.max_descent_angle_deg - 1.0)
        if "airspace" in on:
            if airspace_m is None:
                raise ValueError("the scenario has airspace volumes: assemble needs airspace_m")
            cols.append(np.asarray(airspace_m, float) / L)
        if "end_turn" in on:
            if end_turn_m is None:
                raise ValueError("the scenario flies the whole mission: assemble needs end_turn_m")
            cols.append(np.asarray(end_turn_m, float) / L)
        if "energy" in on:
            if limited_wh is None:
                raise ValueError("the scenario has an energy limit: assemble needs limited_wh")
            cols.append((np.asarray(limited_wh, float) - c.max_energy_wh) / c.max_energy_wh)
        objectives = [f1, f2]
        if self.n_obj == 3:
            objectives.append(energy_wh if self.scenario.optimizer.objectives[2] == "energy" else time_s)
        with np.errstate(divide="ignore"):
            radius = np.where(kappa > 0, 1.0 / kappa, np.inf)
        return Evaluation(np.column_stack(objectives), np.column_stack(cols), clearance, angle,
                          max_alt, radius, climb, descent)

    def __call__(self, X: np.ndarray):
        """``(F, G)`` for optimisers that want plain arrays."""
        ev = self.evaluate(X)
        return ev.F, ev.G
