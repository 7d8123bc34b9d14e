"""Step 1 of the hybrid planner: NSGA-II (pymoo 0.6.2) with the seed paper's operators.

Against a generic array problem ``evaluate(X (n, n_var)) -> (F (n, n_obj), G (n, n_con))`` and
bounds, so the same code runs the UAV problem and the ZDT/TNK/BNH/OSY test problems.

pymoo options set explicitly where pymoo's NSGA2 defaults differ from the paper (section 5.1):

========================  =====================================  ====================================
option                    pymoo NSGA2 default                    here (paper)
========================  =====================================  ====================================
selection                 dominance, then crowding               rank, then crowding (Deb's 3 rules)
crossover                 SBX eta=15, prob=0.9 per mating        SBX eta_c=10, p_c=0.8 per mating
mutation                  polynomial, eta=20, prob 0.9 / 1/n     non-uniform eq. (4), p_m = 1/n_var
duplicate elimination     on (re-mates up to 100 times)          off: every offspring is evaluated
========================  =====================================  ====================================

``eliminate_duplicates=True`` is available (duplicates are then removed before evaluation, so the
budget is unchanged). Its effect on the UAV problem is within the seed-to-seed noise: NSGA-II front
hypervolume over seeds 0-3, 15,000 evaluations, medians on/off: paper-p1 0.93/0.95, paper-p2
1.07/1.03 (the spread between seeds is 0.1-0.2), so the paper's choice is the default.

SBX's per-variable probability (0.5) and child exchange (0.5) are pymoo's and match Deb's reference
implementation. ``generations`` counts evaluated populations including the initial one (pymoo's
``n_gen``), so ``pop_size * generations`` is the evaluation budget (100 x 150 = 15,000).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.core.repair import Repair
from pymoo.core.termination import NoTermination
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.operators.selection.tournament import TournamentSelection
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from planner.operators import ClipRepair, NonUniformMutation, pymoo_tournament

#: ``callback(generation, n_generations, n_evaluations, n_feasible)``; raise StopIteration to stop.
ProgressCallback = Callable[[int, int, int, int], None]


@dataclass(frozen=True)
class NSGA2Settings:
    """NSGA-II parameters; defaults are the paper's (section 6.1)."""

    pop_size: int = 100
    generations: int = 150
    p_crossover: float = 0.8
    eta_crossover: float = 10.0
    mutation_b: float = 1.0
    p_mutation: float | None = None  # None -> 1 / n_var
    eliminate_duplicates: bool = False  # the paper's NSGA-II evaluates every offspring

    def __post_init__(self) -> None:
        if self.pop_size < 4 or self.pop_size % 2:
            raise ValueError(f"pop_size must be even and >= 4, got {self.pop_size}")
        if self.generations < 1:
            raise ValueError(f"generations must be >= 1, got {self.generations}")
        if not 0.0 <= self.p_crossover <= 1.0:
            raise ValueError(f"p_crossover must be in [0, 1], got {self.p_crossover}")
        if self.eta_crossover < 0.0:
            raise ValueError(f"eta_crossover must be >= 0, got {self.eta_crossover}")
        if self.mutation_b <= 0.0:
            raise ValueError(f"mutation_b must be > 0, got {self.mutation_b}")
        if self.p_mutation is not None and not 0.0 <= self.p_mutation <= 1.0:
            raise ValueError(f"p_mutation must be in [0, 1] or None, got {self.p_mutation}")

    def mutation_probability(self, n_var: int) -> float:
        return 1.0 / n_var if self.p_mutation is None else self.p_mutation


@dataclass(frozen=True)
class ArrayProblem:
    """A batch problem: ``evaluate(X (n, n_var)) -> (F (n, n_obj), G (n, n_con))``, feasible G <= 0."""

    evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    xl: np.ndarray
    xu: np.ndarray
    n_obj: int = 2
    n_con: int = 0

    def __post_init__(self) -> None:
        xl, xu = np.asarray(self.xl, float), np.asarray(self.xu, float)
        if xl.ndim != 1 or xl.shape != xu.shape or np.any(xl > xu):
            raise ValueError("xl and xu must be 1-D arrays of equal length with xl <= xu")
        object.__setattr__(self, "xl", xl)
        object.__setattr__(self, "xu", xu)

    @property
    def n_var(self) -> int:
        return len(self.xl)


@dataclass(frozen=True)
class OptimizationResult:
    """The final NSGA-II population and its feasible non-dominated set.

    ``X (pop, n_var)``, ``F (pop, n_obj)``, ``G (pop, n_con)``, ``cv (pop,)`` overall violation
    (sum of positive G); ``front`` indexes the feasible non-dominated members (empty if none is
    feasible); ``n_evaluations`` counts every evaluated decision vector.
    """

    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    cv: np.ndarray
    front: np.ndarray
    n_evaluations: int
    n_generations: int
    wall_time_s: float
    stopped_early: bool


class _PymooProblem(Problem):
    def __init__(self, problem: ArrayProblem) -> None:
        super().__init__(
            n_var=problem.n_var, n_obj=problem.n_obj, n_ieq_constr=problem.n_con,
            xl=problem.xl, xu=problem.xu, elementwise=False,
        )
        self._f = problem.evaluate
        self.n_evaluations = 0

    def _evaluate(self, X, out, *args, **kwargs):
        F, G = self._f(np.asarray(X, dtype=float))
        self.n_evaluations += len(X)
        out["F"] = np.asarray(F, dtype=float)
        if self.n_ieq_constr > 0:
            out["G"] = np.asarray(G, dtype=float)


class _SeededSampling(FloatRandomSampling):
    """Uniform random sampling in the bounds, with optional given vectors replacing the first rows."""

    def __init__(self, seeds: np.ndarray | None) -> None:
        super().__init__()
        self.seeds = seeds

    def _do(self, problem, n_samples, *args, random_state=None, **kwargs):
        X = random_state.uniform(problem.xl, problem.xu, size=(n_samples, problem.n_var))
        if self.seeds is not None:
            k = min(len(self.seeds), n_samples)
            X[:k] = self.seeds[:k]
        return X


def constraint_violation(G: np.ndarray) -> np.ndarray:
    """Overall violation per row: the sum of the positive constraint values (0 when feasible)."""
    G = np.asarray(G, dtype=float)
    if G.ndim != 2 or G.shape[1] == 0:
        return np.zeros(len(G))
    return np.maximum(G, 0.0).sum(axis=1)


def feasible_front(F: np.ndarray, G: np.ndarray) -> np.ndarray:
    """Indices (sorted) of the feasible members of ``F`` that no other feasible member dominates."""
    feasible = np.flatnonzero(constraint_violation(G) <= 0.0)
    if len(feasible) == 0:
        return feasible
    first = NonDominatedSorting().do(np.asarray(F)[feasible], only_non_dominated_front=True)
    return np.sort(feasible[first])


class _PaperNSGA2(NSGA2):
    """pymoo's NSGA2 without per-generation bookkeeping we never read (``opt``), which costs about
    as much as the survival step on a fast evaluator; run_nsga2 reads the population directly."""

    def _set_optimum(self, **kwargs):
        self.opt = None


def make_nsga2(
    settings: NSGA2Settings,
    n_var: int,
    repair: Repair | None = None,
    seeds: np.ndarray | None = None,
) -> NSGA2:
    """The pymoo NSGA2 object with the paper's operators (see the module table)."""
    algorithm = _PaperNSGA2(
        pop_size=settings.pop_size,
        sampling=_SeededSampling(seeds),
        selection=TournamentSelection(func_comp=pymoo_tournament),
        crossover=SBX(prob=settings.p_crossover, eta=settings.eta_crossover),
        mutation=NonUniformMutation(
            settings.generations, settings.mutation_b, settings.mutation_probability(n_var)
        ),
        eliminate_duplicates=settings.eliminate_duplicates,
        repair=repair if repair is not None else ClipRepair(),
    )
    algorithm.tournament_type = "comp_by_rank_and_crowding"  # unused by our func_comp; for clarity
    return algorithm


def run_nsga2(
    problem: ArrayProblem,
    settings: NSGA2Settings,
    rng: np.random.Generator,
    *,
    seeds: np.ndarray | None = None,
    repair: Repair | None = None,
    callback: ProgressCallback | None = None,
) -> OptimizationResult:
    """Run NSGA-II for ``settings.generations`` generations; all randomness comes from ``rng``.

    ``seeds`` (k, n_var), optional, replace the first k random initial members (feasible seeds).
    ``repair`` is applied to every new solution (default: clip to bounds). ``callback`` is called
    after each generation; raising ``StopIteration`` in it ends the run early.
    """
    start = time.perf_counter()
    pproblem = _PymooProblem(problem)
    if seeds is not None:
        seeds = np.clip(np.atleast_2d(np.asarray(seeds, float)), problem.xl, problem.xu)
    algorithm = make_nsga2(settings, problem.n_var, repair, seeds)
    # run_nsga2 counts generations itself; pymoo's default multi-objective termination would
    # compute convergence statistics every generation only to be ignored.
    algorithm.setup(pproblem, termination=NoTermination(), verbose=False, progress=False)
    algorithm.random_state = rng  # pymoo draws every random number from this generator
    stopped = False
    for generation in range(1, settings.generations + 1):
        algorithm.next()
        if callback is not None:
            n_feasible = int(np.sum(algorithm.pop.get("CV")[:, 0] <= 0.0))
            try:
                callback(generation, settings.generations, pproblem.n_evaluations, n_feasible)
            except StopIteration:
                stopped = generation < settings.generations
                break
    pop: Population = algorithm.pop
    X, F = pop.get("X").astype(float), pop.get("F").astype(float)
    G = pop.get("G").astype(float) if problem.n_con > 0 else np.zeros((len(X), 0))
    return OptimizationResult(
        X=X, F=F, G=G, cv=constraint_violation(G), front=feasible_front(F, G),
        n_evaluations=pproblem.n_evaluations, n_generations=int(algorithm.n_gen) - 1,
        wall_time_s=time.perf_counter() - start, stopped_early=stopped,
    )
