"""Which NSGA-II operators converge best on the UAV problem: variants against pymoo's stock NSGA2.

    python benchmarks/bench_operators.py paper-p1 paper-p4 --seeds 2
    python benchmarks/bench_operators.py paper-p1 --variants paper sbx-pm

``hybrid-*`` variants compare :class:`planner.hybrid.HybridSettings` (the others run the paper's
procedure, ``PAPER_HYBRID``, as before).  Per scenario and seed, stock NSGA2 (pymoo defaults, random start) runs once with twice the NSGA-II
budget (what bench_plan gives it: NSGA-II + local search); each variant runs plan(). Printed per
variant: HV of its NSGA-II front and of its candidates over stock's (one normalisation per
scenario and seed, over every front shown), and the extremes of each front (min f1, min f2
relative to stock's): a front that stops short of an extreme loses hypervolume there.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import math

import numpy as np

from bench_plan import SCENARIOS, hypervolumes, stock_front
from plan_then_fly.pipeline import envelope, with_derived_limits
from planner.evaluate.objectives import Evaluator
import planner.plan
from planner.hybrid import DEFAULT_HYBRID, PAPER_HYBRID, HybridSettings, nsga2_settings
from planner.plan import plan
import planner.optimize.lattice_seeds
from planner.optimize.lattice_seeds import polygon_free_points
from planner.select.local_search import LocalSearchSettings
from planner.scenario.load import load_scenario

#: name -> changes to the settings made from the scenario
VARIANTS = {
    "paper": dict(operators="paper", seed_generation=1),
    "paper-dedup": dict(operators="paper", eliminate_duplicates=True, seed_generation=1),
    "sbx-pm": dict(operators="sbx-pm", seed_generation=1),
    "sbx-pm-dedup": dict(operators="sbx-pm", eliminate_duplicates=True, seed_generation=1),
    "stock-ops": dict(operators="sbx-pm", eta_crossover=15.0, p_crossover=0.9,
                      eliminate_duplicates=True, seed_generation=1),
    **{f"paper-g{g}": dict(operators="paper", seed_generation=g) for g in (5, 10, 20, 40)},
    **{f"sbx-pm-g{g}": dict(operators="sbx-pm", seed_generation=g) for g in (5, 10, 20, 40)},
    "paper-dedup-g20": dict(operators="paper", seed_generation=20, eliminate_duplicates=True),
    "g20-ls-best": dict(seed_generation=20, ls=dict(accept="best")),
    "g20-ls-0.95": dict(seed_generation=20, ls=dict(progress=0.95)),
    "g20-ls-0.985": dict(seed_generation=20, ls=dict(progress=0.985)),
    "paper-trapezoid-lifts": dict(seed_generation=1, trapezoid_lifts=True),
    "paper-safe-routes": dict(seed_generation=1, routes=((15.0, 0.0), (15.0, 1.0), (40.0, 0.0),
                                                         (15.0, 10.0), (15.0, 100.0))),
    "paper-latonly": dict(seed_generation=1, scenario=dict(feasible_seeds=False)),
    "sbx-pm-noseed": dict(operators="sbx-pm", scenario=dict(feasible_seeds=False,
                                                             lattice_seeds=False)),
    "paper-noseed": dict(operators="paper", scenario=dict(feasible_seeds=False,
                                                           lattice_seeds=False)),
    # plan.HybridSettings (the default hybrid unless given): the paper's procedure and each part
    "hybrid-paper": dict(hybrid=PAPER_HYBRID),
    "hybrid-default": dict(hybrid=DEFAULT_HYBRID),
    "hybrid-union-hv": dict(hybrid=HybridSettings(candidates="union-hv")),
    "hybrid-risk-seeds": dict(hybrid=HybridSettings(risk_seeds=True)),
    "hybrid-split": dict(hybrid=HybridSettings(nsga2_share=2.0 / 3.0)),
    "hybrid-all-split": dict(hybrid=HybridSettings("union-hv", 2.0 / 3.0, True)),
}


FEASIBLE_SEED_VECTORS = planner.plan.feasible_seed_vectors
LATTICE_SEEDS = planner.plan.lattice_seeds


def _trapezoid_lifts(scenario, evaluator, fraction: float = 0.8):
    """Lifted lines that climb and descend within ``fraction`` of the limits to a flat top under
    the planned ceiling (fitted through the control polygon), instead of plan()'s step."""
    enc, c = evaluator.encoding, scenario.limits.planned
    climb, descent = (math.tan(fraction * math.radians(a)) if a else 1e9
                      for a in (c.max_climb_angle_deg, c.max_descent_angle_deg))
    if len(enc.via_m):
        return FEASIBLE_SEED_VECTORS(scenario, evaluator)  # via points: plan()'s lifts
    a, b = np.asarray(enc.start_m, float), np.asarray(enc.goal_m, float)
    q = np.linspace(0.0, 1.0, 400)[:, None]
    run = q[:, 0] * np.hypot(*(b - a)[:2])
    ramps = np.minimum(a[2] + climb * run, b[2] + descent * (run[-1] - run))
    top = c.planned_ceiling_m - min(a[2], b[2])
    out = []
    for lift in np.linspace(0.0, top, 9):
        pts = a + q * (b - a)
        pts[:, 2] = np.minimum(np.maximum(min(a[2], b[2]) + lift, pts[:, 2]), ramps)
        out.append(polygon_free_points(enc, pts))
    return np.array(out)


def run(name: str, seed_offset: int, variants: list[str], stock_factor: int = 2) -> list[str]:
    scenario = load_scenario(SCENARIOS / f"{name}.toml")
    scenario = with_derived_limits(scenario, envelope(scenario))
    scenario = scenario.with_optimizer(seed=scenario.seed + seed_offset)
    ev = Evaluator.from_scenario(scenario)
    ev(ev.encoding.straight_line_seed(0.0)[None])
    budget = stock_factor * scenario.optimizer.pop_size * scenario.optimizer.generations
    stock, _ = stock_front(scenario, ev, budget, False)
    fronts, results = {"stock": stock}, {}
    for v in variants:
        change = dict(VARIANTS[v])
        sc = scenario.with_optimizer(**change.pop("scenario", {}))
        # local-search settings other than plan()'s (an experiment, so patched in)
        planner.plan.LocalSearchSettings = functools.partial(LocalSearchSettings,
                                                             **change.pop("ls", {}))
        planner.plan.lattice_seeds = functools.partial(
            LATTICE_SEEDS, routes=change.pop("routes", planner.optimize.lattice_seeds.SEED_ROUTES))
        planner.plan.feasible_seed_vectors = (_trapezoid_lifts if change.pop("trapezoid_lifts", False)
                                              else FEASIBLE_SEED_VECTORS)
        hybrid = change.pop("hybrid", PAPER_HYBRID)  # the operator variants: the paper's procedure
        r = plan(sc, evaluator=ev, settings=dataclasses.replace(nsga2_settings(sc), **change),
                 hybrid=hybrid)
        fronts[f"{v}/ga"], fronts[f"{v}/hyb"] = r.nsga2.F[r.nsga2.front], r.F
        results[v] = r
    hv = hypervolumes(fronts)
    hv["stock"] = hv["stock"] or float("nan")  # stock found no feasible path
    lo = stock.min(axis=0) if len(stock) else np.ones(2)
    lines = []
    for v in variants:
        ga, hyb = fronts[f"{v}/ga"], fronts[f"{v}/hyb"]
        ext = ga.min(axis=0) / lo if len(ga) else np.full(2, np.nan)
        lines.append(f"{name:9} {scenario.seed:4} {v:13} GA/stk {hv[f'{v}/ga'] / hv['stock']:6.3f} "
                     f"hyb/stk {hv[f'{v}/hyb'] / hv['stock']:6.3f}  GA min f1, f2 / stock's "
                     f"{ext[0]:6.3f} {ext[1]:6.3f}  front {len(ga):3}  NSGA-II "
                     f"{results[v].wall_time_nsga2_s:5.2f} s")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*")
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--first-seed-offset", type=int, default=0)
    parser.add_argument("--stock-factor", type=int, default=2,
                        help="stock's budget in NSGA-II budgets (2: bench_plan's; 1: NSGA-II's)")
    parser.add_argument("--variants", nargs="*", default=list(VARIANTS), choices=list(VARIANTS))
    args = parser.parse_args()
    names = args.scenarios or sorted(p.stem for p in SCENARIOS.glob("*.toml"))
    for name in names:
        for k in range(args.first_seed_offset, args.first_seed_offset + args.seeds):
            for line in run(name, k, args.variants, args.stock_factor):
                print(line, flush=True)


if __name__ == "__main__":
    main()
