"""Why a plan found no feasible path: which constraints, or pairs of them, no evaluated path met,
whether the terrain every track must cross rules out the ceiling, and the airspace volume the
least-violating path enters; :func:`diagnosis` turns that into the plan's message.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from planner.evaluate.objectives import Evaluator
from planner.optimize.lattice_seeds import no_route_reason
from planner.optimize.nsga2 import constraint_violation
from planner.scenario.load import Scenario


class ConstraintRecorder:
    """Wraps the evaluator: remembers which constraints, and which pairs of them, some evaluated
    path satisfied, and the least-violating path (smallest sum of positive ``G``)."""

    def __init__(self, evaluator: Evaluator) -> None:
        self.evaluator = evaluator
        n = evaluator.n_con
        self.together = np.zeros((n, n), dtype=bool)  # diagonal: ever satisfied
        self.best_violation = np.inf
        self.best_X, self.best_G = np.zeros(evaluator.n_var), np.full(n, np.inf)

    @property
    def ever_satisfied(self) -> np.ndarray:
        return np.diag(self.together).copy()

    def __call__(self, X: np.ndarray):
        F, G = self.evaluator(X)
        ok = (G <= 0.0).astype(np.int64)
        self.together |= (ok.T @ ok) > 0
        violation = constraint_violation(G)
        k = int(np.argmin(violation))
        if violation[k] < self.best_violation:
            self.best_violation, self.best_X, self.best_G = violation[k], np.array(X[k]), np.array(G[k])
        return F, G


def never_together(names, together: np.ndarray) -> tuple[tuple[str, str], ...]:
    """The pairs of constraints each met by some path but never by the same one."""
    n = len(names)
    return tuple((names[i], names[j]) for i in range(n) for j in range(i + 1, n)
                 if together[i, i] and together[j, j] and not together[i, j])


def lowest_crossing_m(scenario: Scenario) -> float:
    """A lower bound (m) on the highest terrain every ground track from the start through the via
    points to the goal inside the planned area must pass over.  A track goes from terrain cell to
    cell across a shared edge, where the bilinear surface is linear (at least the lower of the
    edge's two nodes), or through a shared corner (that node's height), and is nowhere in a cell
    below its lowest corner; the bottleneck over that cell graph is never above the true one."""
    t, (x0, x1, y0, y1) = scenario.terrain, scenario.planned_extent_m
    z = t.z_m
    ny, nx = z.shape[0] - 1, z.shape[1] - 1
    inside = (((t.x_m[1:] >= x0) & (t.x_m[:-1] <= x1))[None, :]
              & ((t.y_m[1:] >= y0) & (t.y_m[:-1] <= y1))[:, None])
    if scenario.flyable_polygon_m is not None:  # cells the inset polygon reaches (sd is 1-Lipschitz)
        from planner.path.area import signed_distance_m

        centres = np.stack(np.meshgrid(0.5 * (t.x_m[1:] + t.x_m[:-1]), 0.5 * (t.y_m[1:] + t.y_m[:-1])), axis=-1)
        half_diagonal = 0.5 * np.hypot(np.diff(t.x_m)[None, :], np.diff(t.y_m)[:, None])
        inside &= (signed_distance_m(centres, scenario.flyable_polygon_m) - half_diagonal
                   <= -scenario.limits.planned.corridor_m)
    cell = np.arange(ny * nx).reshape(ny, nx)
    edges = [(cell[:, :-1], cell[:, 1:], np.minimum(z[:-1, 1:-1], z[1:, 1:-1])),   # east
             (cell[:-1, :], cell[1:, :], np.minimum(z[1:-1, :-1], z[1:-1, 1:])),   # north
             (cell[:-1, :-1], cell[1:, 1:], z[1:-1, 1:-1]),                        # north-east corner
             (cell[:-1, 1:], cell[1:, :-1], z[1:-1, 1:-1])]                        # north-west corner
    low = np.minimum(np.minimum(z[:-1, :-1], z[:-1, 1:]), np.minimum(z[1:, :-1], z[1:, 1:])).ravel()
    a, b, w = (np.concatenate([e[k].ravel() for e in edges]) for k in range(3))
    keep = inside.ravel()[a] & inside.ravel()[b]
    a, b, w = a[keep], b[keep], np.maximum(w[keep], np.maximum(low[a[keep]], low[b[keep]]))
    p = scenario.path
    ends = [int(cell[np.clip(np.searchsorted(t.y_m, q[1], "right") - 1, 0, ny - 1),
                     np.clip(np.searchsorted(t.x_m, q[0], "right") - 1, 0, nx - 1)])
            for q in (p.start_m, *p.via_points_m, p.goal_m)]
    levels = np.unique(np.r_[w, low[ends]])
    lo, hi = 0, len(levels) - 1  # bisect on the level that first joins every leg's ends
    while lo < hi:
        mid = (lo + hi) // 2
        on = w <= levels[mid]
        g = csr_matrix((np.ones(on.sum()), (a[on], b[on])), shape=(ny * nx, ny * nx))
        labels = connected_components(g, directed=False)[1]
        joined = low[ends].max() <= levels[mid] and len(set(labels[ends].tolist())) == 1
        lo, hi = (lo, mid) if joined else (mid + 1, hi)
    return float(levels[lo])


def ceiling_conflict(scenario: Scenario) -> str | None:
    """The clearance-against-ceiling sentence when the lowest crossing rules out every altitude."""
    c = scenario.limits.planned
    need = lowest_crossing_m(scenario) + c.planned_clearance_m
    if need <= c.planned_ceiling_m:
        return None
    return (f"clearance conflicts with the ceiling: every ground track crosses terrain of at least "
            f"{need - c.planned_clearance_m:.1f} m, and terrain + margin + allowance "
            f"({need:.1f} m) is above ceiling - allowance ({c.planned_ceiling_m:.1f} m)")


def airspace_note(evaluator: Evaluator, X: np.ndarray) -> str:
    """The volume the path ``X (n_var,)`` enters most deeply, as a clause ("" when it enters none)."""
    if "airspace" not in evaluator.constraint_names:
        return ""
    enc = evaluator.encoding
    pen = evaluator.airspace.per_volume(enc.curve(enc.control_points(X), enc.n_dense)[0])
    j = int(np.argmax(pen))
    if not pen[j] > 0.0:
        return ""
    return (f"; the least-violating path enters airspace volume {evaluator.airspace.volumes[j].name!r} by "
            f"{pen[j]:.1f} m (widened by the corridor and the tracking allowance)")


def diagnosis(scenario: Scenario, n_evaluations: int, never, pairs, lattice_found, note: str = "") -> str:
    """The message of a plan without a feasible path: what conflicts (``note``: the volume the
    least-violating path enters), the terms of the derived limits behind it
    (:meth:`planner.limits.Limits.diagnosis`), and the lattice's word."""
    conflict = ceiling_conflict(scenario) if "clearance" in never else None
    if conflict:
        detail = conflict + (f"; never satisfied: {', '.join(never)}")
    elif never:
        detail = f"never satisfied: {', '.join(never)}"
    elif pairs:
        detail = "never satisfied together: " + ", ".join(f"{a} + {b}" for a, b in pairs)
    else:
        detail = "every pair of constraints was met by some path, but never all together"
    detail += note + scenario.limits.diagnosis([*never, *(n for pair in pairs for n in pair)])
    if lattice_found is False:
        detail += ("; the lattice search found no route either, strong evidence that the scenario "
                   f"has no feasible path (lattice: {no_route_reason(scenario)})")
    elif lattice_found:
        detail += "; the lattice search found a route, so a feasible path may exist"
    return f"no feasible path in {n_evaluations} evaluations ({detail})"

