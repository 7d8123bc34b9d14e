"""GeoTIFF DEMs (planner.terrain.geotiff) checked against independent pyproj transformations.

Small GeoTIFFs are written into tmp_path: planes whose height at any point is known exactly, and
a crop of the Jacksboro DEM that ships with matplotlib (a lon/lat grid) plus a UTM copy of it.
"""

from __future__ import annotations

import numpy as np
import pyproj
import pytest
import rasterio
import rasterio.warp
from affine import Affine
from matplotlib import cbook

from planner.terrain.geotiff import load_geotiff
from planner.hybrid import HybridSettings
from planner.plan import plan
from planner.scenario.load import ScenarioError, scenario_from_dict
from planner.terrain.grid import TerrainError

UTM16N = "EPSG:32616"
GEOD = pyproj.Geod(ellps="WGS84")


def _write(path, z, transform, crs, nodata=None):
    with rasterio.open(path, "w", driver="GTiff", width=z.shape[1], height=z.shape[0], count=1,
                       dtype="float32", crs=crs, transform=transform, nodata=nodata) as dst:
        dst.write(z.astype("float32"), 1)
    return path


def _utm_plane(tmp_path, nodata_cells=()):
    """40 x 30 nodes, 30 m, z = 300 + 0.01 (E - E0) + 0.02 (N - N0); E0, N0 = the NW corner."""
    e0, n0 = 740_000.0, 4_060_000.0
    cols, rows = np.meshgrid(np.arange(40), np.arange(30))
    z = 300.0 + 0.01 * (cols + 0.5) * 30.0 - 0.02 * (rows + 0.5) * 30.0
    for r, c in nodata_cells:
        z[r, c] = -9999.0
    return _write(tmp_path / "utm.tif", z, Affine(30.0, 0, e0, 0, -30.0, n0), UTM16N, -9999.0)


def _jacksboro_geographic(tmp_path):
    with np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False)) as d:
        elev, dlon, dlat = d["elevation"][100:160, 150:230], float(d["dx"]), float(d["dy"])
        west, north = float(d["xmin"]) + 150 * dlon, float(d["ymin"]) - 100 * dlat
    return _write(tmp_path / "jacksboro_geo.tif", elev, Affine(dlon, 0, west, 0, -dlat, north), "EPSG:4326")


def test_projected_dem_is_used_on_its_grid(tmp_path):
    t = load_geotiff(_utm_plane(tmp_path))
    assert t.shape == (30, 40) and t.min_spacing_m == pytest.approx(30.0)
    # Local (0, 0) is the south-west pixel centre.
    assert (t.crs.offset_x_m, t.crs.offset_y_m) == pytest.approx((740_015.0, 4_060_000.0 - 29.5 * 30))
    e, n = 740_321.0, 4_059_555.0
    x, y = e - t.crs.offset_x_m, n - t.crs.offset_y_m
    assert float(t.height_m(x, y)) == pytest.approx(300.0 + 0.01 * (e - 740_000) + 0.02 * (n - 4_060_000),
                                                    abs=1e-4)  # float32 file
    lon_p, lat_p = pyproj.Transformer.from_crs(UTM16N, "EPSG:4326", always_xy=True).transform(e, n)
    lat, lon = t.crs.to_latlon(x, y)
    assert abs(GEOD.inv(lon, lat, lon_p, lat_p)[2]) < 0.01
    assert np.hypot(*(np.subtract(t.crs.from_latlon(lat_p, lon_p), (x, y)))) < 0.01


def test_geographic_dem_is_resampled_onto_the_tangent_plane(tmp_path):
    # A plane in lon/lat: its height at a given lat/lon is known wherever the grid puts it.
    lat_n, lon_w, d = 36.60, -84.30, 1.0 / 1200.0
    rows, cols = np.meshgrid(np.arange(48) + 0.5, np.arange(64) + 0.5, indexing="ij")
    height = lambda lat, lon: 250.0 + 2000.0 * (lat - 36.58) - 1500.0 * (lon + 84.27)  # noqa: E731
    z = height(lat_n - rows * d, lon_w + cols * d)
    t = load_geotiff(_write(tmp_path / "geo.tif", z, Affine(d, 0, lon_w, 0, -d, lat_n), "EPSG:4326"))
    lat0, lon0 = lat_n - 24 * d, lon_w + 32 * d  # the raster's centre is local (0, 0)
    ortho = pyproj.Transformer.from_crs(
        "EPSG:4326", f"+proj=ortho +lat_0={lat0!r} +lon_0={lon0!r} +ellps=WGS84 +units=m", always_xy=True)
    lat, lon = 36.5834, -84.2711
    xp, yp = ortho.transform(lon, lat)
    x, y = t.crs.from_latlon(lat, lon)
    assert np.hypot(x - xp, y - yp) < 0.01
    assert float(t.height_m(xp, yp)) == pytest.approx(height(lat, lon), abs=0.01)
    lat2, lon2 = t.crs.to_latlon(xp, yp)
    assert abs(GEOD.inv(lon, lat, lon2, lat2)[2]) < 0.01
    # The square grid has the DEM's finer pixel size (3" of longitude at 36.6 deg ~ 74.4 m).
    assert t.min_spacing_m == pytest.approx(2 * np.pi * 6378137.0 * np.cos(np.radians(36.58)) / 360 / 1200,
                                            rel=2e-3)
    assert "distance error <=" in t.crs.source


def test_nodata_refused_with_count_and_location_or_filled(tmp_path):
    path = _utm_plane(tmp_path, nodata_cells=[(4, 7), (4, 8), (20, 33)])
    with pytest.raises(TerrainError, match=r"3 NODATA cells of 30 x 40 \(rows 4-20, cols 7-33; "
                                           r"first at row 4, col 7 = \(740225\.0+, 4059865\.0+\)"):
        load_geotiff(path)
    t = load_geotiff(path, fill_nodata=True)
    # Filled from the neighbours of a plane: within one cell's rise of the true height.
    x, y = 7 * 30.0, (29 - 4) * 30.0
    assert float(t.height_m(x, y)) == pytest.approx(300.0 + 0.01 * 225 - 0.02 * 135, abs=0.6)


def test_bounds_crop_in_the_dem_crs_and_in_lat_lon(tmp_path):
    path = _utm_plane(tmp_path)
    t = load_geotiff(path, bounds=(740_300.0, 4_059_400.0, 740_900.0, 4_059_850.0))
    assert t.shape == (15, 20) and t.crs.offset_x_m == pytest.approx(740_315.0)
    geo = _jacksboro_geographic(tmp_path)
    box = (36.61, -84.28, 36.64, -84.23)
    t = load_geotiff(geo, bounds_latlon_deg=box)
    lat, lon = t.crs.to_latlon([t.x_min_m, t.x_max_m], [t.y_min_m, t.y_max_m])
    pixel = 1.0 / 1200.0
    assert box[0] - pixel < lat[0] < lat[1] < box[2] + pixel
    assert box[1] - pixel < lon[0] < lon[1] < box[3] + pixel
    with pytest.raises(TerrainError, match="fewer than 2 x 2"):
        load_geotiff(path, bounds=(0.0, 0.0, 10.0, 10.0))


def _scenario(tif, start, goal, **terrain):
    return scenario_from_dict({
        "name": "geotiff",
        "terrain": {"kind": "geotiff", "file": str(tif), **terrain},
        "path": {"start_lla": start, "goal_lla": goal, "free_control_points": 3, "order": 4},
        "constraints": {"ceiling_m": 1150.0, "min_turn_radius_m": 95.0},
        "optimizer": {"pop_size": 16, "generations": 4, "local_search_h": 4, "n_clusters": 2, "seed": 3},
    })


def test_plans_on_a_geographic_and_a_projected_jacksboro(tmp_path):
    geo = _jacksboro_geographic(tmp_path)
    utm = tmp_path / "jacksboro_utm.tif"
    with rasterio.open(geo) as src:
        tr, w, h = rasterio.warp.calculate_default_transform(src.crs, UTM16N, src.width, src.height,
                                                             *src.bounds, resolution=90.0)
        z = np.full((h, w), np.nan, dtype="float32")
        rasterio.warp.reproject(src.read(1), z, src_transform=src.transform, src_crs=src.crs,
                                dst_transform=tr, dst_crs=UTM16N, dst_nodata=np.nan)
    _write(utm, z, tr, UTM16N)  # NaN margins where the lon/lat box is not a UTM rectangle
    start, goal = [36.64, -84.28, 1050.0], [36.61, -84.23, 1050.0]
    with pytest.raises(ScenarioError, match="NODATA"):
        _scenario(utm, start, goal)
    box = [36.603, -84.285, 36.646, -84.226]
    for sc in (_scenario(geo, start, goal), _scenario(utm, start, goal, bounds_latlon_deg=box)):
        assert sc.terrain.georeferenced
        x, y = sc.terrain.crs.from_latlon(start[0], start[1])
        assert sc.path.start_m == pytest.approx((float(x), float(y), 1050.0))
        result = plan(sc)
        assert result.success, result.message
        assert result.track[0, 0] == pytest.approx(sc.path.start_m, abs=1e-6)
    # the detour seeds on a lattice not aligned with start -> goal (no node lies exactly on the
    # middle column: this raised IndexError)
    assert plan(sc, hybrid=HybridSettings(risk_seeds=True)).success


def test_lat_lon_fields_are_checked(tmp_path):
    geo = _jacksboro_geographic(tmp_path)
    with pytest.raises(ScenarioError, match=r"path\.goal_lla: \(37\.0000000, -84\.2500000\) is outside"):
        _scenario(geo, [36.64, -84.28, 1050.0], [37.0, -84.25, 1050.0])
    with pytest.raises(ScenarioError, match=r"path\.start_lla: must be \[lat_deg, lon_deg, alt_m\]"):
        _scenario(geo, [36.64, -84.28], [36.61, -84.23, 1050.0])
    with pytest.raises(ScenarioError, match=r"path\.start_lla: the terrain has no CRS"):
        scenario_from_dict({"terrain": {"kind": "analytic"}, "constraints": {"ceiling_m": 500.0},
                            "path": {"start_lla": [1.0, 2.0, 300.0], "goal_m": [4000, 4000, 300]}})
    with pytest.raises(ScenarioError, match=r"path\.start_lla: give start_lla or start_m, not both"):
        scenario_from_dict({"terrain": {"kind": "jacksboro"}, "constraints": {"ceiling_m": 900.0},
                            "path": {"start_lla": [36.6, -84.2, 700.0], "start_m": [0, 0, 700],
                                     "goal_m": [1000, 0, 700]}})


def test_esri_ascii_and_npz_carry_their_crs(tmp_path):
    from planner.terrain.dem import load_esri_ascii, load_npz

    asc = tmp_path / "dem.asc"
    asc.write_text("ncols 3\nnrows 2\nxllcorner 740000\nyllcorner 4059000\ncellsize 30\n"
                   "1 2 3\n4 5 6\n")
    t = load_esri_ascii(asc, crs=UTM16N)
    assert (t.crs.offset_x_m, t.crs.offset_y_m) == (740_015.0, 4_059_015.0)  # south-west node centre
    lon_p, lat_p = pyproj.Transformer.from_crs(UTM16N, "EPSG:4326", always_xy=True).transform(740_045.0, 4_059_045.0)
    lat, lon = t.crs.to_latlon(30.0, 30.0)
    assert abs(GEOD.inv(lon, lat, lon_p, lat_p)[2]) < 0.01
    assert load_esri_ascii(asc).crs is None
    with pytest.raises(TerrainError, match="not a projected CRS"):
        load_esri_ascii(asc, crs="EPSG:4326")
    np.savez(tmp_path / "dem.npz", z_m=np.zeros((3, 4)), dx_m=30.0, dy_m=30.0, origin_lat_deg=47.5,
             origin_lon_deg=8.25)
    t = load_npz(tmp_path / "dem.npz")
    assert (t.origin_lat_deg, t.origin_lon_deg) == pytest.approx((47.5, 8.25), abs=1e-12)
    # One arc-minute north of the origin is 1853.3 m of meridian at 47.5 deg (Geod, WGS 84).
    x, y = t.crs.from_latlon(47.5 + 1 / 60, 8.25)
    assert float(y) == pytest.approx(GEOD.inv(8.25, 47.5, 8.25, 47.5 + 1 / 60)[2], abs=0.01)
    assert abs(float(x)) < 1e-6


def test_projected_dem_in_feet_is_resampled_in_its_own_datum(tmp_path):
    # NAD83 / Tennessee (US survey feet): not metres, so resampled onto a NAD83 tangent plane;
    # the height of a plane z(E, N) at a known point survives to float rounding.
    crs, e0, n0, px = "EPSG:2274", 2_400_000.0, 600_000.0, 100.0
    cols, rows = np.meshgrid(np.arange(60) + 0.5, np.arange(40) + 0.5)
    z = 300.0 + 0.001 * cols * px - 0.002 * rows * px
    path = tmp_path / "feet.tif"
    with rasterio.open(path, "w", driver="GTiff", width=60, height=40, count=1, dtype="float64", crs=crs,
                       transform=Affine(px, 0, e0, 0, -px, n0)) as dst:
        dst.write(z, 1)
    with rasterio.open(path, "r+") as dst:
        dst.units = ("ft",)
    with pytest.raises(TerrainError, match="heights are in 'ft'; convert the DEM to metres"):
        load_geotiff(path)
    with rasterio.open(path, "r+") as dst:
        dst.units = ("metre",)
    t = load_geotiff(path)
    assert t.crs.geodetic_name == "NAD83" and t.min_spacing_m == pytest.approx(100 * 1200 / 3937, rel=1e-4)
    e, n = e0 + 2500.3, n0 - 1700.7
    lon, lat = pyproj.Transformer.from_crs(crs, "EPSG:4269", always_xy=True).transform(e, n)
    x, y = t.crs.from_latlon(lat, lon)
    assert float(t.height_m(x, y)) == pytest.approx(300.0 + 0.001 * 2500.3 - 0.002 * 1700.7, abs=1e-4)
