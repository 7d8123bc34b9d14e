"""Flight-check speed and tracking quality on representative curves (run by hand).

    python benchmarks/bench_flight.py [aircraft]

Prints, per curve: sim seconds, wall seconds of the flight loop and of the whole fly()
(trim and control-derivative measurement included), their ratio, and the tracking errors;
then the peak resident memory of the process.  Curves respect the measured envelope:
curvature <= 1 / (1.5 R_min), climb and descent <= 0.6 of the trimmed limits.
"""
from __future__ import annotations

import importlib
import math
import resource
import sys
import time

import numpy as np

from flightcheck.envelope import flight_envelope
from planner.terrain import flat_terrain

# The module, not the `fly` function that flightcheck/__init__ re-exports under the same name.
fly_module = importlib.import_module("flightcheck.flight")


def curves(r_min: float, climb_deg: float, descent_deg: float) -> dict:
    s = np.linspace(0.0, 3000.0, 300)
    z = np.full_like(s, 300.0)
    r = 3.0 * r_min
    th = np.linspace(0.0, 2.0 * math.pi, 400)
    amp, wave = 150.0, 1200.0            # max curvature amp (2 pi / wave)^2 = 1 / (243 m)
    helix_r = 2.0 * r_min
    th_h = np.linspace(0.0, 3.0 * math.pi, 400)
    gam_h = math.radians(0.6 * climb_deg)
    return {
        "straight": np.c_[s, 0 * s, z],
        "circle 3 Rmin": np.c_[r * np.sin(th), r * np.cos(th) - r, np.full_like(th, 300.0)],
        "S-curve": np.c_[s, amp * np.sin(2 * math.pi * s / wave), z],
        "climbing helix 2 Rmin": np.c_[helix_r * np.sin(th_h), helix_r * np.cos(th_h) - helix_r,
                                       300.0 + helix_r * th_h * math.tan(gam_h)],
        "climb then descend": np.c_[s, 0 * s, 300.0 + np.minimum(s * math.tan(math.radians(0.6 * climb_deg)),
                                                                 (3000 - s) * math.tan(math.radians(0.6 * abs(descent_deg))))],
    }


def main(aircraft: str = "aerosonde") -> None:
    speed = 25.0 if aircraft == "aerosonde" else 45.0
    t0 = time.perf_counter()
    env = flight_envelope(aircraft, speed, 40.0)
    print(f"{aircraft}: envelope in {time.perf_counter() - t0:.2f} s: R_min {env.min_turn_radius_m:.1f} m, "
          f"climb {env.max_climb_angle_deg:.2f} deg, descent {env.max_descent_angle_deg:.2f} deg, "
          f"V_stall {env.stall_speed_mps:.1f} m/s")
    terrain = flat_terrain(0.0, 30_000.0, 11)
    config = fly_module.FlightConfig(aircraft=aircraft, cruise_speed_mps=speed, clearance_margin_m=50.0)
    loop_wall = {}
    original = fly_module.run_loop

    def timed(*args, **kwargs):
        t = time.perf_counter()
        out = original(*args, **kwargs)
        loop_wall["s"] = time.perf_counter() - t
        return out

    fly_module.run_loop = timed
    print(f"{'curve':24s} {'sim s':>6s} {'loop x':>7s} {'fly x':>6s} {'xt rms':>7s} {'xt max':>7s} "
          f"{'v rms':>6s} {'v max':>6s} {'bank':>5s} verdict")
    for name, path in curves(env.min_turn_radius_m, env.max_climb_angle_deg, env.max_descent_angle_deg).items():
        t = time.perf_counter()
        r = fly_module.fly(path, terrain, config, env)
        wall = time.perf_counter() - t
        print(f"{name:24s} {r.flight_time_s:6.1f} {r.flight_time_s / loop_wall['s']:7.0f} "
              f"{r.flight_time_s / wall:6.0f} {r.xtrack_rms_m:7.2f} {r.xtrack_max_m:7.2f} "
              f"{r.vertical_rms_m:6.2f} {r.vertical_max_m:6.2f} {r.max_bank_deg:5.1f} "
              f"{'feasible' if r.flown_feasible else r.flown_reasons}")
    fly_module.run_loop = original
    print(f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


if __name__ == "__main__":
    main(*sys.argv[1:])
