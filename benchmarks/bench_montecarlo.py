"""Monte Carlo flight cost and tracking in wind (run by hand).

    python benchmarks/bench_montecarlo.py [runs] [turbulence]

Flies each benchmark curve (bench_flight.py) `runs` times (default 10) in 5 m/s of wind from a
direction drawn per run and `turbulence` (default light), weather drawn as the workflow draws it
(plan_then_fly.montecarlo.conditions), three ways: every run trimming for itself ("wind fresh",
the workflow before one trim per candidate), the runs starting from one trimmed start per curve
("wind reused", what the workflow does now; the prepare_start is counted), and `runs` calm flights
with fresh trims as the baseline of the same run.  Prints per curve and way: flights/s and the
real-time factor of whole fly() calls (wall and CPU time: the machine may be shared), the success
fraction, the mean cross-track / vertical RMS; then the totals with their ratios to the baseline,
and the load average.  Reused and fresh runs must agree exactly (checked).
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

from flightcheck import FlightConfig, flight_envelope, fly
from flightcheck.flight import prepare_start
from plan_then_fly.montecarlo import conditions
from planner.scenario.sky_tables import WindSpec
from planner.terrain.grid import flat_terrain

sys.path.insert(0, str(Path(__file__).parent))
from bench_flight import curves  # noqa: E402

WAYS = ("calm fresh", "wind fresh", "wind reused")


def main(runs: int = 10, turbulence: str = "light") -> None:
    env = flight_envelope("aerosonde", 25.0, 40.0)
    terrain = flat_terrain(0.0, 30_000.0, 11)
    config = FlightConfig(clearance_margin_m=50.0)
    spec = WindSpec(speed_mps=5.0, from_deg="any", turbulence=turbulence, runs=runs)
    print(f"{runs} runs per curve, 5 m/s from any direction, {turbulence} turbulence; "
          f"load average {os.getloadavg()[0]:.2f} at start")
    print(f"{'curve':22s} {'way':>11s} {'flights/s':>9s} {'RT x wall':>9s} {'RT x CPU':>8s} {'ok':>6s} "
          f"{'xt rms':>7s} {'v rms':>6s} {'v max':>6s}")
    totals = {way: [0.0, 0.0, 0.0, 0] for way in WAYS}       # wall s, CPU s, sim s, flights
    for i, (name, path) in enumerate(curves(env.min_turn_radius_m, env.max_climb_angle_deg,
                                            env.max_descent_angle_deg).items()):
        winds = conditions(spec, 1, i)
        flown = {}
        for way in WAYS:
            t0, c0 = time.perf_counter(), time.process_time()
            start = prepare_start(path, terrain, config, env) if way == "wind reused" else None
            res = [fly(path, terrain, config, env, wind=None if way == "calm fresh" else w, start=start)
                   for w in winds]
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            sim = sum(r.flight_time_s for r in res)
            for k, v in enumerate((wall, cpu, sim, len(res))):
                totals[way][k] += v
            flown[way] = res
            ok = sum(r.flown_feasible for r in res)
            print(f"{name:22s} {way:>11s} {len(res) / wall:9.2f} {sim / wall:9.0f} {sim / cpu:8.0f} "
                  f"{ok:3d}/{len(res):<2d} {np.mean([r.xtrack_rms_m for r in res]):7.2f} "
                  f"{np.mean([r.vertical_rms_m for r in res]):6.2f} {np.max([r.vertical_max_m for r in res]):6.2f}")
        same = all(a.metrics() == b.metrics() for a, b in zip(flown["wind fresh"], flown["wind reused"]))
        if not same:
            raise SystemExit(f"{name}: runs from the reused start differ from freshly trimmed runs")
    base = totals["calm fresh"]
    for way, (wall, cpu, sim, n) in totals.items():
        print(f"all curves, {way:11s}: {n / wall:.2f} flights/s, {sim / wall:.0f}x real time wall "
              f"({(sim / wall) / (base[2] / base[0]):.2f}x the calm fresh baseline), {sim / cpu:.0f}x CPU "
              f"({(sim / cpu) / (base[2] / base[1]):.2f}x)")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main(*(int(a) if a.isdigit() else a for a in sys.argv[1:]))
