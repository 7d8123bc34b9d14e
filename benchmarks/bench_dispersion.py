"""Tracking dispersion in turbulence: what the planner's tracking allowance must cover (run by hand).

    python benchmarks/bench_dispersion.py [--runs N] [--heights H ...] [--model agl|jsbsim] [level ...]

Flies each benchmark curve (bench_flight.py: straight, circle, S-curve, climbing helix, climb then
descend; ~3 km each; turns and slopes the planner could plan in 5 m/s) over flat ground at 0 m,
starting at heights above it (default 50, 150, 300, 600 m: the turbulence, flightcheck.turbulence,
is keyed to the height above the terrain; with ``--model jsbsim`` JSBSim's own, keyed to the same
numbers as heights above sea level) `runs` times (default 20) in 5 m/s of wind from a
direction drawn per run and each turbulence `level` (default none light moderate severe), the
weather drawn as the workflow draws it (plan_then_fly.montecarlo.conditions).  Prints per level
and height the p50 / p95 / p99 over flights of the largest |vertical error| and the largest
cross-track error of each flight, the p99 over all recorded samples of both, the largest bank
and the largest per-flight vertical RMS (``v rms``); the tables of planner.allowance and
planner.limit_terms.BANK_GUARD_DEG are taken from these numbers.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from flightcheck import FlightConfig, flight_envelope, fly
from flightcheck.turbulence import scales
from flightcheck.wind import TURBULENCE_MODELS
from plan_then_fly.montecarlo import conditions
from planner.limits import SkyInputs, planned_limits
from planner.scenario.sky_tables import AircraftSpec, WindSpec
from planner.scenario.tables import ConstraintSpec
from planner.terrain.grid import flat_terrain

sys.path.insert(0, str(Path(__file__).parent))
from bench_flight import curves  # noqa: E402

HEIGHTS_M = (50.0, 150.0, 300.0, 600.0)


def _fly_level(level: str, runs: int, height_m: float, env, terrain, config, model: str = "agl") -> dict:
    spec = WindSpec(speed_mps=5.0, from_deg="any", turbulence=level, runs=runs, turbulence_model=model)
    vmax, xmax, vall, xall, bank, ok, fails, vrms = [], [], [], [], [], 0, [], []
    # Curves the planner could plan in this wind and turbulence: climbs and descents leave the
    # gust reserve of a scenario flown up to this height in 5 m/s (planner.limits, as
    # plan_then_fly.pipeline.with_derived_limits).  The turns keep the envelope's radius / 0.8
    # (tighter than the derived one, so the measured banks are on the safe side).
    sky = SkyInputs(gust_sigma_w_mps=scales(level, height_m)[2])
    lim = planned_limits(ConstraintSpec(ceiling_m=2000.0), AircraftSpec(), spec, terrain, env.inputs(), sky)
    paths = curves(env.min_turn_radius_m / 0.8, lim.max_climb_angle_deg, -lim.max_descent_angle_deg)
    for i, path in enumerate(paths.values()):
        path = path + np.array([0.0, 0.0, height_m - 300.0])
        for w in conditions(spec, 1, i):
            r = fly(path, terrain, config, env, wind=w)
            ok += bool(r.flown_feasible)
            fails.extend(r.flown_reasons)
            vmax.append(r.vertical_max_m)
            vrms.append(r.vertical_rms_m)
            xmax.append(r.xtrack_max_m)
            vall.append(np.abs(r.vertical_err_m))
            xall.append(np.abs(r.xtrack_m))
            bank.append(r.max_bank_deg)
    p = lambda v, q: float(np.percentile(v, q))  # noqa: E731
    va, xa = np.concatenate(vall), np.concatenate(xall)
    return {"n": len(vmax), "ok": ok, "v": [p(vmax, q) for q in (50, 95, 99)],
            "x": [p(xmax, q) for q in (50, 95, 99)], "v_all99": p(va, 99), "x_all99": p(xa, 99),
            "bank": max(bank), "fails": sorted(set(fails)), "vrms": max(vrms)}


def main(runs: int, levels, heights, model: str = "agl") -> None:
    env = flight_envelope("aerosonde", 25.0, 40.0)
    terrain = flat_terrain(0.0, 30_000.0, 11)
    # A margin below every start height: the clearance check stays in the verdict (a flight into
    # the ground fails), the dispersion is what is measured.
    config = FlightConfig(clearance_margin_m=min(20.0, 0.5 * min(heights)), corridor_half_width_m=200.0)
    print(f"{runs} runs per curve and height, 5 m/s from any direction, turbulence model {model}; "
          f"per-flight maxima: p50/p95/p99")
    print(f"{'level':9s} {'h':>6s} {'n':>4s} {'ok':>4s} {'|v| max p50/p95/p99 m':>22s} "
          f"{'xt max p50/p95/p99 m':>21s} {'|v| p99':>7s} {'xt p99':>6s} {'bank':>5s} {'v rms':>5s} {'wall s':>6s}")
    for level in levels:
        for h in heights:
            t0 = time.perf_counter()
            s = _fly_level(level, runs if level != "none" else 1, h, env, terrain, config, model)
            v, x = "/".join(f"{a:.1f}" for a in s["v"]), "/".join(f"{a:.1f}" for a in s["x"])
            print(f"{level:9s} {h:6.0f} {s['n']:4d} {s['ok']:4d} {v:>22s} {x:>21s} {s['v_all99']:7.1f} "
                  f"{s['x_all99']:6.1f} {s['bank']:5.1f} {s['vrms']:5.2f} {time.perf_counter() - t0:6.1f} {','.join(s['fails'])}", flush=True)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("levels", nargs="*", default=["none", "light", "moderate", "severe"])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--heights", type=float, nargs="+", default=list(HEIGHTS_M))
    parser.add_argument("--model", choices=TURBULENCE_MODELS, default="agl")
    a = parser.parse_args()
    main(a.runs, a.levels, a.heights, a.model)
