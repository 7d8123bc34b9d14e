"""Benchmark plan() on the built-in scenarios against pymoo's stock NSGA2 at the same budget.

    python benchmarks/bench_plan.py                     # every built-in scenario
    python benchmarks/bench_plan.py paper-p1 jacksboro  # some of them
    python benchmarks/bench_plan.py --stock-seeded      # stock NSGA2 also gets our feasible seeds
    python benchmarks/bench_plan.py --seeds 3           # scenario seed, +1, +2; medians at the end
    python benchmarks/bench_plan.py --no-lattice        # NSGA-II seeded with the lifted lines only
    python benchmarks/bench_plan.py --paper             # the paper's procedure (plan.PAPER_HYBRID)

Per scenario: wall time of each step (NSGA-II, clustering, local search), evaluations, feasible
count of the final population, hypervolume of the NSGA-II front, of the local-search starts (``HV
clu``: the clustered subset in the paper's procedure, the archive's pick in the default), of the
hybrid candidates and of the non-dominated union (NSGA-II front + candidates), and of pymoo's stock
NSGA2 (its defaults: SBX eta 15 p 0.9, PM eta 20, duplicate elimination, random initial population)
given the hybrid's total number of evaluations. All hypervolumes of one scenario share one
normalisation (ideal and nadir of all fronts shown), reference point (1.1, 1.1). Two fairness
checks, in a normalisation of their own: ``all/all`` the HV of every feasible non-dominated path the
hybrid evaluated (its archive) over that of everything stock evaluated (not only its final
population), ``hyb/sta`` the candidates over stock's archive. Then: full-evaluation rate (paths/s,
on the final NSGA-II population), the largest relative difference of the candidates' f2 against a
direct numpy sum, how many candidates run along the map's or the flyable area's edge (> 10 % of
their samples within one terrain cell of it), the number of lattice seeds, and how many lattice /
lifted seeds are still members of the final NSGA-II front, and the candidates' length range (km;
each is flown calm and in every Monte Carlo run). Envelope limits are derived from the aircraft as
plan-then-fly derives them.

The numba kernels are compiled (or loaded from the on-disk cache) by one warm-up evaluation before
any timing. Paper: 3-4 minutes on a 2.4 GHz Pentium IV for the whole procedure.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.problem import Problem
from pymoo.indicators.hv import HV
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.optimize import minimize

from plan_then_fly.pipeline import envelope, with_derived_limits
from planner.optimize.archive import Archive
from planner.evaluate.objectives import Evaluator
from planner.optimize.nsga2 import feasible_front
from planner.hybrid import DEFAULT_HYBRID, PAPER_HYBRID
from planner.plan import feasible_seed_vectors, plan
from planner.scenario.load import load_scenario
from planner.select.front import non_dominated

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


class _PymooProblem(Problem):
    """The evaluator as a pymoo problem, for the stock NSGA2 yardstick."""

    def __init__(self, evaluator, evaluate=None) -> None:
        enc = evaluator.encoding
        super().__init__(n_var=len(enc.xl), n_obj=2, n_ieq_constr=evaluator.n_con, xl=enc.xl,
                         xu=enc.xu, elementwise=False)
        self._f = evaluator if evaluate is None else evaluate

    def _evaluate(self, X, out, *args, **kwargs):
        out["F"], out["G"] = self._f(np.asarray(X, dtype=float))


class _SeededSampling(FloatRandomSampling):
    """Uniform random sampling with the given vectors replacing the first rows."""

    def __init__(self, seeds: np.ndarray) -> None:
        super().__init__()
        self.seeds = seeds

    def _do(self, problem, n_samples, *args, random_state=None, **kwargs):
        X = random_state.uniform(problem.xl, problem.xu, size=(n_samples, problem.n_var))
        k = min(len(self.seeds), n_samples)
        X[:k] = self.seeds[:k]
        return X


def stock_front(scenario, evaluator, n_eval: int, seeded: bool, archive: Archive | None = None
                ) -> tuple[np.ndarray, float]:
    """Stock NSGA2's final feasible front and its wall time; ``archive`` (optional) collects
    every feasible non-dominated path it evaluated."""
    problem = _PymooProblem(evaluator, None if archive is None else archive.wrap(evaluator))
    kwargs = {}
    if seeded:
        kwargs["sampling"] = _SeededSampling(feasible_seed_vectors(scenario, evaluator))
    start = time.perf_counter()
    res = minimize(problem, NSGA2(pop_size=scenario.optimizer.pop_size, **kwargs),
                   ("n_eval", n_eval), seed=scenario.seed, verbose=False)
    F, G = res.pop.get("F"), res.pop.get("G")
    return F[feasible_front(F, G)], time.perf_counter() - start


def hypervolumes(fronts: dict[str, np.ndarray]) -> dict[str, float]:
    nonempty = [F for F in fronts.values() if len(F)]
    if not nonempty:
        return {k: 0.0 for k in fronts}
    allF = np.vstack(nonempty)
    lo, hi = allF.min(0), allF.max(0)
    span = np.where(hi > lo, hi - lo, 1.0)
    hv = HV(ref_point=np.array([1.1, 1.1]))
    return {k: float(hv((F - lo) / span)) if len(F) else 0.0 for k, F in fronts.items()}


def evaluation_rate(evaluator, X: np.ndarray, repeats: int = 5) -> float:
    """Paths/s of the full evaluation (objectives and every constraint) on a population."""
    evaluator(X)
    t0 = time.perf_counter()
    for _ in range(repeats):
        evaluator(X)
    return repeats * len(X) / (time.perf_counter() - t0)


def exact_f2_error(scenario, samples: np.ndarray) -> float:
    """Largest relative difference of f2 of ``samples (m, n, 3)`` against a direct numpy sum over
    the nodes within the risk radius (or all nodes for the paper's model)."""
    if not len(samples):
        return 0.0
    p, nodes = scenario.path, scenario.risk_terrain().nodes_m()
    got = Evaluator(scenario).risk(samples)
    ref = np.empty(len(samples))
    for k, line in enumerate(samples):
        d = line[:, None, :] - nodes[None]
        near = np.hypot(d[..., 0], d[..., 1]) <= p.risk_radius_m if p.risk_model == "radius" else True
        ref[k] = p.r_safe_m**2 * np.sum(np.where(near, 1.0 / np.maximum((d**2).sum(-1), 1e-6), 0.0))
    return float(np.max(np.abs(got - ref) / ref))


def edge_share(scenario, samples: np.ndarray) -> int:
    """Candidates with more than 10 % of their samples within one terrain cell of the map's edge
    or of the flyable area's edge."""
    t, (x0, x1, y0, y1) = scenario.terrain, scenario.flyable_extent_m
    cell = t.min_spacing_m
    x, y = samples[..., 0], samples[..., 1]
    near = ((x - x0 < cell) | (x1 - x < cell) | (y - y0 < cell) | (y1 - y < cell)
            | (x - t.x_min_m < cell) | (t.x_max_m - x < cell) | (y - t.y_min_m < cell)
            | (t.y_max_m - y < cell))
    return int(np.sum(near.mean(axis=1) > 0.1))


def seed_survivors(r) -> dict[str, int]:
    """Members of the final NSGA-II front that are (copies of) an initial seed, by seed kind."""
    front = r.nsga2.X[r.nsga2.front]
    out = {"lattice": 0, "lifted": 0}
    for x, kind in zip(r.seeds_X, r.seed_kinds):
        out[kind] += int(np.any(np.all(np.isclose(front, x, rtol=0, atol=1e-9), axis=1)))
    return out


def bench(name: str, stock_seeded: bool, seed_offset: int = 0, lattice: bool = True,
          paper: bool = False) -> dict:
    scenario = load_scenario(SCENARIOS / f"{name}.toml")
    # the envelope limits as the workflow derives them from the aircraft
    scenario = with_derived_limits(scenario, envelope(scenario))
    scenario = scenario.with_optimizer(seed=scenario.seed + seed_offset, lattice_seeds=lattice)
    evaluator = Evaluator.from_scenario(scenario)
    evaluator(evaluator.encoding.straight_line_seed(0.0)[None])  # numba compile / cache load
    r = plan(scenario, evaluator=evaluator, hybrid=PAPER_HYBRID if paper else DEFAULT_HYBRID)
    rate = evaluation_rate(evaluator, r.nsga2.X)
    ga = r.nsga2.F[r.nsga2.front]
    union = np.vstack([ga, r.F])
    stock_all = Archive(evaluator.n_var, evaluator.n_con)
    stock, stock_s = stock_front(scenario, evaluator, r.n_evaluations, stock_seeded, stock_all)
    hv = hypervolumes({"nsga2": ga, "clustered": r.local.F_start, "hybrid": r.F,
                       "union": union[non_dominated(union)], "stock": stock})
    # fairness checks in their own box: everything feasible either run evaluated
    every = hypervolumes({"archive": r.archive_F, "stock_archive": stock_all.F, "stock": stock,
                          "hybrid": r.F})
    return dict(
        name=name, seed=scenario.seed, nsga2_s=r.wall_time_nsga2_s, cluster_s=r.wall_time_clustering_s,
        ls_s=r.wall_time_local_search_s, total_s=r.wall_time_total_s, ev_ga=r.n_evaluations_nsga2,
        ev_ls=r.n_evaluations_local_search,
        feasible=int(np.sum(r.nsga2.cv <= 0)), n_front=len(ga), n_cand=len(r.F), stock_s=stock_s,
        n_stock=len(stock), **{f"hv_{k}": v for k, v in hv.items()}, rate=rate,
        arc_ratio=_ratio(every["archive"], every["stock_archive"]),
        hyb_stock_archive=_ratio(every["hybrid"], every["stock_archive"]),
        f2_err=exact_f2_error(scenario, r.samples), edge=edge_share(scenario, r.samples),
        survivors=seed_survivors(r), n_lattice=r.seed_kinds.count("lattice"),
        len_km=(r.F[:, 0].min() / 1e3, r.F[:, 0].max() / 1e3) if len(r.F) else (0.0, 0.0),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*")
    parser.add_argument("--stock-seeded", action="store_true")
    parser.add_argument("--seeds", type=int, default=1, help="seeds per scenario (default 1)")
    parser.add_argument("--no-lattice", action="store_true", help="without the lattice seeds")
    parser.add_argument("--paper", action="store_true", help="the paper's procedure (PAPER_HYBRID)")
    args = parser.parse_args()
    names = args.scenarios or sorted(p.stem for p in SCENARIOS.glob("*.toml"))
    head = (f"{'scenario':10} {'seed':>4} {'NSGA-II s':>9} {'clust s':>7} {'LS s':>6} {'total s':>7} "
            f"{'evals GA+LS':>12} {'feas':>4} {'front':>5} {'cand':>4} | {'HV GA':>6} {'HV clu':>6} "
            f"{'HV hyb':>6} {'HV uni':>6} {'HV stk':>6} | {'hyb/stk':>7} {'uni/stk':>7} {'GA/stk':>6} "
            f"{'all/all':>7} {'hyb/sta':>7}"
            f" {'stock s':>7} | {'paths/s':>7} {'f2 err':>7} {'edge':>4} {'lat':>3} {'surv lat/lift':>13}"
            f" {'cand km':>9}")
    print(head)
    summary = []
    for name in names:
        rows = []
        for k in range(args.seeds):
            b = bench(name, args.stock_seeded, k, lattice=not args.no_lattice, paper=args.paper)
            rows.append(b)
            print(_row(b), flush=True)
        summary.append((name, {key: float(np.median([r[key] for r in rows]))
                               for key in ("total_s", "hyb_ratio", "uni_ratio", "ga_ratio", "rate",
                                           "arc_ratio", "hyb_stock_archive")}))
        summary[-1][1]["max_f2_err"] = max(r["f2_err"] for r in rows)
    print("medians over seeds: " + "; ".join(
        f"{n} total {m['total_s']:.2f} s, hyb/stk {m['hyb_ratio']:.3f}, uni/stk "
        f"{m['uni_ratio']:.3f}, GA/stk {m['ga_ratio']:.3f}, all/all {m['arc_ratio']:.3f}, "
        f"hyb/stock-all {m['hyb_stock_archive']:.3f}, {m['rate']:.0f} paths/s, "
        f"f2 rel. err <= {m['max_f2_err']:.1e}" for n, m in summary))


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 else float("inf")


def _row(b: dict) -> str:
    for key, hv in (("hyb_ratio", "hv_hybrid"), ("uni_ratio", "hv_union"), ("ga_ratio", "hv_nsga2")):
        b[key] = _ratio(b[hv], b["hv_stock"])
    return (f"{b['name']:10} {b['seed']:4} {b['nsga2_s']:9.2f} {b['cluster_s']:7.3f} {b['ls_s']:6.2f} "
            f"{b['total_s']:7.2f} {b['ev_ga']:>6}+{b['ev_ls']:<5} {b['feasible']:4} {b['n_front']:5} "
            f"{b['n_cand']:4} | {b['hv_nsga2']:6.3f} {b['hv_clustered']:6.3f} {b['hv_hybrid']:6.3f} "
            f"{b['hv_union']:6.3f} {b['hv_stock']:6.3f} | {b['hyb_ratio']:7.3f} {b['uni_ratio']:7.3f} "
            f"{b['ga_ratio']:6.3f} {b['arc_ratio']:7.3f} {b['hyb_stock_archive']:7.3f} {b['stock_s']:7.2f} | "
            f"{b['rate']:7.0f} {b['f2_err']:7.1e} {b['edge']:4} "
            f"{b['n_lattice']:3} {b['survivors']['lattice']:6}/{b['survivors']['lifted']:<6} "
            f"{b['len_km'][0]:4.1f}-{b['len_km'][1]:<4.1f}")


if __name__ == "__main__":
    main()
