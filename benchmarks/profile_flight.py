"""Where a flight's time goes, per 120 Hz step (run by hand).

    python benchmarks/profile_flight.py [curve] [top] [sky]

Flies one benchmark curve (bench_flight.py; default "S-curve") from a reused trimmed start and
prints (``sky`` "ideal", the default: calm air, true state, no servo model; "real": 5 m/s wind
and light turbulence, the "gnss" navigation preset and the default servo model, as a Monte
Carlo flight of the built-in scenarios): the CPU time of the set-up stages and of the loop, the loop's cost per step split into
JSBSim's own step (``fdm.run()`` alone on the restored model, same number of steps) and the rest
(our Python: reading the judged quantities, extrema, autopilot, terrain), then the `top` (default
15) functions of a cProfile of the whole fly() by own time, and the load average.
"""
from __future__ import annotations

import cProfile
import importlib
import os
import pstats
import sys
import time
from pathlib import Path

from flightcheck.envelope import flight_envelope
from flightcheck.sensors import navigation_model
from flightcheck.servo import ServoModel
from flightcheck.start import restore
from flightcheck.wind import WindCondition
from planner.terrain.grid import flat_terrain

sys.path.insert(0, str(Path(__file__).parent))
from bench_flight import curves  # noqa: E402

fly_module = importlib.import_module("flightcheck.flight")


def main(curve: str = "S-curve", top: int = 15, sky: str = "ideal") -> None:
    env = flight_envelope("aerosonde", 25.0, 40.0)
    terrain = flat_terrain(0.0, 30_000.0, 11)
    wind, sky_settings = None, {}
    if sky == "real":
        wind = WindCondition(speed_mps=5.0, from_deg=250.0, turbulence="light", seed=7)
        sky_settings = {"navigation": navigation_model("gnss"), "servo": ServoModel()}
    config = fly_module.FlightConfig(clearance_margin_m=50.0, **sky_settings)
    path = curves(env.min_turn_radius_m, env.max_climb_angle_deg, env.max_descent_angle_deg)[curve]
    start = fly_module.prepare_start(path, terrain, config, env)
    cpu = {}
    for name in ("restore", "run_loop", "_result"):
        original = getattr(fly_module, name)

        def timed(*args, _original=original, _name=name, **kwargs):
            t = time.process_time()
            out = _original(*args, **kwargs)
            cpu[_name] = time.process_time() - t
            return out

        setattr(fly_module, name, timed)
    t = time.process_time()
    r = fly_module.fly(path, terrain, config, env, start=start, wind=wind)
    whole = time.process_time() - t
    steps = round(r.flight_time_s * config.rate_hz)
    fdm = restore(start)
    t = time.process_time()
    for _ in range(steps):
        fdm.run()
    jsbsim_s = time.process_time() - t
    print(f"{curve}: {r.flight_time_s:.1f} s simulated, {steps} steps; load average {os.getloadavg()[0]:.2f}")
    print(f"CPU: whole fly() {whole:.3f} s ({r.flight_time_s / whole:.0f}x real time), restore {cpu['restore']:.4f} s, "
          f"loop {cpu['run_loop']:.3f} s, result {cpu['_result']:.4f} s")
    loop_us, jsbsim_us = cpu["run_loop"] / steps * 1e6, jsbsim_s / steps * 1e6
    print(f"per 120 Hz step: loop {loop_us:.2f} us = JSBSim run() {jsbsim_us:.2f} us + ours {loop_us - jsbsim_us:.2f} us")
    profile = cProfile.Profile()
    profile.enable()
    fly_module.fly(path, terrain, config, env, start=start, wind=wind)
    profile.disable()
    pstats.Stats(profile).sort_stats("tottime").print_stats(top)


if __name__ == "__main__":
    main(*(int(a) if a.isdigit() else a for a in sys.argv[1:]))
