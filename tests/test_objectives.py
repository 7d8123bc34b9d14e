"""Objectives and constraints against plain loops and hand-made geometry."""

import numpy as np
import pytest

from planner.evaluate import kernels
from planner.evaluate.objectives import Evaluator
from planner.scenario.load import scenario_from_dict
from planner.terrain.grid import terrain_from_grid


def _scenario(**over):
    d = {
        "name": "tiny",
        "terrain": {"kind": "analytic", "nx": 6, "ny": 5, "extent_x_m": 1000.0, "extent_y_m": 800.0,
                    "vertical_scale_m": 40.0, "vertical_offset_m": 100.0},
        "path": {"start_m": [50.0, 400.0, 300.0], "goal_m": [950.0, 400.0, 300.0],
                 "free_control_points": 3, "order": 4, "n_line": 12, "r_safe_m": 7.0,
                 "risk_model": "paper"},
        "constraints": {"ceiling_m": 600.0, "clearance_margin_m": 20.0},
    }
    for k, v in over.items():
        d.setdefault(k, {}).update(v)
    return scenario_from_dict(d)


def test_risk_equals_a_plain_double_loop():
    sc = _scenario()
    ev = Evaluator(sc)
    X = np.random.default_rng(3).uniform(ev.encoding.xl, ev.encoding.xu, (4, ev.n_var))
    line = ev.encoding.sample(X)
    nodes = sc.terrain.nodes_m()
    for p in range(4):
        ref = 0.0
        for i in range(line.shape[1]):
            for j in range(nodes.shape[0]):
                r = np.sqrt(sum((line[p, i, k] - nodes[j, k]) ** 2 for k in range(3)))
                ref += 1.0 / (r / 7.0) ** 2
        assert ev.evaluate(X[p : p + 1]).F[0, 1] == pytest.approx(ref, rel=1e-12)


def test_radius_risk_equals_a_plain_double_loop_over_the_nodes_within_the_radius():
    sc = _scenario(path={"risk_model": "radius", "risk_radius_m": 150.0, "start_m": [200.0, 400.0, 300.0],
                         "goal_m": [800.0, 400.0, 300.0]})
    ev = Evaluator(sc)
    assert sc.flyable_extent_m == (150.0, 850.0, 150.0, 650.0)
    X = np.random.default_rng(4).uniform(ev.encoding.xl, ev.encoding.xu, (3, ev.n_var))
    line, nodes = ev.encoding.sample(X), sc.terrain.nodes_m()
    for p in range(3):
        d = line[p, :, None, :] - nodes[None]
        near = np.hypot(d[..., 0], d[..., 1]) <= 150.0
        ref = np.sum(np.where(near, 49.0 / (d**2).sum(-1), 0.0))
        assert near.sum() > 0
        assert ev.evaluate(X[p]).F[0, 1] == pytest.approx(ref, rel=1e-12)


def test_padding_the_dem_beyond_the_buffer_leaves_f2_unchanged():
    # A path inside the flyable area sees complete terrain within its risk radius, so adding
    # terrain (of any height) outside the map changes nothing; the paper's sum over the whole map
    # grows, i.e. a path near the old edge looked safer only because the data ended.
    rng = np.random.default_rng(5)
    x = y = np.arange(0.0, 2001.0, 100.0)
    z = rng.uniform(0.0, 150.0, (y.size, x.size))
    pad = 6
    xp = yp = np.arange(-pad * 100.0, 2001.0 + pad * 100.0, 100.0)
    zp = rng.uniform(0.0, 150.0, (yp.size, xp.size))
    zp[pad:-pad, pad:-pad] = z
    path = {"start_m": [300.0, 300.0, 400.0], "goal_m": [1700.0, 1700.0, 400.0], "n_line": 40,
            "risk_radius_m": 250.0, "flyable_area": [250.0, 1750.0, 250.0, 1750.0]}
    X = np.random.default_rng(6).uniform([250, 250, 300], [1750, 1750, 500], (5, 5, 3)).reshape(5, 15)
    f2 = {}
    for name, grid in (("map", (x, y, z)), ("padded", (xp, yp, zp))):
        for model in ("radius", "paper"):
            sc = _grid_scenario(terrain_from_grid(*grid), path | {"risk_model": model})
            f2[name, model] = Evaluator(sc).evaluate(X).F[:, 1]
    np.testing.assert_allclose(f2["padded", "radius"], f2["map", "radius"], rtol=1e-12)
    assert np.all(f2["padded", "paper"] > 1.05 * f2["map", "paper"])


def _grid_scenario(terrain, path):
    import dataclasses
    base = scenario_from_dict({"name": "g", "terrain": {"kind": "analytic", "extent_x_m": 4000.0,
                                                        "extent_y_m": 4000.0},
                               "path": path, "constraints": {"ceiling_m": 900.0}})
    return dataclasses.replace(base, terrain=terrain)


def test_inverse_square_sums_handles_every_row_remainder():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-50, 50, (7, 3))
    for ny in range(1, 10):
        x, y = np.sort(rng.uniform(-100, 100, 3)), np.sort(rng.uniform(-100, 100, ny))
        z = rng.uniform(-100, 100, (ny, 3))
        xx, yy = np.meshgrid(x, y)
        nodes = np.column_stack([xx.ravel(), yy.ravel(), z.ravel()])
        ref = (1.0 / ((pts[:, None] - nodes[None]) ** 2).sum(-1)).sum(1)
        np.testing.assert_allclose(kernels.inverse_square_sums(pts, x, y, z, 1e-12), ref, rtol=1e-13)


def test_length_of_the_straight_path():
    sc = _scenario()
    ev = Evaluator(sc)
    X = np.linspace(sc.path.start_m, sc.path.goal_m, 5)[1:-1].ravel()[None]
    assert ev.evaluate(X).F[0, 0] == pytest.approx(900.0, rel=1e-12)


def _ridge_terrain():
    # Flat 0 m ground with a one-node-wide ridge of 100 m along x = 500 m.
    x = np.arange(0.0, 1001.0, 100.0)
    y = np.arange(0.0, 1001.0, 100.0)
    z = np.zeros((y.size, x.size))
    z[:, 5] = 100.0
    return terrain_from_grid(x, y, z)


def test_clearance_catches_a_ridge_between_samples():
    t = _ridge_terrain()
    # Two samples at x = 450 and 550 m, both 50 m above flat ground: the ridge top (100 m) sits
    # between them, so the polyline passes 50 m *below* it.
    path = np.array([[[450.0, 500.0, 50.0], [550.0, 500.0, 50.0]]])
    c = kernels.min_clearance(path, t.x_m, t.y_m, t.z_m)
    assert c[0] == pytest.approx(-50.0, abs=1e-12)
    assert float(t.height_m(450.0, 500.0)) == pytest.approx(50.0)  # the samples alone look fine


def test_clearance_finds_the_interior_minimum_of_a_saddle_cell():
    # One cell, z = x y / 100 on [0,100]^2 (bilinear), path z = 60 from (0,100) to (100,0):
    # terrain along it is s(1-s) * 100 -> max 25 at s = 0.5, so min clearance 35 m.
    t = terrain_from_grid([0.0, 100.0], [0.0, 100.0], [[0.0, 0.0], [0.0, 100.0]])
    path = np.array([[[0.0, 100.0, 60.0], [100.0, 0.0, 60.0]]])
    assert kernels.min_clearance(path, t.x_m, t.y_m, t.z_m)[0] == pytest.approx(35.0, abs=1e-12)
    # brute force along the segment agrees
    s = np.linspace(0, 1, 100001)
    brute = (60.0 - t.height_m(100 * s, 100 - 100 * s)).min()
    assert brute == pytest.approx(35.0, abs=1e-6)


def test_random_polylines_match_brute_force_clearance():
    rng = np.random.default_rng(1)
    x, y = np.linspace(0, 900, 10), np.linspace(0, 700, 8)
    t = terrain_from_grid(x, y, rng.uniform(0, 200, (8, 10)))
    paths = np.concatenate([rng.uniform([0, 0, 100], [900, 700, 300], (5, 6, 3))], axis=0)
    exact = kernels.min_clearance(paths, t.x_m, t.y_m, t.z_m)
    s = np.linspace(0, 1, 20001)[:, None]
    for p in range(5):
        seg = paths[p, :-1, None, :] + s[None] * np.diff(paths[p], axis=0)[:, None, :]
        brute = (seg[..., 2] - t.height_m(seg[..., 0], seg[..., 1])).min()
        assert exact[p] <= brute + 1e-9
        assert exact[p] == pytest.approx(brute, abs=0.05)


def test_constraints_have_the_right_sign():
    sc = _scenario()
    ev = Evaluator(sc)
    assert ev.constraint_names == ("clearance", "turn_angle", "ceiling", "extent", "self_crossing")
    start, goal = np.array(sc.path.start_m), np.array(sc.path.goal_m)
    straight = np.linspace(start, goal, 5)[1:-1]
    low = straight.copy()
    low[:, 2] = 0.0  # dives into the ground
    high = straight.copy()
    high[:, 2] = 900.0  # above the 600 m ceiling
    ev_ = ev.evaluate(np.stack([p.ravel() for p in (straight, low, high)]))
    G = ev_.G
    assert np.all(G[0] <= 0)
    assert G[1, 0] > 0 and G[2, 2] > 0
    # margin 20 m + default tracking allowance 5 m, scaled by the margin
    assert G[1, 0] == pytest.approx((25.0 - ev_.min_clearance_m[1]) / 20.0)
    assert G[2, 2] == pytest.approx((ev_.max_altitude_m[2] - 595.0) / 20.0)  # ceiling 600 - 5
    # an order-2 spline is its control polygon: a 300 m kink over 225 m turns far beyond 30 deg
    zigzag = straight.copy()
    zigzag[1, 1] += 300.0
    kinked = Evaluator(_scenario(path={"order": 2})).evaluate(zigzag.ravel()[None])
    assert kinked.min_turn_angle_deg[0] < 150.0 and kinked.G[0, 1] > 0
    assert ev_.min_turn_angle_deg[0] == pytest.approx(180.0)
    assert ev_.max_altitude_m[0] == pytest.approx(300.0)


def test_tracking_allowance_tightens_clearance_and_ceiling():
    start, goal = np.array([50.0, 400.0, 300.0]), np.array([950.0, 400.0, 300.0])
    X = np.linspace(start, goal, 5)[1:-1].ravel()[None]  # straight and level at 300 m
    for allowance in (0.0, 40.0, 100.0):
        sc = _scenario(constraints={"tracking_allowance_m": allowance, "ceiling_m": 400.0,
                                    "corridor_half_width_m": 25.0})   # default 5 x allowance: 500 m
        e = Evaluator(sc).evaluate(X)
        # planned ceiling = 400 - allowance; planned clearance = margin 20 + allowance
        assert e.G[0, 2] == pytest.approx((300.0 - (400.0 - allowance)) / 20.0)
        assert e.G[0, 0] == pytest.approx((20.0 + allowance - e.min_clearance_m[0]) / 20.0)


def test_envelope_constraints_switch_on():
    sc = _scenario(constraints={"min_turn_radius_m": 100.0, "max_climb_angle_deg": 10.0,
                                "max_descent_angle_deg": 10.0})
    ev = Evaluator(sc)
    assert ev.constraint_names[-3:] == ("turn_radius", "climb_angle", "descent_angle")
    start, goal = np.array(sc.path.start_m), np.array(sc.path.goal_m)
    e = ev.evaluate(np.linspace(start, goal, 5)[1:-1].ravel()[None])
    assert np.all(e.G[0] <= 0) and e.max_climb_angle_deg[0] == pytest.approx(0.0, abs=1e-9)
    steep = np.linspace(start, goal, 5)[1:-1]
    steep[1, 2] = 590.0  # 290 m up over ~225 m: far beyond 10 degrees
    e = ev.evaluate(steep.ravel()[None])
    assert e.G[0, ev.constraint_names.index("climb_angle")] > 0
    assert e.G[0, ev.constraint_names.index("descent_angle")] > 0


def test_turn_radius_catches_a_track_that_doubles_back():
    # Free control points on the start-goal line but doubling back (x: 300, 700, 250): the curve
    # stays on y = 400 and its speed passes through zero where it reverses, a cusp whose
    # analytic curvature is 0/0 -- seen on a planned path that then diverged in flight.
    sc = _scenario(constraints={"min_turn_radius_m": 100.0})
    ev = Evaluator(sc)
    X = np.array([[300.0, 400.0, 300.0, 700.0, 400.0, 300.0, 250.0, 400.0, 300.0]])
    e = ev.evaluate(X)
    assert e.min_turn_radius_m[0] < 10.0
    assert e.G[0, ev.constraint_names.index("turn_radius")] > 0
    # a gentle arc is not penalised: its discrete and analytic curvature agree
    arc = np.array([[300.0, 500.0, 300.0, 500.0, 550.0, 300.0, 700.0, 500.0, 300.0]])
    d, d1, d2 = ev.encoding.sample_dense(arc)
    from planner.path.bspline import horizontal_curvature
    analytic = horizontal_curvature(d1, d2).max()
    assert 1.0 / ev.evaluate(arc).min_turn_radius_m[0] == pytest.approx(analytic, rel=0.02)


def test_evaluation_shapes_and_determinism():
    sc = _scenario()
    ev = Evaluator(sc)
    X = np.random.default_rng(2).uniform(ev.encoding.xl, ev.encoding.xu, (9, ev.n_var))
    a, b = ev.evaluate(X), ev.evaluate(X)
    assert a.F.shape == (9, 2) and a.G.shape == (9, 5) and a.min_clearance_m.shape == (9,)
    np.testing.assert_array_equal(a.F, b.F)
    np.testing.assert_array_equal(a.G, b.G)
    # single-path calls give the same numbers as the batch
    np.testing.assert_allclose(ev.evaluate(X[3]).F[0], a.F[3], rtol=1e-14)


def test_a_self_crossing_ground_track_is_infeasible_unless_loops_are_allowed():
    # order 2: the curve is its control polygon.  Start (50, 400) -> (600, 400) -> (600, 600)
    # -> (400, 600) -> (400, 200) -> goal (950, 400): the leg down x = 400 crosses the first leg
    # at (400, 400), one crossing; the same points reordered to go round without crossing are fine.
    loop = np.array([[600.0, 400.0, 300.0, 600.0, 600.0, 300.0, 400.0, 600.0, 300.0,
                      400.0, 200.0, 300.0]])
    sc = _scenario(path={"order": 2, "free_control_points": 4, "n_line": 200})
    ev = Evaluator(sc)
    k = ev.constraint_names.index("self_crossing")
    e = ev.evaluate(loop)
    assert e.G[0, k] == 1.0 and not e.feasible[0]
    detour = np.array([[300.0, 200.0, 300.0, 500.0, 200.0, 300.0, 700.0, 600.0, 300.0,
                        800.0, 600.0, 300.0]])
    assert ev.evaluate(detour).G[0, k] == 0.0
    free = Evaluator(_scenario(path={"order": 2, "free_control_points": 4, "n_line": 200,
                                     "allow_loops": True}))
    assert "self_crossing" not in free.constraint_names
    # a figure of eight crosses once, two loops twice (kernel on hand-made polylines)
    eight = np.array([[[0, 0, 0], [1, 1, 0], [1, 0, 0], [0, 1, 0], [0, 0.5, 0]]], float)
    assert kernels.self_crossings(eight)[0] == 1.0
    twice = np.array([[[0, 0, 0], [4, 0, 0], [3, 1, 0], [3, -1, 0], [1, -1, 0], [1, 1, 0], [0, 2, 0]]], float)
    assert kernels.self_crossings(twice)[0] == 2.0


def test_envelope_limits_left_to_the_workflow_count_as_off():
    import dataclasses
    sc = _scenario(constraints={"min_turn_radius_m": 100.0})
    undecided = dataclasses.replace(sc, constraints=dataclasses.replace(sc.constraints, min_turn_radius_m=0.0))
    object.__setattr__(undecided.constraints, "min_turn_radius_m", None)  # as the workflow sees it
    assert "turn_radius" not in Evaluator(undecided).constraint_names


def test_bounded_clearance_is_the_exact_minimum():
    # The bounds only decide which segments are examined; the minimum is the exact kernel's, on
    # rough terrain and on paths that graze it (to rounding: a sample on a grid line may be
    # evaluated in either neighbouring cell).
    from planner.evaluate.clearance import clearance_bounds
    from planner.evaluate.objectives import max_terrain_slope
    rng = np.random.default_rng(7)
    x, y = np.linspace(0, 900, 10), np.linspace(0, 700, 8)
    t = terrain_from_grid(x, y, rng.uniform(0, 200, (8, 10)))
    slope = max_terrain_slope(t)
    gx, gy = t.gradient(rng.uniform(0, 900, 5000), rng.uniform(0, 700, 5000))
    assert np.hypot(gx, gy).max() <= slope + 1e-12
    s = np.linspace(0.0, 1.0, 60)[None, :, None]
    a, b = rng.uniform([0, 0, 150], [900, 700, 260], (2, 40, 1, 3))
    paths = a + s * (b - a)  # straight lines, many through the terrain
    exact = kernels.min_clearance(paths, t.x_m, t.y_m, t.z_m)
    got = kernels.min_clearance_bounded(paths, t.x_m, t.y_m, t.z_m, *clearance_bounds(t.x_m, t.y_m, t.z_m))
    np.testing.assert_allclose(got, exact, rtol=0, atol=1e-9)
    # a ridge between two samples is still found
    r = _ridge_terrain()
    path = np.array([[[450.0, 500.0, 50.0], [550.0, 500.0, 50.0]]])
    got = kernels.min_clearance_bounded(path, r.x_m, r.y_m, r.z_m, *clearance_bounds(r.x_m, r.y_m, r.z_m))
    assert got[0] == pytest.approx(-50.0)


def test_evaluation_matches_the_reference_evaluation():
    # the fused kernels against the previous implementation, kept in tests/kernels_reference.py
    from kernels_reference import evaluate_reference
    sc = _scenario(constraints={"min_turn_radius_m": 100.0, "max_climb_angle_deg": 10.0,
                                "max_descent_angle_deg": 10.0})
    ev = Evaluator(sc)
    X = np.random.default_rng(9).uniform(ev.encoding.xl, ev.encoding.xu, (60, ev.n_var))
    got, ref = ev.evaluate(X), evaluate_reference(ev, X)
    for field in ("F", "G", "min_clearance_m", "min_turn_angle_deg", "max_altitude_m",
                  "min_turn_radius_m", "max_climb_angle_deg", "max_descent_angle_deg"):
        np.testing.assert_allclose(getattr(got, field), getattr(ref, field), rtol=1e-9, atol=1e-9,
                                   err_msg=field)


def test_line_metrics_match_numpy():
    from planner.path.bspline import polyline_length, turn_angles_deg
    line = np.random.default_rng(8).uniform(0, 1000, (6, 30, 3))
    line[0, 5] = line[0, 4]  # a zero-length segment counts as straight
    got = kernels.line_metrics(line)
    np.testing.assert_allclose(got[:, 0], polyline_length(line), rtol=1e-12)
    np.testing.assert_allclose(got[:, 1], turn_angles_deg(line).min(axis=1), rtol=1e-12)


def test_feasible_means_every_constraint_met():
    from planner.evaluate.objectives import feasible

    G = np.array([[0.0, -1.0], [1e-12, -5.0], [-1.0, np.nan], [-0.0, -0.0]])
    assert feasible(G).tolist() == [True, False, False, True]
    assert feasible(np.zeros((3, 0))).tolist() == [True] * 3        # no constraints: every row
    assert feasible(np.zeros((0, 4))).shape == (0,)


def test_end_turn_measures_the_goal_loiter_circle_outside_the_planned_area_and_below_the_clearance():
    # the goal 50 m inside the east side of the planned box; a 200 m loiter circle after it, 200 m
    # over the analytic terrain (at most 140 m high): only the area binds
    sc = _scenario(path={"goal_m": [900.0, 400.0, 300.0]}, mission={"flight": "whole", "loiter_radius_m": 200.0})
    ev = Evaluator(sc)
    assert ev.constraint_names[-1] == "end_turn" and ev.end_loiter_radius_m == 200.0
    x0, x1, y0, y1 = sc.planned_extent_m
    goal = np.array([[900.0, 400.0, 300.0]] * 3)
    heading = np.array([[1.0, 0.0], [0.0, 1.0], [np.cos(np.pi / 6), np.sin(np.pi / 6)]])
    out = ev.end_turn_m(goal, heading)
    # heading east at the edge: either circle reaches 200 m east of the goal
    assert out[0] == pytest.approx(900.0 + 200.0 - x1)
    # heading north along it: the circle centred 200 m west spans x 500..900, y 200..600
    assert out[1] == pytest.approx(max(x0 - 500.0, 600.0 - y1, y0 - 200.0, 900.0 - x1))
    # 30 deg north of east: the circle centred 200 m to the north-west of it reaches x = goal + 200 (1 - sin 30)
    assert out[2] == pytest.approx(max(900.0 + 100.0 - x1, 400.0 + 200.0 * np.cos(np.pi / 6) + 200.0 - y1))
    # at a goal altitude 5 m over the terrain's lowest point the circle passes 5 m over the ground
    # at best: the clearance deficit (margin 20 + allowance 5) binds, whatever the heading
    bottom = float(sc.terrain.z_m.min())
    low = ev.end_turn_m(np.array([[500.0, 400.0, bottom + 5.0]]), np.array([[0.0, 1.0]]))[0]
    assert low >= sc.limits.planned.planned_clearance_m - 5.0 - 1e-9
    # through evaluate: the curve's last control leg is its end direction
    X = np.random.default_rng(5).uniform(ev.encoding.xl, ev.encoding.xu, (4, ev.n_var))
    P = ev.encoding.control_points(X)
    G = ev.evaluate(X).G[:, -1]
    np.testing.assert_allclose(G * ev.length_scale_m, ev.end_turn_m(P[:, -1], P[:, -1, :2] - P[:, -2, :2]))
    # an en-route flight plans no turn after the goal
    assert "end_turn" not in Evaluator(_scenario()).constraint_names
