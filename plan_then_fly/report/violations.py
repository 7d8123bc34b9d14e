"""Where the least-violating path of an infeasible scenario breaks which limit, and by how much.

The worst value of each constraint is the planner's own (:class:`planner.evaluate.objectives.Evaluator`
on the path's decision vector); the stretches that break a limit are found on the same dense
polyline the evaluator checks (``PathEncoding.sample_dense``), so the page shows where the
planner's numbers come from.  ``along`` is horizontal distance from the start (m), as in the
other report tables.  Self-crossings are counted by the planner's kernel, which does not say
where; :func:`ground_crossings` finds the same crossings (proper ones, of non-adjacent segments
of the sampled ground track) and where they are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from plan_then_fly.report.figures import along_of, horizontal_distance_m
from planner.evaluate import kernels
from planner.evaluate.objectives import Evaluator
from planner.path.bspline import horizontal_curvature, turn_angles_deg

VIOLATION_COLUMNS = ("constraint", "kind", "worst", "limit", "unit", "beyond_limit", "along_m",
                     "violating_fraction", "g")


@dataclass(frozen=True)
class ConstraintCheck:
    """One constraint of one path: ``worst`` against ``limit`` (``kind`` "min": must be >= the
    limit; "max": <=), ``g`` the planner's scaled value (> 0: violated), ``along_m`` where the
    worst value is (NaN: not violated, or no place), ``fraction`` of the horizontal length breaking the limit."""

    name: str
    kind: str
    worst: float
    limit: float
    unit: str
    g: float
    along_m: float
    fraction: float

    @property
    def violated(self) -> bool:
        return self.g > 0.0

    @property
    def beyond_m(self) -> float:
        """How far the worst value is beyond the limit, in ``unit`` (negative: inside it)."""
        return self.worst - self.limit if self.kind == "max" else self.limit - self.worst


@dataclass(frozen=True, eq=False)
class Violations:
    """The dense path ``xyz_m (n, 3)``, ``along_m (n,)``, terrain under it ``ground_m (n,)``;
    ``bad``: constraint name -> ``(n,)`` mask of the dense points breaking it (clearance,
    ceiling, extent, turn_radius, climb_angle, descent_angle as the scenario has them);
    ``sharp_m (k, 3)`` / ``sharp_along_m (k,)``: the curve samples whose segment angle is below
    the limit; ``crossings_m (j, 2)`` / ``crossings_along_m (j,)``: where the ground track crosses
    itself (its first pass; empty when the scenario allows loops); ``F (2,)`` its objectives;
    ``checks``: one per planner constraint, in the planner's order."""

    xyz_m: np.ndarray
    along_m: np.ndarray
    ground_m: np.ndarray
    bad: dict
    sharp_m: np.ndarray
    sharp_along_m: np.ndarray
    crossings_m: np.ndarray
    crossings_along_m: np.ndarray
    F: np.ndarray
    checks: tuple[ConstraintCheck, ...]

    def check(self, name: str) -> ConstraintCheck | None:
        return next((c for c in self.checks if c.name == name), None)


def _per_point(segment_bad: np.ndarray) -> np.ndarray:
    """A segment mask ``(n - 1,)`` -> the points at either end of a bad segment ``(n,)``."""
    out = np.zeros(len(segment_bad) + 1, bool)
    out[:-1] |= segment_bad
    out[1:] |= segment_bad
    return out


def _fraction(segment_bad: np.ndarray, along: np.ndarray) -> float:
    """Share of the horizontal length on the segments ``segment_bad (n - 1,)``."""
    total = along[-1] - along[0]
    if total <= 0.0:
        return float(segment_bad.all())
    return float(np.sum(np.diff(along)[segment_bad]) / total)


def _clearance(terrain, xyz: np.ndarray, along: np.ndarray, limit_m: float):
    """Exact least clearance of every dense segment (the planner's kernel): the segments below
    ``limit_m`` and where the least one is."""
    segments = np.ascontiguousarray(np.stack([xyz[:-1], xyz[1:]], axis=1))
    per_segment = kernels.min_clearance(segments, terrain.x_m, terrain.y_m, terrain.z_m)
    k = int(np.argmin(per_segment))
    return per_segment < limit_m, 0.5 * (along[k] + along[k + 1])


def _ground_curvature(xyz: np.ndarray, d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Ground-track curvature per dense point as the evaluator bounds it: the larger of the
    analytic value and the turning angle per unit length (which sees cusps)."""
    kappa = horizontal_curvature(d1, d2)
    a, b = np.diff(xyz[:-1, :2], axis=0), np.diff(xyz[1:, :2], axis=0)
    la, lb = np.hypot(*a.T), np.hypot(*b.T)
    turn = np.arctan2(np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), np.sum(a * b, axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        discrete = np.where((la > 0) & (lb > 0), 2.0 * turn / (la + lb), 0.0)
    kappa[1:-1] = np.maximum(kappa[1:-1], discrete)
    return kappa


def _flight_path_angles_deg(d1: np.ndarray) -> np.ndarray:
    """Flight-path angle per dense point (deg, positive climbing)."""
    return np.degrees(np.arctan2(d1[:, 2], np.hypot(d1[:, 0], d1[:, 1])))


def ground_crossings(points: np.ndarray) -> np.ndarray:
    """Points ``(k, 2)`` where the ground track of the polyline ``(m, 2+)`` crosses itself: pairs of
    non-adjacent segments whose ends lie strictly on both sides of each other, as the planner's
    ``kernels.self_crossings`` counts them; in order of the earlier segment."""
    p = np.asarray(points, float)[:, :2]
    a, b = p[:-1], p[1:]
    i, j = np.triu_indices(len(a), k=2)

    def orient(o, q, r):
        return (q[..., 0] - o[..., 0]) * (r[..., 1] - o[..., 1]) - (q[..., 1] - o[..., 1]) * (r[..., 0] - o[..., 0])

    d1, d2 = orient(a[i], b[i], a[j]), orient(a[i], b[i], b[j])
    d3, d4 = orient(a[j], b[j], a[i]), orient(a[j], b[j], b[i])
    hit = (d1 * d2 < 0.0) & (d3 * d4 < 0.0)
    t = d3[hit] / (d3[hit] - d4[hit])  # where along segment i the other one is met
    return a[i[hit]] + t[:, None] * (b[i[hit]] - a[i[hit]])


def _dense_limits(scenario, ev, xyz, d1, d2, along) -> dict:
    """name -> (mask of the dense points breaking it, segments breaking it, where it is worst) for
    the limits checked on the dense polyline."""
    c = scenario.limits.planned
    outside = ev.outside_m(xyz[:, :2])
    angle = _flight_path_angles_deg(d1)
    with np.errstate(divide="ignore"):
        radius = 1.0 / _ground_curvature(xyz, d1, d2)
    clear_segments, clear_at = _clearance(scenario.terrain, xyz, along, c.planned_clearance_m)

    def located(mask, values, pick):
        return mask, mask[:-1] & mask[1:], float(along[pick(values)])

    return {
        "clearance": (_per_point(clear_segments), clear_segments, clear_at),
        "ceiling": located(xyz[:, 2] > c.planned_ceiling_m, xyz[:, 2], np.argmax),
        "extent": located(outside > 0.0, outside, np.argmax),
        "turn_radius": located(radius < (c.min_turn_radius_m or 0.0), radius, np.argmin),
        "climb_angle": located(angle > (c.max_climb_angle_deg or 0.0), angle, np.argmax),
        "descent_angle": located(-angle > (c.max_descent_angle_deg or 0.0), -angle, np.argmax),
    }


def _worst_and_limit(scenario, ev, e, X) -> dict:
    """name -> (kind, the evaluator's worst value, the limit it is held to, unit)."""
    c, G = scenario.limits.planned, dict(zip(ev.constraint_names, e.G[0]))
    return {
        "clearance": ("min", e.min_clearance_m[0], c.planned_clearance_m, "m"),
        "turn_angle": ("min", e.min_turn_angle_deg[0], c.min_segment_angle_deg, "deg"),
        "ceiling": ("max", e.max_altitude_m[0], c.planned_ceiling_m, "m ASL"),
        "extent": ("max", G["extent"] * ev.length_scale_m, 0.0, "m"),
        "self_crossing": ("max", G.get("self_crossing", 0.0), 0.0, "crossings"),
        "turn_radius": ("min", e.min_turn_radius_m[0], c.min_turn_radius_m or 0.0, "m"),
        "climb_angle": ("max", e.max_climb_angle_deg[0], c.max_climb_angle_deg or 0.0, "deg"),
        "descent_angle": ("max", e.max_descent_angle_deg[0], c.max_descent_angle_deg or 0.0, "deg"),
        "end_turn": ("max", G.get("end_turn", 0.0) * ev.length_scale_m, 0.0, "m"),
        "airspace": ("max", G.get("airspace", 0.0) * ev.length_scale_m, 0.0, "m"),
        "energy": ("max", _limited_wh(ev, X), c.max_energy_wh, "Wh"),
    }


def _limited_wh(ev, X) -> float:
    """The predicted energy the ``energy`` constraint holds path ``X`` to, exactly (the evaluation
    may hold a bound), NaN without it."""
    value = ev.limited_energy_wh(ev.encoding.sample(np.asarray(X, float)[None]))
    return math.nan if value is None else float(value[0])


def find_violations(scenario, X: np.ndarray) -> Violations:
    """Every constraint of the path ``X (n_var,)`` of ``scenario``: see the module doc."""
    ev = Evaluator(scenario)
    e = ev.evaluate(np.asarray(X, float)[None])
    xyz, d1, d2 = (a[0] for a in ev.encoding.sample_dense(X))
    along = horizontal_distance_m(xyz)
    dense = _dense_limits(scenario, ev, xyz, d1, d2, along)
    line = ev.encoding.sample(X)[0]  # the samples of the turn-angle and self-crossing checks
    angles = turn_angles_deg(line)
    sharp = line[1:-1][angles < scenario.constraints.min_segment_angle_deg]
    loops = "self_crossing" in ev.constraint_names
    crossings = ground_crossings(line) if loops else np.zeros((0, 2))
    crossings_along = np.array([along_of(xyz, q) for q in crossings])
    where = {"turn_angle": along_of(xyz, line[1 + np.argmin(angles)]) if len(angles) else math.nan,
             "self_crossing": float(crossings_along[0]) if len(crossings) else math.nan}
    checks, limits = [], _worst_and_limit(scenario, ev, e, X)
    for name, g in zip(ev.constraint_names, e.G[0]):
        kind, worst, limit, unit = limits[name]
        _, segments, at = dense.get(name, (None, None, where.get(name, math.nan)))
        checks.append(ConstraintCheck(
            name, kind, float(worst), float(limit), unit, float(g), float(at) if g > 0.0 else math.nan,
            math.nan if segments is None else _fraction(segments, along)))
    bad = {name: dense[name][0] for name in ev.constraint_names if name in dense}
    return Violations(xyz, along, scenario.terrain.height_m(xyz[:, 0], xyz[:, 1]), bad, sharp,
                      np.array([along_of(xyz, p) for p in sharp]), crossings, crossings_along,
                      e.F[0], tuple(checks))


def violations_table(v: Violations) -> pd.DataFrame:
    """violations.csv: one row per constraint, :data:`VIOLATION_COLUMNS`."""
    rows = [{"constraint": c.name, "kind": c.kind, "worst": c.worst, "limit": c.limit, "unit": c.unit,
             "beyond_limit": c.beyond_m, "along_m": c.along_m, "violating_fraction": c.fraction,
             "g": c.g} for c in v.checks]
    return pd.DataFrame(rows, columns=list(VIOLATION_COLUMNS))
