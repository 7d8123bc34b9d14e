"""Exact terrain clearance of polylines against the bilinear terrain (numba kernels).

A straight segment is cut where it crosses grid lines; inside one cell the terrain along it is
quadratic in the segment parameter, so its least clearance is at a cut or at the stationary point
of that quadratic (:func:`min_clearance`).  :func:`min_clearance_bounded` gives the same value and
cuts only the segments that can hold the minimum.
"""

from __future__ import annotations

import os

# see planner.kernels: passive OpenMP waiting, set before numba's threads start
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
def _bounded_path_clearance(path, xg, yg, z, slope, cuts, c):
    """Exact least clearance of one polyline ``(m, 3)``; see :func:`min_clearance_bounded`."""
    m = path.shape[0]
    best = np.inf
    for s in range(m):
        c[s] = path[s, 2] - _height(xg, yg, z, path[s, 0], path[s, 1])
        best = min(best, c[s])
    for s in range(m - 1):
        dx, dy = path[s + 1, 0] - path[s, 0], path[s + 1, 1] - path[s, 1]
        if min(c[s], c[s + 1]) - slope * np.sqrt(dx * dx + dy * dy) < best:
            best = min(best, _segment_min_clearance(xg, yg, z, path[s], path[s + 1], cuts))
    return best


@nb.njit(parallel=True, cache=True)
def min_clearance_bounded(paths, xg, yg, z, slope):
    """:func:`min_clearance`, the same exact value, cutting only the segments that can hold it.

    The sampled clearances c_i bound the minimum from above (u = min c_i).  Along a segment of
    horizontal length l the bilinear terrain rises at most ``slope`` (its steepest gradient) per
    metre, so the segment's clearance is at least min(c_i, c_i+1) - slope * l; a segment whose
    bound is not below u cannot hold a smaller value and is not cut at the grid lines."""
    n, m = paths.shape[0], paths.shape[1]
    out = np.empty(n)
    for p in nb.prange(n):
        cuts = np.empty(xg.shape[0] + yg.shape[0] + 2)
        out[p] = _bounded_path_clearance(paths[p], xg, yg, z, slope, cuts, np.empty(m))
    return out
