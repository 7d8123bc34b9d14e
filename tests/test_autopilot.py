"""Guidance geometry on known curves, and the control laws' signs, without JSBSim."""
import math

import numpy as np
import pytest

from flightcheck.autopilot import Autopilot, AutopilotGains, ControlDerivatives, PathTrack


def circle(radius, n=400, turns=1.0):
    th = np.linspace(0.0, 2 * math.pi * turns, n)
    return np.c_[radius * np.sin(th), radius * np.cos(th) - radius, np.full_like(th, 100.0)]


def test_straight_line_length_and_cross_track_sign():
    track = PathTrack(np.c_[np.linspace(0, 300, 31), np.linspace(0, 400, 31), np.full(31, 50.0)])
    assert track.length_m == pytest.approx(500.0)
    # Heading 36.87 deg; a point 10 m to the right of the track (direction (0.8, -0.6)).
    k, s, e = track.project(150.0 + 8.0, 200.0 - 6.0, 0)
    assert s == pytest.approx(250.0) and e == pytest.approx(10.0)
    assert track.at(k, s)[0] == pytest.approx(math.atan2(3, 4))


def test_circle_curvature_is_one_over_radius():
    track = PathTrack(circle(250.0))
    assert track.length_m == pytest.approx(2 * math.pi * 250.0, rel=1e-4)
    kappas = [track.curvature(s, 0) for s in np.linspace(50.0, 1400.0, 20)]
    assert kappas == pytest.approx(np.full(20, 1.0 / 250.0), rel=1e-3)   # clockwise = right turn


def test_slope_and_planned_height():
    s = np.linspace(0.0, 1000.0, 11)
    track = PathTrack(np.c_[s, 0 * s, 100.0 + 0.1 * s])
    k, along, _e = track.project(555.0, 3.0, 0)
    _heading, z, slope = track.at(k, along)
    assert z == pytest.approx(155.5) and slope == pytest.approx(0.1)


def test_reference_is_clamped_to_the_path_ends():
    # Guards the runaway "planned height" after an overshoot: the last slope (0.1) used to be
    # extrapolated, 200 m past the goal giving 20 m of fictitious climb.
    s = np.linspace(0.0, 1000.0, 11)
    track = PathTrack(np.c_[0 * s, s, 100.0 + 0.1 * s])        # northbound, goal (0, 1000, 200)
    k, along, e = track.project(30.0, 1200.0, 9)
    _heading, z, slope = track.at(k, along)
    assert z == pytest.approx(200.0) and slope == 0.0
    assert track.clamp(along) == pytest.approx(1000.0)
    # Distance to the path is the distance to the goal, hypot(30, 200), not 30 to the extension.
    assert track.offset(along, e) == pytest.approx(math.hypot(30.0, 200.0))
    k, along, e = track.project(-40.0, -30.0, 0)
    assert track.at(k, along)[1] == pytest.approx(100.0)
    assert track.offset(along, e) == pytest.approx(-50.0)       # left of track, 50 m from start


def test_mean_curvature_is_the_heading_turned_over_the_length():
    # A 250 m circle sampled at 400 points: 1 / 250 anywhere inside it.
    track = PathTrack(circle(250.0))
    assert track.mean_curvature(300.0, 340.0, 0) == pytest.approx(1 / 250.0, rel=1e-3)
    # 200 m north, then a quarter circle of 100 m radius to the east (157 m), 5 m samples: over
    # [150, 250] half the window is straight, so the mean is half the arc's 1 / 100.
    s = np.arange(0.0, 200.0, 5.0)
    th = np.linspace(0.0, 0.5 * math.pi, 32)
    arc = np.c_[100.0 - 100.0 * np.cos(th), 200.0 + 100.0 * np.sin(th)]
    track = PathTrack(np.c_[np.r_[0 * s, arc[:, 0]], np.r_[s, arc[:, 1]], np.full(len(s) + 32, 50.0)])
    assert track.mean_curvature(150.0, 250.0, 0) == pytest.approx(0.5 / 100.0, rel=0.03)
    # The whole path turned a quarter (right, positive); the window never leaves [0, L].
    assert track.turned(track.length_m + 50.0, 0)[0] == pytest.approx(0.5 * math.pi, rel=1e-6)
    assert track.turned(-10.0, 0)[0] == 0.0


def _autopilot(path):
    d = ControlDerivatives(50.0, -20.0, -14.0, -4.6, -88.0, -9.6, -2.4, 29.0, 3.3)
    g = AutopilotGains(25.0, 0.06, 0.06, 0.0, 0.33, -0.33, 0.015, -0.001, d, math.radians(40.0),
                       math.radians(11.0), math.radians(-7.0))
    return Autopilot(PathTrack(path), g, 25.0)


def test_on_circle_commands_the_circle_bank():
    radius = 250.0
    ap = _autopilot(circle(radius))
    # On the path a quarter turn in (the curvature feed-forward's window then lies on the circle),
    # flying its tangent (south) at 25 m/s, wings at the circle's bank: aileron ~ trim.
    phi = math.atan(25.0**2 / (9.80665 * radius))
    ail, _ele, _rud, _thr = ap.step(0.05, radius, -radius, 100.0, 0.0, -25.0, 0.0, 25.0, phi, 0.06, 0.0, 0.0, 0.0, 0.06, 0.0)
    assert abs(ap.xtrack) < 0.05     # the 400-point polygon's chord, not the circle
    assert ail == pytest.approx(0.015, abs=0.02)


def test_right_of_track_turns_left_and_low_pitches_up():
    s = np.linspace(0.0, 1000.0, 11)
    ap = _autopilot(np.c_[0 * s, s, np.full_like(s, 100.0)])    # northbound line at 100 m
    ail, ele, _rud, thr = ap.step(0.05, 20.0, 100.0, 80.0, 0.0, 25.0, 0.0, 25.0, 0.0, 0.06, 0.0, 0.0, 0.0, 0.06, 0.0)
    assert ap.xtrack == pytest.approx(20.0) and ap.vertical_err == pytest.approx(-20.0)
    assert ail < 0.015 - 0.05        # roll left (positive aileron rolls right)
    assert ele < -0.33 - 0.05        # nose up (positive elevator is nose down)
    assert thr > 0.33                # climbing needs energy


def test_compiled_laws_equal_the_interpreted_source():
    # The numba kernels against the same functions interpreted, open loop (no feedback to
    # amplify a last-bit difference): a climbing S-turn flown with states scattered around it,
    # through the clamps (bank, throttle, path angle), the anti-windup and past the goal.
    th = np.linspace(0.0, 2.0 * math.pi, 200)
    path = np.c_[300.0 * np.sin(th), 100.0 * th, 100.0 + 10.0 * th]
    rng = np.random.default_rng(5)
    fast, slow = _autopilot(path), Autopilot(PathTrack(path), _autopilot(path).g, 25.0, compiled=False)
    for i in range(600):
        u = min(i / 500.0, 1.1)             # the last 100 beyond the goal
        j = min(int(u * 199), 199)
        x, y, z = path[j] + rng.normal(0.0, [30.0, 30.0, 15.0])
        args = (0.05, x, y, z, *rng.normal([0.0, 25.0, 0.0], [8.0, 8.0, 3.0]), rng.uniform(15.0, 35.0),
                *rng.normal(0.0, [0.5, 0.1, 0.3, 0.2, 0.1]), rng.normal(0.06, 0.05), rng.normal(0.0, 0.05))
        assert fast.step(*args) == pytest.approx(slow.step(*args), rel=1e-12, abs=1e-12)
        assert fast.state == pytest.approx(slow.state, rel=1e-12, abs=1e-12, nan_ok=True)
    assert fast.k == slow.k == 198 and fast.along == pytest.approx(slow.along)
    assert np.all(fast.state[6:10] == slow.state[6:10]) and np.any(fast.state[6:10] != 0.0)   # saturated
