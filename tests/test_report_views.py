"""The interactive views' data (plan_then_fly/report/scene.py, interactive.py): hand-worked values,
the flight CSV's rows kept as they are, the weight limits, and the shared plotly.js written once.
The browser side (rendering, hover, linking, no JavaScript) is in tests/test_browser.py."""

import json
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from plan_then_fly.report import interactive, scene
from planner.terrain.grid import Terrain


def _terrain(nx: int, ny: int, cell_m: float = 10.0) -> Terrain:
    x, y = np.arange(nx) * cell_m, np.arange(ny) * cell_m
    xx, yy = np.meshgrid(x, y)
    return Terrain(x, y, 100.0 + 0.1 * xx + 0.2 * yy, "plane")


def test_planned_bank_of_a_circle_is_that_of_its_radius():
    # an anticlockwise circle of 500 m at 25 m/s: a left (negative) bank of atan(v^2 / (g R))
    a = np.linspace(0.0, 2.0 * math.pi, 181)
    xyz = np.c_[500.0 * np.cos(a), 500.0 * np.sin(a), np.full_like(a, 300.0)]
    bank = scene.planned_bank_deg(xyz, 25.0)
    expected = math.degrees(math.atan(25.0**2 / (9.80665 * 500.0)))   # 7.264 deg
    assert expected == pytest.approx(7.2640, abs=1e-4)
    np.testing.assert_allclose(bank, -expected, atol=1e-9)
    assert np.all(scene.planned_bank_deg(xyz[::-1], 25.0) > 7.26)    # clockwise: a right bank
    line = np.c_[np.linspace(0, 1000, 11), np.linspace(0, 500, 11), np.full(11, 300.0)]
    np.testing.assert_array_equal(scene.planned_bank_deg(line, 25.0), 0.0)


def test_terrain_is_decimated_to_the_stated_node_count():
    t = _terrain(301, 241)
    assert scene.terrain_step(t.z_m.shape, 120) == 3          # ceil(300 / 119)
    d = scene.terrain_data(t, 120)
    assert d["step"] == 3 and d["nodes"] == [301, 241] and d["shown_nodes"] == [101, 81]
    assert d["cell_m"] == [10.0, 10.0] and d["shown_cell_m"] == [30.0, 30.0]
    assert len(d["x_km"]) == 101 and len(d["z_m"]) == 81 and len(d["z_m"][0]) == 101
    assert d["x_km"][-1] == 3.0 and d["y_km"][-1] == 2.4        # the last node is kept
    assert d["z_m"][1][2] == pytest.approx(100.0 + 0.1 * 60.0 + 0.2 * 30.0)
    assert scene.terrain_data(_terrain(30, 30))["step"] == 1


def _flight() -> pd.DataFrame:
    t = np.arange(1000) * 0.1
    agl = 100.0 + 10.0 * np.sin(t)
    agl[437] = 12.345678
    roll = 5.0 * np.cos(t)
    roll[613] = -33.33
    return pd.DataFrame({"t_s": t, "x_m": 25.0 * t, "y_m": 3.0 * t, "z_m": 300.0 + t, "agl_m": agl,
                         "roll_deg": roll, "along_track_m": 20.0 * t})


def test_flown_rows_keep_every_kth_the_last_and_the_extremes():
    rows = scene.flown_rows(_flight(), points=100)
    assert {0, 10, 990, 999, 437, 613} <= set(rows.tolist())
    assert len(rows) == 100 + 3 and np.all(np.diff(rows) > 0)
    d = scene.flown_data(_flight(), points=100)
    k = rows.tolist().index(437)
    assert d["clear_m"][k] == 12.3 and d["t_s"][k] == 43.7 and d["s_km"][k] == 0.874
    assert d["bank_deg"][rows.tolist().index(613)] == -33.3
    assert len(scene.flown_rows(_flight().iloc[:50], points=600)) == 50


def test_montecarlo_tracks_are_one_line_broken_between_runs():
    runs = [SimpleNamespace(run=r, flown_feasible=r != 1, track_xyz_m=np.c_[np.arange(30.0), np.zeros(30),
                                                                           np.full(30, 300.0 + r)])
            for r in (2, 0, 1)]
    d = scene.montecarlo_data(runs, points=30)
    assert d["runs"] == 3 and d["passed"] == 2
    breaks = [i for i, v in enumerate(d["z_m"]) if v is None]
    assert len(breaks) == 3 and d["z_m"][0] == 300.0 and d["z_m"][breaks[0] + 1] == 301.0
    assert len(d["x_km"]) <= 30 + 3 * 2 + 3        # every 3rd point, the last ones, the nulls
    assert scene.montecarlo_data([]) is None


def test_scene_json_cannot_close_its_script_element():
    text = interactive.scene_json({"name": "</script><script>alert(1)</script>"})
    assert "</" not in text and json.loads(text)["name"].startswith("</script>")


def test_plotly_js_is_written_once_per_folder(tmp_path):
    import plotly

    path = interactive.write_shared(tmp_path)
    assert path.name == interactive.plotly_js_name() and path.name.startswith("plotly-")
    shipped = (__import__("pathlib").Path(plotly.__file__).parent / "package_data" / "plotly.min.js")
    assert path.read_bytes() == shipped.read_bytes()
    before = path.stat()
    assert interactive.write_shared(tmp_path) == path
    assert path.stat().st_mtime_ns == before.st_mtime_ns and path.stat().st_ino == before.st_ino
    assert [p.name for p in tmp_path.iterdir()] == [path.name]   # no temporary file left


def test_airspace_on_the_profile_where_the_track_is_over_each_footprint():
    from planner.path.airspace import Volume

    t = _terrain(1001, 101)                                # 10 km x 1 km, ground 100 + 0.1 x + 0.2 y
    line = np.c_[np.linspace(0.0, 10000.0, 51), np.full(51, 400.0), np.full(51, 900.0)]
    # a circle of 500 m, 300 m off the track: entered at x = 5000 - 400 and left at 5000 + 400
    circle = Volume("zone", centre_m=(5000.0, 700.0), radius_m=500.0, floor_agl_m=50.0, top_m=1500.0)
    square = Volume("reserve", vertices_m=((8000.0, 0.0), (9000.0, 0.0), (9000.0, 900.0), (8000.0, 900.0)))
    missed = Volume("far", centre_m=(2000.0, 5000.0), radius_m=300.0, top_m=800.0)
    (zone, reserve) = scene.airspace_profile([circle, square, missed], line, t)
    assert zone["name"] == "zone" and reserve["name"] == "reserve"
    (iv,) = zone["intervals"]
    assert iv["s_km"][0] == 4.6 and iv["s_km"][-1] == 5.4 and np.all(np.diff(iv["s_km"]) > 0)
    ground = 100.0 + 0.1 * 1000.0 * np.asarray(iv["s_km"]) + 0.2 * 400.0
    np.testing.assert_allclose(iv["floor_m"], ground + 50.0, atol=0.051)   # AGL: over the track's ground
    assert iv["top_m"] == [1500.0] * len(iv["s_km"])
    (iv,) = reserve["intervals"]                            # open floor: the ground; open top: None
    assert iv["s_km"][0] == 8.0 and iv["s_km"][-1] == 9.0 and iv["top_m"] is None
    np.testing.assert_allclose(iv["floor_m"], 100.0 + 100.0 * np.asarray(iv["s_km"]) + 80.0, atol=0.051)
    # a path that starts inside, leaves and comes back: two passes, the first from along-track 0
    vee = np.c_[[5000.0, 7000.0, 5000.0], [400.0, 400.0, 500.0], [900.0, 900.0, 900.0]]
    (zone,) = scene.airspace_profile([circle], vee, t)
    first, second = zone["intervals"]
    assert first["s_km"][0] == 0.0 and first["s_km"][-1] == 0.4
    leg = math.hypot(2000.0, 100.0)
    # the return leg a fraction w before its end is (5000 + 2000 w, 500 - 100 w), 500 m from the
    # centre where 4.01e6 w^2 + 4e4 w - 2.1e5 = 0
    w = (-4e4 + math.sqrt(4e4**2 + 4.0 * 4.01e6 * 2.1e5)) / (2.0 * 4.01e6)
    assert second["s_km"][-1] == pytest.approx((2000.0 + leg) / 1e3, abs=0.0005)
    assert second["s_km"][0] == pytest.approx((2000.0 + leg * (1.0 - w)) / 1e3, abs=0.0005)   # 3.554
