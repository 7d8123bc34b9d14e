"""Compiled kernels for the hot path: the risk factor (eq. 2, over all nodes or within a radius),
basis products, the sampled curve's length, turn angle and self-crossings, and the dense-sample
metrics; the exact terrain clearance kernels are in :mod:`planner.clearance` (re-exported here).

Compiled once and cached on disk by numba (``cache=True``), so only the first run on a
machine pays the compilation.
"""

from __future__ import annotations

import os

# numba's OpenMP layer spins its idle threads by default; on shared or virtualised cores that
# made every small parallel call cost ~8 ms (a single-path evaluation 16 ms instead of 0.6 ms).
# Passive waiting costs nothing measurable on large calls.  Read when libgomp starts, i.e. at the
# first parallel call, so it must be set here; a value the user set is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402

# re-exported: the clearance kernels live in planner.clearance
from planner.clearance import (  # noqa: E402, F401
    _bounded_path_clearance, min_clearance, min_clearance_bounded,
)


@nb.njit(parallel=True, cache=True)
def basis_apply(basis, P):
    """``basis (s, c)`` times control points ``P (n, c, 3)`` -> ``(n, s, 3)``.

    Compiled rather than a BLAS call: the matrices are tiny, and a threaded BLAS stalls badly
    when the cores are shared (a process pool, or other jobs).
    """
    n, c = P.shape[0], P.shape[1]
    s = basis.shape[0]
    out = np.zeros((n, s, 3))
    for p in nb.prange(n):
        for i in range(s):
            x = y = z = 0.0
            for k in range(c):
                b = basis[i, k]
                x += b * P[p, k, 0]
                y += b * P[p, k, 1]
                z += b * P[p, k, 2]
            out[p, i, 0], out[p, i, 1], out[p, i, 2] = x, y, z
    return out


@nb.njit(parallel=True, fastmath=True, cache=True)
def inverse_square_sums(points, xg, yg, z, r_min2):
    """``out[p] = sum over grid nodes of 1 / max(|points[p] - node|^2, r_min2)``.

    Nodes are those of a rectilinear grid ``xg (nx,) x yg (ny,)`` with heights ``z (ny, nx)``,
    so the squared x and y offsets are computed once per point and row/column (2 adds, 1 FMA a
    pair instead of 3 subtractions and 3 multiplies).  Four reciprocals share one division,
    1/a + 1/b + 1/c + 1/d = ((a + b) cd + (c + d) ab) / (ab cd), taking four rows at a time; with
    squared distances below ~1e70 m^8 the products cannot overflow.  One parallel task per curve
    point; the inner loop along a row vectorises.  ``r_min2`` only guards an exact hit on a node.
    """
    n = points.shape[0]
    ny, nx = z.shape
    out = np.empty(n)
    for p in nb.prange(n):
        px, py, pz = points[p, 0], points[p, 1], points[p, 2]
        ax = (px - xg) ** 2
        ay = (py - yg) ** 2
        acc = 0.0
        k = 0
        while k + 4 <= ny:
            a0, a1, a2, a3 = ay[k], ay[k + 1], ay[k + 2], ay[k + 3]
            for j in range(nx):
                e = pz - z[k, j]
                a = max(ax[j] + a0 + e * e, r_min2)
                e = pz - z[k + 1, j]
                b = max(ax[j] + a1 + e * e, r_min2)
                e = pz - z[k + 2, j]
                c = max(ax[j] + a2 + e * e, r_min2)
                e = pz - z[k + 3, j]
                d = max(ax[j] + a3 + e * e, r_min2)
                ab, cd = a * b, c * d
                acc += ((a + b) * cd + (c + d) * ab) / (ab * cd)
            k += 4
        while k < ny:
            for j in range(nx):
                e = pz - z[k, j]
                acc += 1.0 / max(ax[j] + ay[k] + e * e, r_min2)
            k += 1
        out[p] = acc
    return out


@nb.njit(parallel=True, fastmath=True, cache=True)
def inverse_square_sums_within(points, xg, yg, z, r_min2, radius_m):
    """Like :func:`inverse_square_sums`, over only the nodes within ``radius_m`` of each point
    horizontally (``dx^2 + dy^2 <= radius^2``); the window of rows and columns that can hold
    such nodes is found by bisection, so the cost is per node near the path, not per map node."""
    n = points.shape[0]
    r2 = radius_m * radius_m
    out = np.empty(n)
    for p in nb.prange(n):
        px, py, pz = points[p, 0], points[p, 1], points[p, 2]
        i0, i1 = np.searchsorted(xg, px - radius_m), np.searchsorted(xg, px + radius_m, side="right")
        j0, j1 = np.searchsorted(yg, py - radius_m), np.searchsorted(yg, py + radius_m, side="right")
        acc = 0.0
        for j in range(j0, j1):
            ay = (py - yg[j]) ** 2
            for i in range(i0, i1):
                h2 = (px - xg[i]) ** 2 + ay
                if h2 <= r2:
                    e = pz - z[j, i]
                    acc += 1.0 / max(h2 + e * e, r_min2)
        out[p] = acc
    return out


@nb.njit(cache=True)
def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@nb.njit(parallel=True, cache=True)
def self_crossings(paths):
    """Number of pairs of non-adjacent segments of the ground track (x, y of ``paths (n, m, 3)``)
    that cross each other (proper crossings: each segment's ends strictly on both sides of the
    other).  A bounding-box test rejects most pairs before the orientation tests."""
    n, m = paths.shape[0], paths.shape[1]
    out = np.zeros(n)
    for p in nb.prange(n):
        # a track that advances monotonically along the start -> end direction cannot cross
        # itself: the common case, checked in O(m) instead of O(m^2)
        ex, ey = paths[p, m - 1, 0] - paths[p, 0, 0], paths[p, m - 1, 1] - paths[p, 0, 1]
        monotone = True
        for i in range(m - 1):
            if (paths[p, i + 1, 0] - paths[p, i, 0]) * ex + (paths[p, i + 1, 1] - paths[p, i, 1]) * ey <= 0.0:
                monotone = False
                break
        if monotone:
            continue
        count = 0
        for a in range(m - 3):
            ax, ay, bx, by = paths[p, a, 0], paths[p, a, 1], paths[p, a + 1, 0], paths[p, a + 1, 1]
            lox, hix, loy, hiy = min(ax, bx), max(ax, bx), min(ay, by), max(ay, by)
            for c in range(a + 2, m - 1):
                cx, cy, dx, dy = paths[p, c, 0], paths[p, c, 1], paths[p, c + 1, 0], paths[p, c + 1, 1]
                if max(cx, dx) < lox or min(cx, dx) > hix or max(cy, dy) < loy or min(cy, dy) > hiy:
                    continue
                o1, o2 = _orient(ax, ay, bx, by, cx, cy), _orient(ax, ay, bx, by, dx, dy)
                if o1 * o2 < 0.0:
                    o3, o4 = _orient(cx, cy, dx, dy, ax, ay), _orient(cx, cy, dx, dy, bx, by)
                    if o3 * o4 < 0.0:
                        count += 1
        out[p] = count
    return out


@nb.njit(parallel=True, cache=True)
def line_metrics(line):
    """Per sampled curve ``(n, m, 3)``: length, least angle between successive segments (deg,
    180 = straight; a zero-length segment counts as straight) and self-crossings of the ground
    track (:func:`self_crossings`)."""
    n, m = line.shape[0], line.shape[1]
    out = np.empty((n, 2))
    for p in nb.prange(n):
        length, worst = 0.0, np.pi
        for i in range(m - 1):
            ax, ay, az = line[p, i + 1, 0] - line[p, i, 0], line[p, i + 1, 1] - line[p, i, 1], line[p, i + 1, 2] - line[p, i, 2]
            length += np.sqrt(ax * ax + ay * ay + az * az)
            if i < m - 2:
                bx, by, bz = line[p, i + 2, 0] - line[p, i + 1, 0], line[p, i + 2, 1] - line[p, i + 1, 1], line[p, i + 2, 2] - line[p, i + 1, 2]
                cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
                worst = min(worst, np.pi - np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz))
        out[p, 0], out[p, 1] = length, np.degrees(worst)
    return out


@nb.njit(cache=True)
def _dense_path(dense, d1, d2, x_lo, x_hi, y_lo, y_hi):
    """:func:`dense_metrics` of one path: dense samples and derivatives ``(m, 3)`` each."""
    m = dense.shape[0]
    z_max, outside, kappa, climb, descent = -np.inf, 0.0, 0.0, -np.inf, -np.inf
    for i in range(m):
        x, y = dense[i, 0], dense[i, 1]
        z_max = max(z_max, dense[i, 2])
        outside = max(outside, x_lo - x, x - x_hi, y_lo - y, y - y_hi)
        vx, vy, vz = d1[i, 0], d1[i, 1], d1[i, 2]
        h2 = vx * vx + vy * vy
        # the steepest angle is that of the steepest slope: one arctan per path, not per sample
        if h2 > 0.0:
            kappa = max(kappa, abs(vx * d2[i, 1] - vy * d2[i, 0]) / h2**1.5)
            slope = vz / np.sqrt(h2)
            climb, descent = max(climb, slope), max(descent, -slope)
        elif vz != 0.0:
            climb, descent = max(climb, np.inf * vz), max(descent, -np.inf * vz)
        if 0 < i < m - 1:
            ax, ay = x - dense[i - 1, 0], y - dense[i - 1, 1]
            bx, by = dense[i + 1, 0] - x, dense[i + 1, 1] - y
            la, lb = np.sqrt(ax * ax + ay * ay), np.sqrt(bx * bx + by * by)
            if la > 0.0 and lb > 0.0:
                turn = np.arctan2(abs(ax * by - ay * bx), ax * bx + ay * by)
                kappa = max(kappa, 2.0 * turn / (la + lb))
    return z_max, outside, kappa, np.arctan(climb), np.arctan(descent)


@nb.njit(parallel=True, cache=True)
def dense_metrics(dense, d1, d2, x_lo, x_hi, y_lo, y_hi):
    """Per path ``(n, m, 3)``: max altitude, max distance outside the x/y box, max ground-track
    curvature, steepest climb and descent angles (rad).

    The curvature is the larger of the analytic |x'y'' - y'x''| / (x'^2 + y'^2)^1.5 at the samples
    and the turning angle of the sampled ground track per unit length.  The second catches what
    the first cannot: where the curve's speed passes through zero (control points doubling back)
    the track reverses in a cusp that the analytic formula, evaluated between samples, sees as 0.
    """
    n = dense.shape[0]
    out = np.empty((n, 5))
    for p in nb.prange(n):
        out[p] = _dense_path(dense[p], d1[p], d2[p], x_lo, x_hi, y_lo, y_hi)
    return out


@nb.njit(cache=True)
def _curve_into(basis, P, out):
    for i in range(basis.shape[0]):
        x = y = z = 0.0
        for k in range(P.shape[0]):
            b = basis[i, k]
            x += b * P[k, 0]
            y += b * P[k, 1]
            z += b * P[k, 2]
        out[i, 0], out[i, 1], out[i, 2] = x, y, z


@nb.njit(parallel=True, cache=True)
def dense_evaluate(P, b_dense, d1_dense, d2_dense, xg, yg, z, slope, x_lo, x_hi, y_lo, y_hi):
    """Per path of control points ``P (n, c, 3)``: :func:`min_clearance_bounded` and
    :func:`dense_metrics` of its dense samples, which are made, used and dropped path by path
    (a few hundred kB that stay in cache, instead of three ``(n, m, 3)`` arrays).  Returns
    ``(n, 6)``: min clearance (m), then the five dense metrics."""
    n, m = P.shape[0], b_dense.shape[0]
    out = np.empty((n, 6))
    for p in nb.prange(n):
        pts, v1, v2 = np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 3))
        _curve_into(b_dense, P[p], pts)
        _curve_into(d1_dense, P[p], v1)
        _curve_into(d2_dense, P[p], v2)
        cuts = np.empty(xg.shape[0] + yg.shape[0] + 2)
        out[p, 0] = _bounded_path_clearance(pts, xg, yg, z, slope, cuts, np.empty(m))
        out[p, 1:] = _dense_path(pts, v1, v2, x_lo, x_hi, y_lo, y_hi)
    return out
