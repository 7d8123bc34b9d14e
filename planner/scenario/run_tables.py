"""The scenario's tables of the run itself: ``[optimizer]``, ``[selection]`` and ``[export]``, frozen
dataclasses with their range checks (:mod:`planner.scenario.tables` has the others).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from planner.scenario.tables import _require

#: a three-objective run's third objective (OptimizerSettings.objectives)
THIRD_OBJECTIVES = ("energy", "time")


@dataclass(frozen=True)
class OptimizerSettings:
    """NSGA-II (paper 5.1, 6.1), clustering (5.2) and local search (5.3) settings.
    ``p_mutation`` None means 1 / n_var (the paper's choice).  ``feasible_seeds``: lifted straight
    lines in the initial population; ``lattice_seeds``: routes of a lattice search
    (:mod:`planner.optimize.lattice`) too.  ``operators``: ``"paper"`` (SBX + the non-uniform mutation of
    eq. 4), ``"sbx-pm"`` (SBX + polynomial mutation) or ``"pymoo"`` (pymoo NSGA2's operators and
    parameters: SBX eta 15 / 0.9, polynomial mutation eta 20 at 1 / n_var, duplicate elimination;
    then ``p_crossover``, ``eta_crossover``, ``mutation_b`` and ``p_mutation`` are not used for
    NSGA-II); None: ``"paper"`` with ``candidates = "local"``, else
    :data:`planner.hybrid.DEFAULT_HYBRID`'s (``"pymoo"``).  ``candidates``: ``"archive-hv"`` (picked
    for hypervolume from every feasible non-dominated path evaluated), ``"union-hv"`` (from the
    NSGA-II front and the local-search results) or ``"local"`` (the paper: the local-search
    results, and the paper's whole procedure); ``random_share``: the share of NSGA-II's
    generations run by a second population started at random (None: 0 with ``"local"``, else
    :data:`planner.hybrid.DEFAULT_HYBRID`'s); :class:`planner.hybrid.HybridSettings`."""

    pop_size: int = 100
    generations: int = 150
    p_crossover: float = 0.8
    eta_crossover: float = 10.0
    mutation_b: float = 1.0
    p_mutation: float | None = None
    seed: int = 1
    feasible_seeds: bool = True
    lattice_seeds: bool = True
    n_clusters: int = 10
    local_search_h: int = 200
    operators: str | None = None
    candidates: str = "archive-hv"
    random_share: float | None = None
    #: ("length", "risk"): the paper's; a third, "energy" (predicted Wh in the declared wind) or
    #: "time" (s), makes a three-objective run (planner.plan: NSGA-II, 3-D hypervolume pick)
    objectives: tuple[str, ...] = ("length", "risk")

    def __post_init__(self):
        o = self.objectives
        _require(tuple(o[:2]) == ("length", "risk") and len(o) in (2, 3) and (len(o) == 2 or o[2] in THIRD_OBJECTIVES),
                 "optimizer.objectives", f"must be [\"length\", \"risk\"] with at most one of "
                 f"{', '.join(repr(t) for t in THIRD_OBJECTIVES)} after them, got {list(o)!r}")
        _require(self.operators in (None, "paper", "sbx-pm", "pymoo"), "optimizer.operators",
                 f"must be \"paper\", \"sbx-pm\" or \"pymoo\", got {self.operators!r}")
        _require(self.candidates in ("archive-hv", "union-hv", "local"), "optimizer.candidates",
                 f"must be \"archive-hv\", \"union-hv\" or \"local\", got {self.candidates!r}")
        if self.random_share is not None:
            _require(0 <= self.random_share < 1, "optimizer.random_share", "must be in [0, 1)")
        _require(self.pop_size >= 4 and self.pop_size % 2 == 0, "optimizer.pop_size", "must be an even number >= 4")
        _require(self.generations >= 1, "optimizer.generations", "must be >= 1")
        _require(0 <= self.p_crossover <= 1, "optimizer.p_crossover", "must be in [0, 1]")
        _require(self.eta_crossover >= 0, "optimizer.eta_crossover", "must be >= 0")
        _require(self.mutation_b > 0, "optimizer.mutation_b", "must be > 0")
        if self.p_mutation is not None:
            _require(0 <= self.p_mutation <= 1, "optimizer.p_mutation", "must be in [0, 1]")
        _require(0 <= self.seed < 2**63, "optimizer.seed", "must be a non-negative integer")
        _require(self.n_clusters >= 1, "optimizer.n_clusters", "must be >= 1")
        _require(self.local_search_h >= 0, "optimizer.local_search_h", "must be >= 0")
        from planner.scenario.caps import check_optimizer  # caps (docs/scenario.md "Caps"), --quick included

        check_optimizer(self.pop_size, self.generations)


@dataclass(frozen=True)
class SelectionSpec:
    """How the recommended candidate is chosen among those that pass the flight check: empty
    ``weights`` = the knee of the front; ``[w_length, w_risk]`` = the smallest weighted sum of
    the objectives normalised to [0, 1] over those candidates
    (:func:`planner.select.clustering.recommend`)."""

    weights: tuple[float, ...] = ()

    def __post_init__(self):
        if self.weights:
            w = self.weights
            _require(len(w) == 2 and min(w) >= 0 and sum(w) > 0, "selection.weights",
                     "must be [w_length, w_risk], both >= 0, not both 0")


#: The default waypoint tolerance.  The calm flight along the legs is judged against the curve:
#: at 2.5 m the chords alone were 1.5-1.7 m RMS from it, at 1 m (fitted legs) 0.27-0.30 m, the
#: flights 0.28-0.33 m median per built-in (the worst 0.60 m) for ~1.6x the
#: waypoints, at most 39-149 per built-in (234 before the turn check stopped tightening with each
#: halving; benchmarks/bench_tracking.py).
DEFAULT_WAYPOINT_TOLERANCE_M = 1.0


@dataclass(frozen=True)
class ExportSpec:
    """Mission files (:mod:`plan_then_fly.export`): each candidate becomes few waypoints whose
    straight legs stay within ``waypoint_tolerance_m`` of its curve (None: half the tracking
    allowance, at most :data:`DEFAULT_WAYPOINT_TOLERANCE_M` = 1 m, or 1 m when the allowance is 0;
    :mod:`planner.path.waypoints`).  The legs must keep the allowance minus
    ``planner.allowance.WAYPOINT_SHARE_M`` (2.5 m, at most half) above terrain + margin and below
    the ceiling: the rest is the autopilot's (a larger allowance, for turbulence, is all the
    autopilot's, not coarser legs)."""

    waypoint_tolerance_m: float | None = None

    def __post_init__(self):
        t = self.waypoint_tolerance_m
        _require(t is None or (math.isfinite(t) and 0 < t <= 1000), "export.waypoint_tolerance_m",
                 "must be in (0, 1000] m")

    def tolerance_m(self, tracking_allowance_m: float) -> float:
        if self.waypoint_tolerance_m is not None:
            return self.waypoint_tolerance_m
        from planner.allowance import WAYPOINT_SHARE_M

        cap = min(DEFAULT_WAYPOINT_TOLERANCE_M, WAYPOINT_SHARE_M)
        return min(0.5 * tracking_allowance_m, cap) if tracking_allowance_m > 0 else 1.0
