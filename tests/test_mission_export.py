"""The whole exported mission: a climb-out loiter worked by hand, a return to launch whose straight
line crosses a ridge refused and planned over it, a landing approach, the files read by
pymavlink, and the round trip: our .plan / .waypoints read back fly as the planned mission."""

import dataclasses
import json
import math

import numpy as np
import pytest
from pymavlink import mavutil, mavwp

from plan_then_fly.export import write_missions
from plan_then_fly.missionfile.stage import candidate_stage, read_missions
from plan_then_fly.pipeline import RunOptions, ScenarioOutcome, envelope, flight_config, fly_stage, planned_missions
from planner.evaluate.kernels import min_clearance
from planner.path.mission import circle
from planner.path.waypoints import waypoints_for
from planner.scenario.load import load_scenario
from test_mission_import import TOML, _ridge_npz, ridge_height

MAV = mavutil.mavlink
R_M = 1.2 * 95.0                       # default loiter radius: 1.2 x the minimum turn radius


def _scenario(tmp, start_z=250.0, **mission):
    _ridge_npz(tmp / "ridge.npz")
    text = TOML.replace("start_m = [500.0, 1000.0, 380.0]", f"start_m = [500.0, 1000.0, {start_z}]")
    text = text.replace("goal_m = [3500.0, 1000.0, 380.0]", f"goal_m = [3500.0, 1000.0, {start_z}]")
    rally = mission.pop("rally", [])
    text += "[mission]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in mission.items())
    text += "".join("[[mission.rally]]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in r.items()) for r in rally)
    (tmp / "ridge.toml").write_text(text)
    return load_scenario(tmp / "ridge.toml")


def _track(start_z):
    """A curve over the ridge: sideways 120 m, up to 345 m over it, back down to the goal."""
    x = np.linspace(500.0, 3500.0, 301)
    y = 1000.0 + 120.0 * np.sin(np.pi * (x - 500.0) / 3000.0)
    rise = np.clip((x - 500.0) / 800.0, 0, 1) * np.clip((3500.0 - x) / 800.0, 0, 1)
    return np.c_[x, y, start_z + (345.0 - start_z) * (3 - 2 * rise) * rise ** 2]


def _stage(s, start_z):
    track = _track(start_z)
    wp = waypoints_for(track, s.terrain, s.limits.waypoint)
    (plan,) = planned_missions(s, ("A",), (wp,), (track,))
    stage = candidate_stage(s, [plan.mission], "hand-made candidate")
    return dataclasses.replace(stage, waypoints=(wp,), mission_plans=(plan,)), plan


def test_climb_out_loiters_up_on_a_circle_through_the_start(tmp_path):
    s = _scenario(tmp_path)
    _, plan = _stage(s, 250.0)
    climb = plan.mission.phase("climb_out").xyz_m
    launch_z = ridge_height(500.0) + 25.0               # the planned clearance: margin 20 + allowance 5
    per_turn = 2 * math.pi * R_M * math.tan(math.radians(9.0))
    turns = math.ceil((250.0 - launch_z) / per_turn)     # 125 m at 113.5 m a turn: 2 turns
    assert turns == 2 and len(climb) == 12 * turns + 1
    np.testing.assert_allclose(climb[0], [500.0, 1000.0, launch_z], atol=1e-9)
    np.testing.assert_allclose(climb[-1], [500.0, 1000.0, 250.0], atol=1e-9)
    w = plan.mission.phase("enroute").xyz_m
    u = (w[1, :2] - w[0, :2]) / np.hypot(*(w[1, :2] - w[0, :2]))
    _, centre = plan.items[1].command, np.array(plan.items[1].xyz_m)
    assert plan.items[0].command == MAV.MAV_CMD_NAV_TAKEOFF and plan.items[1].command == MAV.MAV_CMD_NAV_LOITER_TO_ALT
    np.testing.assert_allclose(np.hypot(*(climb[:, :2] - centre[:2]).T), R_M, atol=1e-9)
    # tangent to the first leg at the start: the radius there is perpendicular to it
    assert abs(float((climb[-1, :2] - centre[:2]) @ u)) < 1e-6
    d = np.diff(climb, axis=0)
    assert np.degrees(np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1]))).max() <= 9.0 + 1e-9
    assert plan.problems == ()


def test_a_straight_return_through_the_ridge_is_refused_and_planned_over_it(tmp_path):
    s = _scenario(tmp_path, end="rtl")
    _, plan = _stage(s, 250.0)
    end = plan.mission.phase("end")
    # the autopilot's own return: straight from the goal's arc to home at 250 m, through the
    # 300 m ridge top
    assert end.note.startswith("planned return (refused: straight return: clearance -50.0 m < 25 m)")
    c = float(min_clearance(np.ascontiguousarray(end.xyz_m[None]), s.terrain.x_m, s.terrain.y_m, s.terrain.z_m)[0])
    assert c >= 25.0 - 1e-6 and end.xyz_m[:, 2].max() > 300.0 + 25.0
    assert plan.items[-1].command == MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH and plan.problems == ()
    # it ends on the loiter circle around home at the start's altitude, one turn, joined on the
    # tangent from the return's last waypoint (as the autopilot's RTL captures its loiter)
    ring, prev = end.xyz_m[-13:], end.xyz_m[-14]
    np.testing.assert_allclose(np.hypot(ring[:, 0] - 500.0, ring[:, 1] - 1000.0), R_M, atol=1e-9)
    np.testing.assert_allclose(ring[:, 2], 250.0)
    assert abs(float((ring[0, :2] - prev[:2]) @ (ring[0, :2] - [500.0, 1000.0]))) < 1e-6 * R_M ** 2
    # over a low ridge the straight line is kept
    clear = _scenario(tmp_path, start_z=380.0, end="rtl")
    assert _stage(clear, 380.0)[1].mission.phase("end").note == "straight return"


def test_land_ends_at_the_decision_height_after_a_glide_slope_approach(tmp_path):
    s = _scenario(tmp_path, end="land", landing_m=[1500.0, 500.0], landing_heading_deg=90.0)
    _, plan = _stage(s, 250.0)
    end = plan.mission.phase("end").xyz_m
    ground = ridge_height(1500.0)
    np.testing.assert_allclose(end[-1], [1500.0, 500.0, ground + 25.0], atol=1e-9)
    np.testing.assert_allclose(end[-2], [500.0, 500.0, ground + 25.0 + 1000.0 * math.tan(math.radians(3.0))],
                               atol=1e-9)
    assert plan.items[-1].command == MAV.MAV_CMD_NAV_LAND
    np.testing.assert_allclose(plan.items[-1].xyz_m, [1500.0, 500.0, ground], atol=1e-9)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("export")
    s = _scenario(tmp, end="rtl", rally=[{"point_m": [800.0, 600.0], "height_agl_m": 120.0}])
    stage, plan = _stage(s, 250.0)
    folder = tmp / "out"
    folder.mkdir()
    info = write_missions(ScenarioOutcome(stage, (), RunOptions(plan_only=True), {}), {}, folder)
    return s, stage, plan, folder, info


def test_pymavlink_reads_the_whole_mission(exported):
    s, _, plan, folder, info = exported
    assert "missions/A.waypoints" in info["files"]
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(folder / "missions" / "A.waypoints")) == len(plan.items) + 1
    home = loader.wp(0)
    assert home.z == pytest.approx(ridge_height(500.0), abs=1e-3)
    for k, item in enumerate(plan.items, 1):
        w = loader.wp(k)
        assert w.seq == k and w.command == item.command and w.autocontinue == 1
        if item.command == MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            assert w.frame == MAV.MAV_FRAME_MISSION
            continue
        assert w.frame == MAV.MAV_FRAME_GLOBAL
        x, y = s.terrain.crs.from_latlon(w.x, w.y)
        np.testing.assert_allclose([x, y, w.z], item.xyz_m, atol=1e-3)
    assert [loader.wp(k).command for k in (1, 2)] == [MAV.MAV_CMD_NAV_TAKEOFF, MAV.MAV_CMD_NAV_LOITER_TO_ALT]
    assert loader.wp(2).param2 == pytest.approx(R_M)
    doc = json.loads((folder / "missions" / "A.plan").read_text())
    (rally,) = doc["rallyPoints"]["points"]
    x, y = s.terrain.crs.from_latlon(rally[0], rally[1])
    np.testing.assert_allclose([x, y], [800.0, 600.0], atol=1e-6)
    # ArduPilot reads rally altitudes above home: 120 m over the ground there, home on its ground
    assert rally[2] == pytest.approx(ridge_height(800.0) + 120.0 - ridge_height(500.0), abs=1e-6)


def test_exported_files_read_back_are_the_planned_mission(exported):
    s, _, plan, folder, _ = exported
    for name in ("A.plan", "A.waypoints"):
        (imp,) = read_missions([folder / "missions" / name], s).imported
        m = imp.mission
        assert m.phase_names == plan.mission.phase_names and m.end == "rtl" and imp.ignored == ()
        np.testing.assert_allclose(m.waypoints_xyz_m, plan.mission.waypoints_xyz_m, atol=2e-3)
        # the climb-out ends at the first waypoint; a return's end phase (no marker in the file)
        # starts at the last waypoint before the RTL item
        assert len(m.phases[0].xyz_m) == len(plan.mission.phases[0].xyz_m)
        assert len(m.phases[-1].xyz_m) == 14


def test_round_trip_flies_the_same_verdict_and_metrics(tmp_path):
    s = _scenario(tmp_path)                        # end = "loiter": the shortest whole mission
    stage, plan = _stage(s, 250.0)
    folder = tmp_path / "out"
    folder.mkdir()
    write_missions(ScenarioOutcome(stage, (), RunOptions(plan_only=True), {}), {}, folder)
    (imp,) = read_missions([folder / "missions" / "A.plan"], s).imported
    config, env = flight_config(s), envelope(s)
    m = plan.mission
    planned = fly_stage("A", m.waypoints_xyz_m, s.terrain, config, env, m.reference_xyz_m).flight
    back = fly_stage("A.plan", imp.mission.waypoints_xyz_m, s.terrain, config, env,
                     imp.mission.reference_xyz_m).flight
    tol = s.limits.waypoint.tolerance_m
    assert planned.flown_reasons == back.flown_reasons and planned.flown_feasible
    for name in ("flown_min_clearance_m", "flown_max_altitude_m", "xtrack_max_m", "vertical_max_m"):
        assert getattr(back, name) == pytest.approx(getattr(planned, name), abs=tol), name
    assert back.flight_time_s == pytest.approx(planned.flight_time_s, abs=0.5)
    # the flight went round the climb-out circle: it starts at the launch, not at the start
    assert planned.z_m[0] == pytest.approx(ridge_height(500.0) + 25.0, abs=1.0)
    assert circle is not None


def test_rally_points_are_checked_on_their_loiter_circle(tmp_path):
    # 40 m over the ridge top: its loiter circle (r = 114 m) is over lower ground, clear of the
    # 25 m planned clearance; 30 m over the ground 150 m west of the crest, its circle reaches
    # x = 1964 m, where the ridge is ~115 m higher than under the point: not clear
    s = _scenario(tmp_path, rally=[{"point_m": [2000.0, 1000.0], "height_agl_m": 40.0},
                                   {"point_m": [1850.0, 1000.0], "height_agl_m": 30.0}])
    _, plan = _stage(s, 250.0)
    np.testing.assert_allclose(plan.mission.rally_xyz_m[:, 2], [340.0, ridge_height(1850.0) + 30.0])
    (problem,) = [p for p in plan.problems if p.startswith("rally")]
    assert ridge_height(1850.0 + 114.0) - ridge_height(1850.0) > 25.0 + 30.0 + 50.0
    assert problem.startswith("rally point 2 (its loiter circle): clearance -")


def test_a_mission_of_many_circles_captures_its_goal(tmp_path):
    """Six turns of a 12-point circle, then a leg to the goal: the autopilot's fillets cut every
    corner, so its own track is ~90 m shorter than the legs; the final approach opens on its own
    track, and the goal is captured (it was never reached while measured on the legs')."""
    from planner.path.mission import densified, tangent_circles

    s = _scenario(tmp_path, start_z=380.0)
    start, goal = np.array([500.0, 1000.0, 380.0]), np.array([1500.0, 1000.0, 380.0])
    radius, centre = tangent_circles(start, [1.0, 0.0], 1.25 * 95.0)[0]
    w = np.vstack([circle(centre, radius, start, 6.0, 380.0, 380.0), goal])
    flight = fly_stage("loops", w, s.terrain, flight_config(s), envelope(s), densified(w)).flight
    assert "goal_not_reached" not in flight.flown_reasons and flight.reached_goal
    # six turns and the leg, at cruise: ~220 s (it flew on to the timeout, twice that, before)
    assert flight.flight_time_s < 1.3 * (6 * 2 * math.pi * abs(radius) + 1000.0) / s.aircraft.cruise_speed_mps
