"""f2 within the risk radius on fine grids: fewer divisions, no nodes outside the disc, single precision.

On a grid whose cells are small against ``risk_radius_m`` (a 7 m lidar grid and a 500 m radius:
136 x 109 nodes in each curve point's square window) f2's cost is per node, and a fifth of the
square's nodes lie outside the disc.  :func:`inverse_square_sums_within_wide` takes four rows at a
time: the columns that the disc reaches in any of them, and one division for the four
reciprocals, 1/a + 1/b + 1/c + 1/d = ((a + b) cd + (c + d) ab) / (ab cd), each masked by its node's
disc test.  It sums in single precision (float32: eight nodes a vector instead of four, 1.35x on
the 10x-finer Jacksboro): the squared offsets are made in double precision and rounded once, the
heights are held as float32 offsets from the middle of their range (:func:`wide_heights`), and
each run of columns is added to a double.  Measured against the double-precision sum: a
curve's f2 within 6e-7 relative, a curve point's sum within 7e-5 (a node within about 1e-5 m of
the disc's rim may count or not) and, for a point h metres above a node, within about 6e-5 / h
(the heights' rounding over a 600 m relief; tested at 5-10 m).  Where the squared distances could
overflow float32 (:func:`fits_single`) the double-precision per-node kernel is used.
:func:`planner.evaluate.kernels.inverse_square_sums_within` uses it where the window is at least
:data:`WIDE_WINDOW_NODES` nodes wide and tall; coarser grids (every built-in scenario's: about 13
x 11 nodes) keep the double-precision per-node kernel and its bits.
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
def _disc_sum(px, py, pz, xg, yg, z32, z_ref, i0, i1, j0, j1, r2, r_min2, ax):
    """Sum of 1 / max(r^2, r_min2) over the nodes of rows ``[j0, j1)``, columns ``[i0, i1)`` within
    the disc ``dx^2 + dy^2 <= r2`` around (px, py), in single precision (module docstring):
    ``z32`` = heights - ``z_ref`` (:func:`wide_heights`), ``ax`` scratch of ``xg``'s size.  The
    offsets are made in double precision and rounded once; each run of columns is summed in single
    precision and added to a double.  (The numpy error model, as inside a ``prange``: a
    zero-division check per node would keep the loop from vectorising; every divisor is at least
    r_min2^4 > 0.)"""
    f32 = np.float32
    e0, rm = f32(pz - z_ref), f32(r_min2)
    r2s = f32(r2)
    # unsigned column indices here and below: numba wraps a negative signed index around, a
    # select per load that kept these loops from loading the rows' heights as contiguous vectors
    for i in range(np.uint64(i0), np.uint64(i1)):
        ax[i] = f32((px - xg[i]) ** 2)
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
        c0 = np.uint64(i0 + np.searchsorted(xg[i0:i1], px - half))
        c1 = np.uint64(i0 + np.searchsorted(xg[i0:i1], px + half, side="right"))
        run = f32(0.0)
        if rows == 4:
            b0, b1, b2, b3 = f32(a0), f32(a1), f32(a2), f32(a3)
            for i in range(c0, c1):
                x = ax[i]
                h0, h1, h2, h3 = x + b0, x + b1, x + b2, x + b3
                e = e0 - z32[k, i]
                a = max(h0 + e * e, rm)
                e = e0 - z32[k + 1, i]
                b = max(h1 + e * e, rm)
                e = e0 - z32[k + 2, i]
                c = max(h2 + e * e, rm)
                e = e0 - z32[k + 3, i]
                d = max(h3 + e * e, rm)
                ma = f32(1.0) if h0 <= r2s else f32(0.0)
                mb = f32(1.0) if h1 <= r2s else f32(0.0)
                mc = f32(1.0) if h2 <= r2s else f32(0.0)
                md = f32(1.0) if h3 <= r2s else f32(0.0)
                ab, cd = a * b, c * d
                run += ((ma * b + mb * a) * cd + (mc * d + md * c) * ab) / (ab * cd)
        else:
            for j in range(k, k + rows):
                ay = f32((py - yg[j]) ** 2)
                for i in range(c0, c1):
                    h = ax[i] + ay
                    e = e0 - z32[j, i]
                    v = f32(1.0) / max(h + e * e, rm)
                    run += v if h <= r2s else f32(0.0)
        acc += run
        k += rows
    return acc


@nb.njit(parallel=True, cache=True)
def inverse_square_sums_within_wide(points, xg, yg, z32, z_ref, r_min2, radius_m):
    """:func:`planner.evaluate.kernels.inverse_square_sums_within` (points ``(n, m, 3)`` -> ``(n, m)``)
    by :func:`_disc_sum` over the heights of :func:`wide_heights` (module docstring)."""
    n, m = points.shape[0], points.shape[1]
    r2 = radius_m * radius_m
    out = np.empty((n, m))
    for p in nb.prange(n):
        ax = np.empty(xg.shape[0], np.float32)
        i0 = i1 = j0 = j1 = 0   # the first point's window is stepped to from the grid's start
        for s in range(m):
            px, py, pz = points[p, s, 0], points[p, s, 1], points[p, s, 2]
            i0, i1 = step_window(xg, i0, i1, px, radius_m)
            j0, j1 = step_window(yg, j0, j1, py, radius_m)
            out[p, s] = _disc_sum(px, py, pz, xg, yg, z32, z_ref, i0, i1, j0, j1, r2, r_min2, ax)
    return out


def wide_heights(z: np.ndarray) -> tuple[np.ndarray, float, float]:
    """The single-precision heights of :func:`inverse_square_sums_within_wide`: ``(z - z_ref)``
    as float32, ``z_ref`` (the middle of the heights' range, so that a height is rounded to about
    1e-5 m over a 300 m relief instead of 6e-5 m at 900 m above sea level) and the relief (m).
    4 bytes a node, made once per evaluator."""
    z = np.asarray(z, float)
    lo, hi = float(z.min()), float(z.max())
    z_ref = 0.5 * (lo + hi)
    return np.ascontiguousarray(z - z_ref, dtype=np.float32), z_ref, hi - lo


def fits_single(points: np.ndarray, z_ref: float, relief_m: float, radius_m: float) -> bool:
    """Whether every squared distance of the single-precision sums stays below 1e9 m^2, so the
    product of four (one division for four nodes) cannot overflow float32 (3.4e38): the disc's
    radius and the points' height above or below the terrain, at most 31 km together."""
    if points.size == 0:
        return True
    zp = points[..., 2]
    dz = max(abs(float(np.max(zp)) - z_ref), abs(float(np.min(zp)) - z_ref)) + 0.5 * relief_m
    return radius_m * radius_m + dz * dz <= 1e9


def is_wide(xg: np.ndarray, yg: np.ndarray, radius_m: float) -> bool:
    """Whether the square window of ``radius_m`` holds at least :data:`WIDE_WINDOW_NODES` nodes
    across and along on the grid ``xg x yg`` (its coarsest spacing counts)."""
    cell = max(float(np.max(np.diff(xg))), float(np.max(np.diff(yg))))
    return 2.0 * radius_m / cell >= WIDE_WINDOW_NODES
