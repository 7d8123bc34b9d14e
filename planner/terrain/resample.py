"""DEMs not on a north-up metre grid, resampled (bilinear) onto the tangent plane at their centre.

Geographic lon/lat DEMs (SRTM, Copernicus GLO-30), projected CRSs in feet and rotated grids get a
square grid on the tangent plane at the centre of the DEM (or of its ``bounds`` crop), in the
DEM's own datum, local (0, 0) at that centre: the largest rectangle inside the DEM's footprint,
with the DEM's finer pixel size at its centre (or ``terrain.spacing_m``).

The grid follows from the DEM's transform and size alone (:func:`plan_grid`), so the nodes a
scenario can reach (:func:`node_block`) are made from a window of the file holding only the
pixels their bilinear kernels touch (:func:`source_window`), and their heights are the whole
grid's, bit for bit: PROJ places each node in the file's pixels from its own coordinates alone
(no approximated transformation, no interpolation between nodes), and its height is interpolated
between the four pixel centres around it (:func:`resampled_terrain`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyproj
from affine import Affine

from planner.terrain.geodesy import MapCRS, tangent_plane_crs
from planner.terrain.grid import Terrain, TerrainError

EDGE_SAMPLES = 64  # points per footprint edge when finding the rectangle inside it
STRIP_NODES = 1 << 20  # nodes resampled per step (bounds the transformation's temporary arrays)
KERNEL_MARGIN_PX = 1  # pixels read beyond the bilinear kernels' own (rounding at the window's edge)


def _xy(t: Affine, col, row):
    """Coordinates of (column, row) positions, written out (affine 2.x and 3.x differ in syntax)."""
    return t.a * col + t.b * row + t.c, t.d * col + t.e * row + t.f


@dataclass(frozen=True)
class TangentGrid:
    """The whole resampled grid: nodes ``x0_m + i * spacing_m`` (i < nx), likewise y, in
    ``map_crs`` (the tangent plane, offset 0); ``error_m``: its distance error (see
    :func:`plan_grid`)."""

    map_crs: MapCRS
    x0_m: float
    y0_m: float
    spacing_m: float
    nx: int
    ny: int
    error_m: float

    def xs(self, i0: int, i1: int) -> np.ndarray:
        return self.x0_m + np.arange(i0, i1) * self.spacing_m

    def ys(self, j0: int, j1: int) -> np.ndarray:
        return self.y0_m + np.arange(j0, j1) * self.spacing_m


def plan_grid(transform: Affine, shape: tuple[int, int], src_crs: pyproj.CRS, path: Path,
              spacing_m: float = 0.0) -> TangentGrid:
    """The grid for a DEM of ``shape`` (rows, columns) with pixel ``transform`` in ``src_crs``
    (module docstring); its distance error is the largest |planar - geodesic| distance from the
    centre to a corner."""
    ny, nx = shape
    geodetic = src_crs.geodetic_crs
    to_geo = pyproj.Transformer.from_crs(src_crs, geodetic, always_xy=True)
    t = np.linspace(0.0, 1.0, EDGE_SAMPLES)
    c_w, c_e = np.full_like(t, 0.5), np.full_like(t, nx - 0.5)
    r_s, r_n = np.full_like(t, ny - 0.5), np.full_like(t, 0.5)
    cols, rows = t * (nx - 1) + 0.5, t * (ny - 1) + 0.5
    edges = [_xy(transform, c, r) for c, r in ((c_w, rows), (c_e, rows), (cols, r_s), (cols, r_n))]
    lon_c, lat_c = to_geo.transform(*_xy(transform, nx / 2.0, ny / 2.0))
    map_crs = tangent_plane_crs(float(lat_c), float(lon_c), geodetic=geodetic.to_wkt())
    to_map = pyproj.Transformer.from_crs(src_crs, pyproj.CRS(map_crs.definition), always_xy=True)
    (xw, _), (xe, _), (_, ys), (_, yn) = (to_map.transform(ex, ey) for ex, ey in edges)
    x0, x1, y0, y1 = np.max(xw), np.min(xe), np.max(ys), np.min(yn)
    if spacing_m <= 0:  # the finer of the DEM's pixel sizes at its centre
        pc = [to_map.transform(*_xy(transform, nx / 2.0 + dc, ny / 2.0 + dr)) for dc, dr in
              ((0, 0), (1, 0), (0, 1))]
        spacing_m = min(np.hypot(pc[1][0] - pc[0][0], pc[1][1] - pc[0][1]),
                        np.hypot(pc[2][0] - pc[0][0], pc[2][1] - pc[0][1]))
    mx, my = int((x1 - x0) // spacing_m) + 1, int((y1 - y0) // spacing_m) + 1
    if mx < 2 or my < 2:
        raise TerrainError(f"{path}: terrain.spacing_m {spacing_m:g} m leaves fewer than 2 x 2 nodes")
    grid = TangentGrid(map_crs, float(x0), float(y0), float(spacing_m), mx, my, 0.0)
    err = _distance_error_m(map_crs, grid.xs(0, mx)[[0, -1]], grid.ys(0, my)[[0, -1]])
    return TangentGrid(map_crs, grid.x0_m, grid.y0_m, grid.spacing_m, mx, my, err)


def _distance_error_m(map_crs: MapCRS, xs: np.ndarray, ys: np.ndarray) -> float:
    """Largest |planar - geodesic| distance from the centre to the four corners of the grid."""
    geod = pyproj.CRS(map_crs.definition).geodetic_crs.get_geod()
    lat0, lon0 = map_crs.to_latlon(0.0, 0.0)
    cx, cy = np.array([xs[0], xs[-1], xs[0], xs[-1]]), np.array([ys[0], ys[0], ys[-1], ys[-1]])
    lat, lon = map_crs.to_latlon(cx, cy)
    _, _, s = geod.inv(np.full(4, lon0), np.full(4, lat0), lon, lat)
    return float(np.max(np.abs(np.hypot(cx, cy) - s)))


def node_block(grid: TangentGrid, box) -> tuple[int, int, int, int]:
    """``(i0, i1, j0, j1)``, half-open node ranges holding every node of ``box`` ``(x_min, x_max,
    y_min, y_max)`` (local metres) and one node more on each side; the whole grid when there is
    no box or it misses the grid."""
    if box is None:
        return 0, grid.nx, 0, grid.ny
    s = grid.spacing_m
    i0, i1 = max(0, math.floor((box[0] - grid.x0_m) / s) - 1), min(grid.nx, math.ceil((box[1] - grid.x0_m) / s) + 2)
    j0, j1 = max(0, math.floor((box[2] - grid.y0_m) / s) - 1), min(grid.ny, math.ceil((box[3] - grid.y0_m) / s) + 2)
    if i1 - i0 < 2 or j1 - j0 < 2:
        return 0, grid.nx, 0, grid.ny  # outside the grid: the scenario's own checks say where
    return i0, i1, j0, j1


def _pixels(grid: TangentGrid, xs: np.ndarray, ys: np.ndarray, transform: Affine, src_crs: pyproj.CRS):
    """Positions (column, row; pixel centres at k + 0.5) in the DEM of the nodes ``xs x ys`` (or of
    the points ``xs``, ``ys`` when both are 2-D)."""
    x, y = (xs, ys) if xs.ndim == 2 else np.meshgrid(xs, ys)
    to_src = pyproj.Transformer.from_crs(pyproj.CRS(grid.map_crs.definition), src_crs, always_xy=True)
    sx, sy = to_src.transform(x, y)
    return _xy(~transform, np.asarray(sx), np.asarray(sy))


def source_window(grid: TangentGrid, block, transform: Affine, shape, src_crs: pyproj.CRS):
    """``(col0, row0, cols, rows)``: the pixels of the DEM (``shape`` (rows, columns), ``transform``)
    that the bilinear kernels of the nodes of ``block`` touch, and :data:`KERNEL_MARGIN_PX` more.
    The nodes' footprint in the pixels is bounded by that of the block's edge (a continuous
    one-to-one map takes a rectangle's boundary to its image's), so only the edge is placed."""
    i0, i1, j0, j1 = block
    xs, ys = grid.xs(i0, i1), grid.ys(j0, j1)
    ring_x = np.concatenate([xs, xs, np.full(ys.size, xs[0]), np.full(ys.size, xs[-1])])
    ring_y = np.concatenate([np.full(xs.size, ys[0]), np.full(xs.size, ys[-1]), ys, ys])
    col, row = _pixels(grid, ring_x[None, :], ring_y[None, :], transform, src_crs)
    rows, cols = shape
    c0 = max(0, math.floor(float(np.min(col)) - 0.5) - KERNEL_MARGIN_PX)
    c1 = min(cols - 1, math.floor(float(np.max(col)) - 0.5) + 1 + KERNEL_MARGIN_PX)
    r0 = max(0, math.floor(float(np.min(row)) - 0.5) - KERNEL_MARGIN_PX)
    r1 = min(rows - 1, math.floor(float(np.max(row)) - 0.5) + 1 + KERNEL_MARGIN_PX)
    return c0, r0, c1 - c0 + 1, r1 - r0 + 1


def resampled_terrain(z: np.ndarray, offset, grid: TangentGrid, block, transform: Affine, shape,
                      src_crs: pyproj.CRS, path: Path, name: str, z_range=None) -> Terrain:
    """The nodes of ``block`` of ``grid`` from the pixels ``z`` (rows north to south) of the window
    at ``offset`` ``(col0, row0)`` of the DEM (``shape``, ``transform``): bilinear between the four
    pixel centres around each node, clamped to the DEM's edge pixels.  ``z_range``: the whole
    DEM's lowest and highest height (the terrain's ``source_z_range_m``)."""
    i0, i1, j0, j1 = block
    rows, cols = shape
    xs, ys = grid.xs(i0, i1), grid.ys(j0, j1)
    out = np.empty((ys.size, xs.size))
    step = max(1, STRIP_NODES // xs.size)
    for a in range(0, ys.size, step):
        col, row = _pixels(grid, xs, ys[a:a + step], transform, src_crs)
        u, v = col - 0.5, row - 0.5
        c = np.clip(np.floor(u), 0, cols - 2).astype(np.int64)
        r = np.clip(np.floor(v), 0, rows - 2).astype(np.int64)
        fu, fv = np.clip(u - c, 0.0, 1.0), np.clip(v - r, 0.0, 1.0)
        c, r = c - offset[0], r - offset[1]
        out[a:a + step] = ((1 - fv) * ((1 - fu) * z[r, c] + fu * z[r, c + 1])
                           + fv * ((1 - fu) * z[r + 1, c] + fu * z[r + 1, c + 1]))
    crs = MapCRS(grid.map_crs.definition, 0.0, 0.0,
                 f"{path.name} resampled from {src_crs.to_string()} (bilinear, {grid.spacing_m:.2f} m nodes); "
                 f"distance error <= {grid.error_m:.3f} m over the extent")
    return Terrain(xs, ys, out, name, crs, z_range)
