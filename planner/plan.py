"""plan(scenario) -> PlanResult: the paper's three steps end to end (section 5).

Step 1 NSGA-II (:mod:`planner.optimize.nsga2`), step 2 clustering of its feasible non-dominated set to
``n_clusters`` paths, step 3 a local search from each (:mod:`planner.select`); candidates are
labelled A, B, C, ... by increasing f1 (length).  How the steps share the budget and which paths
become candidates: :mod:`planner.hybrid` (``DEFAULT_HYBRID``, ``PAPER_HYBRID``).  A plan without a
feasible path says why (:mod:`planner.diagnosis`).

Initial seeds (:func:`initial_seeds`): up to six fits of lattice routes (``optimizer.lattice_seeds``,
:mod:`planner.optimize.lattice_seeds`; ``HybridSettings.risk_seeds`` adds risk trade-off routes and
detours), then the straight start->goal line through any via points with its free control points
lifted by 0, 1/8, ..., 8/8 of the height between the lower end point and the ceiling
(``optimizer.feasible_seeds``).  They are members of the initial population
(``NSGA2Settings.seed_generation`` can make them join later).  When the lattice has no route, the
message says so and names the conflicting limits (:func:`planner.optimize.lattice_seeds.no_route_reason`).

Randomness: ``SeedSequence(scenario.seed).spawn(3)`` -> generators for NSGA-II, the local search and
the random population, so the same scenario and seed give identical results.
"""

from __future__ import annotations

import dataclasses
import string
import time
from dataclasses import dataclass

import numpy as np

from planner.diagnosis import ConstraintRecorder, airspace_note, diagnosis, never_together
from planner.evaluate.objectives import Evaluator
from planner.hybrid import (LOCAL_SEARCH_BATCH, HybridSettings, hybrid_settings, local_search_budget,
                            nsga2_settings)
from planner.optimize.archive import Archive
from planner.optimize.lattice_seeds import lattice_seeds
from planner.optimize.nsga2 import ArrayProblem, NSGA2Settings, OptimizationResult, ProgressCallback, run_nsga2_pair
from planner.scenario.load import Scenario
from planner.select.clustering import cluster_front
from planner.select.front import hypervolume_subset, hypervolume_subset_nd, non_dominated_2d
from planner.select.hv_search import HypervolumeSearchSettings, phased_hv_search
from planner.select.local_search import LocalSearchSettings, local_search
from planner.select.steps import LocalSearchResult

N_SEED_LIFTS = 9
#: Spacing of the dense ``track`` handed to the flight check: the ``n_line`` samples of f1/f2
#: are hundreds of metres apart on long paths, far coarser than a 95 m turn radius.
TRACK_SPACING_M = 10.0


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Everything the three steps produced for one scenario; every field always present.

    ``nsga2``: final population ``X, F, G`` and ``front`` (its feasible non-dominated members).
    ``clustered``: indices into the final population of the clustered subset (sorted by f1; the
    local search's starts only in the paper's procedure).
    ``local``: each local search's start and end (``X/F/G_start``, ``X/F/G_end``) -- the arrows of
    the paper's Fig. 5 -- and ``front``, the non-dominated ends.
    Candidates (m rows, by increasing f1; chosen as :class:`HybridSettings` says): ``labels``,
    ``X (m, n_var)``, ``control_points (m, n_ctrl, 3)``, ``samples (m, n_line, 3)`` (the points of
    f1, f2 and the turn-angle constraint), ``track (m, n_track, 3)`` (the same curves about
    ``TRACK_SPACING_M`` apart, to be flown), ``F (m, 2)``, ``G (m, n_con)``.
    Wall times: per step, and the total including building the evaluator.
    ``success`` is False when no feasible path was found; ``message`` then names the constraints
    that no evaluated path ever satisfied (``never_satisfied``; when that is clearance and the
    terrain every track must cross (:func:`planner.diagnosis.lowest_crossing_m`) + margin + allowance is above
    ceiling - allowance, it names the ceiling as the conflict: the z bounds keep every sample
    under the ceiling, so that constraint itself is never broken), else the pairs of constraints that
    no path satisfied together (``never_together``), and says whether the lattice search found a
    route.  ``least_violating_X (n_var,)``/``_G (n_con,)``/``_samples (n_line, 3)``: the evaluated
    path with the smallest sum of positive constraint values (feasible when ``success``).
    Initial seeds: ``seeds_X (k, n_var)`` with ``seed_kinds`` ("lattice" or "lifted") per row;
    ``lattice_found``: the lattice search found a route (None: not run).
    ``archive_F (a, 2)``: objectives of every feasible non-dominated path evaluated, NSGA-II and
    local search (:class:`planner.optimize.archive.Archive`), by increasing f1.
    """

    scenario_name: str
    seed: int
    success: bool
    message: str
    constraint_names: tuple[str, ...]
    nsga2: OptimizationResult
    clustered: np.ndarray
    local: LocalSearchResult
    labels: tuple[str, ...]
    X: np.ndarray
    control_points: np.ndarray
    samples: np.ndarray
    track: np.ndarray
    F: np.ndarray
    G: np.ndarray
    never_satisfied: tuple[str, ...]
    never_together: tuple[tuple[str, str], ...]
    least_violating_X: np.ndarray
    least_violating_G: np.ndarray
    least_violating_samples: np.ndarray
    seeds_X: np.ndarray
    seed_kinds: tuple[str, ...]
    lattice_found: bool | None
    archive_F: np.ndarray
    n_evaluations_nsga2: int
    n_evaluations_local_search: int
    wall_time_nsga2_s: float
    wall_time_clustering_s: float
    wall_time_local_search_s: float
    wall_time_total_s: float

    @property
    def n_evaluations(self) -> int:
        return self.n_evaluations_nsga2 + self.n_evaluations_local_search


def _rows(func, X: np.ndarray, n_points: int) -> np.ndarray:
    """``func(X)`` -> (m, n_points, 3), also for m = 0 (the encoding needs at least one row)."""
    return func(X) if len(X) else np.zeros((0, n_points, 3))


def _track(enc, X: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Dense samples of the candidates for flying, the same count for all (the longest decides)."""
    if not len(X):
        return np.zeros((0, 2, 3))
    n = int(np.clip(np.ceil(F[:, 0].max() / TRACK_SPACING_M), 200, 20_000))
    return enc.curve(enc.control_points(X), n)


def candidate_labels(m: int) -> tuple[str, ...]:
    """'A', 'B', ..., 'Z', then 'A2', 'B2', ..."""
    letters = string.ascii_uppercase
    return tuple(letters[i % 26] + ("" if i < 26 else str(i // 26 + 1)) for i in range(m))


def feasible_seed_vectors(scenario: Scenario, evaluator: Evaluator) -> np.ndarray:
    """The lifted straight lines of the module doc, ``(N_SEED_LIFTS, n_var)``."""
    enc = evaluator.encoding
    top = scenario.constraints.ceiling_m - min(enc.start_m[2], enc.goal_m[2])
    return np.array([enc.straight_line_seed(lift) for lift in np.linspace(0.0, top, N_SEED_LIFTS)])


def initial_seeds(scenario: Scenario, evaluator: Evaluator, risk_routes: bool = False):
    """``(X (k, n_var), kinds, lattice_found)``: the lattice seeds first (the scarcer kind, kept
    when the population is small), then the lifted straight lines."""
    o, parts, kinds, found = scenario.optimizer, [], [], None
    if o.lattice_seeds:
        lat = lattice_seeds(scenario, evaluator.encoding,
                            risk_at=(lambda pts: evaluator.risk(pts[:, None, :])) if risk_routes else None,
                            n_detours=8 if risk_routes else 0)
        parts.append(lat.X), kinds.extend(["lattice"] * len(lat.X))
        found = lat.found
    if o.feasible_seeds:
        lifted = feasible_seed_vectors(scenario, evaluator)
        if "airspace" in evaluator.constraint_names:   # a lifted line through a volume guides nowhere useful
            lifted = lifted[evaluator.evaluate(lifted).G[:, evaluator.constraint_names.index("airspace")] <= 0.0]
        parts.append(lifted), kinds.extend(["lifted"] * len(lifted))
    X = np.vstack(parts) if parts else np.zeros((0, evaluator.n_var))
    return X, tuple(kinds), found


def _candidates(ga: OptimizationResult, ls: LocalSearchResult, rule: str, k: int, archive: Archive):
    """``(X, F, G)`` of the candidates, by increasing f1 (see :class:`HybridSettings`)."""
    if rule == "archive-hv" and len(ga.front):
        i = hypervolume_subset(archive.F, k)
        return archive.X[i], archive.F[i], archive.G[i]
    if rule == "local" or not len(ga.front):
        i = ls.front
        return ls.X_end[i], ls.F_end[i], ls.G_end[i]
    X, F, G = (np.vstack([a[ga.front], b]) for a, b in ((ga.X, ls.X_end), (ga.F, ls.F_end), (ga.G, ls.G_end)))
    nd = np.sort(non_dominated_2d(F))  # identical objectives: the first of them
    i = nd[hypervolume_subset(F[nd], k)]
    return X[i], F[i], G[i]


def _three_objective_result(scenario: Scenario, ev: Evaluator, rec: ConstraintRecorder, ga: OptimizationResult,
                            seeded, times) -> PlanResult:
    """A three-objective run's result: NSGA-II's ranking and crowding work in any number of
    objectives; the clustering, the local searches and the archive are two-objective and do not
    run; the candidates are the ``n_clusters`` rows of NSGA-II's feasible non-dominated front
    picked greedily for 3-D hypervolume (:func:`planner.select.front.hypervolume_subset_nd`)."""
    (seeds, kinds, found), (t_setup, t0, t1) = seeded, times
    enc, n_obj = ev.encoding, ev.n_obj
    i = ga.front[hypervolume_subset_nd(ga.F[ga.front], scenario.n_clusters)] if len(ga.front) else np.zeros(0, int)
    X, F, G = ga.X[i], ga.F[i], ga.G[i]
    never = tuple(n for n, ok in zip(ev.constraint_names, rec.ever_satisfied) if not ok)
    pairs = never_together(ev.constraint_names, rec.together)
    e = np.zeros(0)
    ls = LocalSearchResult(np.zeros((0, ev.n_var)), np.zeros((0, n_obj)), np.zeros((0, ev.n_con)),
                           np.zeros((0, ev.n_var)), np.zeros((0, n_obj)), np.zeros((0, ev.n_con)),
                           np.zeros((0, n_obj)), e, e, np.zeros(0, int), np.zeros(0, int), np.zeros(0, int), 0, 0.0)
    success = len(ga.front) > 0
    message = (f"{len(X)} candidate paths picked for 3-D hypervolume from {len(ga.front)} feasible non-dominated "
               f"NSGA-II solutions (objectives {', '.join(scenario.optimizer.objectives)})" if success
               else diagnosis(scenario, ga.n_evaluations, never, pairs, found, airspace_note(ev, rec.best_X)))
    t3 = time.perf_counter()
    return PlanResult(
        scenario_name=scenario.name, seed=scenario.seed, success=success, message=message,
        constraint_names=tuple(ev.constraint_names), nsga2=ga, clustered=np.zeros(0, int), local=ls,
        labels=candidate_labels(len(X)), X=X, control_points=_rows(enc.control_points, X, enc.n_ctrl),
        samples=_rows(enc.sample, X, enc.n_line), track=_track(enc, X, F), F=F, G=G, never_satisfied=never,
        never_together=pairs, least_violating_X=rec.best_X, least_violating_G=rec.best_G,
        least_violating_samples=enc.sample(rec.best_X)[0], seeds_X=seeds, seed_kinds=kinds, lattice_found=found,
        archive_F=np.zeros((0, n_obj)), n_evaluations_nsga2=ga.n_evaluations, n_evaluations_local_search=0,
        wall_time_nsga2_s=t1 - t0, wall_time_clustering_s=0.0, wall_time_local_search_s=0.0,
        wall_time_total_s=t3 - t_setup)


def plan(scenario: Scenario, *, callback: ProgressCallback | None = None,
         evaluator: Evaluator | None = None, settings: NSGA2Settings | None = None,
         hybrid: HybridSettings | None = None) -> PlanResult:
    """Run the hybrid planner on ``scenario``; never raises for an infeasible scenario.

    ``callback(generation, n_generations, n_evaluations, n_feasible)`` reports NSGA-II progress.
    ``evaluator`` may be passed to reuse one already built for this scenario; ``settings``
    replaces the NSGA-II settings made from it (:func:`nsga2_settings`; benchmarks compare
    operators with it); ``hybrid`` the budget split, seeds and candidate rule (None:
    :func:`hybrid_settings` of the scenario).
    """
    if hybrid is None:
        hybrid = hybrid_settings(scenario)
    t_setup = time.perf_counter()
    ev = evaluator if evaluator is not None else Evaluator.from_scenario(scenario)
    t0 = time.perf_counter()
    enc, rec, archive = ev.encoding, ConstraintRecorder(ev), Archive(ev.n_var, ev.n_con)
    evaluate = archive.wrap(rec) if ev.n_obj == 2 else rec     # the archive is two-objective
    # spawn(3)'s first two children are spawn(2)'s: the third (random population) changes neither
    rng_ga, rng_ls, rng_random = (np.random.default_rng(s) for s in np.random.SeedSequence(scenario.seed).spawn(3))
    problem = ArrayProblem(evaluate, enc.xl, enc.xu, ev.n_obj, ev.n_con)
    seeds, kinds, found = initial_seeds(scenario, ev, hybrid.risk_seeds)
    settings = paper = settings if settings is not None else nsga2_settings(scenario, hybrid)
    if hybrid.nsga2_share is not None:
        settings = dataclasses.replace(settings, generations=max(
            settings.seed_generation, round(hybrid.nsga2_share * 2 * settings.generations)))
    ga = run_nsga2_pair(problem, settings, rng_ga, rng_random, seeds=seeds if len(seeds) else None,
                        random_share=hybrid.random_share, callback=callback)

    t1 = time.perf_counter()
    if ev.n_obj > 2:
        return _three_objective_result(scenario, ev, rec, ga, (seeds, kinds, found), (t_setup, t0, t1))
    clustered = ga.front[cluster_front(ga.F[ga.front], hybrid.n_local_searches or scenario.n_clusters)]
    t2 = time.perf_counter()

    F_front = ga.F[ga.front]
    f_min = F_front.min(axis=0) if len(F_front) else np.zeros(2)
    f_max = F_front.max(axis=0) if len(F_front) else np.ones(2)
    ls_settings = LocalSearchSettings(h_max=max(scenario.local_search_h, 1), batch=LOCAL_SEARCH_BATCH,
                                      p_mutation=scenario.optimizer.p_mutation,
                                      max_evaluations=local_search_budget(scenario.local_search_h, hybrid.nsga2_share,
                                                                          paper, ga.n_evaluations))
    if hybrid.local_search == "hypervolume" and len(archive.F):
        hv_settings = HypervolumeSearchSettings(max_evaluations=ls_settings.max_evaluations,
                                                batch=LOCAL_SEARCH_BATCH, step=hybrid.ls_step,
                                                points=hybrid.ls_points, along=hybrid.ls_along)
        ls = phased_hv_search(evaluate, enc.xl, enc.xu, archive, hybrid.n_local_searches or scenario.n_clusters,
                              hv_settings, hybrid.ls_phases, rng_ls)
    else:
        ls = local_search(evaluate, enc.xl, enc.xu, ga.X[clustered], ga.F[clustered], ga.G[clustered],
                          f_min, f_max, ls_settings, rng_ls)
    t3 = time.perf_counter()

    pick = _candidates(ga, ls, hybrid.candidates, scenario.n_clusters, archive)
    X, F, G = pick
    never = tuple(n for n, ok in zip(ev.constraint_names, rec.ever_satisfied) if not ok)
    pairs = never_together(ev.constraint_names, rec.together)
    success = len(ga.front) > 0
    starts = (f"{len(clustered)} clustered" if hybrid.local_search == "composite"
              else f"{len(ls.F_start)} hypervolume-picked local-search starts")
    message = (f"{len(X)} candidate paths from {len(ga.front)} feasible non-dominated NSGA-II "
               f"solutions and {len(archive.F)} in the archive, {starts}" if success
               else diagnosis(scenario, ga.n_evaluations, never, pairs, found, airspace_note(ev, rec.best_X)))
    return PlanResult(
        scenario_name=scenario.name, seed=scenario.seed, success=success, message=message,
        constraint_names=tuple(ev.constraint_names), nsga2=ga, clustered=clustered, local=ls,
        labels=candidate_labels(len(X)), X=X, control_points=_rows(enc.control_points, X, enc.n_ctrl),
        samples=_rows(enc.sample, X, enc.n_line), track=_track(enc, X, F),
        F=F, G=G, never_satisfied=never, never_together=pairs,
        least_violating_X=rec.best_X, least_violating_G=rec.best_G,
        least_violating_samples=enc.sample(rec.best_X)[0], seeds_X=seeds, seed_kinds=kinds,
        lattice_found=found, archive_F=archive.F,
        n_evaluations_nsga2=ga.n_evaluations, n_evaluations_local_search=ls.n_evaluations,
        wall_time_nsga2_s=t1 - t0, wall_time_clustering_s=t2 - t1, wall_time_local_search_s=t3 - t2,
        wall_time_total_s=t3 - t_setup,
    )
