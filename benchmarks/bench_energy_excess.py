"""The energy turbulence costs beyond the planner's prediction (run by hand; ~1 CPU s per flight).

    python benchmarks/bench_energy_excess.py [--runs N] [--wind MPS] [--heights H ...] [level ...]

Flies one 8 km track over flat ground at 0 m (an S-curve of 1.2 km wavelength, 150 m amplitude,
climbing and descending 150 m at 3 deg twice, as a planned path does), starting ``H`` m above
the ground (default 300 and 900 m: the spec's gusts grow with the height), ``N`` times (default
20) for each turbulence ``level`` (default none light moderate severe) in ``MPS`` (default 10) of
mean wind from a direction drawn per run as the workflow draws it (plan_then_fly.montecarlo.
conditions), on the scenarios' default navigation ("gnss" + servos).  Per run the energy drawn
against the planner's prediction in that run's own steady wind (planner.evaluate.energy, the power
model measured as the workflow measures it); prints per level and height the median, p95 and
largest of flown / predicted - 1 over the runs that reached the goal.  The planner's
``planner.limit_terms.ENERGY_EXCESS`` holds a level's p95 (whole missions, docs/limits.md).
"""
from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np

from flightcheck import FlightConfig, flight_envelope, fly
from flightcheck.power import measure_power_model
from flightcheck.sensors import flight_settings
from plan_then_fly.montecarlo import conditions
from planner.evaluate.energy import predict_energy_wh
from planner.scenario.sky_tables import NavigationSpec, WindSpec
from planner.terrain.grid import flat_terrain


def track(height_m: float) -> np.ndarray:
    """The benchmark track (n, 3): see the module text."""
    s = np.linspace(0.0, 8000.0, 801)
    rise = 150.0
    run = rise / math.tan(math.radians(3.0))
    up = np.clip(np.minimum(s % 4000.0, 4000.0 - s % 4000.0) - 1000.0, 0.0, run) / run * rise
    return np.c_[s, 150.0 * np.sin(2 * math.pi * s / 1200.0), height_m + up]


def main(levels, runs: int, wind_mps: float, heights) -> None:
    env = flight_envelope("aerosonde", 25.0, 40.0)
    terrain = flat_terrain(0.0, 30_000.0, 11)
    config = dataclasses.replace(FlightConfig(clearance_margin_m=20.0, corridor_half_width_m=300.0),
                                 **flight_settings(NavigationSpec()))
    model = measure_power_model(env, config.energy_store(None))
    print(f"{runs} runs per level and height, {wind_mps:g} m/s from any direction; flown / predicted in the "
          f"run's own wind - 1 (%): median / p95 / largest over the runs that reached the goal")
    for level in levels:
        for h in heights:
            path = track(h)
            spec = WindSpec(speed_mps=wind_mps, from_deg="any", turbulence=level, runs=runs)
            excess = []
            for w in conditions(spec, 1, int(h)):
                r = fly(path, terrain, config, env, wind=w)
                if r.termination != "goal":
                    continue
                f = math.radians(w.from_deg)     # blowing from f: the air moves towards f + 180 deg
                predicted = predict_energy_wh(path, model, (-w.speed_mps * math.sin(f), -w.speed_mps * math.cos(f)))
                excess.append(r.energy_used_wh / predicted - 1.0)
            e = 100.0 * np.array(excess)
            text = " / ".join(f"{v:+.1f}" for v in (np.median(e), np.percentile(e, 95), e.max())) if len(e) else "-"
            print(f"{level:9s} {h:6.0f} m  {len(e):3d} runs  {text}", flush=True)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("levels", nargs="*", default=["none", "light", "moderate", "severe"])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--wind", type=float, default=10.0)
    parser.add_argument("--heights", type=float, nargs="+", default=[300.0, 900.0])
    a = parser.parse_args()
    main(a.levels, a.runs, a.wind, a.heights)
