"""plan(): the three steps end to end on the built-in paper-p1 scenario (small budgets for CI)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from pymoo.indicators.hv import HV

from planner.evaluate.objectives import Evaluator
from planner.diagnosis import lowest_crossing_m
from planner.hybrid import DEFAULT_HYBRID, PAPER_HYBRID, HybridSettings, hybrid_settings, nsga2_settings
from planner.plan import PlanResult, candidate_labels, plan
from planner.scenario.load import load_scenario
from planner.select.front import non_dominated
from planner.terrain.grid import terrain_from_grid

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
TEST_SCENARIOS = Path(__file__).resolve().parent / "scenarios"


@pytest.fixture(scope="module")
def small_p1():
    sc = load_scenario(SCENARIOS / "paper-p1.toml")
    return sc.with_optimizer(pop_size=40, generations=25, local_search_h=20)


@pytest.fixture(scope="module")
def result(small_p1):
    return plan(small_p1)


def test_result_is_complete_and_consistent(result, small_p1):
    r = result
    assert isinstance(r, PlanResult) and r.success and r.seed == small_p1.seed
    n_var = 3 * small_p1.path.free_control_points
    assert r.nsga2.X.shape == (40, n_var) and r.nsga2.F.shape == (40, 2)
    assert r.nsga2.G.shape == (40, len(r.constraint_names))
    assert np.all(r.nsga2.G[r.nsga2.front] <= 0)
    assert set(r.clustered.tolist()) <= set(r.nsga2.front.tolist())
    assert 1 <= len(r.clustered) <= small_p1.n_clusters
    # the default's hypervolume search starts from archive members: feasible, none dominated by
    # a member of the final NSGA-II front (the archive holds every path that population evaluated)
    assert 1 <= len(r.local.X_start) <= small_p1.n_clusters and np.all(r.local.G_start <= 0)
    front = r.nsga2.F[r.nsga2.front]
    assert not any(np.any(np.all(front <= f, axis=1) & np.any(front < f, axis=1)) for f in r.local.F_start)
    m = len(r.labels)
    assert r.labels == candidate_labels(m) and r.labels[0] == "A"
    assert r.X.shape == (m, n_var) and r.F.shape == (m, 2) and np.all(r.G <= 0)
    assert r.control_points.shape[:2] == (m, small_p1.path.free_control_points + 2)
    assert r.samples.shape == (m, small_p1.path.n_line, 3)
    assert np.all(np.diff(r.F[:, 0]) >= 0)  # A, B, C ... by increasing length
    assert len(non_dominated(r.F)) == m
    # the curve starts and ends at the scenario's end points
    np.testing.assert_allclose(r.samples[:, 0], np.tile(small_p1.path.start_m, (m, 1)), atol=1e-9)
    np.testing.assert_allclose(r.samples[:, -1], np.tile(small_p1.path.goal_m, (m, 1)), atol=1e-9)
    # the default's split: NSGA-II a quarter of 2 x 40 x 25, the local search the rest (same total)
    assert r.n_evaluations_nsga2 == 40 * 12 and r.n_evaluations_local_search == 2 * 40 * 25 - 40 * 12
    for t in (r.wall_time_nsga2_s, r.wall_time_clustering_s, r.wall_time_local_search_s):
        assert 0.0 <= t <= r.wall_time_total_s


def test_track_is_the_same_curve_densely_sampled(result):
    from planner.path.bspline import polyline_length
    from planner.plan import TRACK_SPACING_M

    r = result
    assert r.track.shape[0] == len(r.labels) and r.track.shape[1] >= 200
    np.testing.assert_allclose(r.track[:, 0], r.samples[:, 0], atol=1e-9)
    np.testing.assert_allclose(r.track[:, -1], r.samples[:, -1], atol=1e-9)
    length = polyline_length(r.track)
    # the chord polyline of 100 samples is a little shorter than the dense one, never longer
    assert np.all(length >= r.F[:, 0] - 1e-6) and np.all(length <= 1.01 * r.F[:, 0])
    # about TRACK_SPACING_M apart on the longest candidate (uniform parameter, so not exactly)
    assert length.max() / (r.track.shape[1] - 1) <= 1.01 * TRACK_SPACING_M


def test_deterministic_same_seed_identical_different_seed_different(result, small_p1):
    again = plan(small_p1)
    for a, b in [(result.nsga2.F, again.nsga2.F), (result.nsga2.X, again.nsga2.X),
                 (result.local.X_end, again.local.X_end), (result.F, again.F)]:
        np.testing.assert_array_equal(a, b)
    other = plan(small_p1.with_optimizer(seed=small_p1.seed + 1))
    assert not np.array_equal(other.nsga2.F, result.nsga2.F)


def test_hybrid_front_adds_to_the_nsga2_front(result):
    # Hypervolume, objectives normalised by the ideal/nadir of all points involved, ref (1.1, 1.1):
    # the non-dominated union of the NSGA-II front and the candidates must not lose against the
    # front.  (The candidates alone against the clustered starts is no invariant: each search
    # follows its own weighted sum, and an extreme start that moves along it can shrink the
    # box; with the radius risk model, measured 1.120 vs 1.125 for seed 1 and 1.130 vs 1.124,
    # 1.125 vs 1.119 for seeds 2 and 3 at this budget.)
    ga = result.nsga2.F[result.nsga2.front]
    union = np.vstack([ga, result.F])
    lo, hi = union.min(0), union.max(0)
    hv = HV(ref_point=np.array([1.1, 1.1]))

    def norm(F):
        return (F - lo) / (hi - lo)

    assert hv(norm(union[non_dominated(union)])) >= hv(norm(ga))
    # the hypervolume search pushes the two ends outward, never inward
    ls = result.local
    assert ls.F_end[:, 0].min() <= ls.F_start[:, 0].min() and ls.F_end[:, 1].min() <= ls.F_start[:, 1].min()
    assert np.any(ls.n_accepted > 0)


def test_candidates_are_the_hypervolume_pick_of_the_archive(result, small_p1):
    # default "archive-hv": every candidate is a row of the archive (every feasible
    # non-dominated path evaluated), which no NSGA-II front member nor LS end dominates
    A = result.archive_F
    assert all(np.any(np.all(A == f, axis=1)) for f in result.F)
    assert 1 <= len(result.F) <= small_p1.n_clusters
    assert len(non_dominated(A)) == len(A) and np.all(np.diff(A[:, 0]) > 0)
    pool = np.vstack([result.nsga2.F[result.nsga2.front], result.local.F_end])
    assert not any(np.any(np.all(pool <= a, axis=1) & np.any(pool < a, axis=1)) for a in A)
    assert all(np.any(np.all(A <= f, axis=1)) for f in pool)  # the archive covers them
    # the union rule keeps its meaning: a pick from the NSGA-II front and the LS ends
    u = plan(small_p1, hybrid=dataclasses.replace(DEFAULT_HYBRID, candidates="union-hv"))
    upool = np.vstack([u.nsga2.F[u.nsga2.front], u.local.F_end])
    assert all(np.any(np.all(upool == f, axis=1)) for f in u.F)


def test_the_papers_procedure_stays_available(small_p1, result):
    r = plan(small_p1, hybrid=PAPER_HYBRID)
    assert r.n_evaluations_nsga2 == 40 * 25  # the scenario's generations; LS at most as many
    assert 0 < r.n_evaluations_local_search <= 40 * 25
    np.testing.assert_array_equal(r.F, r.local.F_end[r.local.front])  # candidates = LS ends
    np.testing.assert_array_equal(r.local.X_start, r.nsga2.X[r.clustered])  # from the clustered
    # every search ends at least as good on its own weighted sum, and some improve
    assert np.all(r.local.composite_end <= r.local.composite_start)
    assert np.any(r.local.composite_end < r.local.composite_start)
    # the paper's single seeded population: the default's second, random one changes NSGA-II
    assert not np.array_equal(r.nsga2.F, result.nsga2.F)
    one = plan(small_p1, hybrid=dataclasses.replace(DEFAULT_HYBRID, random_share=0.0, operators="paper",
                                                 nsga2_share=None))
    np.testing.assert_array_equal(r.nsga2.F, one.nsga2.F)
    risky = plan(small_p1, hybrid=HybridSettings(risk_seeds=True))
    assert risky.seed_kinds.count("lattice") > r.seed_kinds.count("lattice")
    with pytest.raises(ValueError, match="candidates"):
        HybridSettings(candidates="best")
    # the budget split option: NSGA-II 2/3 of 2 x 40 x 25 (33 generations), the LS the rest
    s = plan(small_p1, hybrid=HybridSettings(nsga2_share=2.0 / 3.0))
    assert s.n_evaluations_nsga2 == 40 * 33
    assert 0 < s.n_evaluations_local_search <= 2 * 40 * 25 - 40 * 33


def test_local_search_step_options_keep_the_budget(result, small_p1):
    # the default moves one control point per Gaussian step; every variable at once is an option
    assert (DEFAULT_HYBRID.ls_points, DEFAULT_HYBRID.ls_step, DEFAULT_HYBRID.ls_along) == (1, 0.1, 0.1)
    r = plan(small_p1, hybrid=dataclasses.replace(DEFAULT_HYBRID, ls_points=0, ls_step=0.02))
    assert r.success and r.n_evaluations_local_search == result.n_evaluations_local_search
    np.testing.assert_array_equal(r.nsga2.F, result.nsga2.F)  # NSGA-II untouched
    assert not np.array_equal(r.local.F_end, result.local.F_end)
    with pytest.raises(ValueError, match="ls_points"):
        HybridSettings(ls_points=-1)
    with pytest.raises(ValueError, match="ls_step"):
        HybridSettings(ls_step=0.0)
    with pytest.raises(ValueError, match="ls_along"):
        HybridSettings(ls_along=1.5)


def test_local_search_keeps_feasibility_and_never_worsens(result, small_p1):
    assert np.all(result.local.G_end <= 0)
    ls = plan(small_p1, hybrid=PAPER_HYBRID).local
    assert np.all(ls.composite_end <= ls.composite_start)
    assert np.all(ls.G_end <= 0)


def test_infeasible_scenario_reports_why(small_p1):
    # a 5 km clearance margin over a 4 km map under a 550 m ceiling cannot be met
    impossible = dataclasses.replace(
        small_p1, constraints=dataclasses.replace(small_p1.constraints, clearance_margin_m=5000.0))
    r = plan(impossible.with_optimizer(pop_size=10, generations=3))
    assert not r.success and "clearance" in r.never_satisfied
    assert "never satisfied: clearance" in r.message
    assert len(r.nsga2.front) == 0 and len(r.clustered) == 0 and r.labels == ()
    assert r.X.shape == (0, r.nsga2.X.shape[1]) and r.F.shape == (0, 2)
    assert r.n_evaluations_local_search == 0


def test_clearance_against_the_ceiling_is_named_as_the_conflict():
    # walled: the ridge (crest >= 199.7 m at the terrain nodes) + 30 m margin + 5 m allowance is
    # above the 190 m ceiling - 5 m; the z bounds keep every sample under the ceiling, so only
    # clearance is ever violated, and the message must name the ceiling as its counterpart
    r = plan(load_scenario(TEST_SCENARIOS / "walled.toml"))
    assert not r.success and r.never_satisfied == ("clearance",)
    assert "clearance conflicts with the ceiling" in r.message
    assert "(185.0 m)" in r.message and "never satisfied: clearance" in r.message
    # and the terms of the derived allowance behind it: calm air, 5 m
    assert "derived limits: clearance_allowance_m 5: calm-air allowance (legs' share + autopilot) 5 m" in r.message


def test_lowest_crossing_is_the_gap_in_a_wall_of_nodes():
    # flat 0 m with a north-south wall of 100 m nodes at x = 500 m; one wall node is 40 m
    walled = load_scenario(TEST_SCENARIOS / "walled.toml")
    x = y = np.linspace(0.0, 1500.0, 16)
    z = np.zeros((16, 16))
    z[:, 5] = 100.0
    assert lowest_crossing_m(dataclasses.replace(walled, terrain=terrain_from_grid(x, y, z.copy()))) == 100.0
    z[7, 5] = 40.0  # the gap (y = 700 m, inside the planned area)
    gap = dataclasses.replace(walled, terrain=terrain_from_grid(x, y, z))
    assert lowest_crossing_m(gap) == 40.0


def test_candidate_labels():
    assert candidate_labels(3) == ("A", "B", "C")
    assert candidate_labels(28)[25:] == ("Z", "A2", "B2")


def test_type_ii_candidates_pass_through_the_via_point():
    sc = load_scenario(SCENARIOS / "paper-p3.toml").with_optimizer(
        pop_size=20, generations=10, local_search_h=10)
    r = plan(sc)
    assert r.success and len(r.labels) >= 1
    enc = Evaluator.from_scenario(sc).encoding
    # the curve at the via point's parameter, from the candidates' own control points
    at_via = np.einsum("vc,ncd->nvd", enc.b_via, r.control_points)
    np.testing.assert_allclose(at_via, np.broadcast_to(enc.via_m, at_via.shape), atol=1e-6)


def test_recorder_finds_the_pairs_never_satisfied_together_and_the_least_violating_path():
    from planner.diagnosis import never_together, ConstraintRecorder

    class Fake:  # three constraints a, b, c; each row's G is given
        n_con, n_var = 3, 2

        def __call__(self, X):
            return np.zeros((len(X), 2)), X[:, 2:]

    rec = ConstraintRecorder(Fake())
    # a and c are met together (row 0), b only alone (row 1); row 2 violates least in total
    rec(np.array([[0.0, 0.0, -1.0, 3.0, -1.0], [1.0, 1.0, 2.0, -1.0, 2.0], [2.0, 2.0, 0.5, 0.5, -1.0]]))
    assert rec.ever_satisfied.tolist() == [True, True, True]
    assert never_together(("a", "b", "c"), rec.together) == (("a", "b"), ("b", "c"))
    np.testing.assert_array_equal(rec.best_G, [0.5, 0.5, -1.0])
    np.testing.assert_array_equal(rec.best_X[:2], [2.0, 2.0])


def test_scenario_chooses_the_candidate_rule_and_the_operators(small_p1, result):
    """``[optimizer] candidates`` and ``operators`` reach plan(): "local" is the paper's pick,
    "sbx-pm" changes the NSGA-II run; a bad value is an error naming the field."""
    paper = plan(small_p1, hybrid=PAPER_HYBRID)
    local = plan(small_p1.with_optimizer(candidates="local"))
    np.testing.assert_array_equal(local.F, paper.F)
    pm = plan(small_p1.with_optimizer(operators="sbx-pm"))
    assert not np.array_equal(pm.nsga2.F, result.nsga2.F)
    # None is the hybrid's choice: the default's "pymoo", the paper's "paper"
    pymoo = plan(small_p1.with_optimizer(operators="pymoo"))
    np.testing.assert_array_equal(pymoo.F, result.F)
    mixed = plan(small_p1.with_optimizer(operators="paper"))
    assert not np.array_equal(mixed.nsga2.F, result.nsga2.F)
    # "pymoo" is stock's whole setting: the paper operators' parameters in the file are not used
    custom = small_p1.with_optimizer(p_crossover=0.5, eta_crossover=5.0, mutation_b=2.0, p_mutation=0.3)
    s = nsga2_settings(custom, DEFAULT_HYBRID)
    assert (s.operators, s.p_crossover, s.eta_crossover, s.p_mutation, s.eliminate_duplicates) == \
        ("sbx-pm", 0.9, 15.0, None, True)
    s = nsga2_settings(custom, PAPER_HYBRID)
    assert (s.operators, s.p_crossover, s.eta_crossover, s.mutation_b, s.p_mutation) == ("paper", 0.5, 5.0, 2.0, 0.3)
    from planner.scenario.tables import ScenarioError
    with pytest.raises(ScenarioError, match=r"optimizer\.operators"):
        small_p1.with_optimizer(operators="pm")
    with pytest.raises(ScenarioError, match=r"optimizer\.candidates"):
        small_p1.with_optimizer(candidates="best")
    with pytest.raises(ScenarioError, match=r"optimizer\.random_share"):
        small_p1.with_optimizer(random_share=1.0)
    # "local" is the paper's whole procedure; random_share from the file replaces the share
    assert hybrid_settings(small_p1.with_optimizer(candidates="local")) == PAPER_HYBRID
    assert hybrid_settings(small_p1) == DEFAULT_HYBRID
    assert hybrid_settings(small_p1.with_optimizer(random_share=0.0)).random_share == 0.0
