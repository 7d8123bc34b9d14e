"""f2 within the risk radius on fine grids: the same sum, fewer divisions and no nodes outside the disc.

On a grid whose cells are small against ``risk_radius_m`` (a 7 m lidar grid and a 500 m radius:
136 x 109 nodes in each curve point's square window) f2's cost is one division per node, and a
fifth of the square's nodes lie outside the disc.  :func:`inverse_square_sums_within_wide` takes
four rows at a time: the columns that the disc reaches in any of them, and one division for the
four reciprocals, 1/a + 1/b + 1/c + 1/d = ((a + b) cd + (c + d) ab) / (ab cd), each masked by its
node's disc test.  The value is the same sum to rounding (a few units in the last place per four
nodes; the order of the additions differs), so f2 stays exact.
:func:`planner.evaluate.kernels.inverse_square_sums_within` uses it where the window is at least
:data:`WIDE_WINDOW_NODES` nodes wide and tall; coarser grids (every built-in scenario's: about 13
x 11 nodes) keep the per-node kernel and its bits.
"""

from __future__ import annotations

import os

# see planner.evaluate.kernels: passive OpenMP waiting, set before numba's threads start
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402

#: Windows at least this many nodes across (2 risk radii / the cell) use the wide kernel.
WIDE_WINDOW_NODES = 48


@nb.njit(cache=True)
def step_window(grid, lo, hi, v, r):
    """``[lo, hi)`` = the grid indices with v - r <= grid <= v + r (searchsorted left and right),
    found by stepping from the previous point's window (consecutive curve points are close); the
    per-node kernel of :mod:`planner.evaluate.kernels` steps its window so too."""
    n = grid.shape[0]
    while lo > 0 and grid[lo - 1] >= v - r:
        lo -= 1
    while lo < n and grid[lo] < v - r:
        lo += 1
    while hi < n and grid[hi] <= v + r:
        hi += 1
    while hi > 0 and grid[hi - 1] > v + r:
        hi -= 1
    return lo, hi


@nb.njit(cache=True, fastmath=True, error_model="numpy")
def _disc_sum(px, py, pz, xg, yg, z, i0, i1, j0, j1, r2, r_min2):
    """Sum of 1 / max(r^2, r_min2) over the nodes of rows ``[j0, j1)``, columns ``[i0, i1)`` within
    the disc ``dx^2 + dy^2 <= r2`` around (px, py).  (The numpy error model, as inside a
    ``prange``: a zero-division check per node would keep the loop from vectorising; every divisor
    is at least r_min2^4 > 0.)"""
    acc = 0.0
    k = j0
    while k < j1:
        rows = min(4, j1 - k)
        a0 = (py - yg[k]) ** 2
        a1 = (py - yg[k + 1]) ** 2 if rows > 1 else np.inf
        a2 = (py - yg[k + 2]) ** 2 if rows > 2 else np.inf
        a3 = (py - yg[k + 3]) ** 2 if rows > 3 else np.inf
        near = min(min(a0, a1), min(a2, a3))
        if near > r2:
            k += rows
            continue
        half = np.sqrt(r2 - near)  # the columns the disc reaches in the nearest of the rows
        # unsigned column indices: numba wraps a negative signed index around, a select per load
        # that kept these loops from loading the rows' heights as contiguous vectors (1.5x)
        c0 = np.uint64(i0 + np.searchsorted(xg[i0:i1], px - half))
        c1 = np.uint64(i0 + np.searchsorted(xg[i0:i1], px + half, side="right"))
        if rows == 4:
            for i in range(c0, c1):
                ax = (px - xg[i]) ** 2
                h0, h1, h2, h3 = ax + a0, ax + a1, ax + a2, ax + a3
                e = pz - z[k, i]
                a = max(h0 + e * e, r_min2)
                e = pz - z[k + 1, i]
                b = max(h1 + e * e, r_min2)
                e = pz - z[k + 2, i]
                c = max(h2 + e * e, r_min2)
                e = pz - z[k + 3, i]
                d = max(h3 + e * e, r_min2)
                ma = 1.0 if h0 <= r2 else 0.0
                mb = 1.0 if h1 <= r2 else 0.0
                mc = 1.0 if h2 <= r2 else 0.0
                md = 1.0 if h3 <= r2 else 0.0
                ab, cd = a * b, c * d
                acc += ((ma * b + mb * a) * cd + (mc * d + md * c) * ab) / (ab * cd)
        else:
            for j in range(k, k + rows):
                ay = (py - yg[j]) ** 2
                for i in range(c0, c1):
                    h = (px - xg[i]) ** 2 + ay
                    e = pz - z[j, i]
                    v = 1.0 / max(h + e * e, r_min2)
                    acc += v if h <= r2 else 0.0
        k += rows
    return acc


@nb.njit(parallel=True, cache=True)
def inverse_square_sums_within_wide(points, xg, yg, z, r_min2, radius_m):
    """:func:`planner.evaluate.kernels.inverse_square_sums_within` (points ``(n, m, 3)`` -> ``(n, m)``)
    by :func:`_disc_sum`: the same sums to rounding (module docstring)."""
    n, m = points.shape[0], points.shape[1]
    r2 = radius_m * radius_m
    out = np.empty((n, m))
    for p in nb.prange(n):
        i0 = i1 = j0 = j1 = 0   # the first point's window is stepped to from the grid's start
        for s in range(m):
            px, py, pz = points[p, s, 0], points[p, s, 1], points[p, s, 2]
            i0, i1 = step_window(xg, i0, i1, px, radius_m)
            j0, j1 = step_window(yg, j0, j1, py, radius_m)
            out[p, s] = _disc_sum(px, py, pz, xg, yg, z, i0, i1, j0, j1, r2, r_min2)
    return out


def is_wide(xg: np.ndarray, yg: np.ndarray, radius_m: float) -> bool:
    """Whether the square window of ``radius_m`` holds at least :data:`WIDE_WINDOW_NODES` nodes
    across and along on the grid ``xg x yg`` (its coarsest spacing counts)."""
    cell = max(float(np.max(np.diff(xg))), float(np.max(np.diff(yg))))
    return 2.0 * radius_m / cell >= WIDE_WINDOW_NODES
