"""Scenario files: the built-ins load; every class of bad input names file, field and problem."""

from pathlib import Path

import numpy as np
import pytest

from planner.scenario import ScenarioError, load_scenario

SCENARIOS = sorted((Path(__file__).parent.parent / "scenarios").glob("*.toml"))

GOOD = """
name = "t"
[terrain]
kind = "analytic"
extent_x_m = 2000.0
extent_y_m = 2000.0
vertical_scale_m = 50.0
vertical_offset_m = 100.0
[path]
start_m = [300.0, 1000.0, 300.0]
goal_m = [1700.0, 1000.0, 300.0]
{path_extra}
[constraints]
ceiling_m = 500.0
{constraints_extra}
[optimizer]
{optimizer_extra}
"""


def write(tmp_path, path_extra="", constraints_extra="", optimizer_extra="", text=None):
    f = tmp_path / "s.toml"
    f.write_text(text if text is not None else GOOD.format(
        path_extra=path_extra, constraints_extra=constraints_extra, optimizer_extra=optimizer_extra))
    return f


def test_builtin_scenarios_load():
    names = {load_scenario(f).name for f in SCENARIOS}
    assert names == {"paper-p1", "paper-p2", "paper-p3", "paper-p4", "jacksboro"}
    p3 = load_scenario(SCENARIOS[[f.stem for f in SCENARIOS].index("paper-p3")])
    assert p3.is_type_ii and p3.path.order == 5 and p3.optimizer.pop_size == 100


def test_defaults_are_the_papers(tmp_path):
    s = load_scenario(write(tmp_path))
    o = s.optimizer
    assert (o.pop_size, o.generations, o.p_crossover, o.p_mutation, o.mutation_b) == (100, 150, 0.8, None, 1.0)
    assert s.path.order == 5 and s.constraints.min_segment_angle_deg == 150.0
    assert s.terrain.shape == (50, 50)


@pytest.mark.parametrize("kwargs,field,problem", [
    ({"path_extra": "bogus = 1"}, "path.bogus", "unknown key"),
    ({"optimizer_extra": "pop_sise = 10"}, "optimizer.pop_sise", "unknown key"),
    ({"path_extra": "order = 'five'"}, "path.order", "must be an integer"),
    ({"path_extra": "r_safe_m = nan"}, "path.r_safe_m", "finite"),
    ({"path_extra": "r_safe_m = -1.0"}, "path.r_safe_m", "> 0"),
    ({"constraints_extra": "clearance_margin_m = -5.0"}, "constraints.clearance_margin_m", ">= 0"),
    ({"path_extra": "via_points_m = [[5000.0, 1000.0, 300.0]]"}, "path.via_points_m[0]", "inside the flyable area"),
    ({"path_extra": "via_points_m = [[1000.0, 1000.0, 900.0]]"}, "path.via_points_m[0]", "above the ceiling"),
    ({"path_extra": "via_points_m = [[1000.0, 1000.0]]"}, "path.via_points_m[0]", "3 components"),
    ({"path_extra": "flyable_area = [0.0, 2000.0, 0.0, 2000.0]"}, "path.flyable_area", "inside the terrain inset"),
    ({"path_extra": "flyable_area = [400.0, 1600.0, 200.0, 1800.0]"}, "path.start_m", "inside the flyable area"),
    ({"path_extra": "flyable_area = [400.0, 300.0, 200.0, 1800.0]"}, "path.flyable_area", "min < max"),
    ({"path_extra": "risk_model = 'eq2'"}, "path.risk_model", "not one of"),
    ({"path_extra": "risk_radius_m = 1500.0"}, "path.risk_radius_m", "no flyable area"),
    ({"optimizer_extra": "[selection]\nweights = [1.0, -1.0]"}, "selection.weights", "both >= 0"),
    ({"optimizer_extra": "[selection]\nweights = [1.0]"}, "selection.weights", "[w_length, w_risk]"),
    ({"optimizer_extra": "pop_size = 7"}, "optimizer.pop_size", "even"),
    ({"optimizer_extra": "seed = -3"}, "optimizer.seed", "non-negative"),
    ({"constraints_extra": "min_segment_angle_deg = 200.0"}, "constraints.min_segment_angle_deg", "(0, 180)"),
])
def test_bad_fields_are_named(tmp_path, kwargs, field, problem):
    f = write(tmp_path, **kwargs)
    with pytest.raises(ScenarioError) as err:
        load_scenario(f)
    msg = str(err.value)
    assert msg.startswith(f"{f}: {field}: ") and problem in msg and "\n" not in msg


def test_start_below_terrain(tmp_path):
    f = write(tmp_path, text=GOOD.format(path_extra="", constraints_extra="", optimizer_extra="")
              .replace("start_m = [300.0, 1000.0, 300.0]", "start_m = [300.0, 1000.0, 10.0]"))
    with pytest.raises(ScenarioError, match=r"path\.start_m: altitude 10 m is below terrain"):
        load_scenario(f)


def test_ceiling_below_terrain(tmp_path):
    f = write(tmp_path, text=GOOD.format(path_extra="", constraints_extra="", optimizer_extra="")
              .replace("ceiling_m = 500.0", "ceiling_m = -500.0"))
    with pytest.raises(ScenarioError, match=r"constraints\.ceiling_m: .*below the lowest terrain"):
        load_scenario(f)


def test_missing_tables_files_and_syntax(tmp_path):
    with pytest.raises(ScenarioError, match="file not found"):
        load_scenario(tmp_path / "nope.toml")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(write(tmp_path, text="name = [unclosed"))
    with pytest.raises(ScenarioError, match=r": path: table is required"):
        load_scenario(write(tmp_path, text='[terrain]\nkind = "analytic"\n[constraints]\nceiling_m = 1.0\n'))
    with pytest.raises(ScenarioError, match=r"constraints\.ceiling_m: is required"):
        load_scenario(write(tmp_path, text=GOOD.format(path_extra="", constraints_extra="",
                                                       optimizer_extra="").replace("ceiling_m = 500.0", "")))
    with pytest.raises(ScenarioError, match=r"^\S+: wibble: unknown key"):
        load_scenario(write(tmp_path, text="wibble = 1\n" + GOOD.format(
            path_extra="", constraints_extra="", optimizer_extra="")))


def test_missing_dem_file(tmp_path):
    text = GOOD.format(path_extra="", constraints_extra="", optimizer_extra="").replace(
        'kind = "analytic"', 'kind = "esri_ascii"\nfile = "missing.asc"')
    with pytest.raises(ScenarioError, match=r"terrain\.file: DEM file .*missing\.asc does not exist"):
        load_scenario(write(tmp_path, text=text))


def test_dem_scenario_relative_to_its_file(tmp_path):
    z = np.full((21, 21), 100.0)
    np.save(tmp_path / "flat.npy", z)
    text = GOOD.format(path_extra="", constraints_extra="", optimizer_extra="").replace(
        'kind = "analytic"', 'kind = "npy"\nfile = "flat.npy"\nspacing_m = 100.0')
    s = load_scenario(write(tmp_path, text=text))
    assert s.terrain.shape == (21, 21) and s.terrain.x_max_m == 2000.0


def test_end_points_must_leave_room_for_the_tracking_allowance(tmp_path):
    # start 300 m under a 302 m ceiling: fine without allowance, not with the default 5 m
    text = GOOD.format(path_extra="", constraints_extra="", optimizer_extra="").replace(
        "ceiling_m = 500.0", "ceiling_m = 302.0")
    with pytest.raises(ScenarioError, match=r"path\.start_m: altitude 300 m is above the ceiling - tracking allowance"):
        load_scenario(write(tmp_path, text=text))
    ok = text.replace("ceiling_m = 302.0", "ceiling_m = 302.0\ntracking_allowance_m = 0.0")
    assert load_scenario(write(tmp_path, text=ok)).constraints.planned_ceiling_m == 302.0
