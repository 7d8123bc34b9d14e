"""Robustness in a declared sky: built-in scenarios flown with another [wind] table (run by hand).

    python benchmarks/bench_robust.py paper-p2 paper-p3 jacksboro --wind 5 light --wind 10 moderate \\
        [--runs 20] [--navigation gnss] [--quick] [--rev REV] [--out DIR] [--save results.csv]

For each scenario and each ``--wind SPEED TURBULENCE``: a copy of ``scenarios/<name>.toml`` whose
``[wind]`` table is replaced by ``speed_mps = SPEED, from_deg = "any", turbulence = TURBULENCE,
runs = RUNS`` (declared, so the planner's limits follow it) and whose ``[navigation]`` is
``preset = NAVIGATION`` (``--rev REV``: the scenario file as committed at REV, e.g. HEAD, not
the work tree's), run through ``plan-then-fly --workers 1`` (one process: run it under
``nice``), then read back from its candidates.csv and montecarlo.csv:

* robust: candidates ``robust_feasible`` among the planner-feasible ones (the issue's target:
  >= 95 % at 5 m/s light, >= 90 % at 10 m/s moderate);
* runs flown-feasible, and the failing runs' reasons with their counts;
* cross-track and vertical p95: over the runs of the planner-feasible candidates, each run's
  largest error against the planned curve (``xtrack_max_m``, ``vertical_max_m``: anywhere along
  the flight, up or down, at any height above the ground);
* what the vertical error is judged by: the 5th percentile over those runs of the least clearance
  above the margin (``flown_min_clearance_m`` - the margin) and of the least gap below the
  ceiling (the ceiling - ``flown_max_altitude_m``): a sink far above the terrain is a large
  vertical error and no threat;
* the run's CPU seconds (this process's children) and its robustness diagnosis, if any.
"""
from __future__ import annotations

import argparse
import json
import re
import resource
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
COLUMNS = ("scenario", "wind_mps", "turbulence", "navigation", "runs", "quick", "planner_feasible", "robust",
           "robust_pct", "runs_ok", "runs_total", "xtrack_p95_m", "vertical_p95_m", "clearance_p05_m", "ceiling_gap_p05_m",
           "reasons", "cpu_s")


def with_sky(text: str, speed_mps: float, turbulence: str, runs: int, navigation: str) -> str:
    """``text`` (a scenario TOML) with its ``[wind]`` and ``[navigation]`` tables replaced."""
    for table in ("wind", "navigation"):      # from the header to the next table header or the end
        text = re.sub(rf"(?ms)^\[{table}\]\s*$.*?(?=^\[|\Z)", "", text)
    return (text.rstrip() + f'\n\n[wind]\nspeed_mps = {speed_mps:g}\nfrom_deg = "any"\n'
            f'turbulence = "{turbulence}"\nruns = {runs}\n\n[navigation]\npreset = "{navigation}"\n')


def measure(name: str, speed: float, turbulence: str, args) -> dict:
    """Run one copy and read its results back (module text)."""
    tag = f"{name}-w{speed:g}-{turbulence}-{args.navigation}"
    work = Path(args.out) / tag
    work.mkdir(parents=True, exist_ok=True)
    copy = work / f"{name}.toml"
    if args.rev:
        text = subprocess.run(["git", "-C", str(ROOT), "show", f"{args.rev}:scenarios/{name}.toml"],
                              capture_output=True, text=True, check=True).stdout
    else:
        text = (ROOT / "scenarios" / f"{name}.toml").read_text()
    copy.write_text(with_sky(text, speed, turbulence, args.runs, args.navigation))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    cmd = [sys.executable, "-m", "plan_then_fly.cli", str(copy), "--out", str(work / "out"), "--workers", "1"]
    done = subprocess.run(cmd + (["--quick"] if args.quick else []), capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    folder = work / "out" / name
    if done.returncode != 0 or not (folder / "candidates.csv").exists():
        print(f"{tag}: exit {done.returncode}\n{done.stderr[-2000:]}", file=sys.stderr)
        return {"scenario": name, "wind_mps": speed, "turbulence": turbulence, "cpu_s": cpu}
    c = pd.read_csv(folder / "candidates.csv", keep_default_na=False)
    meta = json.loads((folder / "run.json").read_text())
    ok = c["planner_feasible"].astype(str).str.lower() == "true" if len(c) else pd.Series([], dtype=bool)
    if not ok.sum() or not (folder / "montecarlo.csv").exists():   # nothing planned: the planner's word
        return {"scenario": name, "wind_mps": speed, "turbulence": turbulence, "navigation": args.navigation,
                "runs": args.runs, "quick": args.quick, "planner_feasible": int(ok.sum()), "cpu_s": cpu,
                "diagnosis": meta.get("message", "")}
    robust = int((c.loc[ok, "robust_feasible"].astype(str).str.lower() == "true").sum())
    mc = pd.read_csv(folder / "montecarlo.csv", keep_default_na=False)
    mc = mc[mc["label"].isin(set(c.loc[ok, "label"]))]
    flown = mc["flown_feasible"].astype(str).str.lower() == "true"
    reasons = Counter(r for rs in mc.loc[~flown, "flown_reasons"] for r in str(rs).split(";") if r)
    flight = meta["limits"]["flight"]
    clearance = mc["flown_min_clearance_m"].astype(float) - flight["clearance_margin_m"]
    ceiling_gap = flight["ceiling_m"] - mc["flown_max_altitude_m"].astype(float)
    return {"scenario": name, "wind_mps": speed, "turbulence": turbulence, "navigation": args.navigation,
            "runs": args.runs, "quick": args.quick, "planner_feasible": int(ok.sum()), "robust": robust,
            "robust_pct": 100.0 * robust / ok.sum() if ok.sum() else np.nan, "runs_ok": int(flown.sum()),
            "runs_total": len(mc), "xtrack_p95_m": float(np.percentile(mc["xtrack_max_m"].astype(float), 95)),
            "vertical_p95_m": float(np.percentile(mc["vertical_max_m"].astype(float), 95)),
            "clearance_p05_m": float(np.percentile(clearance, 5)), "ceiling_gap_p05_m": float(np.percentile(ceiling_gap, 5)),
            "reasons": " ".join(f"{k}:{v}" for k, v in reasons.most_common()), "cpu_s": cpu,
            "diagnosis": meta.get("robustness_diagnosis", "")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="+", help="built-in scenario names (scenarios/<name>.toml)")
    ap.add_argument("--wind", nargs=2, action="append", metavar=("SPEED_MPS", "TURBULENCE"), required=True)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--navigation", default="gnss")
    ap.add_argument("--quick", action="store_true", help="plan-then-fly --quick (reduced planning budget)")
    ap.add_argument("--rev", help="read the scenario files as committed at this git revision")
    ap.add_argument("--out", default="bench_robust_out")
    ap.add_argument("--save", help="append each result row to this CSV")
    args = ap.parse_args()
    for name in args.scenarios:
        for speed, turbulence in args.wind:
            row = measure(name, float(speed), turbulence, args)
            print(" ".join(f"{k}={row[k]:.4g}" if isinstance(row.get(k), float) else f"{k}={row.get(k)}"
                           for k in COLUMNS if k in row), flush=True)
            if row.get("diagnosis"):
                print(f"  diagnosis: {row['diagnosis']}", flush=True)
            if args.save:
                frame = pd.DataFrame([{k: row.get(k) for k in COLUMNS}])
                frame.to_csv(args.save, mode="a", header=not Path(args.save).exists(), index=False)


if __name__ == "__main__":
    main()
