"""Navigation error per preset: the sensor and estimator model alone, no JSBSim (run by hand).

    python benchmarks/bench_navigation.py [--runs N] [--duration S] [--flights ROUNDS]

A synthetic flight of 150 s at 25 m/s in a 3 m/s wind from the west: 30 s straight, a 180 deg
turn at 0.1 rad/s, straight, a 180 deg turn back, straight (the "degraded" outage, 20-50 s,
covers the end of the first leg and the first turn); ``--duration S`` repeats that pattern
for S seconds (1800 s: a 45 km flight, longer than any built-in's slowest).  Per run (its own seed) the largest
horizontal (magnitude) and vertical estimate error; printed: p50 / p95 / max over the runs per
preset, the numbers behind flightcheck.sensors.NAV_ERROR_P95_M, and the cost of one update.

``--flights ROUNDS``: instead, the cost of a JSBSim flight (a 3 km S-curve from a reused trimmed
start) on the true state, on "gnss" estimates, and on them through the default servo model,
interleaved ROUNDS times in one process (a shared machine's load drifts alike for all three):
median CPU seconds per flight and the ratios to the true-state flight.
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

from flightcheck.estimator import Navigator, sensor_rng
from flightcheck.sensors import PRESETS, navigation_model

DT_S, V_MPS, T_S, WIND_EAST_MPS = 0.05, 25.0, 150.0, 3.0


def synthetic_flight(duration_s: float = T_S):
    """(t, x, y, vx, vy, heading) of the module text's flight, arrays at DT_S."""
    t = np.arange(int(duration_s / DT_S)) * DT_S
    half, tp = math.pi / 0.1, t % T_S
    rate = np.where((tp > 30) & (tp < 30 + half), 0.1, 0.0) - np.where((tp > 90) & (tp < 90 + half), 0.1, 0.0)
    psi = np.cumsum(rate) * DT_S
    vx, vy = V_MPS * np.sin(psi) + WIND_EAST_MPS, V_MPS * np.cos(psi)
    return t, np.cumsum(vx) * DT_S, np.cumsum(vy) * DT_S, vx, vy, psi


def largest_errors(preset: str, seed: int, flight) -> tuple[float, float, float]:
    """(largest horizontal error, largest vertical error, s per update) of one run."""
    t, x, y, vx, vy, psi = flight
    nav = Navigator(navigation_model(preset), DT_S, sensor_rng(seed))
    est = np.empty((len(t), 3))
    t0 = time.perf_counter()
    for k in range(len(t)):
        est[k] = nav.step(t[k], x[k], y[k], 500.0, vx[k], vy[k], 0.0, V_MPS, 0.0, 0.03, psi[k])[:3]
    cost = (time.perf_counter() - t0) / len(t)
    return float(np.max(np.hypot(est[:, 0] - x, est[:, 1] - y))), float(np.max(np.abs(est[:, 2] - 500.0))), cost


def flight_costs(rounds: int) -> None:
    """Print the median CPU time of the three kinds of flight (module text)."""
    from flightcheck.envelope import flight_envelope
    from flightcheck.flight import FlightConfig, fly, prepare_start
    from flightcheck.servo import ServoModel
    from planner.terrain.grid import flat_terrain

    env = flight_envelope("aerosonde", V_MPS, 40.0)
    terrain = flat_terrain(0.0, 30_000.0, 11)
    s = np.linspace(0.0, 3000.0, 300)
    path = np.c_[s, 150.0 * np.sin(2 * math.pi * s / 1200.0), np.full_like(s, 300.0)]
    base = FlightConfig(clearance_margin_m=50.0)
    kinds = {"true state": base, "gnss": FlightConfig(clearance_margin_m=50.0, navigation=navigation_model("gnss")),
             "gnss + servo": FlightConfig(clearance_margin_m=50.0, navigation=navigation_model("gnss"),
                                          servo=ServoModel())}
    start = prepare_start(path, terrain, base, env)
    cpu = {k: [] for k in kinds}
    for _ in range(rounds):
        for k, config in kinds.items():
            c = time.process_time()
            r = fly(path, terrain, config, env, start=start)
            cpu[k].append(time.process_time() - c)
    ref = np.median(cpu["true state"])
    for k, v in cpu.items():
        print(f"{k:14s} {np.median(v):6.3f} CPU s per {r.flight_time_s:.0f} s flight  x{np.median(v) / ref:5.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=300)
    ap.add_argument("--duration", type=float, default=T_S)
    ap.add_argument("--flights", type=int, default=0)
    args = ap.parse_args()
    if args.flights:
        flight_costs(args.flights)
        return
    runs = args.runs
    flight = synthetic_flight(args.duration)
    print(f"{'preset':10s} {'horizontal p50/p95/max m':>26s} {'vertical p50/p95/max m':>24s}  us/update")
    for preset in PRESETS:
        if preset == "ideal":
            continue
        rows = np.array([largest_errors(preset, seed, flight) for seed in range(1, runs + 1)])
        h, v = rows[:, 0], rows[:, 1]
        print(f"{preset:10s} {np.percentile(h, 50):8.2f} {np.percentile(h, 95):8.2f} {h.max():8.2f} "
              f"{np.percentile(v, 50):7.2f} {np.percentile(v, 95):7.2f} {v.max():7.2f}   {1e6 * np.median(rows[:, 2]):6.2f}")


if __name__ == "__main__":
    main()
