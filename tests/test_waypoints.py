"""Waypoints (planner.path.waypoints): fewest points within tolerance, and the exact re-check."""

import math

import numpy as np
import pytest

from planner.terrain.grid import flat_terrain, terrain_from_grid
from planner.evaluate import kernels
from planner.limits import WaypointLimits
from planner.path.waypoints import (deviations_m, fillet_radius_m, fit_legs, legs_within, simplify,
                              waypoints_for)


def _arc(radius_m, angle_rad, n, z_m=100.0):
    th = np.linspace(0.0, angle_rad, n)
    return np.c_[radius_m * np.sin(th), radius_m * (1 - np.cos(th)), np.full(n, z_m)]


def test_straight_line_is_two_waypoints():
    track = np.c_[np.linspace(0, 3000, 301), np.linspace(0, 1000, 301), np.linspace(200, 260, 301)]
    assert simplify(track, 0.01).tolist() == [0, 300]


def test_arc_needs_about_the_chord_count_of_its_sagitta():
    # A chord of a circle of radius R with sagitta t spans 2 acos(1 - t / R) of arc: a half circle
    # of R = 200 m within t = 2 m needs at least ceil(pi / 0.2834) = 12 legs (13 waypoints).
    track = _arc(200.0, math.pi, 629)  # ~1 m apart
    idx = simplify(track, 2.0)
    assert len(idx) - 1 in (12, 13)
    assert idx[0] == 0 and idx[-1] == len(track) - 1
    worst = max(deviations_m(track, i, j).max() for i, j in zip(idx[:-1], idx[1:]))
    assert worst <= 2.0


def test_fillet_radius_of_a_square_corner_and_of_straight_legs():
    # One 90 deg turn between legs of 300 m and 100 m: the arc needs R tan(45 deg) = R of half
    # the shorter leg, so R = 50 m; a 60 deg turn there: 50 / tan(30 deg) = 86.6 m; no turn at
    # all: unlimited.
    corner = np.array([[0.0, 0.0, 0.0], [0.0, 300.0, 0.0], [100.0, 300.0, 0.0]])
    assert fillet_radius_m(corner) == pytest.approx(50.0)
    s60 = np.array([[0.0, 0.0, 0.0], [0.0, 300.0, 0.0], [100.0 * np.sin(np.pi / 3), 300 + 50.0, 0.0]])
    assert fillet_radius_m(s60) == pytest.approx(50.0 / np.tan(np.pi / 6))
    assert fillet_radius_m(np.array([[0.0, 0, 0], [0, 100, 0], [0, 300, 0]])) == math.inf


def test_recheck_reports_clearance_ceiling_climb_and_turn():
    # A ridge 50 m high between two waypoints 30 m above the ground: the legs cut it.
    x = np.linspace(0.0, 1000.0, 101)
    ridge = terrain_from_grid(x, x, np.tile(np.where(np.abs(x - 500) < 20, 50.0, 0.0), (101, 1)))
    track = np.c_[np.linspace(100, 900, 81), np.full(81, 500.0), np.full(81, 30.0)]
    wp = waypoints_for(track, ridge, WaypointLimits(1.0, 10.0, 500.0))
    assert wp.n_waypoints == 2 and wp.min_clearance_m == pytest.approx(-20.0)
    assert wp.problems == ("clearance -20.00 m < margin 10 m",)
    assert wp.tolerance_m == 1.0          # halving did not help: the configured tolerance's legs
    steep = np.c_[np.zeros(11), np.linspace(0, 100, 11), np.linspace(0, 20, 11)]  # 11.3 deg
    wp = waypoints_for(steep + [0, 0, 100], flat_terrain(0.0), WaypointLimits(1.0, 10.0, 110.0, 0, 10, 0))
    assert set(wp.problems) == {"altitude 120.00 m > ceiling 110 m", "climb 11.31 deg > 10 deg"}


def test_tolerance_is_halved_until_the_clearance_holds():
    # A track 11 m above a sine-shaped hill (margin 10 m): legs of the crest sag below the curve,
    # so 5 m and 2.5 m break the margin; at 1.25 m the fitted legs keep it (they straddle the
    # crest: 10.21 m), where the chords of the same breaks would not (9.71 m).
    x = np.linspace(0.0, 1000.0, 101)
    hill = 100.0 * np.sin(np.pi * x / 1000.0)
    terrain = terrain_from_grid(x, np.linspace(-500, 500, 11), np.tile(hill, (11, 1)))
    xs = np.linspace(0.0, 1000.0, 1001)
    track = np.c_[xs, np.zeros_like(xs), 11.0 + 100.0 * np.sin(np.pi * xs / 1000.0)]
    first = waypoints_for(track, terrain, WaypointLimits(5.0, 10.0, 500.0, 0, 0, 0))
    assert first.ok and first.tolerance_m == 1.25
    assert first.min_clearance_m == pytest.approx(10.21, abs=0.01) and first.max_deviation_m <= 1.25
    assert first.n_waypoints > len(simplify(track, 5.0))
    _idx, chords, _dev = legs_within(track, 1.25, fit=0.0)
    assert kernels.min_clearance(chords[None], terrain.x_m, terrain.y_m, terrain.z_m)[0] == pytest.approx(9.71, abs=0.01)


def test_fitted_legs_of_a_line_are_its_chords():
    # A straight line is its own least-squares polyline, whatever the breaks.
    track = np.c_[np.linspace(0, 3000, 301), np.linspace(0, 1000, 301), np.linspace(200, 260, 301)]
    idx = np.array([0, 40, 170, 300])
    assert fit_legs(track, idx) == pytest.approx(track[idx], abs=1e-9)


def test_fitted_legs_straddle_an_arc():
    # Chords of an arc lie wholly inside it (RMS distance sqrt(8/15) = 0.73 of the sagitta for a
    # parabola-like sag); the least-squares legs move the waypoints outside the circle so the
    # curve crosses each leg: the RMS falls to ~0.3 of the sagitta (0.41 x the chords'), with the
    # same waypoints, start and goal kept, still within the tolerance; a level arc stays level.
    radius = 200.0
    track = _arc(radius, math.pi, 629)
    idx, fitted, dev = legs_within(track, 2.0)
    _, chords, chord_dev = legs_within(track, 2.0, fit=0.0)
    assert len(fitted) == len(chords) and np.all(fitted[[0, -1]] == track[[0, -1]])
    assert dev <= 2.0 and chord_dev <= 2.0
    inner = np.hypot(fitted[1:-1, 0], fitted[1:-1, 1] - radius)
    assert np.all(inner > radius) and np.all(fitted[:, 2] == 100.0)

    def rms_to(xyz):
        dense = np.concatenate([a + (b - a) * np.linspace(0, 1, 200)[:, None] for a, b in zip(xyz[:-1], xyz[1:])])
        return np.sqrt(np.mean((np.hypot(dense[:, 0], dense[:, 1] - radius) - radius) ** 2))

    assert rms_to(fitted) < 0.5 * rms_to(chords)


def test_turn_check_allows_the_chords_of_a_circle_at_the_limit():
    # Chords of an arc of R = 150 m within t leave fillets of about R - t: an arc that meets a
    # 150 m limit keeps its waypoints (the check asks for 150 m - t).
    track = _arc(150.0, math.pi / 2, 300)
    wp = waypoints_for(track, flat_terrain(0.0), WaypointLimits(5.0, 10.0, 500.0, min_turn_radius_m=150.0))
    assert wp.ok and wp.tolerance_m == 5.0
    assert 150.0 - 5.0 <= wp.fillet_radius_m < 150.0
    assert wp.max_deviation_m <= 5.0


def test_legs_keep_the_autopilots_share_of_the_allowance():
    # Calm 5 m: legs within 1 m of the curve (the default tolerance, below the legs' 2.5 m share)
    # and 2.5 m above terrain + margin (half); a 12 m allowance (turbulence) is the autopilot's
    # beyond the legs' 2.5 m: legs keep 9.5 m; a 1.5 m allowance: tolerance and keep are half.
    from types import SimpleNamespace

    from planner.limits import planned_limits, waypoint_limits
    from planner.scenario.run_tables import ExportSpec
    from planner.scenario.sky_tables import AircraftSpec, WindSpec
    from planner.scenario.tables import ConstraintSpec

    def limits(c):
        flat = SimpleNamespace(z_min_m=0.0, z_max_m=100.0)
        return waypoint_limits(planned_limits(c, AircraftSpec(), WindSpec(), flat), ExportSpec())

    for allowance, tolerance, keep in ((5.0, 1.0, 2.5), (2.0, 1.0, 1.0), (12.0, 1.0, 9.5), (1.5, 0.75, 0.75)):
        c = ConstraintSpec(ceiling_m=500.0, clearance_margin_m=30.0, tracking_allowance_m=allowance)
        lim = limits(c)
        assert (lim.tolerance_m, lim.clearance_margin_m, lim.ceiling_m) == (tolerance, 30.0 + keep, 500.0 - keep)
    # A smaller allowance above the terrain than below the ceiling: each side keeps its own.
    c = ConstraintSpec(ceiling_m=600.0, clearance_margin_m=30.0, tracking_allowance_m=17.9, clearance_allowance_m=11.4)
    lim = limits(c)
    assert (lim.tolerance_m, lim.clearance_margin_m, lim.ceiling_m) == pytest.approx((1.0, 38.9, 584.6))


def test_turn_check_at_the_radius_limit_does_not_halve_to_the_end():
    # A planned curve rides the radius limit a little inside it (a 10 m track of the B-spline:
    # 168.2 m against 169.1 m on paper-p1).  Here a half circle of 149.6 m, limit 150 m, tolerance
    # 1 m.  Fillets of legs within t come out about R - t: the check asks 150 - 1 = 149 m whatever
    # the halving, so one halving (t = 0.5 m) holds; asking 150 - t of the halved t failed at
    # every tolerance (R - t < 150 - t) and left 47 waypoints at t = 0.125 m with the problem.
    radius = 149.6
    track = _arc(radius, math.pi, int(radius * math.pi / 10.0) + 1)      # ~10 m apart
    wp = waypoints_for(track, flat_terrain(0.0), WaypointLimits(1.0, 10.0, 500.0, min_turn_radius_m=150.0))
    assert wp.ok and wp.tolerance_m >= 0.5
    assert wp.fillet_radius_m >= 150.0 - 1.0 and wp.max_deviation_m <= wp.tolerance_m
    assert wp.n_waypoints < len(simplify(track, 0.125))


def test_evened_removes_a_short_leg_in_a_bend():
    # Breaks every 80 m along an arc of R = 300 m (sagitta 80^2 / 8R = 2.7 m, tolerance 3 m) and
    # one 2 m leg after the second break: its two turns (~8 deg) share 2 m, a fillet of 15 m where
    # equal legs give R cos(a / 2) = 297 m.  Evening drops the extra break (the leg over it is within
    # the tolerance), moving a neighbour where that evens the legs: the fillets are at least the
    # 250 m asked for, at most those of equal chords.
    from planner.path.waypoints import evened

    radius = 300.0
    track = _arc(radius, 400.0 / radius, 201)                # 2 m apart, 400 m of arc
    even = np.arange(0, 201, 40)
    short = np.sort(np.r_[even, 81])
    assert fillet_radius_m(track[short]) < 20.0
    idx = evened(track, short, 3.0, 250.0)
    assert len(idx) == len(even) and idx[0] == 0 and idx[-1] == 200
    assert 250.0 <= fillet_radius_m(track[idx]) <= radius * math.cos(40.0 / radius) + 1e-9
    assert max(deviations_m(track, i, j).max() for i, j in zip(idx[:-1], idx[1:])) <= 3.0


def test_a_gentle_profile_whose_whole_fit_leaves_the_tolerance_gets_part_of_its_heights_fit():
    # 20 km level in plan with four gentle humps and dips: the chords sag within 1 m, the whole
    # least-squares fit (heights too) leaves 1 m somewhere, so the waypoints used to keep the
    # chords' heights (Jacksboro A: 0.68 m RMS below the curve); now they go the largest part of
    # the way to the fit that stays within the tolerance, and sag less.
    s = np.arange(0.0, 20000.0, 10.0)
    z = 500.0 + sum(a * np.exp(-((s - c) / w) ** 2) for c, w, a in
                    ((9717, 3613, 34.7), (7156, 2500, -14.3), (11886, 1683, -8.7), (17805, 1295, 9.9)))
    track = np.c_[s, 0.0 * s, z]
    _, chords, _ = legs_within(track, 1.0, fit=0.0)
    # legs_within gives the chords back when the moved legs leave the tolerance
    assert np.all(legs_within(track, 1.0, fit=1.0, fit_heights=True)[1] == chords)
    wp = waypoints_for(track, flat_terrain(0.0, half_size_m=30000.0), WaypointLimits(1.0, 10.0, 1000.0))
    assert wp.ok and wp.max_deviation_m <= 1.0 and len(wp.xyz_m) == len(chords)

    def vertical_rms(xyz):
        return np.sqrt(np.mean((np.interp(s, xyz[:, 0], xyz[:, 2]) - z) ** 2))

    assert not np.all(wp.xyz_m[:, 2] == chords[:, 2])
    # between the chords (0.59 m) and the whole fit, which leaves the tolerance: 0.49 m
    whole = fit_legs(track, simplify(track, 1.0))
    assert vertical_rms(whole) < vertical_rms(wp.xyz_m) < vertical_rms(chords)
