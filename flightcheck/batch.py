"""``plan-then-fly``: plan every scenario, fly every candidate in JSBSim, write the reports.

Exit status: 0 every scenario ran (infeasible paths are results), 2 user error (bad arguments or
scenario file: one line on stderr, nothing written), 1 a scenario failed internally (the others
still ran; summary.csv lists it with its error).

Jobs (plan one scenario, fly one candidate, write one report) run in a process pool (spawn
context: numba and JSBSim are not fork-safe) or, with ``--workers 1``, in this process; every job
is seeded and deterministic, so the output does not depend on the worker count or the order in
which jobs finish.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import traceback
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path

from flightcheck.errors import FlightCheckError
from flightcheck.output import error_row, write_scenario, write_summary
from flightcheck.pipeline import (
    RunOptions, ScenarioOutcome, envelope, flight_config, fly_stage, plan_stage, prepare,
)
from flightcheck.progress import Bars, QueueProgress
from planner.scenario import ScenarioError, load_scenario

BUILTIN_SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


class UsageError(Exception):
    """Bad command-line input (argparse errors included)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # raise instead of exiting, so main() handles every user error once
        raise UsageError(message)


def parse_args(argv) -> argparse.Namespace:
    p = _Parser(prog="plan-then-fly", description="Plan every scenario (NSGA-II over B-splines), "
                "fly every candidate in JSBSim, write CSV/PNG/HTML reports.")
    p.add_argument("paths", nargs="*", type=Path, metavar="SCENARIO_FILE_OR_DIR",
                   help=f"scenario .toml files or folders of them (default: {BUILTIN_SCENARIOS})")
    p.add_argument("--out", type=Path, default=Path("reports"), help="output folder (default: reports)")
    p.add_argument("--seed", type=int, default=None, help="override every scenario's optimizer seed")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                   help="processes for planning and flights (default: number of cores)")
    p.add_argument("--quick", action="store_true", help="reduced budget for smoke runs")
    p.add_argument("--plan-only", action="store_true", help="plan, do not fly")
    args = p.parse_args(argv)
    if args.seed is not None and not 0 <= args.seed < 2**63:
        raise UsageError(f"--seed: must be a non-negative integer, got {args.seed}")
    if args.workers < 1:
        raise UsageError(f"--workers: must be >= 1, got {args.workers}")
    return args


def scenario_files(paths: list[Path]) -> list[Path]:
    """Files as given; folders expand to their ``*.toml`` (sorted); none given: the built-ins."""
    files = []
    for path in paths or [BUILTIN_SCENARIOS]:
        if path.is_dir():
            found = sorted(path.glob("*.toml"))
            if not found:
                raise UsageError(f"{path}: folder holds no .toml scenario files")
            files += found
        elif path.is_file():
            files.append(path)
        else:
            raise UsageError(f"{path}: no such file or folder")
    return files


def load_all(files: list[Path], options: RunOptions) -> tuple[list, dict]:
    """Load and validate every scenario before anything runs (a user error stops the run), and
    measure the flight envelope of each aircraft setting (which checks that its model loads).
    Returns the scenarios and ``{FlightConfig: FlightEnvelope}``."""
    scenarios, seen, envelopes = [], {}, {}
    for f in files:
        s = prepare(load_scenario(f), options)
        if s.name in seen:
            raise UsageError(f"{f}: name: {s.name!r} is also the name of {seen[s.name]}")
        seen[s.name] = f
        if not options.plan_only:
            try:
                config = flight_config(s)
                if config not in envelopes:
                    envelopes[config] = envelope(config)
            except FlightCheckError as exc:
                raise UsageError(f"{f}: aircraft: {exc}") from None
        scenarios.append(s)
    return scenarios, envelopes


class _Inline:
    """An executor that runs each job at once in this process (``--workers 1``)."""

    def submit(self, fn, *args) -> Future:
        future = Future()
        try:
            future.set_result(fn(*args))
        except Exception as exc:  # noqa: BLE001 - handed to the caller like a pool would
            future.set_exception(exc)
        return future

    def shutdown(self, *args, **kwargs):
        pass


def versions() -> dict:
    from importlib import metadata

    out = {"python": sys.version.split()[0]}
    for dist in ("uav-plan-then-fly", "numpy", "scipy", "pandas", "matplotlib", "pymoo", "jsbsim", "numba"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


def run_all(scenarios: list, envelopes: dict, options: RunOptions, out_dir: Path,
            workers: int) -> list[dict]:
    """Run every scenario through plan -> fly -> report; one summary row each, in input order."""
    names = [s.name for s in scenarios]
    bars = Bars(names)
    info = versions()
    if workers > 1:
        manager = multiprocessing.get_context("spawn").Manager()
        queue = manager.Queue()
        progress = QueueProgress(queue)
        pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    else:
        manager, queue, progress, pool = None, None, bars.update, _Inline()
    rows, plans, flights, pending = {}, {}, {}, {}

    def failed(name, exc):
        rows[name] = error_row(name, f"{type(exc).__name__}: {exc}")
        text = "".join(traceback.format_exception(exc))
        bars.write(f"{name}: internal error\n{text}", err=True)

    def report(name):
        outcome = ScenarioOutcome(plans[name], tuple(flights[name][k] for k in sorted(flights[name])),
                                  options, info)
        pending[pool.submit(write_scenario, outcome, out_dir)] = ("report", name, None)

    try:
        for s in scenarios:
            pending[pool.submit(plan_stage, s, progress)] = ("plan", s.name, None)
        while pending:
            done, _ = wait(list(pending), timeout=0.2, return_when=FIRST_COMPLETED)
            bars.drain(queue)
            for future in done:
                kind, name, label = pending.pop(future)
                if name in rows and kind != "report":
                    continue  # the scenario already failed
                try:
                    result = future.result()
                except Exception as exc:  # noqa: BLE001 - one scenario's failure must not stop the rest
                    failed(name, exc)
                    continue
                if kind == "plan":
                    plans[name], flights[name] = result, {}
                    labels = result.plan.labels if not options.plan_only else ()
                    if not labels:
                        report(name)
                    config = flight_config(result.scenario) if labels else None
                    bars.update(name, "flights", 0, len(labels))
                    for label, xyz in zip(labels, result.plan.samples):
                        job = pool.submit(fly_stage, label, xyz, result.scenario.terrain, config,
                                          envelopes[config])
                        pending[job] = ("fly", name, label)
                elif kind == "fly":
                    flights[name][label] = result
                    bars.update(name, "flights", len(flights[name]), len(plans[name].plan.labels))
                    if len(flights[name]) == len(plans[name].plan.labels):
                        report(name)
                else:
                    rows[name] = result
                    bars.write(f"{name}: {result['status']}, {result['candidates']} candidates, "
                               f"{result['planner_feasible']} planner-feasible, "
                               f"{result['flown_feasible']} flown-feasible -> {out_dir / name}")
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        if manager is not None:
            manager.shutdown()
        bars.close()
    return [rows[n] for n in names]


def main(argv: list[str] | None = None) -> int:
    """The console script; returns the exit status."""
    try:
        args = parse_args(argv)
        options = RunOptions(seed=args.seed, quick=args.quick, plan_only=args.plan_only)
        scenarios, envelopes = load_all(scenario_files(args.paths), options)
    except (UsageError, ScenarioError, FlightCheckError) as exc:
        print(f"plan-then-fly: error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    rows = run_all(scenarios, envelopes, options, args.out, args.workers)
    note = "quick run (reduced budget). " if options.quick else ""
    note += "plan only (no flights). " if options.plan_only else ""
    summary = write_summary(rows, args.out, note + f"{len(rows)} scenario(s).")
    print(summary.to_string(index=False))
    print(f"reports in {args.out}/ (open {args.out / 'index.html'})")
    return 1 if (summary["status"] == "error").any() else 0


if __name__ == "__main__":
    sys.exit(main())
