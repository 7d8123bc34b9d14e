"""Compiled kernels for the hot path: the risk factor (eq. 2) and exact terrain clearance.

Compiled once and cached on disk by numba (``cache=True``), so only the first run on a
machine pays the compilation.
"""

from __future__ import annotations

import numba as nb
import numpy as np


def split_nodes(nodes: np.ndarray):
    """Nodes ``(m, 3)`` -> ``(quads (3, 4, m // 4), rest (3, m % 4))`` for :func:`inverse_square_sums`."""
    m4 = nodes.shape[0] // 4
    quads = np.ascontiguousarray(nodes[: 4 * m4].T.reshape(3, 4, m4))
    return quads, np.ascontiguousarray(nodes[4 * m4 :].T)


@nb.njit(fastmath=True, inline="always")
def _r2(px, py, pz, x, y, z, r_min2):
    dx, dy, dz = px - x, py - y, pz - z
    return max(dx * dx + dy * dy + dz * dz, r_min2)


@nb.njit(parallel=True, fastmath=True, cache=True)
def inverse_square_sums(points, quads, rest, r_min2):
    """``out[p] = sum_j 1 / max(|points[p] - node_j|^2, r_min2)`` for ``points (n, 3)``.

    Nodes come from :func:`split_nodes`.  Four reciprocals share one division,
    1/a + 1/b + 1/c + 1/d = ((a + b) cd + (c + d) ab) / (ab cd): the divide unit is the
    bottleneck, and with squared distances below ~1e70 m^8 the products cannot overflow.
    One parallel task per curve point; the inner loop vectorises.  ``r_min2`` only guards an
    exact hit on a node.
    """
    n, m4, mr = points.shape[0], quads.shape[2], rest.shape[1]
    qx, qy, qz = quads[0], quads[1], quads[2]
    out = np.empty(n)
    for p in nb.prange(n):
        px, py, pz = points[p, 0], points[p, 1], points[p, 2]
        acc = 0.0
        for j in range(m4):
            # Written out (not via _r2): numba's inlining of a helper stops LLVM vectorising.
            dx, dy, dz = px - qx[0, j], py - qy[0, j], pz - qz[0, j]
            a = max(dx * dx + dy * dy + dz * dz, r_min2)
            dx, dy, dz = px - qx[1, j], py - qy[1, j], pz - qz[1, j]
            b = max(dx * dx + dy * dy + dz * dz, r_min2)
            dx, dy, dz = px - qx[2, j], py - qy[2, j], pz - qz[2, j]
            c = max(dx * dx + dy * dy + dz * dz, r_min2)
            dx, dy, dz = px - qx[3, j], py - qy[3, j], pz - qz[3, j]
            d = max(dx * dx + dy * dy + dz * dz, r_min2)
            ab, cd = a * b, c * d
            acc += ((a + b) * cd + (c + d) * ab) / (ab * cd)
        for j in range(mr):
            acc += 1.0 / _r2(px, py, pz, rest[0, j], rest[1, j], rest[2, j], r_min2)
        out[p] = acc
    return out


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
