"""The legs-and-turns path through waypoints: tangent arcs of the given radius, geometry by hand."""
import math

import numpy as np
import pytest

from flightcheck.legs import turn_path


def headings(p):
    d = np.diff(p[:, :2], axis=0)
    return np.arctan2(d[:, 0], d[:, 1])


def test_right_angle_corner_is_a_quarter_circle_tangent_to_both_legs():
    # North 1000 m, then east 1000 m; R = 100 m: the turn starts 100 m before the corner (tan 45
    # deg = 1) on a circle centred at (100, 900), and its midpoint lies R (sqrt(2) - 1) = 41.4 m
    # inside the corner.
    w = np.array([[0.0, 0.0, 100.0], [0.0, 1000.0, 200.0], [1000.0, 1000.0, 200.0]])
    p = turn_path(w, 100.0, spacing_m=5.0)
    assert np.allclose(p[0], w[0]) and np.allclose(p[-1], w[-1])
    on_arc = (p[:, 1] > 900.0 + 1e-9) & (p[:, 0] < 100.0 - 1e-9)
    r = np.hypot(p[on_arc, 0] - 100.0, p[on_arc, 1] - 900.0)
    assert r == pytest.approx(100.0, abs=1e-9)
    assert np.min(np.hypot(p[:, 0], p[:, 1] - 1000.0)) == pytest.approx(100.0 * (math.sqrt(2) - 1), abs=0.1)
    # Heading changes smoothly (at most 5 m / 100 m rad per sample), 90 deg in all, to the right.
    dh = np.diff(np.unwrap(headings(p)))
    assert np.max(np.abs(dh)) <= 5.0 / 100.0 + 1e-9
    assert np.sum(dh) == pytest.approx(math.pi / 2, abs=1e-9)
    # Heights: linear along the first leg, level on the second.
    first = p[:, 1] <= 900.0
    assert p[first, 2] == pytest.approx(100.0 + 0.1 * p[first, 1], abs=1e-9)
    assert p[p[:, 0] >= 100.0, 2] == pytest.approx(200.0, abs=1e-9)


def test_short_legs_shrink_the_radius_and_straight_corners_stay():
    # A 90 deg corner between 100 m legs: the tangent distance can be at most 50 m, so R = 50 m.
    w = np.array([[0.0, 0.0, 0.0], [0.0, 100.0, 0.0], [100.0, 100.0, 0.0]])
    p = turn_path(w, 500.0, spacing_m=2.0)
    assert np.min(np.hypot(p[:, 0], p[:, 1] - 100.0)) == pytest.approx(50.0 * (math.sqrt(2) - 1), abs=0.05)
    line = np.array([[0.0, 0.0, 0.0], [0.0, 50.0, 5.0], [0.0, 100.0, 10.0]])
    q = turn_path(line, 100.0)
    assert np.allclose(q[:, 0], 0.0) and np.allclose(q[:, 2], 0.1 * q[:, 1])


def test_a_waypoint_without_heading_change_keeps_its_height():
    # Guards a bug that dropped collinear waypoints: on a straight diagonal the legs' heights
    # changed at the waypoint (a descent steepening), and the flown legs cut 18 m under it.
    w = np.array([[0.0, 0.0, 500.0], [1000.0, 1000.0, 480.0], [2000.0, 2000.0, 400.0]])
    p = turn_path(w, 100.0, spacing_m=10.0)
    at = np.flatnonzero(np.all(np.isclose(p, w[1]), axis=1))
    assert len(at) >= 1
    s = np.hypot(p[:, 0], p[:, 1])
    expected = np.interp(s, np.hypot(w[:, 0], w[:, 1]), w[:, 2])
    assert p[:, 2] == pytest.approx(expected, abs=1e-9)


def test_calm_flight_of_a_mission_tracks_the_planned_curve(envelope, flat):
    # Issue 9's calm-air target (cross-track RMS <= 0.6 m, vertical <= 0.5 m against the planned
    # curve) on a curve like the built-ins' (an S over flat ground, bends of 380 m radius,
    # climbing and descending 20 m): the mission's waypoints at the default tolerance flown as
    # legs and 150 m turns.  The chords at the former 2.5 m default fail it (1.6 m, as the
    # built-ins did): the legs' own distance from the curve was most of the error.
    from flightcheck import FlightConfig, fly
    from planner.scenario.run_tables import ExportSpec
    from planner.limits import WaypointLimits
    from planner.path.waypoints import legs_within, waypoints_for

    s = np.linspace(0.0, 3000.0, 301)
    curve = np.c_[s, 150.0 * np.sin(2 * math.pi * s / 1500.0), 300.0 + 20.0 * np.sin(2 * math.pi * s / 3000.0)]
    wp = waypoints_for(curve, flat, WaypointLimits(ExportSpec().tolerance_m(5.0), 20.0, 1000.0, 150.0))
    assert wp.ok and len(wp.xyz_m) > 2
    config = FlightConfig(clearance_margin_m=20.0, waypoint_turn_radius_m=150.0)
    r = fly(wp.xyz_m, flat, config, envelope, reference_xyz_m=curve)
    assert r.reached_goal and r.flown_feasible
    assert r.xtrack_rms_m <= 0.6 and r.vertical_rms_m <= 0.5
    old = fly(legs_within(curve, 2.5, fit=0.0)[1], flat, config, envelope, reference_xyz_m=curve)
    assert old.xtrack_rms_m > 1.0
