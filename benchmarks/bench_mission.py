"""Whole missions on the built-in scenarios: each candidate flown en route only and whole (run by hand).

    python benchmarks/bench_mission.py [--quick] [--end loiter|rtl|land] [--flight enroute|whole] [scenario ...]

Per built-in scenario (or the named ones): plan (``--quick``: the reduced budget of
``plan-then-fly --quick``; ``[mission] flight`` as in the file or ``--flight``: with ``"whole"``
the planner keeps the turn after the goal clear, its ``end_turn`` constraint), plan each
candidate's whole mission (``[mission]`` as in the file, ``--end`` overrides its end), fly every
candidate in calm air twice, the en-route waypoints
(what the default flight check flies) and the whole mission (``[mission] flight = "whole"``),
and print per candidate the verdict of each phase (phases.csv's reasons), the mission's own
problems, simulated and CPU seconds of both flights; then per scenario and in total the ratio
whole / en route of simulated and CPU time, which is what the default run's flights (calm and
Monte Carlo: every run flies the same path) would cost more.  CPU time, as the machine may be
shared; the load average is printed.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import time

from plan_then_fly.options import QUICK_OPTIMIZER
from plan_then_fly.pipeline import envelope, flight_config, fly_stage, plan_stage, with_derived_limits
from plan_then_fly.report import phases
from planner.scenario.load import load_scenario


def _scenario(path, quick: bool, end: str | None, flight: str | None = None):
    s = load_scenario(path)
    if flight is not None:
        s = dataclasses.replace(s, mission=dataclasses.replace(s.mission, flight=flight))
    if quick:
        s = s.with_optimizer(**dict(QUICK_OPTIMIZER, n_clusters=min(s.optimizer.n_clusters, 5)))
    if end is not None:
        s = dataclasses.replace(s, mission=dataclasses.replace(s.mission, end=end))
    return with_derived_limits(s, envelope(s))


def _fly(label, legs, reference, s, config, env):
    t0 = time.process_time()
    f = fly_stage(label, legs, s.terrain, config, env, reference).flight
    return f, time.process_time() - t0


def main() -> None:
    from plan_then_fly.cli.args import builtin_scenarios

    p = argparse.ArgumentParser()
    p.add_argument("--quick", action="store_true")
    p.add_argument("--end", choices=("loiter", "rtl", "land"))
    p.add_argument("--flight", choices=("enroute", "whole"))
    p.add_argument("names", nargs="*")
    args = p.parse_args()
    files = sorted(builtin_scenarios().glob("*.toml"))
    files = [f for f in files if not args.names or f.stem in args.names]
    totals = [0.0, 0.0, 0.0, 0.0]
    for f in files:
        s = _scenario(f, args.quick, args.end, args.flight)
        stage = plan_stage(s)
        config, env = flight_config(s), envelope(s)
        sums = [0.0, 0.0, 0.0, 0.0]
        print(f"{s.name}: end {s.mission.end}, {len(stage.plan.labels)} candidates")
        for i, label in enumerate(stage.plan.labels):
            plan = stage.mission_plans[i]
            enroute, cpu_e = _fly(label, stage.waypoints[i].xyz_m, stage.plan.track[i], s, config, env)
            m = plan.mission
            whole, cpu_w = _fly(label, m.waypoints_xyz_m, m.reference_xyz_m, s, config, env)
            table = phases.with_phase(whole.timeseries_frame(), m)
            by_phase = phases.phase_table(label, table, whole)
            verdicts = ", ".join(f"{r.phase} {r.reasons or 'ok'}" for r in by_phase.itertuples())
            print(f"  {label}: en route {'ok' if enroute.flown_feasible else ';'.join(enroute.flown_reasons)} "
                  f"{enroute.flight_time_s:.0f} s sim {cpu_e:.2f} CPU-s | whole "
                  f"{'ok' if whole.flown_feasible else ';'.join(whole.flown_reasons)} "
                  f"{whole.flight_time_s:.0f} s sim {cpu_w:.2f} CPU-s | phases: {verdicts}"
                  + (f" | mission problems: {'; '.join(plan.problems)}" if plan.problems else ""))
            for k, v in enumerate((enroute.flight_time_s, whole.flight_time_s, cpu_e, cpu_w)):
                sums[k] += v
        if not stage.plan.labels:
            print(f"  no candidates: {stage.plan.message}")
            continue
        print(f"  whole / en route: sim x{sums[1] / sums[0]:.2f}, CPU x{sums[3] / sums[2]:.2f}")
        totals = [a + b for a, b in zip(totals, sums)]
    print(f"all: sim {totals[0]:.0f} -> {totals[1]:.0f} s (x{totals[1] / totals[0]:.2f}), CPU {totals[2]:.1f} -> "
          f"{totals[3]:.1f} s (x{totals[3] / totals[2]:.2f}); load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
