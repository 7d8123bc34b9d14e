"""GeoTIFF (or any raster GDAL reads) DEMs in any CRS, through rasterio.

* A north-up DEM in a projected CRS with metre axes (UTM, a national grid) is used on its own
  grid: nodes are the pixel centres, local (0, 0) is the south-west one, and the terrain's
  :class:`planner.terrain.geodesy.MapCRS` is the DEM's CRS offset to that node.
* Any other DEM (geographic lon/lat such as SRTM or Copernicus GLO-30, foot units, rotated grids)
  is resampled (bilinear) onto a square grid on the tangent plane at the centre of the DEM (or of
  the ``bounds`` crop), in the DEM's own datum (:mod:`planner.terrain.resample`).

Either way, with a ``reach`` (the box a scenario can reach, :mod:`planner.terrain.reach`) only the
pixels that box needs are read, and its nodes are the whole read's, bit for bit.

NODATA cells (the file's nodata value or NaN) are refused with their count and location, or
filled by ``rasterio.fill.fillnodata`` (inverse-distance interpolation) when asked.
"""

from __future__ import annotations

import contextlib
import math
from pathlib import Path

import numpy as np
import pyproj
import rasterio
import rasterio.fill
import rasterio.warp
import rasterio.windows
from affine import Affine
from rasterio.crs import CRS as RasterioCRS

from planner.terrain import dem_checks as check
from planner.terrain import resample
from planner.terrain.geodesy import MapCRS
from planner.terrain.grid import Terrain, TerrainError
from planner.terrain.mosaic import Mosaic

STRIP_ROWS = 256  # rows per read when the height range of a whole DEM is found around a window
METRE_NAMES = ("m", "metre", "metres", "meter", "meters")  # band units taken as heights in metres


def load_geotiff(path, bounds=(), bounds_latlon_deg=(), fill_nodata: bool = False,
                 spacing_m: float = 0.0, crs: str = "", name: str | None = None, reach=None,
                 max_memory_mb: float = check.DEFAULT_MAX_MEMORY_MB) -> Terrain:
    """Read band 1 of ``path`` as a :class:`Terrain` in local metres (module docstring).

    ``path``: one raster (GeoTIFF, a GDAL ``.vrt``, ...) or a sequence of tiles on one grid,
    mosaicked (:mod:`planner.terrain.mosaic`).  ``bounds``: ``[left, bottom, right, top]`` crop in
    the DEM's CRS; ``bounds_latlon_deg``: ``[lat_min, lon_min, lat_max, lon_max]`` in the DEM's
    datum (at most one of the two).  ``spacing_m``: node spacing of a resampled grid (0: the DEM's
    finer pixel size at its centre).  ``crs``: the CRS of a file that has none (an error if the
    file has one that differs).  ``reach``: ``reach(map_crs) -> (x_min, x_max, y_min, y_max) | None``
    in the local metres of the unwindowed read (:func:`planner.terrain.reach.reach_box_m`): the DEM
    is read only there (a resampled one: the pixels under that box's nodes), on the same nodes and
    frame as the whole read.  ``max_memory_mb``:
    the budget of :func:`planner.terrain.dem_checks.check_budget`, checked before reading.
    """
    paths = [Path(p) for p in path] if isinstance(path, (list, tuple)) else [Path(path)]
    first = paths[0]
    name = name or first.stem
    try:
        with check.reading(first, "a raster"), contextlib.ExitStack() as stack:
            sources = [_open(stack, p) for p in paths]
            src = sources[0] if len(sources) == 1 else Mosaic(sources, paths)
            src_crs = _source_crs(src, crs, first)
            base = _window(src, src_crs, bounds, bounds_latlon_deg, first)
            if np.dtype(src.dtypes[0]).kind not in "iuf":
                raise TerrainError(f"{first}: heights must be real numbers, got dtype {src.dtypes[0]}")
            unit = (src.units or (None,))[0]
            if unit and unit.strip().lower() not in METRE_NAMES:
                raise TerrainError(f"{first}: heights are in {unit!r}; convert the DEM to metres")
            projected = pyproj.CRS.from_user_input(src_crs.to_wkt())
            base_transform = src.window_transform(base)
            if _is_native(projected, base_transform):
                return _read_native(src, base, base_transform, projected, first, name, reach,
                                    max_memory_mb, fill_nodata)
            return _read_resampled(src, base, base_transform, projected, first, name, reach,
                                   max_memory_mb, fill_nodata, spacing_m)
    except rasterio.errors.RasterioError as exc:
        raise TerrainError(f"{first}: cannot read as a raster ({check.short(exc)})") from None


def _read_native(src, base, base_transform, projected, path: Path, name: str, reach, max_memory_mb,
                 fill_nodata) -> Terrain:
    """A native grid (:func:`_is_native`): the window of ``base`` that ``reach`` asks for, or all."""
    window = base
    if reach is not None:
        window = _reach_window(base, base_transform, reach(_native_crs(base_transform, base, projected, path)))
    check.check_nodes((round(window.height), round(window.width)), path, cap=False)
    check.check_budget((round(window.height), round(window.width)), max_memory_mb, path)
    z = src.read(1, window=window, masked=True).astype(np.float64)
    z_range = None if window == base else _height_range(src, base)
    z = _checked_heights(z, src.window_transform(window), path, fill_nodata)
    return _native(z, window, base, base_transform, projected, path, name, z_range)


def _read_resampled(src, base, base_transform, projected, path: Path, name: str, reach, max_memory_mb,
                    fill_nodata, spacing_m) -> Terrain:
    """Any other grid, resampled (:mod:`planner.terrain.resample`): the nodes ``reach`` asks for,
    or all, from the pixels their kernels touch.  The budget holds both the nodes and the pixels."""
    shape = (round(base.height), round(base.width))
    grid = resample.plan_grid(base_transform, shape, projected, path, spacing_m)
    block = resample.node_block(grid, None if reach is None else reach(grid.map_crs))
    check.check_budget((block[3] - block[2], block[1] - block[0]), max_memory_mb, path)
    c0, r0, cols, rows = resample.source_window(grid, block, base_transform, shape, projected)
    check.check_nodes((rows, cols), path, cap=False)
    check.check_budget((rows, cols), max_memory_mb, path)
    window = rasterio.windows.Window(base.col_off + c0, base.row_off + r0, cols, rows)
    z = src.read(1, window=window, masked=True).astype(np.float64)
    # the whole DEM's height range, whatever part is resampled (bilinear stays inside it)
    z_range = _masked_range(z) if window == base else _height_range(src, base)
    z = _checked_heights(z, src.window_transform(window), path, fill_nodata)
    return resample.resampled_terrain(z, (c0, r0), grid, block, base_transform, shape, projected, path,
                                      name, z_range)


def _open(stack: contextlib.ExitStack, path: Path):
    """``rasterio.open(path)`` kept open by ``stack``; a failure names this file."""
    with check.reading(path, "a raster"):
        return stack.enter_context(rasterio.open(path))


def _is_native(projected: pyproj.CRS, t: Affine) -> bool:
    """A north-up grid in a projected CRS with metre axes: its pixel centres are the nodes."""
    metric = projected.is_projected and {a.unit_name for a in projected.axis_info[:2]} == {"metre"}
    return metric and t.b == 0 and t.d == 0 and t.e < 0 < t.a


def _native_crs(base_transform: Affine, base, crs: pyproj.CRS, path: Path) -> MapCRS:
    """The local frame of a native grid: its CRS offset to the south-west node of ``base``."""
    x_sw, y_sw = _xy(base_transform, 0.5, round(base.height) - 0.5)
    return MapCRS(crs.to_wkt(), float(x_sw), float(y_sw), f"{path.name}: native grid")


def _reach_window(base, t: Affine, box):
    """The window of ``base`` holding every node of ``box`` (local metres, see :func:`_native_crs`)
    and one node more on each side; ``base`` itself when there is no box or it misses the grid."""
    if box is None:
        return base
    w, h = round(base.width), round(base.height)
    x0, x1, y0, y1 = box
    c0, c1 = max(0, math.floor(x0 / t.a)), min(w - 1, math.ceil(x1 / t.a))
    r0, r1 = max(0, math.floor(h - 1 - y1 / -t.e)), min(h - 1, math.ceil(h - 1 - y0 / -t.e))
    if c1 - c0 < 1 or r1 - r0 < 1:
        return base  # outside the grid: the scenario's own checks say where
    return rasterio.windows.Window(base.col_off + c0, base.row_off + r0, c1 - c0 + 1, r1 - r0 + 1)


def _xy(t: Affine, col, row):
    """Coordinates of (column, row) pixel positions: written out, since affine 2.x and 3.x
    spell the point product differently (``*`` deprecated in 3, ``@`` missing in 2)."""
    return t.a * col + t.b * row + t.c, t.d * col + t.e * row + t.f


def _source_crs(src, crs: str, path: Path) -> RasterioCRS:
    given = RasterioCRS.from_user_input(crs) if crs else None
    if src.crs is None and given is None:
        raise TerrainError(f"{path}: the file has no CRS; give terrain.crs (e.g. \"EPSG:32616\")")
    if src.crs is not None and given is not None and src.crs != given:
        raise TerrainError(f"{path}: terrain.crs {crs!r} differs from the file's CRS {src.crs}")
    return src.crs or given


def _window(src, src_crs, bounds, bounds_latlon_deg, path: Path):
    full = rasterio.windows.Window(0, 0, src.width, src.height)
    if bounds and bounds_latlon_deg:
        raise TerrainError(f"{path}: give terrain.bounds or terrain.bounds_latlon_deg, not both")
    if bounds_latlon_deg:
        lat0, lon0, lat1, lon1 = bounds_latlon_deg
        geodetic = RasterioCRS.from_wkt(pyproj.CRS(src_crs.to_wkt()).geodetic_crs.to_wkt())
        bounds = rasterio.warp.transform_bounds(geodetic, src_crs, lon0, lat0, lon1, lat1)
    if not bounds:
        return full
    win = rasterio.windows.from_bounds(*bounds, transform=src.transform)
    win = win.round_offsets().round_lengths()
    try:
        win = win.intersection(full)
    except rasterio.errors.WindowError:
        win = None
    if win is None or win.width < 2 or win.height < 2:
        raise TerrainError(f"{path}: bounds {tuple(bounds)} select fewer than 2 x 2 cells of the DEM")
    return win


def _checked_heights(z: np.ma.MaskedArray, transform, path: Path, fill: bool) -> np.ndarray:
    """Heights with every NODATA cell refused (count, first cell, bounding rows/cols) or filled."""
    bad = np.ma.getmaskarray(z) | ~np.isfinite(z.filled(np.nan))
    if not bad.any():
        return z.filled(np.nan)
    if bad.all():
        raise TerrainError(f"{path}: every cell in the selected area is NODATA")
    if fill:
        valid = (~bad).astype(np.uint8)
        out = rasterio.fill.fillnodata(z.filled(0.0), mask=valid, max_search_distance=float(max(z.shape)))
        return np.asarray(out, dtype=np.float64)
    rows, cols = np.nonzero(bad)
    x, y = _xy(transform, cols[0] + 0.5, rows[0] + 0.5)
    raise TerrainError(
        f"{path}: {rows.size} NODATA cells of {z.shape[0]} x {z.shape[1]} (rows {rows.min()}-"
        f"{rows.max()}, cols {cols.min()}-{cols.max()}; first at row {rows[0]}, col {cols[0]} = "
        f"({x:.6f}, {y:.6f}) in the DEM's CRS); set terrain.fill_nodata = true or crop with "
        "terrain.bounds")


def _native(z, window, base, base_transform: Affine, crs: pyproj.CRS, path: Path, name: str,
            z_range=None) -> Terrain:
    """Nodes of ``window`` in the frame of ``base`` (its south-west node at local (0, 0)): a
    window's nodes are the whole read's, bit for bit (integer offsets times the pixel size)."""
    ny, nx = z.shape
    col = round(window.col_off - base.col_off)
    row = round((base.row_off + base.height) - (window.row_off + window.height))  # rows above base's south
    t = base_transform
    return Terrain((col + np.arange(nx)) * t.a, (row + np.arange(ny)) * -t.e, z[::-1], name,
                   _native_crs(base_transform, base, crs, path), z_range)


def _height_range(src, base) -> tuple[float, float] | None:
    """Lowest and highest valid height over ``base``, read in strips of :data:`STRIP_ROWS` rows
    (memory of one strip); None when no cell is valid (the window's own check reports it)."""
    lo, hi = np.inf, -np.inf
    rows, r0 = round(base.height), round(base.row_off)
    for r in range(0, rows, STRIP_ROWS):
        strip = rasterio.windows.Window(base.col_off, r0 + r, base.width, min(STRIP_ROWS, rows - r))
        part = _masked_range(src.read(1, window=strip, masked=True).astype(np.float64))
        if part is not None:
            lo, hi = min(lo, part[0]), max(hi, part[1])
    return (lo, hi) if lo <= hi else None


def _masked_range(z: np.ma.MaskedArray) -> tuple[float, float] | None:
    """(lowest, highest) of the valid (unmasked, finite) cells of ``z``; None when there are none."""
    z = np.ma.masked_invalid(z)
    return (float(z.min()), float(z.max())) if z.count() else None
