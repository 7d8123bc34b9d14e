"""The climb-out's geometry worked by hand on flat ground: circles that reach the joined waypoint on
the path's heading, and a start too near the area's edge for any circle, joined further on."""

import math

import numpy as np
import pytest

from planner.optimize.lattice import LatticeLimits
from planner.path.mission import aligned_circles, exit_arc, loiter_to_altitude
from planner.path.mission_plan import MissionPlanSettings, plan_mission
from planner.terrain.grid import Terrain

R_M = 240.0
GROUND_M = 100.0


def _flat():
    x = np.linspace(0.0, 4000.0, 41)
    return Terrain(x, x.copy(), np.full((41, 41), GROUND_M))


def _limits(x0=200.0):
    # clearance 40 m, box from x0 (the area's edge), turn radius 200 m: a 240 m loiter radius
    return LatticeLimits(40.0, 1000.0, math.radians(8.0), math.radians(5.0), 200.0, (x0, 3800.0, 200.0, 3800.0))


def _settings(start):
    return MissionPlanSettings((start[0], start[1], GROUND_M), 40.0, "loiter", R_M, 8.0, 5.0, launch_auto=True)


def _straight(x_start, n=15):
    """A level path along +x from ``x_start``, waypoints 150 m apart, 200 m over the ground."""
    x = x_start + 150.0 * np.arange(n)
    return np.c_[x, np.full(n, 2000.0), np.full(n, GROUND_M + 200.0)]


def test_aligned_circles_are_tangent_to_the_line_behind_the_point():
    p, u = np.array([1000.0, 500.0, 300.0]), np.array([0.6, 0.8])
    for k, (radius, centre) in enumerate(aligned_circles(p, u, R_M)):
        back = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0)[k // 2]
        d = centre[:2] - p[:2]
        # the centre is one radius off the line, ``back`` radii behind the point along it
        assert abs(d[0] * u[1] - d[1] * u[0]) == pytest.approx(R_M)
        assert float(d @ u) == pytest.approx(-back * R_M)
        # leaving on the tangent towards the point, the aircraft flies the line's heading
        start = centre[:2] + R_M * np.array([1.0, 0.0])
        arc = exit_arc(np.r_[centre[:2], 300.0], radius, np.r_[start, 300.0], p[:2])
        leg = p[:2] - arc[-1, :2]
        if np.hypot(*leg) > 1.0:
            np.testing.assert_allclose(leg / np.hypot(*leg), u, atol=1e-9)


def test_a_loiter_is_joined_on_the_tangent_from_outside():
    centre = np.array([0.0, 0.0, 200.0])
    ring = loiter_to_altitude(centre, R_M, [0.0, -2 * R_M, 100.0], 8.0, 5.0)
    # from 2 radii below, the tangent touches the circle 60 deg from the line to the centre, on the
    # side where a clockwise turn carries on from the leg (the left: clockwise runs west at the bottom)
    np.testing.assert_allclose(ring[0, :2], [-R_M * math.cos(math.radians(30.0)), -R_M * math.sin(math.radians(30.0))],
                               atol=1e-9)
    assert ring[0, 2] == 100.0 and ring[-1, 2] == 200.0


def test_a_start_clear_of_the_edge_is_joined_at_the_start():
    w = _straight(800.0)                     # 600 m inside the edge: room for a circle through it
    plan = plan_mission("A", w, w, _flat(), _limits(), _settings(w[0]))
    assert plan.problems == ()
    np.testing.assert_array_equal(plan.mission.phase("enroute").xyz_m, w)
    climb = plan.mission.phase("climb_out").xyz_m
    np.testing.assert_allclose(climb[-1], w[0])
    # the circle through the start: one radius from its centre everywhere but the launch
    centre = np.array(plan.items[1].xyz_m)
    np.testing.assert_allclose(np.hypot(*(climb[1:, :2] - centre[:2]).T), R_M, atol=1e-6)


def test_a_start_at_the_edge_joins_the_path_where_a_circle_fits():
    w = _straight(250.0)                     # 50 m inside the edge at x = 200, heading away from it
    plan = plan_mission("A", w, w, _flat(), _limits(), _settings(w[0]))
    assert plan.problems == ()
    enroute = plan.mission.phase("enroute").xyz_m
    # a circle through waypoint k reaches x_k - R behind it: the first with x_k - 240 >= 200 is
    # x = 550 (k = 2); circles set back on the line need more room still
    k = int(np.flatnonzero(w[:, 0] - R_M >= 200.0)[0])
    assert k == 2
    np.testing.assert_array_equal(enroute, w[k:])
    climb = plan.mission.phase("climb_out")
    assert climb.xyz_m[0, 0] == 250.0 and np.allclose(climb.xyz_m[-1], w[k])
    assert "joining the path at its waypoint 2 (300 m along" in climb.note
    assert climb.xyz_m[:, 0].min() >= 200.0 - 1e-6
    # the exported waypoints start at the joined one
    assert [i.command for i in plan.items[:3]] == [22, 31, 16] and np.allclose(plan.items[2].xyz_m, w[k])


def test_no_room_anywhere_keeps_the_circle_through_the_start_and_says_so():
    w = _straight(250.0, n=5)
    lim = LatticeLimits(40.0, 1000.0, math.radians(8.0), math.radians(5.0), 200.0, (200.0, 1000.0, 1900.0, 2100.0))
    plan = plan_mission("A", w, w, _flat(), lim, _settings(w[0]))
    assert any("climb-out loiter: leaves the flyable area" in p for p in plan.problems)
    np.testing.assert_array_equal(plan.mission.phase("enroute").xyz_m, w)


def test_a_loiter_above_climbs_at_the_limit_then_turns_once_level():
    from planner.path.mission import loiter_climbing

    climb = math.degrees(math.atan(0.1))               # 1 m up per 10 m along
    ring = loiter_climbing([0.0, 0.0, 300.0], 100.0, [100.0, 0.0, 200.0], climb, 5.0)
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(ring[:, :2], axis=0).T))]
    # 100 m up: 1000 m of circle climbing, then one whole level turn (12 chords of 2 pi 100 m)
    np.testing.assert_allclose(ring[:, 2], np.minimum(200.0 + 0.1 * s, 300.0), atol=1e-9)
    turns = 1.0 + 1000.0 / (2 * math.pi * 100.0)
    n = math.ceil(12 * turns)                          # chords, each 2 R sin(half its angle)
    assert len(ring) == n + 1 and s[-1] == pytest.approx(n * 200.0 * math.sin(math.pi * turns / n), rel=1e-12)
    np.testing.assert_allclose(np.hypot(ring[:, 0], ring[:, 1]), 100.0, atol=1e-9)
    # level: one turn at its altitude
    flat = loiter_climbing([0.0, 0.0, 200.0], 100.0, [100.0, 0.0, 200.0], climb, 5.0)
    assert len(flat) == 13 and np.all(flat[:, 2] == 200.0)
