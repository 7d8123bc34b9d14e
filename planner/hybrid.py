"""How the hybrid planner (:func:`planner.plan.plan`) shares its budget between its three steps,
and which paths become candidates.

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
  (``ls_phases = 5``, :func:`planner.select.hv_search.phased_hv_search`), each re-picking its
  members and ends from the archive and restarting its steps; the clustering is still computed
  (``PlanResult.clustered``) but starts nothing;
* candidates ``"archive-hv"``: the ``n_clusters`` paths picked greedily for hypervolume
  (:func:`planner.select.front.hypervolume_subset`) from every feasible non-dominated path
  evaluated (:class:`planner.optimize.archive.Archive`; ``"union-hv"``: from the final NSGA-II
  front and the local-search ends; paper: the non-dominated local-search ends).

The paper's local search: H = ``optimizer.local_search_h`` (default 200), ``LOCAL_SEARCH_BATCH``
perturbations per solution per round, eq. (4) at ``t/T_max = 0.97`` with b = 1 whatever the
scenario's b (a mean step of 2.9 % of each variable's range), and never more evaluations in total
than NSGA-II used.

Why each choice, measured against stock NSGA2 and the options left off: ``docs/planner-measurements.md``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from planner.optimize.nsga2 import NSGA2Settings, stock_operators
from planner.scenario.load import Scenario
from planner.select.hv_search import HypervolumeSearchSettings

#: Perturbations per solution per round, in both local searches.
LOCAL_SEARCH_BATCH = 10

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



def hybrid_settings(scenario: Scenario) -> HybridSettings:
    """The scenario's hybrid: ``candidates = "local"`` is the paper's procedure (:data:`PAPER_HYBRID`),
    another rule the default with that rule; ``random_share``, when given, replaces the share."""
    o = scenario.optimizer
    base = PAPER_HYBRID if o.candidates == "local" else dataclasses.replace(DEFAULT_HYBRID, candidates=o.candidates)
    return base if o.random_share is None else dataclasses.replace(base, random_share=o.random_share)

