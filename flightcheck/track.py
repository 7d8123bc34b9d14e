"""The planned path prepared for guidance: horizontal arc length, tangent heading, curvature and
slope at every sample, and the queries the autopilot makes at its rate (Python floats and lists:
a numpy call per query would cost more than the JSBSim step).
"""
from __future__ import annotations

import math

import numpy as np


def wrap_pi(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# A sampled planned path prepared for guidance: horizontal arc length s, tangent, curvature
# d(heading)/ds (positive turning right) and slope; queries use Python floats and lists.
class PathTrack:
    """Planned path `path_xyz_m` (n, 3), x east, y north, z up ASL, start -> goal."""

    def __init__(self, path_xyz_m):
        p = np.asarray(path_xyz_m, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2 or not np.all(np.isfinite(p)):
            raise ValueError(f"path_xyz_m must be a finite (n >= 2, 3) array, got shape {p.shape}")
        d = np.diff(p[:, :2], axis=0)
        seg = np.hypot(d[:, 0], d[:, 1])
        keep = np.concatenate([[True], seg > 1e-6])          # drop repeated points
        p = p[keep]
        d = np.diff(p[:, :2], axis=0)
        seg = np.hypot(d[:, 0], d[:, 1])
        if len(seg) == 0:
            raise ValueError("path_xyz_m has no horizontal extent")
        heading = np.arctan2(d[:, 0], d[:, 1])
        dturn = (np.diff(heading) + np.pi) % (2 * np.pi) - np.pi
        kappa_nodes = np.zeros(len(p))
        kappa_nodes[1:-1] = dturn / (0.5 * (seg[1:] + seg[:-1]))
        s = np.concatenate([[0.0], np.cumsum(seg)])
        self.xyz = p
        self.length_m = float(s[-1])
        self._x, self._y, self._z = p[:, 0].tolist(), p[:, 1].tolist(), p[:, 2].tolist()
        self._tx, self._ty = (d[:, 0] / seg).tolist(), (d[:, 1] / seg).tolist()
        self._seg, self._s = seg.tolist(), s.tolist()
        self._heading = heading.tolist()
        end_turn = (dturn[0], dturn[-1]) if len(dturn) else (0.0, 0.0)   # end tangents extrapolated
        node_heading = np.concatenate([[heading[0] - 0.5 * end_turn[0]], heading[:-1] + 0.5 * dturn,
                                       [heading[-1] + 0.5 * end_turn[1]]])
        self._node_heading = node_heading.tolist()
        self._kappa = kappa_nodes.tolist()
        # The tangent heading turned since the start at each node (unwrapped; `at` interpolates
        # the heading linearly between nodes): the mean curvature over any stretch is the
        # heading turned over it divided by its length (mean_curvature).
        step = (np.diff(node_heading) + np.pi) % (2 * np.pi) - np.pi
        self._turned = np.concatenate([[0.0], np.cumsum(step)]).tolist()
        self._slope = (np.diff(p[:, 2]) / seg).tolist()
        self.n_seg = len(seg)

    def project(self, x: float, y: float, k: int) -> tuple[int, float, float]:
        """Nearest segment near hint `k`: returns (k, s along track, signed cross-track, +right)."""
        best_k, best_d2, best_u = k, math.inf, 0.0
        n, xs, ys, txs, tys, segs = self.n_seg, self._x, self._y, self._tx, self._ty, self._seg
        lo, hi = max(0, k - 1), min(n, k + 4)
        i = lo
        while i < hi:
            tx, ty = txs[i], tys[i]
            dx, dy = x - xs[i], y - ys[i]
            u = dx * tx + dy * ty
            # Clamped by comparisons (this runs ~5 times per autopilot step), as max / min would.
            if i > 0 and u < 0.0:          # only the first segment extends backwards
                u = 0.0
            if i < n - 1 and segs[i] < u:  # only the last extends beyond the goal
                u = segs[i]
            px, py = dx - u * tx, dy - u * ty
            d2 = px * px + py * py
            if d2 < best_d2:
                best_k, best_d2, best_u = i, d2, u
            if i == hi - 1 and best_k == i and hi < n:   # still approaching: look further
                hi = min(n, hi + 4)
            i += 1
        i = best_k
        dx, dy = x - self._x[i], y - self._y[i]
        e = dx * self._ty[i] - dy * self._tx[i]
        return i, self._s[i] + best_u, e

    def at(self, k: int, s: float) -> tuple[float, float, float]:
        """(heading, planned z, slope dz/ds) of the reference point at arc length s on segment k.

        The reference is the path's own point: s is clamped to [0, L], so past the goal the
        planned height is the goal's and the slope 0 (level), and before the start it is the
        start's with the first slope (the aircraft is about to join the path).  Extrapolating
        the last slope instead made the "planned" height run away after an overshoot.
        """
        u = min(max(s - self._s[k], 0.0), self._seg[k])
        # Tangent heading interpolated between node tangents (mean of adjacent chords), so a
        # sampled circle gives its true tangent, not the chord's half-segment-early heading.
        f = u / self._seg[k]
        h0, h1 = self._node_heading[k], self._node_heading[k + 1]
        slope = 0.0 if s > self.length_m else self._slope[k]
        return h0 + f * wrap_pi(h1 - h0), self._z[k] + self._slope[k] * u, slope

    def offset(self, s: float, e: float) -> float:
        """Signed horizontal distance to the path itself from `project`'s (s, e): e along the
        path, the distance to the nearer end point beyond its ends (the sign is e's side)."""
        over = s - self.clamp(s)
        return e if over == 0.0 else math.copysign(math.hypot(e, over), e)

    def clamp(self, s: float) -> float:
        """Arc length s clamped to the path, [0, L]."""
        return min(max(s, 0.0), self.length_m)

    def curvature(self, s: float, k: int) -> float:
        """Curvature at arc length s (linear between nodes), starting the search at segment k."""
        n = self.n_seg
        while k < n - 1 and self._s[k + 1] < s:
            k += 1
        if s >= self.length_m:
            return self._kappa[-1]
        f = min(max((s - self._s[k]) / self._seg[k], 0.0), 1.0)
        return (1.0 - f) * self._kappa[k] + f * self._kappa[k + 1]

    def turned(self, s: float, k: int) -> tuple[float, int]:
        """(tangent heading turned from the start to arc length s, clamped to [0, L]; the
        segment of s), searching from segment k on; linear between nodes, as `at`'s heading."""
        n, ss = self.n_seg, self._s
        while k < n - 1 and ss[k + 1] < s:
            k += 1
        if s <= 0.0:
            return 0.0, k
        if s >= self.length_m:
            return self._turned[-1], k
        t = self._turned
        f = (s - ss[k]) / self._seg[k]
        return t[k] + f * (t[k + 1] - t[k]), k

    def mean_curvature(self, s0: float, s1: float, k: int) -> float:
        """Mean curvature (heading turned / length) over [s0, s1] (s1 > s0), searching from k."""
        a, k = self.turned(s0, k)
        b, _ = self.turned(s1, k)
        return (b - a) / (s1 - s0)

    def packed(self) -> np.ndarray:
        """The samples as one (11, n_seg + 1) array for the compiled autopilot, rows in
        ``flightcheck.autopilot.TRACK_ROWS`` order: x, y, z, s, node heading, heading turned,
        curvature at the nodes, then tangent x, y, length and slope of each segment (0 at the end)."""
        seg_rows = [r + [0.0] for r in (self._tx, self._ty, self._seg, self._slope)]
        return np.array([self._x, self._y, self._z, self._s, self._node_heading, self._turned, self._kappa,
                         *seg_rows], dtype=float)

    def start_heading_rad(self) -> float:
        return self._node_heading[0]

    def start_gamma_rad(self) -> float:
        return math.atan(self._slope[0])
