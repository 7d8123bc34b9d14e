"""Compiled kernels for the hot path: the risk factor (eq. 2, over all nodes or within a radius),
basis products, the sampled curve's length, turn angle and self-crossings, and the dense-sample
metrics; the exact terrain clearance kernels are in :mod:`planner.evaluate.clearance` (re-exported here).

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

from planner.evaluate import risk_wide  # noqa: E402
# re-exported: the clearance kernels live in planner.evaluate.clearance
from planner.evaluate.clearance import (  # noqa: E402, F401
    _cell_index, _walk_index, cell_bounds, clearance_bounds, min_clearance, min_clearance_bounded,
    path_clearance,
)


@nb.njit(parallel=True, cache=True)
def basis_apply(basis, P):
    """``basis (s, c)`` times control points ``P (n, c, 3)`` -> ``(n, s, 3)``.

    Compiled rather than a BLAS call: the matrices are tiny, and a threaded BLAS stalls badly
    when the cores are shared (a process pool, or other jobs).
    """
    n, s = P.shape[0], basis.shape[0]
    out = np.zeros((n, s, 3))
    for p in nb.prange(n):
        for i in range(s):
            _curve_point(basis, P, p, i, out[p, i])
    return out


@nb.njit(cache=True, inline="always")
def _curve_point(basis, P, p, i, row):
    """Sample ``i`` of path ``p``: ``row (3,)`` = sum over k of ``basis[i, k] * P[p, k]``."""
    x = y = z = 0.0
    for k in range(P.shape[1]):
        b = basis[i, k]
        x += b * P[p, k, 0]
        y += b * P[p, k, 1]
        z += b * P[p, k, 2]
    row[0], row[1], row[2] = x, y, z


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



def inverse_square_sums_within(points, xg, yg, z, r_min2, radius_m, wide=None):
    """:func:`_sums_within_narrow`, or on a grid fine against ``radius_m``
    (:func:`planner.evaluate.risk_wide.is_wide`) the same sums in single precision by
    :func:`planner.evaluate.risk_wide.inverse_square_sums_within_wide` (four nodes a division; a
    curve's total within about 1e-6 relative, one point's within 1e-4: that module's docstring).
    ``wide``: :func:`planner.evaluate.risk_wide.wide_heights` of ``z`` from a caller that has
    found the grid wide (an evaluator, once); without it both are done here."""
    if wide is not None or risk_wide.is_wide(xg, yg, radius_m):
        z32, z_ref, relief_m = risk_wide.wide_heights(z) if wide is None else wide
        if risk_wide.fits_single(points, z_ref, relief_m, radius_m):
            return risk_wide.inverse_square_sums_within_wide(points, xg, yg, z32, z_ref, r_min2, radius_m)
    return _sums_within_narrow(points, xg, yg, z, r_min2, radius_m)


@nb.njit(parallel=True, fastmath=True, cache=True)
def _sums_within_narrow(points, xg, yg, z, r_min2, radius_m):
    """Like :func:`inverse_square_sums`, per curve point of ``points (n, m, 3)`` -> ``(n, m)``, over
    only the nodes within ``radius_m`` of the point horizontally (``dx^2 + dy^2 <= radius^2``).

    The square window of rows and columns that can hold such nodes is stepped along from the
    previous point of the curve (no bisection); each row of it is summed without a branch, the
    nodes outside the disc adding 0 (a loop that vectorises; measured faster than trimming each
    row to the disc).  The cost is per node near the path, not per map node."""
    n, m = points.shape[0], points.shape[1]
    nx, ny = xg.shape[0], yg.shape[0]
    r2 = radius_m * radius_m
    out = np.empty((n, m))
    for p in nb.prange(n):
        i0 = i1 = j0 = j1 = 0   # the first point's window is stepped to from the grid's start
        for s in range(m):
            px, py, pz = points[p, s, 0], points[p, s, 1], points[p, s, 2]
            i0, i1 = risk_wide.step_window(xg, i0, i1, px, radius_m)
            j0, j1 = risk_wide.step_window(yg, j0, j1, py, radius_m)
            acc = 0.0
            for j in range(j0, j1):
                ay = (py - yg[j]) ** 2
                for i in range(i0, i1):
                    h2 = (px - xg[i]) ** 2 + ay
                    e = pz - z[j, i]
                    v = 1.0 / max(h2 + e * e, r_min2)
                    acc += v if h2 <= r2 else 0.0
            out[p, s] = acc
    return out


@nb.njit(cache=True)
def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@nb.njit(cache=True)
def _crossings(path):
    """:func:`self_crossings` of one polyline ``(m, 3)``."""
    m = path.shape[0]
    # a track that advances monotonically along the start -> end direction cannot cross
    # itself: the common case, checked in O(m) instead of O(m^2)
    ex, ey = path[m - 1, 0] - path[0, 0], path[m - 1, 1] - path[0, 1]
    monotone = True
    for i in range(m - 1):
        if (path[i + 1, 0] - path[i, 0]) * ex + (path[i + 1, 1] - path[i, 1]) * ey <= 0.0:
            monotone = False
            break
    if monotone:
        return 0.0
    count = 0
    for a in range(m - 3):
        ax, ay, bx, by = path[a, 0], path[a, 1], path[a + 1, 0], path[a + 1, 1]
        lox, hix, loy, hiy = min(ax, bx), max(ax, bx), min(ay, by), max(ay, by)
        for c in range(a + 2, m - 1):
            cx, cy, dx, dy = path[c, 0], path[c, 1], path[c + 1, 0], path[c + 1, 1]
            if max(cx, dx) < lox or min(cx, dx) > hix or max(cy, dy) < loy or min(cy, dy) > hiy:
                continue
            o1, o2 = _orient(ax, ay, bx, by, cx, cy), _orient(ax, ay, bx, by, dx, dy)
            if o1 * o2 < 0.0:
                o3, o4 = _orient(cx, cy, dx, dy, ax, ay), _orient(cx, cy, dx, dy, bx, by)
                if o3 * o4 < 0.0:
                    count += 1
    return float(count)


@nb.njit(parallel=True, cache=True)
def self_crossings(paths):
    """Number of pairs of non-adjacent segments of the ground track (x, y of ``paths (n, m, 3)``)
    that cross each other (proper crossings: each segment's ends strictly on both sides of the
    other).  A bounding-box test rejects most pairs before the orientation tests."""
    out = np.zeros(paths.shape[0])
    for p in nb.prange(paths.shape[0]):
        out[p] = _crossings(paths[p])
    return out


@nb.njit(cache=True)
def _line_path(line):
    """:func:`line_metrics` of one polyline ``(m, 3)``: length, least angle (deg)."""
    m = line.shape[0]
    length, worst = 0.0, np.pi
    for i in range(m - 1):
        ax, ay, az = line[i + 1, 0] - line[i, 0], line[i + 1, 1] - line[i, 1], line[i + 1, 2] - line[i, 2]
        length += np.sqrt(ax * ax + ay * ay + az * az)
        if i < m - 2:
            bx, by, bz = line[i + 2, 0] - line[i + 1, 0], line[i + 2, 1] - line[i + 1, 1], line[i + 2, 2] - line[i + 1, 2]
            cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
            worst = min(worst, np.pi - np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz))
    return length, np.degrees(worst)


@nb.njit(parallel=True, cache=True)
def line_metrics(line):
    """Per sampled curve ``(n, m, 3)``: length and least angle between successive segments (deg,
    180 = straight; a zero-length segment counts as straight) -> ``(n, 2)``."""
    n = line.shape[0]
    out = np.empty((n, 2))
    for p in nb.prange(n):
        out[p, 0], out[p, 1] = _line_path(line[p])
    return out


@nb.njit(parallel=True, cache=True)
def line_evaluate(P, basis, crossings):
    """The ``n_line`` samples of control points ``P (n, c, 3)`` (``basis (s, c)``) and, per path,
    :func:`line_metrics`, the highest sample and (if ``crossings``) :func:`self_crossings`:
    ``line (n, s, 3)``, ``(n, 4)`` = length (m), least angle (deg), max z (m), crossings.  One
    parallel loop instead of four, the same numbers."""
    n, m = P.shape[0], basis.shape[0]
    line = np.empty((n, m, 3))
    out = np.zeros((n, 4))
    for p in nb.prange(n):
        top = -np.inf
        for i in range(m):
            _curve_point(basis, P, p, i, line[p, i])
            top = max(top, line[p, i, 2])
        out[p, 0], out[p, 1] = _line_path(line[p])
        out[p, 2] = top
        if crossings:
            out[p, 3] = _crossings(line[p])
    return line, out


@nb.njit(cache=True)
def _dense_path(P, first, W, xg, yg, z, bounds, box, pts, ci, cj, cuts):
    """:func:`dense_evaluate` of one path of control points ``P (c, 3)``: one pass over the dense
    samples makes each point and its derivatives from the few non-zero basis weights, finds its
    terrain cell (stepping from the last one) and updates the running metrics; then
    :func:`path_clearance` finds the exact least clearance.  ``pts (m, 3)``, ``ci``, ``cj (m,)``
    and ``cuts`` are scratch."""
    x_lo, x_hi, y_lo, y_hi = box
    m, w = first.shape[0], W.shape[2]
    z_max, outside, kappa, climb, descent = -np.inf, 0.0, 0.0, -np.inf, -np.inf
    la, ux, uy = 0.0, 0.0, 0.0
    i = j = 0
    for s in range(m):
        x = y = h = vx = vy = vz = wx = wy = 0.0
        k0 = first[s]
        for k in range(w):
            px, py, pz = P[k0 + k, 0], P[k0 + k, 1], P[k0 + k, 2]
            b, b1, b2 = W[s, 0, k], W[s, 1, k], W[s, 2, k]
            x += b * px
            y += b * py
            h += b * pz
            vx += b1 * px
            vy += b1 * py
            vz += b1 * pz
            wx += b2 * px
            wy += b2 * py
        pts[s, 0], pts[s, 1], pts[s, 2] = x, y, h
        if s == 0:
            i, j = _cell_index(xg, x), _cell_index(yg, y)
        i, j = _walk_index(xg, i, x), _walk_index(yg, j, y)
        ci[s], cj[s] = i, j
        z_max = max(z_max, h)
        outside = max(outside, x_lo - x, x - x_hi, y_lo - y, y - y_hi)
        h2 = vx * vx + vy * vy
        # the maxima of ratios are updated only where the ratio exceeds them (a multiply and a
        # compare instead of a division per sample); the steepest angle is that of the steepest
        # slope, so one arctan per path
        if h2 > 0.0:
            speed = np.sqrt(h2)
            cross = abs(vx * wy - vy * wx)
            if cross > kappa * (h2 * speed):
                kappa = cross / (h2 * speed)
            if vz > climb * speed:
                climb = vz / speed
            if -vz > descent * speed:
                descent = -vz / speed
        elif vz != 0.0:
            climb, descent = max(climb, np.inf * vz), max(descent, -np.inf * vz)
        if s > 0:  # turning angle of the sampled track at sample s - 1, per unit length
            bx, by = x - pts[s - 1, 0], y - pts[s - 1, 1]
            lb = np.sqrt(bx * bx + by * by)
            if s > 1 and la > 0.0 and lb > 0.0:
                cross, dot = abs(ux * by - uy * bx), ux * bx + uy * by
                # atan2(cross, dot) <= cross / dot for dot > 0: skip the arctan where even that
                # bound cannot raise kappa
                if dot <= 0.0 or 2.0 * cross > kappa * dot * (la + lb):
                    kappa = max(kappa, 2.0 * np.arctan2(cross, dot) / (la + lb))
            ux, uy, la = bx, by, lb
    cell_z_max, cell_slope, block_top, shift = bounds
    best = path_clearance(pts, ci, cj, xg, yg, z, cell_z_max, cell_slope, block_top, shift, cuts)
    return best, z_max, outside, kappa, np.arctan(climb), np.arctan(descent)


@nb.njit(parallel=True, cache=True)
def dense_evaluate(P, first, W, xg, yg, z, cell_z_max, cell_slope, block_top, shift, x_lo, x_hi, y_lo, y_hi):
    """Per path of control points ``P (n, c, 3)``, over its dense samples (``first``, ``W``: the
    sparse basis of :attr:`planner.path.bspline.PathEncoding.dense_first`): the exact least clearance
    above the bilinear terrain (:func:`planner.evaluate.clearance.path_clearance`; ``cell_z_max``,
    ``cell_slope``, ``block_top``, ``shift`` from :func:`planner.evaluate.clearance.clearance_bounds`),
    max altitude, max distance outside the x/y box, max ground-track curvature, steepest climb and
    descent angles (rad) -> ``(n, 6)``.

    The curvature is the larger of the analytic |x'y'' - y'x''| / (x'^2 + y'^2)^1.5 at the samples
    and the turning angle of the sampled ground track per unit length.  The second catches what
    the first cannot: where the curve's speed passes through zero (control points doubling back)
    the track reverses in a cusp that the analytic formula, evaluated between samples, sees as 0.
    The samples are made, used and dropped path by path (a few hundred kB that stay in cache).
    """
    n, m = P.shape[0], first.shape[0]
    out = np.empty((n, 6))
    box = (x_lo, x_hi, y_lo, y_hi)
    for p in nb.prange(n):
        pts, ci, cj = np.empty((m, 3)), np.empty(m, np.int64), np.empty(m, np.int64)
        cuts = np.empty(xg.shape[0] + yg.shape[0] + 2)
        out[p] = _dense_path(P[p], first, W, xg, yg, z, (cell_z_max, cell_slope, block_top, shift), box, pts,
                             ci, cj, cuts)
    return out
