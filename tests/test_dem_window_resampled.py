"""Resampled DEMs (lon/lat, a CRS in feet, a rotated grid) read in part: the nodes a scenario can
reach are the whole read's, bit for bit, from a window of pixels that covers their bilinear
kernels; a lon/lat DEM plans the same candidates (byte-identical CSVs) read both ways; the memory
budget is held by the window.  Test DEMs are cut from matplotlib's Jacksboro DEM (3", lon/lat)."""

import filecmp
import math
from pathlib import Path

import numpy as np
import pytest
import rasterio
from affine import Affine
from matplotlib import cbook

from plan_then_fly.cli import main
from planner.scenario import load as load_module
from planner.scenario.load import load_scenario
from planner.scenario.tables import ScenarioError
from planner.terrain import geotiff, resample
from planner.terrain.geotiff import load_geotiff

ROWS, COLS = slice(80, 280), slice(60, 310)  # 200 x 250 pixels (~18.5 x 18.6 km)


def _jacksboro_pixels():
    with np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False)) as d:
        return (d["elevation"][ROWS, COLS].astype(np.float64), float(d["dx"]), float(d["dy"]),
                float(d["xmin"]) + COLS.start * float(d["dx"]), float(d["ymin"]) - ROWS.start * float(d["dy"]))


def write(path: Path, kind: str, cols=slice(None)) -> Path:
    """The pixels (columns ``cols``) as a GeoTIFF: ``"lonlat"`` (EPSG:4326), ``"feet"`` (the same
    heights on a Tennessee State Plane grid in US feet) or ``"rotated"`` (that grid turned by 20
    degrees)."""
    z, dlon, dlat, west, north = _jacksboro_pixels()
    west += (cols.start or 0) * dlon
    z = z[:, cols]
    crs, t = "EPSG:4326", Affine(dlon, 0, west, 0, -dlat, north)
    if kind != "lonlat":  # ~90 m pixels, 300 ft
        crs, px = "EPSG:2274", 300.0
        t = Affine(px, 0, 2_400_000.0, 0, -px, 600_000.0)
        if kind == "rotated":
            t = t * Affine.rotation(20.0)
    with rasterio.open(path, "w", driver="GTiff", width=z.shape[1], height=z.shape[0], count=1,
                       dtype="float64", crs=crs, transform=t) as dst:
        dst.write(z, 1)
    return path


def _slice_of(whole, part):
    """The node indices where ``part``'s grid starts inside ``whole``'s (asserting it is there)."""
    i0 = int(np.searchsorted(whole.x_m, part.x_m[0]))
    j0 = int(np.searchsorted(whole.y_m, part.y_m[0]))
    ny, nx = part.shape
    assert np.array_equal(whole.x_m[i0:i0 + nx], part.x_m)
    assert np.array_equal(whole.y_m[j0:j0 + ny], part.y_m)
    return j0, i0


@pytest.mark.parametrize("kind", ["lonlat", "feet", "rotated"])
def test_a_window_of_a_resampled_dem_is_the_whole_read_bit_for_bit(tmp_path, kind, monkeypatch):
    path = write(tmp_path / f"{kind}.tif", kind)
    whole = load_geotiff(path)
    box = (-3000.0, 2500.0, -1500.0, 4000.0)
    reads = []
    real_read = rasterio.io.DatasetReader.read

    def spy(self, *args, **kwargs):
        reads.append(kwargs.get("window"))
        return real_read(self, *args, **kwargs)

    monkeypatch.setattr(rasterio.io.DatasetReader, "read", spy)
    part = load_geotiff(path, reach=lambda crs: box)
    assert part.n_nodes < 0.35 * whole.n_nodes
    j0, i0 = _slice_of(whole, part)
    ny, nx = part.shape
    assert np.array_equal(whole.z_m[j0:j0 + ny, i0:i0 + nx], part.z_m)
    # every node of the box and one more each side
    s = part.x_m[1] - part.x_m[0]
    assert part.x_m[0] <= box[0] - s < part.x_m[1] and part.x_m[-2] < box[1] + s <= part.x_m[-1]
    assert part.y_m[0] <= box[2] - s < part.y_m[1] and part.y_m[-2] < box[3] + s <= part.y_m[-1]
    assert part.crs == whole.crs  # the same frame, and the description of the whole grid
    assert (part.z_min_m, part.z_max_m) == (whole.z_min_m, whole.z_max_m)
    # the heights came from a window of the pixels, not the whole file (then strips for the range)
    first = reads[0]
    assert first is not None and first.width * first.height < 0.5 * 200 * 250
    if kind == "lonlat":  # two 1-degree-style tiles, the window straddling their seam
        tiles = [write(tmp_path / "w.tif", kind, slice(0, 120)), write(tmp_path / "e.tif", kind, slice(120, None))]
        mosaic = load_geotiff(tiles, reach=lambda crs: box)
        assert np.array_equal(mosaic.z_m, part.z_m) and np.array_equal(mosaic.x_m, part.x_m)
        assert mosaic.crs.definition == part.crs.definition


def test_the_window_covers_every_bilinear_kernel(tmp_path):
    # each node of the block needs the pixels around its position: inside the window
    path = write(tmp_path / "lonlat.tif", "lonlat")
    with rasterio.open(path) as src:
        t, shape = src.transform, (src.height, src.width)
        crs = geotiff.pyproj.CRS.from_user_input(src.crs.to_wkt())
    grid = resample.plan_grid(t, shape, crs, path)
    block = resample.node_block(grid, (-3000.0, 2500.0, -1500.0, 4000.0))
    c0, r0, cols, rows = resample.source_window(grid, block, t, shape, crs)
    col, row = resample._pixels(grid, grid.xs(*block[:2]), grid.ys(*block[2:]), t, crs)
    assert c0 <= math.floor(col.min() - 0.5) and math.floor(col.max() - 0.5) + 1 <= c0 + cols - 1
    assert r0 <= math.floor(row.min() - 0.5) and math.floor(row.max() - 0.5) + 1 <= r0 + rows - 1
    assert cols < shape[1] and rows < shape[0]


def test_resampled_heights_are_the_bilinear_of_the_pixels(tmp_path):
    # an independent bilinear (scipy, on the pixel centres in lon/lat) at every node
    from scipy.interpolate import RegularGridInterpolator

    z, dlon, dlat, west, north = _jacksboro_pixels()
    t = load_geotiff(write(tmp_path / "lonlat.tif", "lonlat"))
    lat_c = north - (np.arange(z.shape[0]) + 0.5) * dlat
    lon_c = west + (np.arange(z.shape[1]) + 0.5) * dlon
    f = RegularGridInterpolator((lat_c[::-1], lon_c), z[::-1])
    x, y = np.meshgrid(t.x_m, t.y_m)
    lat, lon = t.crs.to_latlon(x, y)
    assert np.max(np.abs(f(np.column_stack([lat.ravel(), lon.ravel()])).reshape(x.shape) - t.z_m)) < 1e-6


SCENARIO = """
name = "geo"
[terrain]
kind = "geotiff"
file = "{file}"
{budget}
[path]
start_m = [-2300.0, -1000.0, 1050.0]
goal_m = [1700.0, 1500.0, 1050.0]
free_control_points = 4
order = 4
n_line = 40
risk_radius_m = 300.0
flyable_area = [-2800.0, 2200.0, -1500.0, 2000.0]
[constraints]
ceiling_m = 1150.0
clearance_margin_m = 50.0
[aircraft]
name = "aerosonde"
cruise_speed_mps = 25.0
bank_limit_deg = 40.0
[navigation]
# the clearance allowance's slope term is the steepest slope of the grid as read (docs/large-dems.md,
# "Limits"): the ideal estimate has none, so the two reads plan under the same limits
preset = "ideal"
[optimizer]
pop_size = 16
generations = 6
n_clusters = 3
local_search_h = 4
seed = 3
"""


def test_a_lonlat_dem_read_in_part_plans_what_the_whole_read_plans(tmp_path, monkeypatch):
    from plan_then_fly.cli import scenarios
    from plan_then_fly.report import plots

    # the aircraft measured once for both runs (deterministic), no figures (CSVs are compared)
    memo = {}
    for name, key in (("envelope", scenarios.envelope_key), ("power_model", scenarios.power_model_key)):
        real = getattr(scenarios, name)
        monkeypatch.setattr(scenarios, name, lambda s, *rest, real=real, key=key, name=name:
                            memo.setdefault((name, key(s)), real(s, *rest)))
    monkeypatch.setattr(plots, "write_plots", lambda *args, **kwargs: [])
    dem = write(tmp_path / "dem.tif", "lonlat")
    toml = tmp_path / "s" / "geo.toml"
    toml.parent.mkdir()
    # a budget the window fits and the whole DEM does not: the window is what is costed
    toml.write_text(SCENARIO.format(file=dem, budget="max_memory_mb = 2.0"))
    part_terrain = load_scenario(toml).terrain
    assert part_terrain.n_nodes * 64 / 2**20 < 2.0
    whole, part = tmp_path / "whole", tmp_path / "part"
    assert main([str(toml), "--plan-only", "--out", str(part)]) == 0
    monkeypatch.setattr(load_module, "reach_box_m", lambda table, crs: None)
    with pytest.raises(ScenarioError, match=r"above terrain\.max_memory_mb = 2 \(raise it"):
        load_scenario(toml)
    toml.write_text(SCENARIO.format(file=dem, budget=""))
    full_terrain = load_scenario(toml).terrain
    j0, i0 = _slice_of(full_terrain, part_terrain)
    ny, nx = part_terrain.shape
    assert np.array_equal(full_terrain.z_m[j0:j0 + ny, i0:i0 + nx], part_terrain.z_m)
    assert main([str(toml), "--plan-only", "--out", str(whole)]) == 0
    csvs = sorted(p.relative_to(whole) for p in (whole / "geo").rglob("*.csv"))
    assert {"candidates.csv", "front.csv"} <= {p.name for p in csvs}
    for rel in csvs:
        assert filecmp.cmp(whole / rel, part / rel, shallow=False), rel
