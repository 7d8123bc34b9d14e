"""Exact terrain clearance of polylines against the bilinear terrain (numba kernels).

A straight segment is cut where it crosses grid lines; inside one cell the terrain along it is
quadratic in the segment parameter, so its least clearance is at a cut or at the stationary point
of that quadratic (:func:`min_clearance`, every segment).  :func:`path_clearance` gives the same
value by branch and bound: per-cell highest nodes and slopes (:func:`cell_bounds`) rule out most
segments unexamined, and only the segments that can hold the minimum are cut.  On a large grid
(:data:`BLOCKED_MIN_NODES`) the highest node of each block of 2^k x 2^k cells (:func:`block_tops`)
rules segments out first: a few MB that stay in cache, where the per-cell arrays of a lidar grid
(100 MB each) cost a cache miss per sample.
"""

from __future__ import annotations

import os

# see planner.evaluate.kernels: passive OpenMP waiting, set before numba's threads start
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402


@nb.njit(cache=True)
def _cell_index(grid, v):
    """Index i of the cell [grid[i], grid[i+1]] holding v (clamped to the grid)."""
    i = np.searchsorted(grid, v, side="right") - 1
    return min(max(i, 0), grid.shape[0] - 2)


@nb.njit(cache=True)
def _bilinear_in_cell(xg, yg, z, i, j, x, y):
    hx = xg[i + 1] - xg[i]
    hy = yg[j + 1] - yg[j]
    u = min(max((x - xg[i]) / hx, 0.0), 1.0)
    v = min(max((y - yg[j]) / hy, 0.0), 1.0)
    return (1 - v) * ((1 - u) * z[j, i] + u * z[j, i + 1]) + v * ((1 - u) * z[j + 1, i] + u * z[j + 1, i + 1])


@nb.njit(cache=True)
def _grid_cuts(grid, a, d, cuts, n):
    """Append to ``cuts[:n]`` the parameters in (0, 1) where a + s d crosses a grid line."""
    if d != 0.0:
        lo, hi = min(a, a + d), max(a, a + d)
        for k in range(np.searchsorted(grid, lo, side="right"), np.searchsorted(grid, hi, side="left")):
            cuts[n] = (grid[k] - a) / d
            n += 1
    return n


@nb.njit(cache=True)
def _segment_min_clearance(xg, yg, z, p0, p1, cuts):
    """Exact min of (path z - bilinear terrain) along the straight segment p0 -> p1.

    The segment is cut where it crosses grid lines; inside one cell the terrain along a line
    is quadratic in the segment parameter, so its minimum clearance is at a cut or at the
    stationary point of that quadratic.  ``cuts`` is scratch space of size nx + ny + 2.
    """
    x0, y0, z0 = p0[0], p0[1], p0[2]
    dx, dy, dz = p1[0] - x0, p1[1] - y0, p1[2] - z0
    cuts[0] = 0.0
    n = _grid_cuts(xg, x0, dx, cuts, 1)
    n = _grid_cuts(yg, y0, dy, cuts, n)
    cuts[n] = 1.0
    n += 1
    if n > 3:
        cuts[:n].sort()
    elif n == 3 and cuts[1] > cuts[2]:
        cuts[1], cuts[2] = cuts[2], cuts[1]
    best = np.inf
    for c in range(n - 1):
        sa, sb = cuts[c], cuts[c + 1]
        sm = 0.5 * (sa + sb)
        i = _cell_index(xg, x0 + sm * dx)
        j = _cell_index(yg, y0 + sm * dy)
        hx, hy = xg[i + 1] - xg[i], yg[j + 1] - yg[j]
        du, dv = dx / hx, dy / hy
        q = z[j, i] - z[j, i + 1] - z[j + 1, i] + z[j + 1, i + 1]
        h2 = q * du * dv
        st = -1.0
        if h2 < 0.0:  # clearance is convex in s: an interior minimum is possible
            u0, v0 = (x0 - xg[i]) / hx, (y0 - yg[j]) / hy
            h1 = (z[j, i + 1] - z[j, i]) * du + (z[j + 1, i] - z[j, i]) * dv + q * (u0 * dv + v0 * du)
            st = (dz - h1) / (2.0 * h2)
        for sc in (sa, sb, st):
            if sc >= sa and sc <= sb:
                zc = z0 + sc * dz - _bilinear_in_cell(xg, yg, z, i, j, x0 + sc * dx, y0 + sc * dy)
                best = min(best, zc)
    return best


@nb.njit(parallel=True, cache=True)
def min_clearance(paths, xg, yg, z):
    """Exact minimum height above the bilinear terrain of polylines ``paths (n, m, 3)``."""
    n, m = paths.shape[0], paths.shape[1]
    out = np.empty(n)
    for p in nb.prange(n):
        cuts = np.empty(xg.shape[0] + yg.shape[0] + 2)
        best = np.inf
        for s in range(m - 1):
            best = min(best, _segment_min_clearance(xg, yg, z, paths[p, s], paths[p, s + 1], cuts))
        out[p] = best
    return out


@nb.njit(cache=True)
def _height(xg, yg, z, x, y):
    return _bilinear_in_cell(xg, yg, z, _cell_index(xg, x), _cell_index(yg, y), x, y)


@nb.njit(cache=True)
def _walk_index(grid, i, v):
    """:func:`_cell_index` of ``v`` found by stepping from cell ``i``: O(1) for successive
    samples of a curve, which lie within a cell or two of each other (no bisection)."""
    last = grid.shape[0] - 2
    while i < last and v >= grid[i + 1]:
        i += 1
    while i > 0 and v < grid[i]:
        i -= 1
    return i


def cell_bounds(xg: np.ndarray, yg: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per cell ``(ny - 1, nx - 1)``: the highest of its four nodes (the bilinear surface lies
    below it) and a bound on its gradient's magnitude (dimensionless, m/m): dz/dx is linear between
    its values on the cell's south and north edges, dz/dy between the west and east edges, so the
    largest of each bounds the gradient there."""
    z_max = np.maximum(np.maximum(z[:-1, :-1], z[:-1, 1:]), np.maximum(z[1:, :-1], z[1:, 1:]))
    gx = np.abs(np.diff(z, axis=1)) / np.diff(xg)[None, :]  # (ny, nx-1): along x edges
    gy = np.abs(np.diff(z, axis=0)) / np.diff(yg)[:, None]  # (ny-1, nx): along y edges
    slope = np.hypot(np.maximum(gx[:-1], gx[1:]), np.maximum(gy[:, :-1], gy[:, 1:]))
    return np.ascontiguousarray(z_max), np.ascontiguousarray(slope)


#: Grids of at least this many nodes get per-block tops (:func:`block_tops`) in the clearance
#: check; smaller ones (every built-in scenario's) check the per-cell bounds only, bit for bit as
#: before.  At a million nodes each per-cell array is 8 MB, past this machine's 1 MB L2 per core.
BLOCKED_MIN_NODES = 1_000_000
#: Blocks of 2^BLOCK_SHIFT cells a side (8 x 8: a 13.9M-node grid's tops are 1.7 MB).
BLOCK_SHIFT = 3


def block_tops(cell_z_max: np.ndarray, shift: int) -> np.ndarray:
    """The highest of :func:`cell_bounds`' per-cell tops over blocks of 2^shift x 2^shift cells
    (the last row and column of blocks partial), ``(ceil(ny-1 / 2^shift), ceil(nx-1 / 2^shift))``;
    cell (j, i) is in block (j >> shift, i >> shift).  ``shift = 0``: the per-cell tops themselves."""
    if shift == 0:
        return cell_z_max
    b = 1 << shift
    ny, nx = cell_z_max.shape
    pad = np.full((-(-ny // b) * b, -(-nx // b) * b), -np.inf)
    pad[:ny, :nx] = cell_z_max
    return np.ascontiguousarray(pad.reshape(pad.shape[0] // b, b, pad.shape[1] // b, b).max(axis=(1, 3)))


def clearance_bounds(xg: np.ndarray, yg: np.ndarray, z: np.ndarray):
    """``(cell_z_max, cell_slope, block_top, shift)``: :func:`cell_bounds` and, on a grid of at
    least :data:`BLOCKED_MIN_NODES` nodes, :func:`block_tops` at :data:`BLOCK_SHIFT` (else the
    per-cell tops and shift 0): the arguments :func:`path_clearance` takes after ``z``."""
    top, slope = cell_bounds(xg, yg, z)
    shift = BLOCK_SHIFT if z.size >= BLOCKED_MIN_NODES else 0
    return top, slope, block_tops(top, shift), shift


@nb.njit(cache=True)
def segment_lower_bound(c0, c1, rise_m):
    """Least clearance a straight segment can have, given its end clearances ``c0``, ``c1`` and
    ``rise_m`` = terrain slope bound x horizontal length.

    The path height is linear along the segment; the terrain h is Lipschitz (constant L per
    horizontal metre), so h(s) exceeds its chord by at most 2 L l s (1 - s) and the clearance is at
    least g(s) = (1 - s) c0 + s c1 - k s (1 - s) with k = 2 L l.  Its minimum over [0, 1] is at the
    ends, or at s* = (k - (c1 - c0)) / 2k inside, where g = c0 - (k - (c1 - c0))^2 / 4k (= min(c0, c1)
    - L l / 2 for equal ends)."""
    k = 2.0 * rise_m
    d = c1 - c0
    if k > abs(d):
        return c0 - (k - d) * (k - d) / (4.0 * k)
    return min(c0, c1)


@nb.njit(cache=True)
def path_clearance(path, ci, cj, xg, yg, z, cell_z_max, cell_slope, block_top, shift, cuts):
    """Exact least clearance of the polyline ``path (m, 3)`` whose points lie in cells
    ``(ci, cj)`` (:func:`_cell_index`): branch and bound, the value the same as
    :func:`min_clearance`'s.

    The exact clearance at the sample that looks lowest (under ``block_top``) is a first upper
    bound ``best``.  A segment lies in the cells spanned by its end points' cells; under the
    highest node of those it cannot be lower than min(end heights) - that node's height, and if
    that is not below ``best`` nothing in it is examined; with ``shift`` > 0 the same test is
    made first against the blocks' tops (:func:`block_tops`, never below the cells' own), and
    only a segment it keeps reads the per-cell arrays.  Otherwise its end clearances and the
    cells' slope bound give :func:`segment_lower_bound`, and only a segment whose bound is below
    ``best`` is cut at the grid lines and solved exactly.  ``cuts`` is scratch of size nx + ny + 2.
    ``block_top`` = ``cell_z_max`` with ``shift`` 0 (:func:`clearance_bounds`)."""
    m = path.shape[0]
    s0, low = 0, np.inf
    for s in range(m):
        v = path[s, 2] - block_top[cj[s] >> shift, ci[s] >> shift]
        if v < low:
            s0, low = s, v
    best = path[s0, 2] - _bilinear_in_cell(xg, yg, z, ci[s0], cj[s0], path[s0, 0], path[s0, 1])
    for s in range(m - 1):
        a0, a1, b0, b1 = ci[s], ci[s + 1], cj[s], cj[s + 1]
        if shift > 0:   # the blocks the segment's cells lie in (mostly one)
            top = -np.inf
            for j in range(min(b0, b1) >> shift, (max(b0, b1) >> shift) + 1):
                for i in range(min(a0, a1) >> shift, (max(a0, a1) >> shift) + 1):
                    top = max(top, block_top[j, i])
            if min(path[s, 2], path[s + 1, 2]) - top >= best:
                continue
        if a0 == a1 and b0 == b1:  # most segments (~1/3 cell long) stay in one cell
            top, slope = cell_z_max[b0, a0], cell_slope[b0, a0]
        else:
            top, slope = -np.inf, 0.0
            for j in range(min(b0, b1), max(b0, b1) + 1):
                for i in range(min(a0, a1), max(a0, a1) + 1):
                    top, slope = max(top, cell_z_max[j, i]), max(slope, cell_slope[j, i])
        h0, h1 = path[s, 2], path[s + 1, 2]
        if min(h0, h1) - top >= best:  # (a NaN path is never skipped)
            continue
        c0 = h0 - _bilinear_in_cell(xg, yg, z, ci[s], cj[s], path[s, 0], path[s, 1])
        c1 = h1 - _bilinear_in_cell(xg, yg, z, ci[s + 1], cj[s + 1], path[s + 1, 0], path[s + 1, 1])
        best = min(best, c0, c1)
        dx, dy = path[s + 1, 0] - path[s, 0], path[s + 1, 1] - path[s, 1]
        if not segment_lower_bound(c0, c1, slope * np.sqrt(dx * dx + dy * dy)) >= best:
            best = min(best, _segment_min_clearance(xg, yg, z, path[s], path[s + 1], cuts))
    return best


@nb.njit(parallel=True, cache=True)
def min_clearance_bounded(paths, xg, yg, z, cell_z_max, cell_slope, block_top, shift):
    """:func:`min_clearance`, the same exact value, by :func:`path_clearance` (the bounds from
    :func:`clearance_bounds`)."""
    n, m = paths.shape[0], paths.shape[1]
    out = np.empty(n)
    for p in nb.prange(n):
        cuts = np.empty(xg.shape[0] + yg.shape[0] + 2)
        ci, cj = np.empty(m, np.int64), np.empty(m, np.int64)
        i, j = _cell_index(xg, paths[p, 0, 0]), _cell_index(yg, paths[p, 0, 1])
        for s in range(m):
            i, j = _walk_index(xg, i, paths[p, s, 0]), _walk_index(yg, j, paths[p, s, 1])
            ci[s], cj[s] = i, j
        out[p] = path_clearance(paths[p], ci, cj, xg, yg, z, cell_z_max, cell_slope, block_top, shift, cuts)
    return out
