"""plan(scenario) -> PlanResult: the paper's three steps end to end (section 5).

Step 1 NSGA-II (:mod:`planner.optimize.nsga2`), step 2 clustering of its feasible non-dominated set to
``n_clusters`` paths, step 3 a local search from each (:mod:`planner.select`); candidates are
labelled A, B, C, ... by increasing f1 (length).

The default (``DEFAULT_HYBRID``) departs from the paper at the same budget; ``PAPER_HYBRID``
(also ``[optimizer] candidates = "local"``) is the paper's procedure:

* the budget split (``nsga2_share = 0.25``): NSGA-II gets a quarter of the paper's total
  (2 x pop_size x generations), the local search the other three quarters;
* two NSGA-II populations (``random_share = 0.75``, :func:`planner.optimize.nsga2.run_nsga2_pair`):
  the seeded one runs the first quarter of NSGA-II's generations, one started at random (as stock
  NSGA2) the rest; the final population is the elitist survival of both;
* pymoo NSGA2's operators (``operators = "pymoo"``: SBX 15 / 0.9, PM 20, duplicate elimination)
  in both populations; ``[optimizer] operators`` set in the file wins;
* local search ``"hypervolume"`` (:func:`planner.select.hv_search.hypervolume_local_search`) from
  the archive's ``n_clusters`` hypervolume pick: moves that raise the set's hypervolume (ends:
  their own objective), Gaussian steps of adaptive size (first 10 % of each variable's range) on
  one free control point at a time (``ls_points = 1``), or (``ls_along = 0.1`` of them) along
  the line to another member, for the whole local-search budget in five equal parts
  (``ls_phases = 5``, :func:`phased_hv_search`), each re-picking its members and ends from the
  archive and restarting its steps; the clustering is still computed (``PlanResult.clustered``)
  but starts nothing;
* candidates ``"archive-hv"``: the ``n_clusters`` paths picked greedily for hypervolume
  (:func:`planner.select.front.hypervolume_subset`) from every feasible non-dominated path
  evaluated (:class:`planner.optimize.archive.Archive`; ``"union-hv"``: from the final NSGA-II
  front and the local-search ends; paper: the non-dominated local-search ends).

The paper's local search: H = ``optimizer.local_search_h`` (default 200), ``LOCAL_SEARCH_BATCH``
perturbations per solution per round, eq. (4) at ``t/T_max = 0.97`` with b = 1 whatever the
scenario's b (a mean step of 2.9 % of each variable's range), and never more evaluations in total
than NSGA-II used.

Initial seeds (:func:`initial_seeds`): up to six fits of lattice routes (``optimizer.lattice_seeds``,
:mod:`planner.optimize.lattice_seeds`; ``HybridSettings.risk_seeds`` adds risk trade-off routes and
detours), then the straight start->goal line through any via points with its free control points
lifted by 0, 1/8, ..., 8/8 of the height between the lower end point and the ceiling
(``optimizer.feasible_seeds``).  They are members of the initial population
(``NSGA2Settings.seed_generation`` can make them join later).  When the lattice has no route, the
message says so and names the conflicting limits (:func:`planner.optimize.lattice_seeds.no_route_reason`).

Randomness: ``SeedSequence(scenario.seed).spawn(3)`` -> generators for NSGA-II, the local search and
the random population, so the same scenario and seed give identical results.

Why each choice, measured against stock NSGA2 and the options left off: ``docs/planner-measurements.md``.
"""

from __future__ import annotations

import dataclasses
import string
import time
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from planner.optimize.archive import Archive
from planner.optimize.lattice_seeds import lattice_seeds, no_route_reason
from planner.evaluate.objectives import Evaluator
from planner.optimize.nsga2 import (ArrayProblem, NSGA2Settings, OptimizationResult, ProgressCallback,
                                    constraint_violation, run_nsga2_pair, stock_operators)
from planner.scenario.load import Scenario
from planner.select.clustering import cluster_front
from planner.select.front import hypervolume_subset, hypervolume_subset_nd, non_dominated_2d
from planner.select.hv_search import HypervolumeSearchSettings, hypervolume_local_search
from planner.select.local_search import LocalSearchSettings, local_search
from planner.select.steps import LocalSearchResult

N_SEED_LIFTS = 9
LOCAL_SEARCH_BATCH = 10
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
    terrain every track must cross (:func:`lowest_crossing_m`) + margin + allowance is above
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


class _Recorder:
    """Wraps the evaluator: remembers which constraints, and which pairs of them, some evaluated
    path satisfied, and the least-violating path (smallest sum of positive ``G``)."""

    def __init__(self, evaluator: Evaluator) -> None:
        self.evaluator = evaluator
        n = evaluator.n_con
        self.together = np.zeros((n, n), dtype=bool)  # diagonal: ever satisfied
        self.best_violation = np.inf
        self.best_X, self.best_G = np.zeros(evaluator.n_var), np.full(n, np.inf)

    @property
    def ever_satisfied(self) -> np.ndarray:
        return np.diag(self.together).copy()

    def __call__(self, X: np.ndarray):
        F, G = self.evaluator(X)
        ok = (G <= 0.0).astype(np.int64)
        self.together |= (ok.T @ ok) > 0
        violation = constraint_violation(G)
        k = int(np.argmin(violation))
        if violation[k] < self.best_violation:
            self.best_violation, self.best_X, self.best_G = violation[k], np.array(X[k]), np.array(G[k])
        return F, G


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


CANDIDATE_RULES = ("local", "union-hv", "archive-hv")
HYBRID_OPERATORS = ("paper", "sbx-pm", "pymoo")
LOCAL_SEARCHES = ("composite", "hypervolume")


@dataclass(frozen=True)
class HybridSettings:
    """How the three steps share the work and which paths become candidates (module doc).

    ``candidates``: ``"local"`` (the paper: the non-dominated local-search ends) or
    ``"union-hv"`` (``n_clusters`` paths picked for hypervolume from the non-dominated union of
    the NSGA-II front and the local-search ends, :func:`planner.select.front.hypervolume_subset`).
    ``nsga2_share``: None (the paper's split as here: NSGA-II runs the scenario's generations,
    the local search at most as many evaluations), or the share of the total budget
    (2 x pop_size x generations) NSGA-II gets, the local search the rest.
    ``risk_seeds``: add lattice routes that trade length against f2 and detours on either side
    (:data:`planner.optimize.lattice_seeds.RISK_SCALES`, :func:`planner.optimize.lattice.detour_routes`).
    ``"archive-hv"``: ``n_clusters`` paths picked for hypervolume from every feasible
    non-dominated path evaluated (:class:`planner.optimize.archive.Archive`).  ``random_share``: that
    share of NSGA-II's generations goes to a second population started at random
    (:func:`planner.optimize.nsga2.run_nsga2_pair`).  ``operators``: NSGA-II's when the scenario
    sets none (:func:`nsga2_settings`).  ``local_search``: ``"composite"`` (the paper's, from the
    clustered front) or ``"hypervolume"`` (:func:`planner.select.hv_search.hypervolume_local_search`
    from the archive's hypervolume pick).  ``ls_step``, ``ls_points``, ``ls_along``: the
    hypervolume search's first Gaussian step (share of each variable's range), how many free
    control points each Gaussian perturbation moves (0: every variable) and the share of its
    perturbations taken along the line to another member instead
    (:class:`planner.select.hv_search.HypervolumeSearchSettings`).  ``ls_phases``: the hypervolume
    search runs in that many equal parts of its budget, each started afresh (first step size, its
    own two ends) from the archive's hypervolume pick at that moment (:func:`phased_hv_search`).
    """

    candidates: str = "local"
    nsga2_share: float | None = None
    risk_seeds: bool = False
    random_share: float = 0.0
    n_local_searches: int | None = None
    operators: str = "paper"
    local_search: str = "composite"
    ls_step: float = 0.02
    ls_points: int = 0
    ls_along: float = 0.3
    ls_phases: int = 1

    def __post_init__(self):
        if self.candidates not in CANDIDATE_RULES:
            raise ValueError(f"candidates must be one of {', '.join(CANDIDATE_RULES)}, got {self.candidates!r}")
        if self.nsga2_share is not None and not 0.0 < self.nsga2_share <= 1.0:
            raise ValueError(f"nsga2_share must be in (0, 1] or None, got {self.nsga2_share}")
        if not 0.0 <= self.random_share < 1.0:
            raise ValueError(f"random_share must be in [0, 1), got {self.random_share}")
        if self.local_search not in LOCAL_SEARCHES:
            raise ValueError(f"local_search must be one of {', '.join(LOCAL_SEARCHES)}, got {self.local_search!r}")
        if self.operators not in HYBRID_OPERATORS:
            raise ValueError(f"operators must be one of {', '.join(HYBRID_OPERATORS)}, got {self.operators!r}")
        if self.n_local_searches is not None and self.n_local_searches < 1:
            raise ValueError(f"n_local_searches must be >= 1 or None, got {self.n_local_searches}")
        if not 0.0 < self.ls_step <= HypervolumeSearchSettings.max_step:
            raise ValueError(f"ls_step must be in (0, {HypervolumeSearchSettings.max_step}], got {self.ls_step}")
        if self.ls_points < 0:
            raise ValueError(f"ls_points must be >= 0, got {self.ls_points}")
        if not 0.0 <= self.ls_along <= 1.0:
            raise ValueError(f"ls_along must be in [0, 1], got {self.ls_along}")
        if self.ls_phases < 1:
            raise ValueError(f"ls_phases must be >= 1, got {self.ls_phases}")


def nsga2_settings(scenario: Scenario, hybrid: HybridSettings | None = None) -> NSGA2Settings:
    """The scenario's NSGA-II settings; ``[optimizer] operators`` when given, else the hybrid's
    (None: the paper's); ``"pymoo"`` is :func:`planner.optimize.nsga2.stock_operators`."""
    o = scenario.optimizer
    operators = o.operators or (hybrid.operators if hybrid is not None else "paper")
    settings = NSGA2Settings(pop_size=o.pop_size, generations=o.generations, p_crossover=o.p_crossover,
                             eta_crossover=o.eta_crossover, mutation_b=o.mutation_b,
                             p_mutation=o.p_mutation, operators="paper" if operators == "pymoo" else operators)
    return stock_operators(settings) if operators == "pymoo" else settings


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


def _never_together(names, together: np.ndarray) -> tuple[tuple[str, str], ...]:
    n = len(names)
    return tuple((names[i], names[j]) for i in range(n) for j in range(i + 1, n)
                 if together[i, i] and together[j, j] and not together[i, j])


def lowest_crossing_m(scenario: Scenario) -> float:
    """A lower bound (m) on the highest terrain every ground track from the start through the via
    points to the goal inside the planned area must pass over.  A track goes from terrain cell to
    cell across a shared edge, where the bilinear surface is linear (at least the lower of the
    edge's two nodes), or through a shared corner (that node's height), and is nowhere in a cell
    below its lowest corner; the bottleneck over that cell graph is never above the true one."""
    t, (x0, x1, y0, y1) = scenario.terrain, scenario.planned_extent_m
    z = t.z_m
    ny, nx = z.shape[0] - 1, z.shape[1] - 1
    inside = (((t.x_m[1:] >= x0) & (t.x_m[:-1] <= x1))[None, :]
              & ((t.y_m[1:] >= y0) & (t.y_m[:-1] <= y1))[:, None])
    if scenario.flyable_polygon_m is not None:  # cells the inset polygon reaches (sd is 1-Lipschitz)
        from planner.path.area import signed_distance_m

        centres = np.stack(np.meshgrid(0.5 * (t.x_m[1:] + t.x_m[:-1]), 0.5 * (t.y_m[1:] + t.y_m[:-1])), axis=-1)
        half_diagonal = 0.5 * np.hypot(np.diff(t.x_m)[None, :], np.diff(t.y_m)[:, None])
        inside &= (signed_distance_m(centres, scenario.flyable_polygon_m) - half_diagonal
                   <= -scenario.limits.planned.corridor_m)
    cell = np.arange(ny * nx).reshape(ny, nx)
    edges = [(cell[:, :-1], cell[:, 1:], np.minimum(z[:-1, 1:-1], z[1:, 1:-1])),   # east
             (cell[:-1, :], cell[1:, :], np.minimum(z[1:-1, :-1], z[1:-1, 1:])),   # north
             (cell[:-1, :-1], cell[1:, 1:], z[1:-1, 1:-1]),                        # north-east corner
             (cell[:-1, 1:], cell[1:, :-1], z[1:-1, 1:-1])]                        # north-west corner
    low = np.minimum(np.minimum(z[:-1, :-1], z[:-1, 1:]), np.minimum(z[1:, :-1], z[1:, 1:])).ravel()
    a, b, w = (np.concatenate([e[k].ravel() for e in edges]) for k in range(3))
    keep = inside.ravel()[a] & inside.ravel()[b]
    a, b, w = a[keep], b[keep], np.maximum(w[keep], np.maximum(low[a[keep]], low[b[keep]]))
    p = scenario.path
    ends = [int(cell[np.clip(np.searchsorted(t.y_m, q[1], "right") - 1, 0, ny - 1),
                     np.clip(np.searchsorted(t.x_m, q[0], "right") - 1, 0, nx - 1)])
            for q in (p.start_m, *p.via_points_m, p.goal_m)]
    levels = np.unique(np.r_[w, low[ends]])
    lo, hi = 0, len(levels) - 1  # bisect on the level that first joins every leg's ends
    while lo < hi:
        mid = (lo + hi) // 2
        on = w <= levels[mid]
        g = csr_matrix((np.ones(on.sum()), (a[on], b[on])), shape=(ny * nx, ny * nx))
        labels = connected_components(g, directed=False)[1]
        joined = low[ends].max() <= levels[mid] and len(set(labels[ends].tolist())) == 1
        lo, hi = (lo, mid) if joined else (mid + 1, hi)
    return float(levels[lo])


def ceiling_conflict(scenario: Scenario) -> str | None:
    """The clearance-against-ceiling sentence when the lowest crossing rules out every altitude."""
    c = scenario.limits.planned
    need = lowest_crossing_m(scenario) + c.planned_clearance_m
    if need <= c.planned_ceiling_m:
        return None
    return (f"clearance conflicts with the ceiling: every ground track crosses terrain of at least "
            f"{need - c.planned_clearance_m:.1f} m, and terrain + margin + allowance "
            f"({need:.1f} m) is above ceiling - allowance ({c.planned_ceiling_m:.1f} m)")


def airspace_note(evaluator: Evaluator, X: np.ndarray) -> str:
    """The volume the path ``X (n_var,)`` enters most deeply, as a clause ("" when it enters none)."""
    if "airspace" not in evaluator.constraint_names:
        return ""
    enc = evaluator.encoding
    pen = evaluator.airspace.per_volume(enc.curve(enc.control_points(X), enc.n_dense)[0])
    j = int(np.argmax(pen))
    if not pen[j] > 0.0:
        return ""
    return (f"; the least-violating path enters airspace volume {evaluator.airspace.volumes[j].name!r} by "
            f"{pen[j]:.1f} m (widened by the corridor and the tracking allowance)")


def _diagnosis(scenario: Scenario, n_evaluations: int, never, pairs, lattice_found, note: str = "") -> str:
    """The message of a plan without a feasible path: what conflicts (``note``: the volume the
    least-violating path enters), the terms of the derived limits behind it
    (:meth:`planner.limits.Limits.diagnosis`), and the lattice's word."""
    conflict = ceiling_conflict(scenario) if "clearance" in never else None
    if conflict:
        detail = conflict + (f"; never satisfied: {', '.join(never)}")
    elif never:
        detail = f"never satisfied: {', '.join(never)}"
    elif pairs:
        detail = "never satisfied together: " + ", ".join(f"{a} + {b}" for a, b in pairs)
    else:
        detail = "every pair of constraints was met by some path, but never all together"
    detail += note + scenario.limits.diagnosis([*never, *(n for pair in pairs for n in pair)])
    if lattice_found is False:
        detail += ("; the lattice search found no route either, strong evidence that the scenario "
                   f"has no feasible path (lattice: {no_route_reason(scenario)})")
    elif lattice_found:
        detail += "; the lattice search found a route, so a feasible path may exist"
    return f"no feasible path in {n_evaluations} evaluations ({detail})"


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


#: The paper's procedure (section 5): seeds as before, its budget split, candidates = LS ends.
PAPER_HYBRID = HybridSettings()
#: The default (module doc; measured against stock NSGA2 at the same total budget in
#: docs/planner-measurements.md).
DEFAULT_HYBRID = HybridSettings(candidates="archive-hv", nsga2_share=0.25, random_share=0.75,
                                operators="pymoo", local_search="hypervolume", ls_step=0.1, ls_points=1,
                                ls_along=0.1, ls_phases=5)


def local_search_budget(local_search_h: int, nsga2_share: float | None, paper: NSGA2Settings,
                        nsga2_evaluations: int) -> int:
    """The local search's evaluations once NSGA-II has used ``nsga2_evaluations``: none when
    ``local_search_h`` <= 0; as many as NSGA-II used (the paper's split, ``nsga2_share`` None);
    else what is left of the paper's total, 2 x pop_size x generations of ``paper`` (the NSGA-II
    settings before the share is taken)."""
    if local_search_h <= 0:
        return 0
    return nsga2_evaluations if nsga2_share is None else 2 * paper.pop_size * paper.generations - nsga2_evaluations


def phased_hv_search(evaluate, xl: np.ndarray, xu: np.ndarray, archive: Archive, k: int,
                     settings: HypervolumeSearchSettings, phases: int, rng: np.random.Generator) -> LocalSearchResult:
    """:func:`planner.select.hv_search.hypervolume_local_search` in ``phases`` parts of
    ``settings.max_evaluations`` (equal, the last takes the remainder), each from the ``k`` paths
    of ``archive`` picked for hypervolume (:func:`planner.select.front.hypervolume_subset`) when
    it starts: a part restarts the step sizes and re-picks the members and the two ends from
    everything found so far, so a member stuck in a crowded or dominated spot is replaced.  The
    result is the last part's, with every part's evaluations and wall time."""
    total, n, wall = settings.max_evaluations, 0, 0.0
    for p in range(phases):
        i = hypervolume_subset(archive.F, k)
        budget = total // phases if p < phases - 1 else total - n
        ls = hypervolume_local_search(evaluate, xl, xu, archive.X[i], archive.F[i], archive.G[i],
                                      dataclasses.replace(settings, max_evaluations=budget), rng)
        n, wall = n + ls.n_evaluations, wall + ls.wall_time_s
    return dataclasses.replace(ls, n_evaluations=n, wall_time_s=wall)


def hybrid_settings(scenario: Scenario) -> HybridSettings:
    """The scenario's hybrid: ``candidates = "local"`` is the paper's procedure (:data:`PAPER_HYBRID`),
    another rule the default with that rule; ``random_share``, when given, replaces the share."""
    o = scenario.optimizer
    base = PAPER_HYBRID if o.candidates == "local" else dataclasses.replace(DEFAULT_HYBRID, candidates=o.candidates)
    return base if o.random_share is None else dataclasses.replace(base, random_share=o.random_share)


def _three_objective_result(scenario: Scenario, ev: Evaluator, rec: _Recorder, ga: OptimizationResult,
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
    pairs = _never_together(ev.constraint_names, rec.together)
    e = np.zeros(0)
    ls = LocalSearchResult(np.zeros((0, ev.n_var)), np.zeros((0, n_obj)), np.zeros((0, ev.n_con)),
                           np.zeros((0, ev.n_var)), np.zeros((0, n_obj)), np.zeros((0, ev.n_con)),
                           np.zeros((0, n_obj)), e, e, np.zeros(0, int), np.zeros(0, int), np.zeros(0, int), 0, 0.0)
    success = len(ga.front) > 0
    message = (f"{len(X)} candidate paths picked for 3-D hypervolume from {len(ga.front)} feasible non-dominated "
               f"NSGA-II solutions (objectives {', '.join(scenario.optimizer.objectives)})" if success
               else _diagnosis(scenario, ga.n_evaluations, never, pairs, found, airspace_note(ev, rec.best_X)))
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
    enc, rec, archive = ev.encoding, _Recorder(ev), Archive(ev.n_var, ev.n_con)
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
    pairs = _never_together(ev.constraint_names, rec.together)
    success = len(ga.front) > 0
    starts = (f"{len(clustered)} clustered" if hybrid.local_search == "composite"
              else f"{len(ls.F_start)} hypervolume-picked local-search starts")
    message = (f"{len(X)} candidate paths from {len(ga.front)} feasible non-dominated NSGA-II "
               f"solutions and {len(archive.F)} in the archive, {starts}" if success
               else _diagnosis(scenario, ga.n_evaluations, never, pairs, found, airspace_note(ev, rec.best_X)))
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
