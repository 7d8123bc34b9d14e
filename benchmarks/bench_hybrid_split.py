"""Where the hybrid's hypervolume goes: its NSGA-II / local-search split and its budget, against
the reference front that ``benchmarks/bench_moea.py --save`` kept for a scenario.

    python benchmarks/bench_moea.py paper-p2 --seeds 5 --save p2.pkl     # the reference (once)
    python benchmarks/bench_hybrid_split.py p2.pkl --seeds 3             # the hybrid's variants

Per seed (the scenario's seed + 0, 1, ...) the hybrid runs as plan-then-fly runs it and in
variants: NSGA-II given 10 %, 50 % (the paper's split) or 75 % of the same total budget
(``HybridSettings.nsga2_share``; the default gives it 25 % and the local search the rest), the
default's local search run in one part (the default until it took five) or 10 parts of its
budget, each part re-picking its members from the archive (``HybridSettings.ls_phases``,
:func:`planner.select.hv_search.phased_hv_search`), and the default at
3x the generations.  Each variant's candidates, its archive (every feasible
non-dominated path it evaluated) whole and the best n of it (n = its number of candidates,
chosen exactly) are measured against the saved reference front, normalised by the ideal and nadir
of the reference and the candidates (a stricter normalisation than bench_moea's, which also
spans every algorithm's front).  Run it at the commit the reference was made at: the page of
bench_moea names it; a planner changed since then moves every ratio.
"""

from __future__ import annotations

import argparse
import dataclasses
import pickle
import time
from pathlib import Path

import numpy as np

from planner.hybrid import hybrid_settings
from planner.plan import plan

import bench_moea as bm   # benchmarks/bench_moea.py, beside this file


def variants(scenario) -> dict:
    """Name -> (scenario, hybrid settings or None for the scenario's own)."""
    base = hybrid_settings(scenario)
    return {"default": (scenario, None),
            "NSGA-II 10 % / local search 90 %": (scenario, dataclasses.replace(base, nsga2_share=0.1)),
            "NSGA-II 50 % / local search 50 %": (scenario, dataclasses.replace(base, nsga2_share=0.5)),
            "NSGA-II 75 % / local search 25 %": (scenario, dataclasses.replace(base, nsga2_share=0.75)),
            "local search in one part": (scenario, dataclasses.replace(base, ls_phases=1)),
            "local search in 10 parts": (scenario, dataclasses.replace(base, ls_phases=10)),
            "default at 3x the generations": (bm.long_hybrid_scenario(scenario, 3), None)}


def measure(scenario, hybrid, reference: np.ndarray) -> list[float]:
    """``[candidates, archive, best n of the archive, best n of the reference]`` / HV(reference),
    then the evaluations and CPU seconds of the run."""
    ev = bm.CountingEvaluator(scenario)
    ev(ev.encoding.straight_line_seed(0.0)[None])      # compile / cache load, not counted
    ev.rows = 0
    c0 = time.process_time()
    r = plan(scenario, evaluator=ev, hybrid=hybrid)
    cpu = time.process_time() - c0
    cand = bm.feasible_front(r.F, r.G)
    every = np.vstack([reference, cand])
    N = bm.normalised({"R": reference, "C": cand, "A": r.archive_F}, every.min(axis=0), every.max(axis=0))
    hv_ref, n = bm.hv2d(N["R"]), max(1, len(cand))
    return [bm.hv2d(N["C"]) / hv_ref, bm.hv2d(N["A"]) / hv_ref, bm.best_subset_hv(N["A"], n) / hv_ref,
            bm.best_subset_hv(N["R"], n) / hv_ref, float(ev.rows), cpu]


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("saved", type=Path, help="a pickle bench_moea.py --save wrote (its first scenario)")
    parser.add_argument("--seeds", type=int, default=3, help="seeds (default 3)")
    args = parser.parse_args(argv)
    res = pickle.loads(args.saved.read_bytes())[0]
    path = bm.SCENARIOS / f"{res['name']}.toml"
    path = path if path.is_file() else Path(res["command"].split()[2])   # a .toml given by path
    rows: dict = {}
    for k in range(args.seeds):
        scenario = bm.load(path, k, res["quick"])
        for name, (s, hybrid) in variants(scenario).items():
            rows.setdefault(name, []).append(measure(s, hybrid, res["reference"]))
            print(f"  seed {scenario.seed} {name}: " + ", ".join(f"{v:.4f}" for v in rows[name][-1][:4]), flush=True)
    print(f"\n{res['name']}, median over {args.seeds} seed(s), each HV / HV(reference front):\n")
    print("| variant | candidates | archive, whole | best n of the archive | best n of the reference | "
          "evaluations | CPU s |\n|---|---|---|---|---|---|---|")
    for name, v in rows.items():
        m = np.median(np.array(v), axis=0)
        print(f"| {name} | {m[0]:.3f} | {m[1]:.3f} | {m[2]:.3f} | {m[3]:.3f} | {m[4]:.0f} | {m[5]:.2f} |")
    return rows


if __name__ == "__main__":
    main()
