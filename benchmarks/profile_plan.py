"""Where a plan's time goes, by evaluation kernel (run by hand).

    python benchmarks/profile_plan.py SCENARIO.toml [--quick]

Loads the scenario (a built-in name or a .toml path, e.g. one ``bench_scale_dem.py`` writes),
derives its limits from the aircraft as plan-then-fly does (not timed), builds the evaluator and
evaluates one path (kernel compilation or cache load, not timed), then times
``planner.plan.plan`` with each kernel wrapped: f2 (the risk sums, per-node or four-row), the
dense samples (clearance and envelope metrics), the curve points (length, turn angles) and the
whole of ``Evaluator.evaluate``; the rest is NSGA-II, the local search and the archive.  Wall
seconds of the calls (with numba's threads, ``NUMBA_NUM_THREADS``), the plan's CPU seconds and
the number of calls, as one JSON line.
"""
from __future__ import annotations

import argparse
import json
import time
from collections import Counter
from pathlib import Path

from planner.evaluate import kernels, objectives

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
#: label -> (module, attribute) of the wrapped calls; f2 is the first (risk_model "radius") or the
#: second ("paper", every node)
WRAPPED = {"f2": (kernels, "inverse_square_sums_within"), "f2_every_node": (kernels, "inverse_square_sums"),
           "dense": (kernels, "dense_evaluate"), "line": (kernels, "line_evaluate"),
           "evaluate": (objectives.Evaluator, "evaluate")}


def profile(scenario) -> dict:
    """Time ``plan(scenario)`` by kernel (module doc); the wrappers are removed afterwards."""
    from planner.plan import plan

    wall, calls, saved = Counter(), Counter(), {}

    def wrap(label, owner, name):
        real = saved[label] = getattr(owner, name)

        def timed(*args, **kw):
            t = time.perf_counter()
            try:
                return real(*args, **kw)
            finally:
                wall[label] += time.perf_counter() - t
                calls[label] += 1
        setattr(owner, name, timed)

    ev = objectives.Evaluator.from_scenario(scenario)
    ev.evaluate(ev.encoding.straight_line_seed(0.0)[None])
    for label, (owner, name) in WRAPPED.items():
        wrap(label, owner, name)
    try:
        t, c = time.perf_counter(), time.process_time()
        r = plan(scenario, evaluator=ev)
        total, cpu = time.perf_counter() - t, time.process_time() - c
    finally:
        for label, (owner, name) in WRAPPED.items():
            setattr(owner, name, saved[label])
    out = {"plan_s": round(total, 3), "cpu_s": round(cpu, 2), "evaluations": r.n_evaluations_nsga2 +
           r.n_evaluations_local_search, "candidates": len(r.X)}
    out.update({f"{k}_s": round(wall[k], 3) for k in WRAPPED})
    out["rest_s"] = round(total - wall["evaluate"], 3)
    out["calls"] = dict(calls)
    return out


def main(argv=None) -> dict:
    from plan_then_fly.pipeline import RunOptions, envelope, prepare, with_derived_limits
    from planner.scenario.load import load_scenario

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", help="built-in name or .toml path")
    ap.add_argument("--quick", action="store_true", help="plan-then-fly's reduced --quick budget")
    args = ap.parse_args(argv)
    path = Path(args.scenario)
    s = load_scenario(path if path.suffix == ".toml" else SCENARIOS / f"{args.scenario}.toml")
    out = profile(prepare(with_derived_limits(s, envelope(s)), RunOptions(quick=args.quick)))
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
