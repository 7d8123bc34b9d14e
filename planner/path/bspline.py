"""B-spline paths (paper appendix) and the decision-vector encoding (paper 5.1.1).

A path has ``n_ctrl = n + 1`` control points; ``P_0`` = start and ``P_n`` = goal.  Order ``K``
(degree ``K - 1``) with the uniform non-periodic knots of eq. (9), ``t`` in ``[0, n - K + 2]``.
The curve is a fixed linear map of the control points, so a basis matrix built once per
scenario turns a whole population into one matrix product.

Type II (via points).  The paper's construction (three collinear, equidistant control points
around the via point) makes the curve pass through the middle one only for special orders and
knot layouts.  We instead pin via point ``V_j`` at a fixed parameter ``t_j`` (the Greville
abscissa of a chosen control point ``m_j``) and *solve* the interpolation condition
``sum_i B_i(t_j) P_i = V_j`` for the control points ``P_{m_j}``: a small linear system that is
exact for any order, any number of via points, and needs no repair.  Those control points are
therefore not decision variables.  For ``K >= 3`` the curve is C^1, so the tangent at a via
point is continuous.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline

from planner.evaluate.kernels import basis_apply


def knot_vector(n_ctrl: int, order: int) -> np.ndarray:
    """Eq. (9): ``n_ctrl + order`` knots, ``order``-fold at both ends."""
    n = n_ctrl - 1
    i = np.arange(n + order + 1)
    return np.where(i < order, 0.0, np.where(i <= n, i - order + 1.0, n - order + 2.0))


def parameter_max(n_ctrl: int, order: int) -> float:
    return float(n_ctrl - order + 1)


def basis_matrix(n_ctrl: int, order: int, t: np.ndarray, derivative: int = 0) -> np.ndarray:
    """``(len(t), n_ctrl)`` matrix of B_{i,K}(t) (or its ``derivative``-th t-derivative)."""
    if not 2 <= order <= n_ctrl:
        raise ValueError(f"B-spline order must be in [2, n_ctrl={n_ctrl}], got {order}")
    t = np.asarray(t, float)
    if derivative >= order:  # beyond the degree: identically zero
        return np.zeros((t.size, n_ctrl))
    spline = BSpline(knot_vector(n_ctrl, order), np.eye(n_ctrl), order - 1)
    if derivative:
        spline = spline.derivative(derivative)
    return np.ascontiguousarray(spline(t))


def greville(n_ctrl: int, order: int) -> np.ndarray:
    """Greville abscissae: the parameter each control point most influences."""
    k = knot_vector(n_ctrl, order)
    return np.array([k[i + 1 : i + order].mean() for i in range(n_ctrl)])


def via_control_indices(n_ctrl: int, n_via: int) -> np.ndarray:
    """Control points that pin the via points: spread evenly over the interior."""
    idx = np.rint(np.arange(1, n_via + 1) * (n_ctrl - 1) / (n_via + 1)).astype(int)
    return np.clip(idx, 1, n_ctrl - 2)


def curvature(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Curvature |C' x C''| / |C'|^3 from first and second derivatives ``(..., 3)``."""
    cross = np.cross(d1, d2)
    speed = np.linalg.norm(d1, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(speed > 0, np.linalg.norm(cross, axis=-1) / speed**3, 0.0)


def horizontal_curvature(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Curvature of the ground track (the turn a bank produces), ``(...)``."""
    num = np.abs(d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0])
    speed = np.hypot(d1[..., 0], d1[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(speed > 0, num / speed**3, 0.0)


def polyline_length(points: np.ndarray) -> np.ndarray:
    """Sum of segment lengths of ``(..., n, 3)`` polylines."""
    return np.linalg.norm(np.diff(points, axis=-2), axis=-1).sum(axis=-1)


def turn_angles_deg(points: np.ndarray) -> np.ndarray:
    """Angle between successive segments at each interior vertex, ``(..., n - 2)``, degrees.

    180 deg is straight on (the paper's Fig. 2 convention); a zero-length segment counts as
    straight.
    """
    a = np.diff(points, axis=-2)
    u, v = a[..., :-1, :], a[..., 1:, :]
    turn = np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.einsum("...i,...i", u, v))
    return 180.0 - np.degrees(turn)


def sparse_basis(*bases: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Basis matrices ``(m, c)`` of one set of parameters (value, derivatives) as the window of
    columns holding their non-zeros: ``first (m,)`` and weights ``(m, len(bases), w)``, with
    ``sum_k W[i, d, k] P[first[i] + k] == (bases[d] @ P)[i]`` exactly (only zeros are dropped).
    A B-spline of order K has at most K non-zero basis functions at any parameter, so w <= K."""
    nz = np.any(np.stack(bases) != 0.0, axis=0)  # (m, c)
    c = nz.shape[1]
    lo = np.where(nz.any(axis=1), nz.argmax(axis=1), 0)
    hi = np.where(nz.any(axis=1), c - 1 - nz[:, ::-1].argmax(axis=1), 0)
    w = int((hi - lo).max()) + 1
    first = np.minimum(lo, c - w).astype(np.int64)
    cols = first[:, None] + np.arange(w)[None, :]
    W = np.stack([np.take_along_axis(b, cols, axis=1) for b in bases], axis=1)
    return first, np.ascontiguousarray(W)


def _apply(basis: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``basis (s, c)`` times control points ``P (n, c, 3)`` -> ``(n, s, 3)``."""
    return basis_apply(basis, np.ascontiguousarray(P))


#: Most dense samples per path: a 100 km route at the 10 m floor is about 20,000 (the
#: built-ins need at most 2522).
MAX_DENSE_SAMPLES = 200_000
#: Dense samples are never closer than this: the spacing of the track the flight check flies and
#: measures its errors against (``planner.plan.TRACK_SPACING_M``).  The chord between two samples
#: leaves the curve by at most kappa L^2 / 8: 0.25 m at a 50 m turn radius (every derived radius
#: is larger), far inside any clearance margin, so a finer grid than 30 m gains nothing from more.
DENSE_MIN_SPACING_M = 10.0
#: ``path.n_line`` when the file leaves it out on a route of up to 99 risk radii (the paper's 100)
DEFAULT_N_LINE = 100


def dense_sample_count(terrain, start_m, goal_m, via_m=()) -> int:
    """Dense samples for the clearance/envelope checks: ~1/3 cell per sample, but no closer than
    :data:`DENSE_MIN_SPACING_M`, on a path twice the straight distance, or as long as the lines
    through the via points ``via_m`` where those are longer (the check is exact on the polyline;
    this bounds the chord error), so the count follows the route length and the terrain cell."""
    points = np.array([start_m, *via_m, goal_m], float)[:, :2]
    route = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
    cell = terrain.min_spacing_m
    span = max(2.0 * np.linalg.norm(np.subtract(goal_m, start_m)[:2]), route) + cell
    n = 3.0 * span / cell if cell >= 3.0 * DENSE_MIN_SPACING_M else span / DENSE_MIN_SPACING_M
    return int(np.clip(np.ceil(n), 100, MAX_DENSE_SAMPLES))


def line_sample_count(straight_length_m: float, risk_radius_m: float) -> int:
    """``path.n_line`` when the file leaves it out: :data:`DEFAULT_N_LINE`, or on a route whose
    straight-line length is above 99 risk radii, one curve point per risk radius of it (so f2's
    discs around the points still touch along a 100 km route), at most 5000."""
    n = int(np.ceil(straight_length_m / risk_radius_m)) + 1
    return int(min(max(n, DEFAULT_N_LINE), 5000))


@dataclass(frozen=True, eq=False)
class PathEncoding:
    """Decision vector <-> control points <-> sampled curve for one scenario.

    Shapes: ``X (n_pop, n_var)``; control points ``(n_pop, n_ctrl, 3)``; samples
    ``(n_pop, n_line, 3)``.  ``n_var = 3 * n_free``, ordered (x1, y1, z1, x2, ...).
    """

    start_m: np.ndarray
    goal_m: np.ndarray
    via_m: np.ndarray  # (n_via, 3)
    n_free: int
    order: int
    n_line: int
    n_dense: int
    xl: np.ndarray
    xu: np.ndarray

    def __post_init__(self):
        n_ctrl, n_via = self.n_ctrl, len(self.via_m)
        if n_via and self.order < 3:
            raise ValueError("via points need B-spline order >= 3 (a continuous tangent)")
        via_idx = via_control_indices(n_ctrl, n_via)
        if len(set(via_idx.tolist())) != n_via:
            raise ValueError(f"{n_via} via points need more free control points than {self.n_free}")
        free_idx = np.setdiff1d(np.arange(1, n_ctrl - 1), via_idx)
        t_via = greville(n_ctrl, self.order)[via_idx]
        b_via = basis_matrix(n_ctrl, self.order, t_via)
        a = b_via[:, via_idx]
        if n_via and np.linalg.cond(a) > 1e8:
            raise ValueError("via points cannot be pinned independently; add control points")
        tmax = parameter_max(n_ctrl, self.order)
        t_line, t_dense = np.linspace(0, tmax, self.n_line), np.linspace(0, tmax, self.n_dense)
        derived = {
            "via_idx": via_idx, "free_idx": free_idx, "t_via": t_via,
            "b_via": b_via, "a_inv": np.linalg.inv(a) if n_via else np.zeros((0, 0)),
            "b_line": basis_matrix(n_ctrl, self.order, t_line),
            "b_dense": basis_matrix(n_ctrl, self.order, t_dense),
            "d1_dense": basis_matrix(n_ctrl, self.order, t_dense, 1),
            "d2_dense": basis_matrix(n_ctrl, self.order, t_dense, 2),
        }
        # the dense samples' non-zero weights, for the fused kernel (planner.evaluate.kernels.dense_evaluate)
        derived["dense_first"], derived["dense_weights"] = sparse_basis(
            derived["b_dense"], derived["d1_dense"], derived["d2_dense"])
        for k, v in derived.items():
            object.__setattr__(self, k, v)

    @classmethod
    def from_scenario(cls, scenario, terrain=None) -> "PathEncoding":
        """Bounds: x, y in the flyable area less the flight corridor, z in [lowest terrain,
        planned ceiling] (paper 5.1.1)."""
        t = terrain if terrain is not None else scenario.terrain
        p, c = scenario.path, scenario.limits.planned
        x0, x1, y0, y1 = scenario.planned_extent_m
        lo = np.tile([x0, y0, t.z_min_m], p.free_control_points)
        hi = np.tile([x1, y1, c.planned_ceiling_m], p.free_control_points)
        return cls(np.array(p.start_m, float), np.array(p.goal_m, float),
                   np.array(p.via_points_m, float).reshape(-1, 3), p.free_control_points, p.order,
                   p.n_line, dense_sample_count(t, p.start_m, p.goal_m, p.via_points_m), lo, hi)

    @property
    def n_ctrl(self) -> int:
        return self.n_free + len(self.via_m) + 2

    @property
    def n_var(self) -> int:
        return 3 * self.n_free

    def control_points(self, X: np.ndarray) -> np.ndarray:
        """Decision vectors ``(n, n_var)`` -> control points ``(n, n_ctrl, 3)``, via points exact."""
        X = np.atleast_2d(np.asarray(X, float))
        n = X.shape[0]
        P = np.empty((n, self.n_ctrl, 3))
        P[:, 0], P[:, -1] = self.start_m, self.goal_m
        P[:, self.free_idx] = X.reshape(n, self.n_free, 3)
        if len(self.via_m):
            P[:, self.via_idx] = 0.0
            rhs = self.via_m[None] - np.einsum("vc,ncd->nvd", self.b_via, P)
            P[:, self.via_idx] = np.einsum("uv,nvd->nud", self.a_inv, rhs)
        return P

    def sample(self, X: np.ndarray) -> np.ndarray:
        """The ``n_line`` curve samples used by f1, f2 and the turn-angle constraint."""
        return _apply(self.b_line, self.control_points(X))

    def sample_dense(self, X: np.ndarray):
        """Dense samples and first/second t-derivatives, each ``(n, n_dense, 3)``."""
        P = self.control_points(X)
        return tuple(_apply(b, P) for b in (self.b_dense, self.d1_dense, self.d2_dense))

    def curve(self, P: np.ndarray, n: int) -> np.ndarray:
        """Control points ``(m, n_ctrl, 3)`` sampled at ``n`` uniform parameters -> ``(m, n, 3)``."""
        t = np.linspace(0.0, parameter_max(self.n_ctrl, self.order), n)
        return _apply(basis_matrix(self.n_ctrl, self.order, t), P)

    def straight_line_seed(self, lift_m: float) -> np.ndarray:
        """Free control points on the start->via->goal polyline, lifted by ``lift_m``."""
        anchors = np.vstack([self.start_m, *self.via_m, self.goal_m])
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(anchors, axis=0), axis=1))]
        s_free = s[-1] * self.free_idx / (self.n_ctrl - 1)
        pts = np.column_stack([np.interp(s_free, s, anchors[:, k]) for k in range(3)])
        pts[:, 2] += lift_m
        return np.clip(pts.ravel(), self.xl, self.xu)
