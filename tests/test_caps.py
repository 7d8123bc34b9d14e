"""Caps (docs/scenario.md "Caps"): each accepted at the cap and refused one above with the number and the
cap; derived checks (start-goal separation, spacing, extent, heights) refuse what every field
alone allows.  Validation only: nothing here plans or flies."""

import dataclasses
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from flightcheck import FlightConfig
from plan_then_fly import flight_csv_cap
from plan_then_fly.cli import main
from planner.scenario import caps
from planner.scenario.run_tables import OptimizerSettings
from planner.scenario.sky_tables import WindSpec
from planner.scenario.tables import PathSpec, ScenarioError
from planner.terrain.grid import Terrain

TINY = Path(__file__).parent / "scenarios" / "tiny.toml"


def test_population_cap():
    OptimizerSettings(pop_size=caps.MAX_POP_SIZE, generations=1)
    with pytest.raises(ScenarioError, match="optimizer.pop_size: 5002 is above the cap of 5000"):
        OptimizerSettings(pop_size=caps.MAX_POP_SIZE + 2, generations=1)  # pop_size is even


def test_evaluation_budget_cap():
    OptimizerSettings(pop_size=100, generations=10_000)  # exactly 1e6
    with pytest.raises(ScenarioError, match="pop_size x generations = 1000100 evaluations is above "
                                            "the cap of 1000000"):
        OptimizerSettings(pop_size=100, generations=10_001)
    quick = OptimizerSettings(pop_size=100, generations=10_000)
    with pytest.raises(ScenarioError, match="evaluations is above the cap"):  # --quick/--seed too
        dataclasses.replace(quick, pop_size=102)


def path(**kw):
    base = dict(start_m=(0.0, 0.0, 100.0), goal_m=(1000.0, 0.0, 100.0))
    base.update(kw)
    return PathSpec(**base)


def test_control_point_cap():
    path(free_control_points=caps.MAX_FREE_CONTROL_POINTS)
    with pytest.raises(ScenarioError, match="path.free_control_points: 101 is above the cap of 100"):
        path(free_control_points=caps.MAX_FREE_CONTROL_POINTS + 1)


def test_r_safe_cap():
    path(r_safe_m=caps.MAX_R_SAFE_M)
    with pytest.raises(ScenarioError, match="path.r_safe_m: 100001 m is above the cap"):
        path(r_safe_m=caps.MAX_R_SAFE_M + 1)


def test_start_goal_horizontal_separation():
    path(goal_m=(100.0, 0.0, 100.0))  # exactly the minimum
    with pytest.raises(ScenarioError, match="path.goal_m: is 99.9 m from start_m horizontally"):
        path(goal_m=(99.9, 0.0, 100.0))
    with pytest.raises(ScenarioError, match="is 0 m from start_m horizontally"):
        path(goal_m=(0.0, 0.0, 400.0))  # straight up: every field fine, unflyable together


def test_path_length_cap_counts_the_via_points():
    cap = caps.MAX_PATH_LENGTH_M
    path(goal_m=(cap, 0.0, 100.0))
    with pytest.raises(ScenarioError, match="200001 m in straight lines, above the cap of 200000 m"):
        path(goal_m=(cap + 1, 0.0, 100.0))
    # there and back through a far via point: short start-goal, long path
    with pytest.raises(ScenarioError, match="above the cap"):
        path(goal_m=(1000.0, 0.0, 100.0), via_points_m=((1000.0 + cap / 2, 0.0, 100.0),),
             free_control_points=2)


def grid(nx, ny, dx=1.0, z=0.0):
    return Terrain(np.arange(nx) * dx, np.arange(ny) * dx, np.full((ny, nx), z), "g")


def test_terrain_memory_budget():
    # 2000 x 2000 nodes at 64 B/node = 244.1 MB: inside 245 MB, refused at 244 MB naming the field
    caps.check_terrain(grid(2000, 2000), max_memory_mb=245.0)
    with pytest.raises(ScenarioError, match=r"terrain.max_memory_mb: the terrain as used: 2000 x 2000 = "
                       r"4000000 nodes need ~244 MB \(64 B/node\), above terrain.max_memory_mb = 244 "
                       r"\(raise it, or read less"):
        caps.check_terrain(grid(2000, 2000), max_memory_mb=244.0)
    caps.check_terrain(grid(4000, 4000))  # 16M nodes: within the default 2048 MB


def test_terrain_spacing_extent_and_heights():
    caps.check_terrain(grid(3, 3, dx=caps.MIN_SPACING_M))
    with pytest.raises(ScenarioError, match="node spacing 1e-300 m is below 0.001 m"):
        caps.check_terrain(grid(3, 3, dx=1e-300))
    caps.check_terrain(grid(3, 3, dx=caps.MAX_EXTENT_M / 2))
    with pytest.raises(ScenarioError, match="the map is 1000002 m across, above the cap of 1000000 m"):
        caps.check_terrain(grid(3, 3, dx=caps.MAX_EXTENT_M / 2 + 1))
    caps.check_terrain(grid(3, 3, z=12_000.0))
    with pytest.raises(ScenarioError, match="heights span \\[12001, 12001\\] m"):
        caps.check_terrain(grid(3, 3, z=12_001.0))


def test_flight_csv_cap_at_and_above(monkeypatch):
    s = SimpleNamespace(path=path(goal_m=(50_000.0, 0.0, 100.0)), wind=WindSpec(), source="s.toml")
    config = FlightConfig()
    size = flight_csv_cap.flight_csv_bytes(s, config, 20)
    # hand-worked: 1.5 x 50 km at 25 m/s, timeout 2 x that + 30 s, 10 rows/s, 20 x 13 characters
    assert size == int(10 * (2 * 75_000 / 25 + 30) + 1) * 20 * 13
    monkeypatch.setattr(flight_csv_cap, "MAX_FLIGHT_CSV_BYTES", size)
    flight_csv_cap.check_flight_csv(s, config, 20)
    monkeypatch.setattr(flight_csv_cap, "MAX_FLIGHT_CSV_BYTES", size - 1)
    with pytest.raises(ScenarioError, match=f"s.toml: path: a flight CSV could reach {size} bytes"):
        flight_csv_cap.check_flight_csv(s, config, 20)
    # a wind that leaves 1 m/s of ground speed makes the same path 25 times longer to fly
    windy = SimpleNamespace(path=s.path, wind=WindSpec(speed_mps=24.0), source="s.toml")
    assert flight_csv_cap.flight_csv_bytes(windy, config, 20) > 20 * size


def test_the_command_refuses_a_capped_scenario_in_one_line(tmp_path, capsys):
    bad = tmp_path / "big.toml"
    bad.write_text(TINY.read_text().replace("pop_size = 16", "pop_size = 6000"))
    assert main([str(bad), "--out", str(tmp_path / "r"), "--plan-only"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{bad}: optimizer.pop_size: 6000 is above the cap of 5000" in err
    assert not (tmp_path / "r").exists()


def test_ceiling_cap():
    caps.check_ceiling(caps.MAX_CEILING_M)
    with pytest.raises(ScenarioError, match="constraints.ceiling_m: 30001 m is above the cap of 30000 m"):
        caps.check_ceiling(caps.MAX_CEILING_M + 1)


def test_scenario_file_size_cap(tmp_path):
    from planner.scenario.load import load_scenario

    text = TINY.read_text()
    f = tmp_path / "s.toml"
    pad = caps.MAX_SCENARIO_BYTES - len(text.encode()) - 2
    f.write_text(text + "#" + "x" * pad + "\n")
    assert f.stat().st_size == caps.MAX_SCENARIO_BYTES
    assert load_scenario(f).name == "tiny"
    f.write_text(text + "#" + "x" * (pad + 1) + "\n")
    with pytest.raises(ScenarioError, match="1048577 bytes, above the cap of 1048576 bytes"):
        load_scenario(f)
