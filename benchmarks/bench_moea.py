"""The hybrid planner's candidates against pymoo's multi-objective algorithms at the same budget.

    python benchmarks/bench_moea.py                       # every built-in, 5 seeds, reference 10x
    python benchmarks/bench_moea.py paper-p1 --seeds 2    # some scenarios, fewer seeds
    python benchmarks/bench_moea.py --quick --reference-factor 2   # a reduced budget (smoke run)
    python benchmarks/bench_moea.py --docs docs/           # also write docs/moea-benchmark.md + .png
    python benchmarks/bench_moea.py jacksboro --save j.pkl  # scenarios in separate processes ...
    python benchmarks/bench_moea.py --merge j.pkl p.pkl --docs docs/   # ... tabulated together

Per scenario and seed the hybrid (``planner.plan``, as plan-then-fly runs it: envelope limits
derived from the aircraft) is run first and every row it evaluates is counted, lattice and
lifted seeds included; each pymoo algorithm then gets exactly that many evaluations, the
scenario's population size, its defaults otherwise, and the same seed: NSGA2, SMS-EMOA,
AGE-MOEA2, SPEA2, GDE3 and NSGA-III (Das-Dennis directions, one per population member).
MOEA/D is left out: pymoo's implementation refuses constrained problems.

Hypervolume (two objectives minimised, feasible points only) of the hybrid's candidates
(at most the scenario's n_candidates, 10) against each algorithm's whole final feasible front
and against its best subset of as many points as the hybrid has candidates (exact, by dynamic
programming over the sorted front), in one normalisation per seed: the ideal and nadir of all
fronts of that seed and of the reference front, reference point (1.1, 1.1).  The reference front,
the best known, is per scenario: the hybrid and every algorithm run once more at
``--reference-factor`` times the budget of the scenario's first seed, merged with every archive of
every run (each run's every feasible non-dominated evaluated path) of the hybrid and the algorithms.

Targets: the candidates' HV >= 1.00 x every algorithm's on every scenario (median over seeds)
and >= 0.98 x the reference front's.  Wall times are per run on a shared machine: ratios only.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
from pymoo.core.problem import Problem
from pymoo.optimize import minimize

from plan_then_fly.options import RunOptions
from plan_then_fly.pipeline import envelope, prepare, with_derived_limits
from planner.evaluate.objectives import Evaluator
from planner.optimize.archive import Archive
from planner.hybrid import hybrid_settings
from planner.plan import plan
from planner.scenario.load import load_scenario
from planner.select.front import non_dominated_2d

from moea_report import BEST_K, table, verdicts, write_docs   # benchmarks/moea_report.py

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
REF_POINT = 1.1
ALGORITHMS = ("NSGA2", "SMS-EMOA", "AGE-MOEA2", "SPEA2", "GDE3", "NSGA-III")

def make_algorithm(name: str, pop_size: int):
    """A pymoo algorithm with its defaults and the scenario's population size."""
    from pymoo.algorithms.moo.age2 import AGEMOEA2
    from pymoo.algorithms.moo.gde3 import GDE3
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.algorithms.moo.nsga3 import NSGA3
    from pymoo.algorithms.moo.sms import SMSEMOA
    from pymoo.algorithms.moo.spea2 import SPEA2
    from pymoo.util.ref_dirs import get_reference_directions

    if name == "NSGA-III":
        dirs = get_reference_directions("das-dennis", 2, n_partitions=pop_size - 1)
        return NSGA3(ref_dirs=dirs, pop_size=pop_size)
    return {"NSGA2": NSGA2, "SMS-EMOA": SMSEMOA, "AGE-MOEA2": AGEMOEA2, "SPEA2": SPEA2,
            "GDE3": GDE3}[name](pop_size=pop_size)

class CountingEvaluator(Evaluator):
    """The scenario's evaluator, counting every row it evaluates."""

    def __init__(self, scenario) -> None:
        super().__init__(scenario)
        self.rows = 0

    def __call__(self, X):
        self.rows += len(X)
        return super().__call__(X)

class _Problem(Problem):
    """An evaluate function ``X -> (F, G)`` as a pymoo problem."""

    def __init__(self, evaluate, xl, xu, n_con: int) -> None:
        super().__init__(n_var=len(xl), n_obj=2, n_ieq_constr=n_con, xl=xl, xu=xu)
        self._f = evaluate

    def _evaluate(self, X, out, *args, **kwargs):
        out["F"], out["G"] = self._f(np.asarray(X, float))

def feasible_front(F: np.ndarray, G: np.ndarray) -> np.ndarray:
    """The non-dominated feasible rows of ``F`` (by increasing f1); none of none."""
    F = np.asarray(F, float).reshape(-1, 2)
    if not len(F):
        return F
    G = np.asarray(G, float).reshape(len(F), -1)
    ok = np.flatnonzero(np.all(G <= 0.0, axis=1))
    return F[ok[non_dominated_2d(F[ok])]]

def run_algorithm(name: str, scenario, evaluator, n_eval: int, seed: int) -> dict:
    """One pymoo run of ``n_eval`` evaluations: its final feasible front, its archive, wall time."""
    archive = Archive(evaluator.n_var, evaluator.n_con)
    enc = evaluator.encoding
    problem = _Problem(archive.wrap(evaluator), enc.xl, enc.xu, evaluator.n_con)
    t0, c0 = time.perf_counter(), time.process_time()
    res = minimize(problem, make_algorithm(name, scenario.optimizer.pop_size), ("n_eval", n_eval),
                   seed=seed, verbose=False)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    pop = res.pop
    return {"front": feasible_front(pop.get("F"), pop.get("G")), "archive": archive.F, "wall_s": wall,
            "cpu_s": cpu}

def run_hybrid(scenario, ls_phases: int | None = None) -> dict:
    """The hybrid planner: its candidates, its archive, the rows it evaluated, wall time.
    ``ls_phases``: the local search in that many parts (``HybridSettings.ls_phases``; None: the
    scenario's hybrid as it is)."""
    ev = CountingEvaluator(scenario)
    ev(ev.encoding.straight_line_seed(0.0)[None])   # numba compile / cache load, not counted
    ev.rows = 0
    hybrid = None if ls_phases is None else dataclasses.replace(hybrid_settings(scenario), ls_phases=ls_phases)
    t0, c0 = time.perf_counter(), time.process_time()
    r = plan(scenario, evaluator=ev, hybrid=hybrid)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    cand = feasible_front(r.F, r.G)
    return {"front": cand, "archive": r.archive_F, "n_eval": ev.rows, "wall_s": wall, "cpu_s": cpu,
            "evaluator": ev}

# -- hypervolume ------------------------------------------------------------------------------
def hv2d(F: np.ndarray, ref: float = REF_POINT) -> float:
    """Hypervolume of normalised points ``F (n, 2)`` (minimised) below the point (ref, ref)."""
    F = np.asarray(F, float).reshape(-1, 2)
    F = F[np.all(F < ref, axis=1)]
    if not len(F):
        return 0.0
    P = F[non_dominated_2d(F)]                       # f1 increasing, f2 decreasing
    upper = np.r_[ref, P[:-1, 1]]
    return float(np.sum((ref - P[:, 0]) * (upper - P[:, 1])))

def best_subset_hv(F: np.ndarray, k: int, ref: float = REF_POINT) -> float:
    """The largest hypervolume of at most ``k`` points of ``F (n, 2)`` (normalised, minimised).

    Exact: on the front sorted by f1 (f2 decreasing), a chain's HV is the sum over its points of
    (ref - f1_i) (f2_prev - f2_i) with f2_prev = ref for the first, so the best chain of j points
    ending at i extends the best chain of j - 1 points ending before i (dynamic programming,
    O(k n^2))."""
    F = np.asarray(F, float).reshape(-1, 2)
    F = F[np.all(F < ref, axis=1)]
    if not len(F) or k < 1:
        return 0.0
    P = F[non_dominated_2d(F)]
    x, y = P[:, 0], P[:, 1]
    width = ref - x
    best = width * (ref - y)                            # chains of one point ending at i
    top = float(best.max())
    earlier = np.tri(len(P), k=-1, dtype=bool)          # earlier[i, p]: p < i
    for _ in range(1, min(k, len(P))):
        gain = best[None, :] + width[:, None] * (y[None, :] - y[:, None])
        best = np.where(earlier, gain, -np.inf).max(axis=1)
        top = max(top, float(best.max()))
    return top

def normalised(fronts: dict, ideal: np.ndarray, nadir: np.ndarray) -> dict:
    span = np.where(nadir > ideal, nadir - ideal, 1.0)
    return {k: (np.asarray(F, float).reshape(-1, 2) - ideal) / span for k, F in fronts.items()}

def seed_row(hyb: dict, algos: dict, reference: np.ndarray) -> dict:
    """Every hypervolume and ratio of one seed, in that seed's normalisation."""
    fronts = {"hybrid": hyb["front"], "reference": reference, **{a: r["front"] for a, r in algos.items()}}
    every = np.vstack([F for F in fronts.values() if len(F)])
    N = normalised(fronts, every.min(axis=0), every.max(axis=0))
    k = BEST_K
    h = hv2d(N["hybrid"])
    row = {"hv_hybrid": h, "hv_reference": hv2d(N["reference"]), "n_candidates": len(hyb["front"]),
           "n_eval": hyb["n_eval"], "wall_hybrid_s": hyb["wall_s"], "cpu_hybrid_s": hyb["cpu_s"]}
    row["hyb_ref"] = _ratio(h, row["hv_reference"])
    # where the shortfall against the reference lies: the best n-point subset of the reference
    # (no n candidates can do better) and of the hybrid's own archive (what it had evaluated)
    n = max(1, len(hyb["front"]))
    N_arch = normalised({"a": hyb["archive"]}, every.min(axis=0), every.max(axis=0))["a"]
    row.update({"hv_hybrid_archive": hv2d(N_arch), "hvn_hybrid_archive": best_subset_hv(N_arch, n),
                "hvn_reference": best_subset_hv(N["reference"], n)})
    for a, r in algos.items():
        whole, best = hv2d(N[a]), best_subset_hv(N[a], k)
        row.update({f"hv_{a}": whole, f"hv10_{a}": best, f"ratio_{a}": _ratio(h, whole),
                    f"ratio10_{a}": _ratio(h, best), f"wall_{a}_s": r["wall_s"], f"cpu_{a}_s": r["cpu_s"],
                    f"front_{a}": len(r["front"])})
    return row

def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 else (float("inf") if a > 0 else float("nan"))

# -- one scenario -----------------------------------------------------------------------------
def load(path: Path, seed_offset: int, quick: bool):
    """The scenario as plan-then-fly runs it (derived limits), its seed moved by ``seed_offset``."""
    scenario = load_scenario(path)
    scenario = with_derived_limits(scenario, envelope(scenario))
    return prepare(scenario, RunOptions(seed=scenario.seed + seed_offset, quick=quick))

def long_hybrid_scenario(scenario, factor: float):
    """The scenario with ``factor`` times its generations: the hybrid's budget (2 x pop_size x
    generations, NSGA-II's share and the local search's alike) times ``factor``."""
    o = scenario.optimizer
    return dataclasses.replace(scenario, optimizer=dataclasses.replace(
        o, generations=max(1, int(round(factor * o.generations)))))

def warm_up(algorithms=ALGORITHMS) -> None:
    """Compile what the algorithms compile (AGE-MOEA2's numba kernels) before anything is timed:
    a few generations on pymoo's ZDT1 (a full front every generation) and BNH (constrained)."""
    from pymoo.problems import get_problem

    for name in ("zdt1", "bnh"):
        for a in algorithms:
            minimize(get_problem(name), make_algorithm(a, 20), ("n_gen", 5), seed=0, verbose=False)


def bench_scenario(path: Path, seeds: int, factor: float, quick: bool, algorithms=ALGORITHMS,
                   log=print, saved=None, ls_phases: int | None = None) -> dict:
    """Every seed's runs of one scenario, then the reference front and every seed's ratios.
    ``saved``: ``(front, factor)`` of a reference front another run saved for this scenario,
    merged into this one's (the best known front only grows); ``ls_phases``: :func:`run_hybrid`'s."""
    runs = []
    if len(load(path, 0, quick).optimizer.objectives) != 2:
        raise SystemExit(f"{path.stem}: bench_moea compares two-objective plans (length, risk) only")
    for k in range(seeds):
        scenario = load(path, k, quick)
        hyb = run_hybrid(scenario, ls_phases)
        algos = {a: run_algorithm(a, scenario, hyb["evaluator"], hyb["n_eval"], scenario.seed)
                 for a in algorithms}
        runs.append((scenario.seed, hyb, algos))
        log(f"  {scenario.name} seed {scenario.seed}: {hyb['n_eval']} evaluations, hybrid "
            f"{hyb['wall_s']:.1f} s, " + ", ".join(f"{a} {r['wall_s']:.1f} s" for a, r in algos.items()))
    first_seed, first, _ = runs[0]
    long_eval = int(round(factor * first["n_eval"]))
    archives = [F for _, h, al in runs for F in [h["archive"], *(r["archive"] for r in al.values())]]
    long_wall = {}
    for a in algorithms:
        r = run_algorithm(a, load(path, 0, quick), first["evaluator"], long_eval, first_seed + 1000)
        archives.append(r["archive"])
        long_wall[a] = r["wall_s"]
        log(f"  {path.stem} reference: {a} {long_eval} evaluations, {r['wall_s']:.1f} s")
    r = run_hybrid(long_hybrid_scenario(load(path, 1000, quick), factor), ls_phases)   # the hybrid too
    archives.append(r["archive"])
    long_wall["hybrid"] = r["wall_s"]
    log(f"  {path.stem} reference: hybrid {r['n_eval']} evaluations, {r['wall_s']:.1f} s")
    if saved is not None:
        archives.append(saved[0])
    every = np.vstack([F for F in archives if len(F)])
    reference = every[non_dominated_2d(every)]
    rows = [dict(seed=s, **seed_row(h, al, reference)) for s, h, al in runs]
    return {"name": path.stem, "seeds": seeds, "factor": factor, "quick": quick,
            "saved_factor": None if saved is None else saved[1],
            "rows": rows, "reference": reference, "long_eval": long_eval,
            "long_wall_s": long_wall, "fronts": {"hybrid": first["front"],
                                                  **{a: r["front"] for a, r in runs[0][2].items()}}}

def _log(text: str) -> None:
    print(text, flush=True)


def code_version() -> str:
    """The commit the planner ran at (``git rev-parse --short HEAD``), "+ uncommitted changes" when
    the packages or scenarios differ from it; "unknown" outside a git work tree."""
    import subprocess

    root = SCENARIOS.parent
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--", "planner", "flightcheck",
                                "plan_then_fly", "aircraft", "scenarios"], capture_output=True, text=True,
                               check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + (" + uncommitted changes" if dirty else "")


def _command(argv) -> str:
    import sys

    return " ".join(["python benchmarks/bench_moea.py", *map(str, sys.argv[1:] if argv is None else argv)])


def _saved_references(files, quick: bool) -> dict:
    """Scenario name -> (reference front, its reference factor) from ``--save`` files; a front saved
    with its own saved front merged keeps the larger factor."""
    import pickle

    out = {}
    for path in files:
        for r in pickle.loads(Path(path).read_bytes()):
            if r["quick"] != quick:
                raise SystemExit(f"{path}: {r['name']} was run {'with' if r['quick'] else 'without'} --quick")
            factor = max(r["factor"], r.get("saved_factor") or 0.0)
            if r["name"] in out:
                front = np.vstack([out[r["name"]][0], r["reference"]])
                out[r["name"]] = (front[non_dominated_2d(front)], max(factor, out[r["name"]][1]))
            else:
                out[r["name"]] = (r["reference"], factor)
    return out


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", help="built-in names or .toml paths (default: every built-in)")
    parser.add_argument("--seeds", type=int, default=5, help="seeds per scenario (default 5)")
    parser.add_argument("--reference-factor", type=float, default=10.0,
                        help="budget of the reference runs, times the hybrid's (default 10)")
    parser.add_argument("--quick", action="store_true", help="plan-then-fly's reduced --quick budget")
    parser.add_argument("--algorithms", nargs="+", default=list(ALGORITHMS), choices=ALGORITHMS)
    parser.add_argument("--docs", type=Path, help="write moea-benchmark.md and .png into this folder")
    parser.add_argument("--save", type=Path, help="also pickle the results here (for --merge)")
    parser.add_argument("--reference-from", type=Path, nargs="+", default=[],
                        help="merge the reference fronts these --save files hold (same scenarios) into this run's")
    parser.add_argument("--ls-phases", type=int, metavar="N",
                        help="the hybrid's local search in N parts (HybridSettings.ls_phases; default: the default's)")
    parser.add_argument("--merge", type=Path, nargs="+",
                        help="run nothing: tabulate the results --save wrote (scenarios run apart)")
    args = parser.parse_args(argv)
    if args.merge:
        import pickle

        results = [r for path in args.merge for r in pickle.loads(path.read_bytes())]
    else:
        paths = [Path(s) if s.endswith(".toml") else SCENARIOS / f"{s}.toml" for s in args.scenarios] or \
            sorted(SCENARIOS.glob("*.toml"))
        code = code_version()   # the modules are imported now: later edits do not reach this run
        warm_up(args.algorithms)
        results, saved = [], _saved_references(args.reference_from, args.quick)
        for p in paths:   # saved after each scenario: a run stopped early keeps what it finished
            results.append(dict(bench_scenario(p, args.seeds, args.reference_factor, args.quick,
                                               args.algorithms, log=_log, saved=saved.get(p.stem),
                                               ls_phases=args.ls_phases),
                                command=_command(argv), code=code))
            if args.save is not None:
                import pickle

                args.save.write_bytes(pickle.dumps(results))
    lines = table(results, args.algorithms) + [""] + verdicts(results, args.algorithms)
    print("\n".join(lines))
    if args.docs is not None:
        write_docs(results, args.docs, _command(argv), args.algorithms)
    return results

if __name__ == "__main__":
    main()
