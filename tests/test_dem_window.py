"""Large DEMs read in part: a window of the reachable area plans what the whole read plans, tiles
mosaic to the file they were cut from (also through a GDAL .vrt), and the memory budget refuses
with one line naming the field.  Test DEMs are cut from the shipped Jacksboro DEM."""

import filecmp
from pathlib import Path

import numpy as np
import pytest
import rasterio
from affine import Affine

from plan_then_fly.cli import main
from planner.scenario import load as load_module
from planner.scenario.load import load_scenario
from planner.scenario.tables import ScenarioError
from planner.terrain.dem import jacksboro_terrain
from planner.terrain.geotiff import load_geotiff

CROP = (80, 280, 60, 310)  # 200 x 250 raster nodes (~18 x 18 km)


def write_dem(path: Path, terrain, rows=slice(None), cols=slice(None)) -> Path:
    """``terrain``'s nodes (north-up rows ``rows``, columns ``cols``) as a GeoTIFF in its CRS
    with a regular grid of its mean spacing (the pixel centres are the nodes)."""
    dx = (terrain.x_m[-1] - terrain.x_m[0]) / (terrain.x_m.size - 1)
    dy = (terrain.y_m[-1] - terrain.y_m[0]) / (terrain.y_m.size - 1)
    z = terrain.z_m[::-1][rows, cols]
    r0, c0 = rows.start or 0, cols.start or 0
    crs = terrain.crs
    west = crs.offset_x_m + terrain.x_m[0] + (c0 - 0.5) * dx
    north = crs.offset_y_m + terrain.y_m[0] + (terrain.y_m.size - 1 - r0 + 0.5) * dy
    with rasterio.open(path, "w", driver="GTiff", width=z.shape[1], height=z.shape[0], count=1,
                       dtype="float64", crs=crs.definition, transform=Affine(dx, 0, west, 0, -dy, north)) as dst:
        dst.write(z, 1)
    return path


@pytest.fixture(scope="module")
def terrain():
    return jacksboro_terrain(crop=CROP)


SCENARIO = """
name = "window"
[terrain]
kind = "geotiff"
file = {file}
[path]
start_m = [7000.0, 8000.0, 1050.0]
goal_m = [11000.0, 10500.0, 1050.0]
free_control_points = 4
order = 4
n_line = 40
risk_radius_m = 300.0
flyable_area = [6500.0, 11500.0, 7500.0, 11000.0]
[constraints]
ceiling_m = 1150.0
clearance_margin_m = 50.0
[aircraft]
name = "aerosonde"
cruise_speed_mps = 25.0
bank_limit_deg = 40.0
[optimizer]
pop_size = 16
generations = 6
n_clusters = 3
local_search_h = 4
seed = 3
"""


def scenario_file(folder: Path, file_value: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / "window.toml"
    p.write_text(SCENARIO.format(file=file_value))
    return p


def test_windowed_read_plans_the_same_candidates_as_the_whole_read(tmp_path, terrain, monkeypatch):
    dem = write_dem(tmp_path / "dem.tif", terrain)
    toml = scenario_file(tmp_path / "s", f'"{dem}"')
    whole, part = tmp_path / "whole", tmp_path / "part"
    windowed = load_scenario(toml).terrain
    assert windowed.n_nodes < 0.5 * terrain.n_nodes  # the window is a real part of the DEM
    assert main([str(toml), "--plan-only", "--out", str(part)]) == 0
    monkeypatch.setattr(load_module, "reach_box_m", lambda table, crs: None)
    full = load_scenario(toml).terrain
    assert full.shape == terrain.shape
    # the window's nodes are the whole read's, bit for bit, in the same local frame
    i0 = int(np.searchsorted(full.x_m, windowed.x_m[0]))
    j0 = int(np.searchsorted(full.y_m, windowed.y_m[0]))
    ny, nx = windowed.shape
    assert np.array_equal(full.x_m[i0:i0 + nx], windowed.x_m)
    assert np.array_equal(full.y_m[j0:j0 + ny], windowed.y_m)
    assert np.array_equal(full.z_m[j0:j0 + ny, i0:i0 + nx], windowed.z_m)
    assert full.crs.definition == windowed.crs.definition
    assert (full.crs.offset_x_m, full.crs.offset_y_m) == (windowed.crs.offset_x_m, windowed.crs.offset_y_m)
    assert main([str(toml), "--plan-only", "--out", str(whole)]) == 0
    # every CSV of the scenario (summary.csv beside it holds the wall times)
    csvs = sorted(p.relative_to(whole) for p in (whole / "window").rglob("*.csv"))
    assert {"candidates.csv", "front.csv"} <= {p.name for p in csvs}
    for rel in csvs:
        assert filecmp.cmp(whole / rel, part / rel, shallow=False), rel


def test_two_tiles_mosaic_to_the_file_they_were_cut_from(tmp_path, terrain):
    merged = write_dem(tmp_path / "merged.tif", terrain)
    rows, cols = terrain.shape
    west = write_dem(tmp_path / "west.tif", terrain, cols=slice(0, 130))
    east = write_dem(tmp_path / "east.tif", terrain, cols=slice(130, cols))
    one = load_geotiff(merged)
    two = load_geotiff([west, east])
    for a, b in ((one.x_m, two.x_m), (one.y_m, two.y_m), (one.z_m, two.z_m)):
        assert np.array_equal(a, b)
    assert (one.crs.offset_x_m, one.crs.offset_y_m) == (two.crs.offset_x_m, two.crs.offset_y_m)
    # a window of the mosaic that straddles the seam equals the same window of the file
    box = lambda crs: (8000.0, 11000.0, 5000.0, 9000.0)  # noqa: E731
    a, b = load_geotiff(merged, reach=box), load_geotiff([west, east], reach=box)
    assert a.shape == b.shape and a.shape[1] < cols
    assert np.array_equal(a.z_m, b.z_m) and np.array_equal(a.x_m, b.x_m) and np.array_equal(a.y_m, b.y_m)
    # the same tiles through a GDAL VRT
    vrt = tmp_path / "tiles.vrt"
    vrt.write_text(_vrt(merged, ((west, 0), (east, 130)), rows))
    c = load_geotiff(vrt)
    assert np.array_equal(c.z_m, one.z_m) and np.array_equal(c.x_m, one.x_m)


def _vrt(like: Path, tiles, rows: int) -> str:
    """A GDAL VRT of ``tiles`` ((path, first column), ...) on the grid of ``like``."""
    with rasterio.open(like) as src:
        t, w, crs = src.transform, src.width, src.crs.to_wkt()
    sources = "".join(
        f"<SimpleSource><SourceFilename relativeToVRT=\"0\">{p}</SourceFilename><SourceBand>1</SourceBand>"
        f"<SrcRect xOff=\"0\" yOff=\"0\" xSize=\"{_width(p)}\" ySize=\"{rows}\"/>"
        f"<DstRect xOff=\"{c0}\" yOff=\"0\" xSize=\"{_width(p)}\" ySize=\"{rows}\"/></SimpleSource>"
        for p, c0 in tiles)
    crs_xml = crs.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
    return (f"<VRTDataset rasterXSize=\"{w}\" rasterYSize=\"{rows}\"><SRS>{crs_xml}</SRS>"
            f"<GeoTransform>{t.c!r}, {t.a!r}, 0.0, {t.f!r}, 0.0, {t.e!r}</GeoTransform>"
            f"<VRTRasterBand dataType=\"Float64\" band=\"1\">{sources}</VRTRasterBand></VRTDataset>")


def _width(path: Path) -> int:
    with rasterio.open(path) as src:
        return src.width


def test_memory_budget_refuses_with_one_line_naming_the_field(tmp_path, terrain):
    dem = write_dem(tmp_path / "dem.tif", terrain)
    toml = scenario_file(tmp_path / "s", f'"{dem}"')
    text = toml.read_text().replace('kind = "geotiff"', 'kind = "geotiff"\nmax_memory_mb = 1.0')
    toml.write_text(text.replace("flyable_area = [6500.0, 11500.0, 7500.0, 11000.0]\n", ""))
    with pytest.raises(ScenarioError) as err:
        load_scenario(toml)
    message = str(err.value)
    assert "\n" not in message
    # the whole DEM is read (no flyable area): 200 x 250 nodes at 64 B/node = 3.05 MB
    assert "200 x 250 = 50000 nodes need ~3 MB (64 B/node), above terrain.max_memory_mb = 1" in message
    assert "raise it, or read less: path.flyable_area, terrain.bounds, terrain.decimate" in message


def test_long_route_gets_a_curve_point_per_risk_radius(tmp_path):
    from planner.path.bspline import DENSE_MIN_SPACING_M, dense_sample_count, line_sample_count
    from planner.plan import TRACK_SPACING_M
    from planner.terrain.grid import flat_terrain

    # up to 99 risk radii: the paper's 100 points; a 100 km route at r = 200 m: 500 + 1
    assert line_sample_count(19_800.0, 200.0) == 100
    assert line_sample_count(100_000.0, 200.0) == 501
    assert line_sample_count(2e6, 200.0) == 5000
    # dense samples: 3 per cell on twice the straight distance (+ a cell) on cells of 30 m and
    # more; 7.5 m cells, 100 km: no closer than 10 m, (200 km + 7.5 m) / 10 m
    grid = flat_terrain(0.0, 60_000.0, 16_001)  # 7.5 m spacing
    assert dense_sample_count(grid, (-50_000.0, 0.0, 0.0), (50_000.0, 0.0, 0.0)) == 20_001
    # through a via point the lines are longer than twice the straight distance (2 km):
    # 10 km + hypot(10 km, 1 km) = 20,049.9 m, + 7.5 m, / 10 m = 2005.7
    assert dense_sample_count(grid, (0.0, 0.0, 0.0), (0.0, 1000.0, 0.0), ((10_000.0, 0.0, 0.0),)) == 2006
    coarse = flat_terrain(0.0, 60_000.0, 2401)  # 50 m spacing: 3 per cell, (200 km + 50 m) x 3 / 50 m
    assert dense_sample_count(coarse, (-50_000.0, 0.0, 0.0), (50_000.0, 0.0, 0.0)) == 12_003
    # the floor is the flown track's spacing
    assert DENSE_MIN_SPACING_M == TRACK_SPACING_M == 10.0
    text = (Path(__file__).parent / "scenarios" / "tiny.toml").read_text()
    long = text.replace("extent_x_m = 2000.0", "extent_x_m = 102000.0").replace(
        "goal_m = [1800.0, 1000.0, 300.0]", "goal_m = [101800.0, 1000.0, 300.0]")
    (tmp_path / "given.toml").write_text(long)
    (tmp_path / "left_out.toml").write_text(long.replace("n_line = 60\n", ""))
    assert load_scenario(tmp_path / "given.toml").path.n_line == 60  # the file's value is kept
    assert load_scenario(tmp_path / "left_out.toml").path.n_line == 679  # ceil(101600 / 150) + 1
