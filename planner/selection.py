"""Steps 2 and 3 of the hybrid planner: clustering of the front (paper 5.2) and local search (5.3);
and the recommended candidate (:func:`recommend`).

Local search, batched. The paper perturbs one clustered solution at a time, replaces it by the first
perturbation that improves its composite objective, and stops after ``H`` consecutive perturbations
without improvement. Here every round perturbs *all* still-active solutions at once, ``batch`` times
each, and the evaluator sees one array. Each solution then takes the *first* improving feasible
perturbation of its batch (in draw order) and discards the rest, so the sequence of accepted points
is exactly that of the sequential procedure fed the same perturbations; the perturbations after the
first improvement are speculative evaluations, counted in ``n_evaluations``. A solution's batch is
cut to the perturbations it has left before reaching ``H``, so each search stops exactly where the
sequential one would.

The default hybrid's local search is :func:`hypervolume_local_search` instead: every start moves
to raise the hypervolume of the set as a whole (the two ends along their own objective), for the
whole budget; :func:`objective_local_search` lowers one objective alone (``safe_starts``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.cluster.hierarchy import cut_tree, linkage
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from planner.operators import nonuniform_mutation

Evaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def non_dominated(F: np.ndarray) -> np.ndarray:
    """Sorted indices of the rows of ``F`` (n, n_obj) that no other row dominates."""
    if len(F) == 0:
        return np.zeros(0, dtype=int)
    return np.sort(NonDominatedSorting().do(np.asarray(F, float), only_non_dominated_front=True))


def _normalise(F: np.ndarray, f_min: np.ndarray, f_max: np.ndarray) -> np.ndarray:
    span = np.where(f_max > f_min, f_max - f_min, 1.0)
    return (F - f_min) / span


def cluster_front(F: np.ndarray, k: int = 10) -> np.ndarray:
    """Indices of ``k`` well-dispersed representatives of the front ``F`` (n, 2), sorted by f1.

    Agglomerative clustering (average linkage) in objective space normalised to [0, 1], merged down
    to ``k`` clusters; fewer when ``F`` has fewer distinct points. The clusters holding the f1- and
    f2-minima keep that extreme solution; every other cluster keeps the member nearest its centroid.
    Of identical objective vectors only the first is considered.
    """
    if k < 1:
        raise ValueError(f"k must be >= 1, got {k}")
    F = np.asarray(F, float)
    if len(F) == 0:
        return np.zeros(0, dtype=int)
    _, first = np.unique(F, axis=0, return_index=True)
    distinct = np.sort(first)
    Z = _normalise(F[distinct], F.min(axis=0), F.max(axis=0))
    if len(distinct) <= k:
        chosen = distinct
    else:
        labels = cut_tree(linkage(Z, method="average"), n_clusters=k)[:, 0]
        extremes = {int(np.lexsort((Z[:, 1], Z[:, 0]))[0]), int(np.lexsort((Z[:, 0], Z[:, 1]))[0])}
        chosen = []
        for label in np.unique(labels):
            members = np.flatnonzero(labels == label)
            in_cluster = sorted(extremes.intersection(members.tolist()))
            if in_cluster:
                pick = in_cluster[0]
            else:
                centre = Z[members].mean(axis=0)
                pick = members[np.argmin(np.linalg.norm(Z[members] - centre, axis=1))]
            chosen.append(distinct[pick])
        chosen = np.array(chosen)
    return chosen[np.lexsort((F[chosen, 1], F[chosen, 0]))]


def composite_weights(F: np.ndarray, f_min: np.ndarray, f_max: np.ndarray) -> np.ndarray:
    """Eq. (5): weights (n, 2) from each solution's distance to the worst value of each objective.

    The f1-minimum gets all its weight on f1, the f2-minimum on f2. A solution at the worst of both
    (a one-point front) gets equal weights.
    """
    closeness = 1.0 - _normalise(np.asarray(F, float), f_min, f_max)
    total = closeness.sum(axis=1, keepdims=True)
    equal = np.full_like(closeness, 1.0 / closeness.shape[1])
    return np.where(total > 0.0, closeness / np.where(total > 0.0, total, 1.0), equal)


def composite(F: np.ndarray, w: np.ndarray, f_min: np.ndarray, f_max: np.ndarray) -> np.ndarray:
    """Weighted sum of the objectives normalised by the front's range (the search direction of Fig. 4)."""
    return np.sum(w * _normalise(F, f_min, f_max), axis=-1)


def recommend(F: np.ndarray, eligible: np.ndarray, weights=()) -> int | None:
    """Row of ``F (n, 2)`` to recommend among the ``eligible (n,)`` rows; None if there are none.

    Objectives are normalised to [0, 1] over the eligible rows.  Without ``weights`` the choice
    is the *knee*: the row farthest below the chord joining the two extremes (the shortest and
    the safest eligible row); on a non-dominated set this is the smallest z1 + z2.  With
    ``weights = (w_length, w_risk)`` it is the smallest weighted sum of the normalised
    objectives.  Ties go to the shorter path, then to the earlier row.
    """
    F = np.asarray(F, float)
    idx = np.flatnonzero(np.asarray(eligible, bool))
    if len(idx) == 0:
        return None
    Z = _normalise(F[idx], F[idx].min(axis=0), F[idx].max(axis=0))
    if len(weights):
        score = Z @ np.asarray(weights, float)
    else:
        a = Z[np.lexsort((Z[:, 1], Z[:, 0]))[0]]  # shortest
        b = Z[np.lexsort((Z[:, 0], Z[:, 1]))[0]]  # safest
        d = b - a
        # cross product with the chord a -> b: |chord| times the signed distance from it,
        # negative below it (towards the ideal point); the most negative is the knee
        cross = d[0] * (Z[:, 1] - a[1]) - d[1] * (Z[:, 0] - a[0])
        score = cross if np.any(d) else Z.sum(axis=1)
    best = np.flatnonzero(np.isclose(score, score.min(), rtol=0.0, atol=1e-12))
    return int(idx[best[np.lexsort((best, F[idx[best], 0]))[0]]])


@dataclass(frozen=True)
class LocalSearchSettings:
    """``h_max`` is the paper's H (10,000 there); ``batch`` perturbations per solution per round;
    ``progress`` is the ``t/T_max`` at which eq. (4) is applied (0.97: mean step
    e / (1 + e) = 2.9 % of the range, e = 1 - 0.97);
    ``max_evaluations`` caps the total work (None: no cap). ``accept="first"`` takes the first
    improving perturbation of a batch (the paper's sequential procedure, see the module doc);
    ``"best"`` takes the best one (steepest descent over the batch)."""

    h_max: int = 10_000
    batch: int = 10
    progress: float = 0.97
    b: float = 1.0
    p_mutation: float | None = None
    max_evaluations: int | None = None
    accept: str = "first"

    def __post_init__(self) -> None:
        if self.h_max < 1:
            raise ValueError(f"h_max must be >= 1, got {self.h_max}")
        if self.batch < 1:
            raise ValueError(f"batch must be >= 1, got {self.batch}")
        if not 0.0 <= self.progress < 1.0:
            raise ValueError(f"progress must be in [0, 1), got {self.progress}")
        if self.accept not in ("first", "best"):
            raise ValueError(f"accept must be 'first' or 'best', got {self.accept!r}")
        if self.max_evaluations is not None and self.max_evaluations < 0:
            raise ValueError(f"max_evaluations must be >= 0 or None, got {self.max_evaluations}")


@dataclass(frozen=True)
class LocalSearchResult:
    """Start and end of each search (k rows each) and the non-dominated set of the ends.

    ``X_start``/``X_end (k, n_var)``, ``F_* (k, 2)``, ``G_* (k, n_con)``, ``weights (k, 2)``,
    ``composite_start``/``composite_end (k,)``, ``n_accepted (k,)`` accepted moves,
    ``n_misses (k,)`` consecutive non-improvements at the end (``>= h_max``: stopped by H, else by
    the evaluation cap),
    ``front`` indices into the ends that are non-dominated among the ends (sorted by f1).
    """

    X_start: np.ndarray
    F_start: np.ndarray
    G_start: np.ndarray
    X_end: np.ndarray
    F_end: np.ndarray
    G_end: np.ndarray
    weights: np.ndarray
    composite_start: np.ndarray
    composite_end: np.ndarray
    n_accepted: np.ndarray
    n_misses: np.ndarray
    front: np.ndarray
    n_evaluations: int
    wall_time_s: float


def _feasible(G: np.ndarray) -> np.ndarray:
    return np.all(G <= 0.0, axis=1) if G.shape[1] else np.ones(len(G), dtype=bool)


def local_search(
    evaluate: Evaluate,
    xl: np.ndarray,
    xu: np.ndarray,
    X: np.ndarray,
    F: np.ndarray,
    G: np.ndarray,
    f_min: np.ndarray,
    f_max: np.ndarray,
    settings: LocalSearchSettings,
    rng: np.random.Generator,
    repair: Callable[[np.ndarray], np.ndarray] | None = None,
) -> LocalSearchResult:
    """Improve each feasible start ``X`` (k, n_var) along its eq. (5) composite; see the module doc.

    ``f_min``/``f_max`` (2,) are the objective ranges of the NSGA-II front (eq. 5). A perturbation is
    accepted when it is feasible and its composite is strictly smaller. ``repair`` (optional, pure
    array function) is applied to every perturbation before it is evaluated.
    """
    start = time.perf_counter()
    X0, F0, G0 = (np.array(a, dtype=float) for a in (X, F, G))
    if not np.all(_feasible(G0)):
        raise ValueError("local_search needs feasible start solutions")
    f_min, f_max = np.asarray(f_min, float), np.asarray(f_max, float)
    k, n_var = X0.shape
    w = composite_weights(F0, f_min, f_max)
    Xc, Fc, Gc = X0.copy(), F0.copy(), G0.copy()
    cur = composite(Fc, w, f_min, f_max)
    misses = np.zeros(k, dtype=int)
    accepted = np.zeros(k, dtype=int)
    prob_var = 1.0 / n_var if settings.p_mutation is None else settings.p_mutation
    budget = np.inf if settings.max_evaluations is None else settings.max_evaluations
    n_eval = 0
    while n_eval < budget:
        active = np.flatnonzero(misses < settings.h_max)
        if len(active) == 0:
            break
        # each active solution gets up to `batch` perturbations, never more than it has left
        count = np.minimum(settings.batch, settings.h_max - misses[active])
        count = _trim_to_budget(count, budget - n_eval)
        owner = np.repeat(active, count)
        slot = np.arange(len(owner)) - np.repeat(np.cumsum(count) - count, count)
        trial = nonuniform_mutation(Xc[owner], xl, xu, settings.progress, settings.b, prob_var,
                                    rng, at_least_once=True)
        if repair is not None:
            trial = np.clip(repair(trial), xl, xu)
        Ft, Gt = _evaluated(evaluate, trial)
        n_eval += len(trial)
        ct = composite(Ft, w[owner], f_min, f_max)
        good = _feasible(Gt) & (ct < cur[owner])
        take = _chosen(good, slot if settings.accept == "first" else ct, owner, k)
        winners = owner[take]
        Xc[winners], Fc[winners], Gc[winners] = trial[take], Ft[take], Gt[take]
        cur[winners] = composite(Fc[winners], w[winners], f_min, f_max)
        accepted[winners] += 1
        misses[active] += count
        misses[winners] = 0
    order = non_dominated(Fc)
    front = order[np.lexsort((Fc[order, 1], Fc[order, 0]))]
    return LocalSearchResult(
        X_start=X0, F_start=F0, G_start=G0, X_end=Xc, F_end=Fc, G_end=Gc, weights=w,
        composite_start=composite(F0, w, f_min, f_max), composite_end=cur, n_accepted=accepted,
        n_misses=misses, front=front, n_evaluations=n_eval, wall_time_s=time.perf_counter() - start,
    )


@dataclass(frozen=True)
class HypervolumeSearchSettings:
    """:func:`hypervolume_local_search`: ``step`` the first Gaussian step (share of each
    variable's range), grown x ``grow`` after a round that moved the member, else x ``shrink``,
    kept in [``min_step``, ``max_step``]; ``along`` the share of perturbations taken along the
    line to another member instead; ``ref_margin`` places the reference point at
    1 + ref_margin of the start set's normalised range; ``max_evaluations`` the budget.
    ``points`` (0: every variable): a Gaussian perturbation moves that many free control points
    (the variables as consecutive (x, y, z) triples), drawn at random, and leaves the rest."""

    max_evaluations: int
    batch: int = 10
    step: float = 0.02
    grow: float = 1.2
    shrink: float = 0.9
    min_step: float = 1e-5
    max_step: float = 0.3
    along: float = 0.3
    ref_margin: float = 0.5
    points: int = 0

    def __post_init__(self) -> None:
        if self.max_evaluations < 0:
            raise ValueError(f"max_evaluations must be >= 0, got {self.max_evaluations}")
        if self.batch < 1:
            raise ValueError(f"batch must be >= 1, got {self.batch}")
        if not 0.0 < self.min_step <= self.step <= self.max_step:
            raise ValueError(f"steps must satisfy 0 < min_step <= step <= max_step, got "
                             f"{self.min_step}, {self.step}, {self.max_step}")
        if self.grow < 1.0 or not 0.0 < self.shrink <= 1.0:
            raise ValueError(f"grow must be >= 1 and shrink in (0, 1], got {self.grow}, {self.shrink}")
        if not 0.0 <= self.along <= 1.0:
            raise ValueError(f"along must be in [0, 1], got {self.along}")
        if self.ref_margin <= 0.0:
            raise ValueError(f"ref_margin must be > 0, got {self.ref_margin}")
        if self.points < 0:
            raise ValueError(f"points must be >= 0, got {self.points}")


def hypervolume_local_search(
    evaluate: Evaluate,
    xl: np.ndarray,
    xu: np.ndarray,
    X: np.ndarray,
    F: np.ndarray,
    G: np.ndarray,
    settings: HypervolumeSearchSettings,
    rng: np.random.Generator,
) -> LocalSearchResult:
    """Improve the hypervolume of the feasible set ``X (k, n_var)`` as a whole.

    Objectives are normalised by the start set's range.  Each round every member gets ``batch``
    perturbations: Gaussian of its own step size on every variable (or on ``points`` control
    points), or (share ``along``) a move
    ``x + u (x_j - x)``, ``u ~ U(-0.5, 0.5)``, towards or away from another member j.  Then, in
    row order, each member takes its feasible perturbation that raises the set's hypervolume most
    (the others as they are at that moment), if any does; the two extremes instead take the
    largest decrease of their own objective (least f1, least f2; on a tie, of the other one),
    which pushes the ends out
    where a hypervolume gain inside the reference box would stop them.  Unlike a weighted sum
    this reaches concave parts of a front and fills its gaps.  Runs until ``max_evaluations``.
    ``weights`` are zero; ``composite_*`` are minus each member's exclusive contribution to the
    start / end set; ``n_misses`` the rounds since each member last moved.
    """
    start = time.perf_counter()
    X0, F0, G0 = (np.array(a, dtype=float) for a in (X, F, G))
    if not len(X0):
        raise ValueError("hypervolume_local_search needs at least one start solution")
    if not np.all(_feasible(G0)):
        raise ValueError("hypervolume_local_search needs feasible start solutions")
    k = len(X0)
    lo, hi = F0.min(axis=0), F0.max(axis=0)
    ref = np.full(2, 1.0 + settings.ref_margin)
    Xc, Fc, Gc, Zc = X0.copy(), F0.copy(), G0.copy(), _normalise(F0, lo, hi)
    misses, accepted = np.zeros(k, dtype=int), np.zeros(k, dtype=int)
    step = np.full(k, settings.step)
    ends = {} if k < 2 else {int(np.argmin(F0[:, 0])): 0, int(np.argmin(F0[:, 1])): 1}
    n_eval = 0
    while n_eval < settings.max_evaluations:
        owner, trial = _gaussian_round(Xc, step, settings, settings.max_evaluations - n_eval, xl, xu, rng)
        partner = (owner + rng.integers(1, max(k, 2), size=len(owner))) % k
        along = rng.random(len(owner)) < settings.along
        u = rng.uniform(-0.5, 0.5, size=(len(owner), 1))
        trial = np.clip(np.where(along[:, None], Xc[owner] + u * (Xc[partner] - Xc[owner]), trial), xl, xu)
        Ft, Gt = _evaluated(evaluate, trial)
        n_eval += len(trial)
        Zt, ok = _normalise(Ft, lo, hi), _feasible(Gt)
        moved = np.zeros(k, dtype=bool)
        for i in range(k):
            rows = np.flatnonzero((owner == i) & ok)
            if not len(rows):
                continue
            if i in ends:  # lexicographic: its own objective, then (on a tie, at a bound) the other
                e = ends[i]
                own, other = Zc[i, e] - Zt[rows, e], Zc[i, 1 - e] - Zt[rows, 1 - e]
                j = int(np.lexsort((np.arange(len(rows)), -other, -own))[0])
                better = own[j] > 0.0 or (own[j] == 0.0 and other[j] > 0.0)
            else:
                others = np.delete(Zc, i, axis=0)
                gain = contributions(others, Zt[rows], ref) - contributions(others, Zc[i:i + 1], ref)[0]
                j = int(np.argmax(gain))  # ties: the earliest
                better = gain[j] > 0.0
            if better:
                r = rows[j]
                Xc[i], Fc[i], Gc[i], Zc[i] = trial[r], Ft[r], Gt[r], Zt[r]
                moved[i] = True
        accepted += moved
        misses = np.where(moved, 0, misses + 1)
        step = _adapted(step, moved, settings)
    order = non_dominated(Fc)
    front = order[np.lexsort((Fc[order, 1], Fc[order, 0]))]
    return LocalSearchResult(
        X_start=X0, F_start=F0, G_start=G0, X_end=Xc, F_end=Fc, G_end=Gc, weights=np.zeros((k, 2)),
        composite_start=-_exclusive(_normalise(F0, lo, hi), ref), composite_end=-_exclusive(Zc, ref),
        n_accepted=accepted, n_misses=misses, front=front, n_evaluations=n_eval,
        wall_time_s=time.perf_counter() - start,
    )


def distinct_starts(X: np.ndarray, F: np.ndarray, G: np.ndarray, k: int, objective: int,
                    xl: np.ndarray, xu: np.ndarray, min_distance: float = 0.15) -> np.ndarray:
    """Indices of up to ``k`` feasible rows, by increasing ``F[:, objective]``, each at least
    ``min_distance`` (root-mean-square over the variables, in shares of each one's range) from
    every row taken before it: the best of several route families, not k variations of one."""
    X, F = np.asarray(X, float), np.asarray(F, float)
    rows = np.flatnonzero(_feasible(np.asarray(G, float).reshape(len(X), -1)))
    rows = rows[np.lexsort((F[rows, 1 - objective], F[rows, objective]))]
    Z = (X - xl) / np.where(xu > xl, xu - xl, 1.0)
    chosen: list[int] = []
    for r in rows:
        if len(chosen) == k:
            break
        if all(np.sqrt(np.mean((Z[r] - Z[c]) ** 2)) >= min_distance for c in chosen):
            chosen.append(int(r))
    return np.array(chosen, dtype=int)


def objective_local_search(
    evaluate: Evaluate,
    xl: np.ndarray,
    xu: np.ndarray,
    X: np.ndarray,
    F: np.ndarray,
    G: np.ndarray,
    objective: int,
    settings: HypervolumeSearchSettings,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Lower ``F[:, objective]`` of each feasible row of ``X (k, n_var)`` on its own: every round
    ``batch`` Gaussian perturbations per row with :func:`hypervolume_local_search`'s adaptive
    steps, and the row takes its feasible one of least objective (ties: the other objective,
    then the earliest) when that is lower.  Returns ``(X, F, G, n_evaluations)`` at the end."""
    Xc, Fc, Gc = (np.array(a, dtype=float) for a in (X, F, G))
    if not np.all(_feasible(Gc)):
        raise ValueError("objective_local_search needs feasible start solutions")
    k = len(Xc)
    step = np.full(k, settings.step)
    n_eval = 0
    while k and n_eval < settings.max_evaluations:
        owner, trial = _gaussian_round(Xc, step, settings, settings.max_evaluations - n_eval, xl, xu, rng)
        trial = np.clip(trial, xl, xu)
        Ft, Gt = _evaluated(evaluate, trial)
        n_eval += len(trial)
        ok = _feasible(Gt)
        moved = np.zeros(k, dtype=bool)
        for i in range(k):
            rows = np.flatnonzero((owner == i) & ok)
            if not len(rows):
                continue
            r = rows[np.lexsort((rows, Ft[rows, 1 - objective], Ft[rows, objective]))[0]]
            if Ft[r, objective] < Fc[i, objective]:
                Xc[i], Fc[i], Gc[i] = trial[r], Ft[r], Gt[r]
                moved[i] = True
        step = _adapted(step, moved, settings)
    return Xc, Fc, Gc, n_eval


def _gaussian_round(Xc, step, settings, left, xl, xu, rng):
    """``(owner, trial)``: ``settings.batch`` Gaussian perturbations of each row of ``Xc`` (its own
    ``step``, a share of each variable's range), cut to the ``left`` evaluations; not clipped."""
    owner = np.repeat(np.arange(len(Xc)), _trim_to_budget(np.full(len(Xc), settings.batch), left))
    noise = rng.standard_normal((len(owner), Xc.shape[1]))
    n_points = Xc.shape[1] // 3
    if 0 < settings.points < n_points:
        noise *= np.repeat(_point_mask(len(owner), n_points, settings.points, rng), 3, axis=1)
    return owner, Xc[owner] + step[owner, None] * (xu - xl) * noise


def _point_mask(n: int, n_points: int, k: int, rng: np.random.Generator) -> np.ndarray:
    """``(n, n_points)`` bool, ``k`` distinct control points drawn uniformly in each row."""
    mask = np.zeros((n, n_points), dtype=bool)
    if k == 1:
        mask[np.arange(n), rng.integers(0, n_points, size=n)] = True
    else:
        mask[np.arange(n)[:, None], np.argsort(rng.random((n, n_points)), axis=1)[:, :k]] = True
    return mask


def _adapted(step, moved, settings):
    """Each step x ``grow`` where its row moved, else x ``shrink``, kept in [min_step, max_step]."""
    return np.clip(np.where(moved, step * settings.grow, step * settings.shrink), settings.min_step,
                   settings.max_step)


def _evaluated(evaluate, trial):
    """``evaluate(trial)`` as float arrays, ``G`` as ``(len(trial), n_con)``."""
    F, G = evaluate(trial)
    return np.asarray(F, float), np.asarray(G, float).reshape(len(trial), -1)


def contributions(S: np.ndarray, P: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Exact hypervolume (up to ``ref (2,)``) each row of ``P (m, 2)`` alone adds to the rows of
    ``S (s, 2)`` (any set; minimised): the area above and right of the point, below ``ref``,
    that no row of S dominates, summed over the intervals of S's staircase along f1."""
    S = np.asarray(S, float)
    P = np.asarray(P, float)
    S = S[np.all(S < ref, axis=1)]
    S = S[np.lexsort((S[:, 1], S[:, 0]))]
    # interval j of f1 runs from lefts[j] to rights[j] under the staircase height heights[j]
    lefts = np.r_[-np.inf, S[:, 0]]
    rights = np.r_[S[:, 0], ref[0]]
    heights = np.r_[ref[1], np.minimum.accumulate(S[:, 1])]
    a = np.minimum(np.maximum(lefts[None], P[:, :1]), ref[0])
    b = np.minimum(np.maximum(rights[None], P[:, :1]), ref[0])
    return np.sum((b - a) * np.maximum(np.minimum(heights, ref[1])[None] - P[:, 1:], 0.0), axis=1)


def _exclusive(Z: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Each row's exclusive hypervolume contribution to the set ``Z (k, 2)``."""
    return np.array([contributions(np.delete(Z, i, axis=0), Z[i:i + 1], ref)[0] for i in range(len(Z))])


def _chosen(good: np.ndarray, key: np.ndarray, owner: np.ndarray, k: int) -> np.ndarray:
    """Row per owner with the smallest ``key`` among its ``good`` rows (ties: the earliest)."""
    pos = np.where(good, key, np.inf)
    best = np.full(k, np.inf)
    np.minimum.at(best, owner, pos)
    hit = np.flatnonzero(good & (pos == best[owner]))
    _, first = np.unique(owner[hit], return_index=True)
    return hit[first]


def _trim_to_budget(count: np.ndarray, left: float) -> np.ndarray:
    """Cut the per-solution counts so their sum does not exceed the remaining evaluation budget."""
    if count.sum() <= left:
        return count
    cum = np.cumsum(count)
    return np.clip(count - np.maximum(cum - int(left), 0), 0, None)


def hypervolume_2d(Z: np.ndarray, ref: np.ndarray) -> float:
    """Hypervolume of the rows of ``Z (n, 2)`` (minimised) up to ``ref (2,)``; rows not below
    ``ref`` in both objectives add nothing."""
    Z = np.asarray(Z, float)
    Z = Z[np.all(Z < ref, axis=1)]
    if not len(Z):
        return 0.0
    Z = Z[np.lexsort((Z[:, 1], Z[:, 0]))]
    best = np.minimum.accumulate(Z[:, 1])  # the staircase's height after each point
    keep = np.r_[True, best[1:] < best[:-1]]
    x, y = Z[keep, 0], best[keep]
    return float(np.sum((np.r_[x[1:], ref[0]] - x) * (ref[1] - y)))


def hypervolume_subset(F: np.ndarray, k: int, ref_margin: float = 0.1) -> np.ndarray:
    """Indices (sorted by f1) of ``k`` rows of the non-dominated ``F (n, 2)`` chosen greedily for
    hypervolume: the two extremes first, then each time the row adding the most, in objectives
    normalised to [0, 1] over ``F`` with the reference point at ``1 + ref_margin``."""
    F = np.asarray(F, float)
    if len(F) <= k:
        return np.lexsort((F[:, 1], F[:, 0]))
    Z = _normalise(F, F.min(axis=0), F.max(axis=0))
    ref = np.full(2, 1.0 + ref_margin)
    chosen = sorted({int(np.lexsort((Z[:, 1], Z[:, 0]))[0]), int(np.lexsort((Z[:, 0], Z[:, 1]))[0])})[:k]
    while len(chosen) < k:
        rest = np.setdiff1d(np.arange(len(F)), chosen)
        gains = _staircase_gains(Z[chosen], Z[rest], ref)
        chosen.append(int(rest[int(np.argmax(gains))]))  # ties: the lowest index
    chosen = np.array(chosen)
    return chosen[np.lexsort((F[chosen, 1], F[chosen, 0]))]


def _staircase_gains(S: np.ndarray, P: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Hypervolume each row of ``P (m, 2)`` adds to the staircase of ``S (s, 2)`` (together
    non-dominated): the box from the point to its right neighbour in S (or ref) along f1 and up
    to its left neighbour (or ref) along f2."""
    S = S[np.argsort(S[:, 0], kind="stable")]
    pos = np.searchsorted(S[:, 0], P[:, 0])
    x_right = np.r_[S[:, 0], ref[0]][pos]
    y_left = np.r_[ref[1], S[:, 1]][pos]
    return np.maximum(x_right - P[:, 0], 0.0) * np.maximum(y_left - P[:, 1], 0.0)
