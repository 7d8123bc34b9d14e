"""The paper's variation and selection operators as pure array functions, with thin pymoo wrappers.

* :func:`nonuniform_mutation` -- eq. (4) of the seed paper (Michalewicz's non-uniform mutation in the
  form of Deb's book): ``y = x + eta (x_U - x_L) (1 - r^((1 - t/T_max)^b))``, ``eta`` = +-1.
* :func:`constrained_tournament` -- binary tournament with Deb's three rules (paper section 5.1.2).
* :class:`ClipRepair` -- the default repair hook: clip to the variable bounds.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.mutation import Mutation
from pymoo.core.repair import Repair


def nonuniform_mutation(
    X: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    progress: float,
    b: float,
    prob_var: float,
    rng: np.random.Generator,
    at_least_once: bool = False,
) -> np.ndarray:
    """Non-uniform mutation, eq. (4), of every row of ``X`` (n, n_var); returns a new array.

    ``progress`` is ``t / T_max`` in [0, 1]: the perturbation shrinks to zero as it reaches 1.
    Each variable mutates with probability ``prob_var``; with ``at_least_once`` every row changes
    in at least one variable (used by the local search, where an unchanged copy is a wasted evaluation).
    Eq. (4) scales by the full range ``x_U - x_L``, so a step can leave the box: it is clipped to the
    bound, as in Deb's implementation of the operator.
    """
    if not 0.0 <= progress <= 1.0:
        raise ValueError(f"progress must be in [0, 1], got {progress}")
    X = np.asarray(X, dtype=float)
    n, n_var = X.shape
    mutate = rng.random((n, n_var)) < prob_var
    if at_least_once and n_var > 0:
        forced = rng.integers(0, n_var, size=n)
        mutate[np.arange(n), forced] = True
    r = rng.random((n, n_var))
    sign = np.where(rng.random((n, n_var)) < 0.5, -1.0, 1.0)
    step = sign * (xu - xl) * (1.0 - r ** ((1.0 - progress) ** b))
    Y = np.where(mutate, X + step, X)
    return np.clip(Y, xl, xu)


class NonUniformMutation(Mutation):
    """pymoo wrapper of :func:`nonuniform_mutation` that reads the algorithm's generation counter.

    pymoo numbers the initial population generation 1 and its counter ``algorithm.n_gen`` already reads
    ``g + 1`` while the offspring of generation ``g + 1`` are made (2 at the first mating). We take
    ``t = n_gen - 2`` (matings already done) and ``T_max = n_generations - 1`` (matings in the run), so
    the first offspring get the full-range perturbation and the last ones ``1/T_max`` of it.
    """

    def __init__(self, n_generations: int, b: float, prob_var: float) -> None:
        # prob=1.0: every offspring is offered to the operator; the per-variable probability
        # prob_var (the paper's p_m) decides what changes. pymoo's PM default is prob=0.9.
        super().__init__(prob=1.0)
        if n_generations < 1:
            raise ValueError(f"n_generations must be >= 1, got {n_generations}")
        self.n_generations = int(n_generations)
        self.b = float(b)
        self.p_var = float(prob_var)

    def _do(self, problem, X, *args, random_state=None, algorithm=None, **kwargs):
        if algorithm is None:
            raise ValueError("NonUniformMutation needs the algorithm to read the generation counter")
        t = max(int(algorithm.n_gen) - 2, 0)
        progress = min(t / max(self.n_generations - 1, 1), 1.0)
        return nonuniform_mutation(
            X, problem.xl, problem.xu, progress, self.b, self.p_var, random_state
        )


def constrained_tournament(
    pairs: np.ndarray,
    rank: np.ndarray,
    crowding: np.ndarray,
    cv: np.ndarray,
    rng: np.random.Generator,
) -> np.ndarray:
    """Winner of each binary tournament in ``pairs`` (n, 2) of population indices -> (n,) indices.

    Deb's rules (paper 5.1.2): feasible (``cv == 0``) beats infeasible; of two infeasible the smaller
    overall violation wins; of two feasible the better (lower) non-dominated rank wins, then the larger
    crowding distance. Remaining ties are broken uniformly at random. ``rank`` and ``crowding`` are only
    read for feasible members (pymoo leaves them unset, NaN, for infeasible survivors).
    """
    a, b = pairs[:, 0], pairs[:, 1]
    cva, cvb = cv[a], cv[b]
    both_feasible = (cva <= 0.0) & (cvb <= 0.0)
    # key1: violation (smaller wins); among feasible pairs key2: rank, key3: -crowding.
    a_wins = cva < cvb
    b_wins = cvb < cva
    ra, rb = rank[a], rank[b]
    ca, cb = crowding[a], crowding[b]
    with np.errstate(invalid="ignore"):
        by_rank_a = both_feasible & (ra < rb)
        by_rank_b = both_feasible & (rb < ra)
        same_rank = both_feasible & (ra == rb)
        by_crowd_a = same_rank & (ca > cb)
        by_crowd_b = same_rank & (cb > ca)
    a_wins = a_wins | by_rank_a | by_crowd_a
    b_wins = b_wins | by_rank_b | by_crowd_b
    coin = rng.random(len(pairs)) < 0.5
    return np.where(a_wins, a, np.where(b_wins, b, np.where(coin, a, b)))


def pymoo_tournament(pop, P, random_state=None, **kwargs) -> np.ndarray:
    """``func_comp`` for pymoo's ``TournamentSelection``: :func:`constrained_tournament` on a Population."""
    n = len(pop)
    cv = np.asarray(pop.get("CV"), dtype=float).reshape(n, -1)[:, 0]
    rank = np.array([np.nan if r is None else r for r in pop.get("rank")], dtype=float)
    crowding = np.array([np.nan if c is None else c for c in pop.get("crowding")], dtype=float)
    winners = constrained_tournament(P, rank, crowding, cv, random_state)
    return winners[:, None].astype(int)


class ClipRepair(Repair):
    """Default repair hook: clip every decision vector to the variable bounds."""

    def _do(self, problem, X, **kwargs):
        return np.clip(np.asarray(X, dtype=float), problem.xl, problem.xu)


class FunctionRepair(Repair):
    """Repair hook from a pure array function ``X (n, n_var) -> X (n, n_var)``, then clip to bounds."""

    def __init__(self, func) -> None:
        super().__init__()
        self.func = func

    def _do(self, problem, X, **kwargs):
        return np.clip(self.func(np.asarray(X, dtype=float)), problem.xl, problem.xu)
