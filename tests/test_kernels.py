"""The fast evaluation kernels against the slow exact references (tests/kernels_reference.py, and
planner.evaluate.clearance.min_clearance cutting every segment) on hand-made terrain with ridges between
the samples."""

import numpy as np
import pytest

from planner.evaluate import kernels, risk_wide
from planner.evaluate import clearance
from planner.evaluate.clearance import (
    block_tops, cell_bounds, clearance_bounds, min_clearance, min_clearance_bounded, segment_lower_bound,
)
from kernels_reference import dense_evaluate_reference
from planner.path.bspline import PathEncoding, sparse_basis
from planner.terrain.grid import terrain_from_grid


def _ridged_terrain(rng):
    """Rolling ground, 0-60 m, with one-node-wide ridges 150-250 m high along three grid columns
    and one row: a 100 m grid, so a ridge sits between samples spaced more than 100 m apart."""
    x, y = np.arange(0.0, 2001.0, 100.0), np.arange(0.0, 1501.0, 100.0)
    z = rng.uniform(0.0, 60.0, (y.size, x.size))
    z[:, [4, 9, 15]] += rng.uniform(150.0, 250.0, (y.size, 3))
    z[7, :] += 200.0
    return terrain_from_grid(x, y, z)


def _bounds(t, shift):
    """:func:`clearance_bounds`' arguments with blocks of 2^shift cells (0: none)."""
    top, slope = cell_bounds(t.x_m, t.y_m, t.z_m)
    return top, slope, block_tops(top, shift), shift


def _paths(rng, n, m, x1=2000.0, y1=1500.0):
    """Random polylines (straight lines with wiggles) that cross the ridges, graze the terrain
    or fly through it, some leaving the grid (the terrain is clamped beyond its edge)."""
    s = np.linspace(0.0, 1.0, m)[None, :, None]
    a = rng.uniform([-200.0, -200.0, 0.0], [x1 + 200.0, y1 + 200.0, 400.0], (n, 1, 3))
    b = rng.uniform([-200.0, -200.0, 0.0], [x1 + 200.0, y1 + 200.0, 400.0], (n, 1, 3))
    wiggle = rng.normal(0.0, 30.0, (n, m, 3))
    return np.ascontiguousarray(a + s * (b - a) + wiggle)


def test_cell_bounds_of_a_hand_worked_cell():
    # one 10 m x 20 m cell, z = x (0..10 m) plus 5 m on the north-east node: dz/dx is 1 on the
    # south edge and 1.5 on the north edge, dz/dy 0 on the west and 0.25 on the east
    t = terrain_from_grid([0.0, 10.0], [0.0, 20.0], [[0.0, 10.0], [0.0, 15.0]])
    top, slope = cell_bounds(t.x_m, t.y_m, t.z_m)
    assert top.shape == slope.shape == (1, 1)
    assert top[0, 0] == 15.0
    assert slope[0, 0] == pytest.approx(np.hypot(1.5, 0.25), rel=1e-15)


def test_segment_lower_bound_hand_worked():
    # equal ends: min - L l / 2 (the chord of a Lipschitz function sags by at most L l / 2)
    assert segment_lower_bound(10.0, 10.0, 4.0) == pytest.approx(8.0, rel=1e-15)
    # ends far apart relative to the rise: the lower end
    assert segment_lower_bound(10.0, 30.0, 4.0) == 10.0
    # flat terrain: the ends decide
    assert segment_lower_bound(7.0, 5.0, 0.0) == 5.0


def test_segment_lower_bound_is_below_every_exact_segment_minimum():
    rng = np.random.default_rng(11)
    t = _ridged_terrain(rng)
    top, slope = cell_bounds(t.x_m, t.y_m, t.z_m)
    seg = _paths(rng, 2000, 2)
    seg[1000:, 1] = seg[1000:, 0] + rng.uniform(-40.0, 40.0, (1000, 3))  # short ones too
    exact = min_clearance(seg, t.x_m, t.y_m, t.z_m)
    c0 = seg[:, 0, 2] - t.height_m(seg[:, 0, 0], seg[:, 0, 1])
    c1 = seg[:, 1, 2] - t.height_m(seg[:, 1, 0], seg[:, 1, 1])
    rise = slope.max() * np.hypot(*(seg[:, 1, :2] - seg[:, 0, :2]).T)
    bound = np.array([segment_lower_bound(a, b, r) for a, b, r in zip(c0, c1, rise)])
    assert np.all(bound <= exact + 1e-9)


def test_block_tops_hand_worked():
    # 3 x 5 cells in blocks of 2 x 2: the last block row and column are partial
    top = np.arange(15.0).reshape(3, 5)
    np.testing.assert_array_equal(block_tops(top, 1), [[6.0, 8.0, 9.0], [11.0, 13.0, 14.0]])
    assert block_tops(top, 0) is top
    assert block_tops(top, 3).tolist() == [[14.0]]


def test_clearance_bounds_block_only_large_grids(monkeypatch):
    t = _ridged_terrain(np.random.default_rng(1))          # 16 x 21 nodes
    top, slope, block, shift = clearance_bounds(t.x_m, t.y_m, t.z_m)
    assert shift == 0 and block is top                      # small grids: the per-cell check alone
    monkeypatch.setattr(clearance, "BLOCKED_MIN_NODES", t.z_m.size)
    top, slope, block, shift = clearance_bounds(t.x_m, t.y_m, t.z_m)
    assert shift == clearance.BLOCK_SHIFT and block.shape == (2, 3) and block.max() == top.max()


@pytest.mark.parametrize("shift", [0, 1, 3])
@pytest.mark.parametrize("m", [2, 7, 40, 300])
def test_branch_and_bound_clearance_is_the_exact_minimum(m, shift):
    # m = 7: samples ~300 m apart, ridges between them; m = 300: a few metres apart, most
    # segments ruled out by the bound
    rng = np.random.default_rng(m)
    t = _ridged_terrain(rng)
    paths = _paths(rng, 300, m)
    exact = min_clearance(paths, t.x_m, t.y_m, t.z_m)
    got = min_clearance_bounded(paths, t.x_m, t.y_m, t.z_m, *_bounds(t, shift))
    np.testing.assert_allclose(got, exact, rtol=0, atol=1e-9)
    assert np.any(exact < 0) and np.any(exact > 0)
    if shift == 0:   # what the evaluator uses on a small grid, bit for bit
        np.testing.assert_array_equal(got, min_clearance_bounded(paths, t.x_m, t.y_m, t.z_m,
                                                                 *clearance_bounds(t.x_m, t.y_m, t.z_m)))


@pytest.mark.parametrize("shift", [0, 1, 2])
def test_branch_and_bound_finds_a_ridge_between_two_samples_high_above_the_ground(shift):
    # flat 0 m ground, one 100 m ridge along x = 500 m; both samples 50 m up, the ridge between
    x = y = np.arange(0.0, 1001.0, 100.0)
    z = np.zeros((y.size, x.size))
    z[:, 5] = 100.0
    t = terrain_from_grid(x, y, z)
    path = np.array([[[450.0, 500.0, 50.0], [550.0, 500.0, 50.0]]])
    assert min_clearance_bounded(path, x, y, z, *_bounds(t, shift))[0] == pytest.approx(-50.0, abs=1e-12)


def _encoding(n_free, order, n_dense, rng):
    start, goal = np.array([100.0, 100.0, 200.0]), np.array([1900.0, 1400.0, 250.0])
    lo, hi = np.tile([-100.0, -100.0, 0.0], n_free), np.tile([2100.0, 1600.0, 700.0], n_free)
    return PathEncoding(start, goal, np.zeros((0, 3)), n_free, order, 20, n_dense, lo, hi)


@pytest.mark.parametrize("shift", [0, 2])
@pytest.mark.parametrize("n_free, order, n_dense", [(5, 5, 261), (7, 5, 60), (3, 2, 25), (6, 4, 500)])
def test_dense_evaluate_matches_the_reference_kernel(n_free, order, n_dense, shift):
    rng = np.random.default_rng(n_free * 100 + n_dense)
    t = _ridged_terrain(rng)
    enc = _encoding(n_free, order, n_dense, rng)
    X = rng.uniform(enc.xl, enc.xu, (200, enc.n_var))
    X[0] = np.linspace(enc.start_m, enc.goal_m, n_free + 2)[1:-1].ravel()  # straight
    X[1, 3:6] = X[1, 0:3]  # a doubled control point
    X[2, 0:3] = X[2, 6:9] = X[2, 3:6] + [300.0, 0.0, 0.0]  # doubling back: a cusp
    P = np.ascontiguousarray(enc.control_points(X))
    box = (0.0, 2000.0, 0.0, 1500.0)
    slope = cell_bounds(t.x_m, t.y_m, t.z_m)[1].max()
    ref = dense_evaluate_reference(P, enc.b_dense, enc.d1_dense, enc.d2_dense, t.x_m, t.y_m, t.z_m,
                                   slope, *box)
    got = kernels.dense_evaluate(P, enc.dense_first, enc.dense_weights, t.x_m, t.y_m, t.z_m,
                                 *_bounds(t, shift), *box)
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-9)
    dense = enc.sample_dense(X)[0]
    np.testing.assert_allclose(got[:, 0], min_clearance(dense, t.x_m, t.y_m, t.z_m), rtol=0, atol=1e-9)
    assert np.any(got[:, 0] < 0) and np.any(got[:, 0] > 0) and np.any(got[:, 2] > 0)


def test_dense_evaluate_is_deterministic_and_independent_of_the_batch():
    rng = np.random.default_rng(3)
    t = _ridged_terrain(rng)
    enc = _encoding(5, 5, 200, rng)
    X = rng.uniform(enc.xl, enc.xu, (50, enc.n_var))
    P = np.ascontiguousarray(enc.control_points(X))
    args = (enc.dense_first, enc.dense_weights, t.x_m, t.y_m, t.z_m,
            *clearance_bounds(t.x_m, t.y_m, t.z_m), 0.0, 2000.0, 0.0, 1500.0)
    whole = kernels.dense_evaluate(P, *args)
    np.testing.assert_array_equal(kernels.dense_evaluate(P, *args), whole)
    for k in (0, 17, 49):
        np.testing.assert_array_equal(kernels.dense_evaluate(P[k:k + 1], *args)[0], whole[k])


def test_sparse_basis_reproduces_the_full_products_exactly():
    rng = np.random.default_rng(4)
    enc = _encoding(7, 5, 333, rng)
    assert enc.dense_weights.shape == (333, 3, 5)  # order 5: five non-zero weights per sample
    P = enc.control_points(rng.uniform(enc.xl, enc.xu, (3, enc.n_var)))
    for d, full in enumerate((enc.b_dense, enc.d1_dense, enc.d2_dense)):
        cols = enc.dense_first[:, None] + np.arange(5)
        sparse = np.einsum("mk,nmkd->nmd", enc.dense_weights[:, d], P[:, cols])
        np.testing.assert_allclose(sparse, np.einsum("mc,ncd->nmd", full, P), rtol=1e-13, atol=1e-9)
    first, W = sparse_basis(np.eye(3), np.zeros((3, 3)))
    assert W.shape == (3, 2, 1) and first.tolist() == [0, 1, 2]


@pytest.mark.parametrize("radius_m", [30.0, 150.0, 420.0, 5000.0])
def test_risk_within_a_radius_matches_the_reference_kernel(radius_m):
    # an uneven grid (rows and columns trimmed at different places), curves that wander off the map
    from kernels_reference import inverse_square_sums_within_reference
    rng = np.random.default_rng(int(radius_m))
    x, y = np.cumsum(rng.uniform(20.0, 120.0, 30)), np.cumsum(rng.uniform(20.0, 120.0, 25))
    z = rng.uniform(0.0, 300.0, (y.size, x.size))
    curves = _paths(rng, 40, 60, x1=x[-1], y1=y[-1])
    curves[0, 10] = [x[4], y[7], z[7, 4]]  # on a node: 1 / r_min2
    got = kernels.inverse_square_sums_within(curves, x, y, z, 1e-6, radius_m)
    ref = inverse_square_sums_within_reference(curves.reshape(-1, 3), x, y, z, 1e-6, radius_m)
    # 5000 m on these 20-120 m cells is a fine grid: the single-precision sums (the next test)
    rtol = 1e-5 if risk_wide.is_wide(x, y, radius_m) else 1e-12
    np.testing.assert_allclose(got, ref.reshape(40, 60), rtol=rtol, atol=0)
    assert got[0, 10] >= 1e6 * (1 - rtol) and np.any(got == 0.0) == np.any(ref == 0.0)


@pytest.mark.parametrize("radius_m", [250.0, 420.0])
def test_risk_within_a_radius_on_a_fine_grid_matches_the_reference_kernel(radius_m):
    # the four-row single-precision kernel of fine grids: an uneven grid of 4-9 m cells (row
    # counts in the window not a multiple of four), curves that wander off the map, a point on a
    # node; each point's sum within 1e-5 of the double-precision one, each curve's within 1e-6
    from kernels_reference import inverse_square_sums_within_reference
    rng = np.random.default_rng(int(radius_m))
    x, y = np.cumsum(rng.uniform(4.0, 9.0, 260)), np.cumsum(rng.uniform(4.0, 9.0, 230))
    z = rng.uniform(0.0, 300.0, (y.size, x.size))
    curves = _paths(rng, 12, 30, x1=x[-1], y1=y[-1])
    curves[0, 10] = [x[40], y[70], z[70, 40]]
    assert risk_wide.is_wide(x, y, radius_m)
    got = kernels.inverse_square_sums_within(curves, x, y, z, 1e-6, radius_m)
    ref = inverse_square_sums_within_reference(curves.reshape(-1, 3), x, y, z, 1e-6, radius_m).reshape(12, 30)
    np.testing.assert_allclose(got, ref, rtol=1e-5, atol=0)
    np.testing.assert_allclose(got.sum(axis=1), ref.sum(axis=1), rtol=1e-6, atol=0)
    assert not np.array_equal(got, kernels._sums_within_narrow(curves, x, y, z, 1e-6, radius_m))
    assert got[0, 10] >= 1e6 * (1 - 1e-5) and np.any(got == 0.0) == np.any(ref == 0.0)
    # the heights made once by an evaluator give the same sums as those made per call
    wide = risk_wide.wide_heights(z)
    assert wide[0].dtype == np.float32 and wide[2] == pytest.approx(np.ptp(z))
    assert np.array_equal(kernels.inverse_square_sums_within(curves, x, y, z, 1e-6, radius_m, wide), got)
    # a coarse grid keeps the per-node kernel, bit for bit
    xc, yc = x[::12], y[::12]
    assert not risk_wide.is_wide(xc, yc, radius_m)
    zc = np.ascontiguousarray(z[::12, ::12])
    assert np.array_equal(kernels.inverse_square_sums_within(curves, xc, yc, zc, 1e-6, radius_m),
                          kernels._sums_within_narrow(curves, xc, yc, zc, 1e-6, radius_m))


def test_single_precision_risk_near_high_terrain_and_its_double_precision_fallback():
    # the hardest case for single precision: points 5-10 m above 5 m-grid nodes at 3500-4100 m,
    # where the nearest node's term dominates the sum: each within 1e-5 (heights are offset by
    # the middle of their range before rounding; the bound is about 6e-5 m / the height above
    # the node, module docstring of planner.evaluate.risk_wide)
    from kernels_reference import inverse_square_sums_within_reference
    rng = np.random.default_rng(7)
    x, y = np.arange(200) * 5.0, np.arange(180) * 5.0
    z = 3500.0 + rng.uniform(0.0, 600.0, (y.size, x.size))
    i, j = rng.integers(40, 160, 50), rng.integers(40, 140, 50)
    pts = np.stack([x[i] + rng.uniform(-1, 1, 50), y[j] + rng.uniform(-1, 1, 50),
                    z[j, i] + rng.uniform(5.0, 10.0, 50)], axis=1)[:, None, :].copy()
    assert risk_wide.is_wide(x, y, 300.0)
    got = kernels.inverse_square_sums_within(pts, x, y, z, 1e-6, 300.0)
    ref = inverse_square_sums_within_reference(pts.reshape(-1, 3), x, y, z, 1e-6, 300.0).reshape(50, 1)
    np.testing.assert_allclose(got, ref, rtol=1e-5, atol=0)
    # points 40 km above the terrain: a product of four squared distances would overflow float32,
    # so the sums are the double-precision per-node kernel's, bit for bit
    pts[:, 0, 2] += 40_000.0
    assert not risk_wide.fits_single(pts, *risk_wide.wide_heights(z)[1:], 300.0)
    assert np.array_equal(kernels.inverse_square_sums_within(pts, x, y, z, 1e-6, 300.0),
                          kernels._sums_within_narrow(pts, x, y, z, 1e-6, 300.0))


def test_reference_signed_distance_of_an_l_shape_by_hand():
    from kernels_reference import polygon_signed_distance_reference
    # the L of tests/scenarios/l_shaped.toml: [150, 1850]^2 less its corner [900, 1850]^2
    L = np.array([[150.0, 150.0], [1850.0, 150.0], [1850.0, 900.0], [900.0, 900.0], [900.0, 1850.0],
                  [150.0, 1850.0]])
    pts = np.array([[500.0, 500.0], [1400.0, 1400.0], [900.0, 900.0], [1000.0, 1000.0], [0.0, 0.0],
                    [500.0, 1000.0]])
    want = [-350.0, 500.0, 0.0, 100.0, 150.0 * np.sqrt(2.0), -350.0]  # (1000, 1000): 100 m above y = 900
    np.testing.assert_allclose(polygon_signed_distance_reference(pts, L), want, rtol=0, atol=1e-9)
    np.testing.assert_allclose(polygon_signed_distance_reference(pts, L[::-1]), want, rtol=0, atol=1e-9)


def test_polygon_evaluation_matches_the_reference_on_the_l_shape():
    # the fast extent kernel (planner.path.area_kernel, raster-bounded) and the whole evaluation
    # against tests/kernels_reference.py on the L-shaped scenario: paths in and out of the corner
    from pathlib import Path

    from kernels_reference import evaluate_reference
    from planner.evaluate.objectives import Evaluator
    from planner.scenario.load import load_scenario

    ev = Evaluator(load_scenario(Path(__file__).parent / "scenarios" / "l_shaped.toml"))
    X = np.random.default_rng(11).uniform(ev.encoding.xl, ev.encoding.xu, (80, ev.n_var))
    got, ref = ev.evaluate(X), evaluate_reference(ev, X)
    np.testing.assert_allclose(got.G, ref.G, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(got.F, ref.F, rtol=1e-9, atol=1e-9)
    extent = list(ev.constraint_names).index("extent")
    assert np.any(got.G[:, extent] > 0) and np.any(got.G[:, extent] == 0)
