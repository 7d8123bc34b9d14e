"""Monte Carlo flight cost and tracking in wind (run by hand).

    python benchmarks/bench_montecarlo.py [runs] [turbulence]

Flies each benchmark curve (bench_flight.py) `runs` times (default 10) in 5 m/s of wind from a
direction drawn per run and `turbulence` (default light), weather drawn as the workflow draws it
(plan_then_fly.montecarlo.conditions), and prints per curve: flights/s and the real-time factor of
whole fly() calls (trim and control derivatives included), the success fraction, and the mean
cross-track / vertical RMS; then the same in calm air as the baseline of the same run.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from flightcheck import FlightConfig, flight_envelope, fly
from plan_then_fly.montecarlo import conditions
from planner.config import WindSpec
from planner.terrain import flat_terrain

sys.path.insert(0, str(Path(__file__).parent))
from bench_flight import curves  # noqa: E402


def main(runs: int = 10, turbulence: str = "light") -> None:
    env = flight_envelope("aerosonde", 25.0, 40.0)
    terrain = flat_terrain(0.0, 30_000.0, 11)
    config = FlightConfig(clearance_margin_m=50.0)
    spec = WindSpec(speed_mps=5.0, from_deg="any", turbulence=turbulence, runs=runs)
    print(f"{runs} runs per curve, 5 m/s from any direction, {turbulence} turbulence")
    print(f"{'curve':24s} {'weather':>8s} {'flights/s':>9s} {'RT x':>6s} {'ok':>6s} {'xt rms':>7s} {'v rms':>6s} "
          f"{'v max':>6s}")
    totals = {"wind": [0.0, 0.0, 0], "calm": [0.0, 0.0, 0]}
    for i, (name, path) in enumerate(curves(env.min_turn_radius_m, env.max_climb_angle_deg,
                                            env.max_descent_angle_deg).items()):
        for weather, winds in (("wind", conditions(spec, 1, i)), ("calm", [None] * runs)):
            t0, sim, res = time.perf_counter(), 0.0, []
            for w in winds:
                r = fly(path, terrain, config, env, wind=w)
                sim += r.flight_time_s
                res.append(r)
            wall = time.perf_counter() - t0
            for k, v in zip(range(3), (wall, sim, len(res))):
                totals[weather][k] += v
            ok = sum(r.flown_feasible for r in res)
            print(f"{name:24s} {weather:>8s} {len(res) / wall:9.2f} {sim / wall:6.0f} {ok:3d}/{len(res):<2d} "
                  f"{np.mean([r.xtrack_rms_m for r in res]):7.2f} {np.mean([r.vertical_rms_m for r in res]):6.2f} "
                  f"{np.max([r.vertical_max_m for r in res]):6.2f}")
    for weather, (wall, sim, n) in totals.items():
        print(f"all curves, {weather}: {n / wall:.2f} flights/s, {sim / wall:.0f}x real time")


if __name__ == "__main__":
    main(*(int(a) if a.isdigit() else a for a in sys.argv[1:]))
