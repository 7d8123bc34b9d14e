"""Step 3 of the default hybrid: the hypervolume local search.

The default hybrid's local search is :func:`hypervolume_local_search` instead of the paper's:
every start moves to raise the hypervolume of the set as a whole (the two ends along their own
objective), for the whole budget; :func:`phased_hv_search` runs it in parts, each re-picking
its members.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from planner.select.front import contributions, hypervolume_subset, non_dominated, normalise
from planner.evaluate.objectives import feasible
from planner.select.steps import Evaluate, LocalSearchResult, evaluated, trim_to_budget

if TYPE_CHECKING:
    from planner.optimize.archive import Archive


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
    if not np.all(feasible(G0)):
        raise ValueError("hypervolume_local_search needs feasible start solutions")
    k = len(X0)
    lo, hi = F0.min(axis=0), F0.max(axis=0)
    ref = np.full(2, 1.0 + settings.ref_margin)
    Xc, Fc, Gc, Zc = X0.copy(), F0.copy(), G0.copy(), normalise(F0, lo, hi)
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
        Ft, Gt = evaluated(evaluate, trial)
        n_eval += len(trial)
        Zt, ok = normalise(Ft, lo, hi), feasible(Gt)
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
        composite_start=-_exclusive(normalise(F0, lo, hi), ref), composite_end=-_exclusive(Zc, ref),
        n_accepted=accepted, n_misses=misses, front=front, n_evaluations=n_eval,
        wall_time_s=time.perf_counter() - start,
    )


def _gaussian_round(Xc, step, settings, left, xl, xu, rng):
    """``(owner, trial)``: ``settings.batch`` Gaussian perturbations of each row of ``Xc`` (its own
    ``step``, a share of each variable's range), cut to the ``left`` evaluations; not clipped."""
    owner = np.repeat(np.arange(len(Xc)), trim_to_budget(np.full(len(Xc), settings.batch), left))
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


def _exclusive(Z: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Each row's exclusive hypervolume contribution to the set ``Z (k, 2)``."""
    return np.array([contributions(np.delete(Z, i, axis=0), Z[i:i + 1], ref)[0] for i in range(len(Z))])


def phased_hv_search(evaluate, xl: np.ndarray, xu: np.ndarray, archive: Archive, k: int,
                     settings: HypervolumeSearchSettings, phases: int, rng: np.random.Generator) -> LocalSearchResult:
    """:func:`hypervolume_local_search` in ``phases`` parts of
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

