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
import signal
import sys
import threading
import traceback
import warnings
from concurrent.futures import FIRST_COMPLETED, Future, wait
from multiprocessing.managers import SyncManager
from importlib.resources import files
from pathlib import Path

from flightcheck.errors import FlightCheckError
from plan_then_fly import outdir
from plan_then_fly.budget import check_flight_csv
from plan_then_fly.executor import RetryingPool, watch_parent
from plan_then_fly import dask_executor
from plan_then_fly import montecarlo
from plan_then_fly.output import error_row, remove_leftovers, write_scenario, write_summary
from plan_then_fly.pipeline import (
    QUICK_OPTIMIZER, RunOptions, ScenarioOutcome, envelope, envelope_key, flight_config, fly_stage, plan_stage,
    with_derived_limits,
    prepare,
)
from plan_then_fly.progress import Bars, QueueProgress, silence_stdout
from plan_then_fly.report.tables import FLIGHT_COLUMNS
from planner.scenario import ScenarioError, load_scenario

# The repo's scenarios/ folder, installed as package data (pyproject.toml).
BUILTIN_SCENARIOS = Path(files("plan_then_fly.scenarios"))


#: More processes than this is a typo, not a machine (each worker is a Python process of
#: ~200 MB with numba and JSBSim loaded).
MAX_WORKERS = 256


class UsageError(Exception):
    """Bad command-line input (argparse errors included)."""


class Stopped(BaseException):
    """SIGTERM or SIGHUP reached the parent: stop the run, exit 128 + the signal number."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _stop(signum, _frame):
    raise Stopped(signum)


def _out_path(text: str) -> Path:
    if not text:
        raise argparse.ArgumentTypeError("must not be empty")  # Path("") would mean "."
    return Path(text)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # raise instead of exiting, so main() handles every user error once
        raise UsageError(message)


def _cores() -> int:
    """Cores this process may use (the affinity mask, which containers and batch systems set)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on every platform
        return os.cpu_count() or 1


def parse_args(argv) -> argparse.Namespace:
    p = _Parser(prog="plan-then-fly", description="Plan every scenario (NSGA-II over B-splines), "
                "fly every candidate in JSBSim, write CSV/PNG/HTML reports.")
    p.add_argument("paths", nargs="*", type=Path, metavar="SCENARIO_FILE_OR_DIR",
                   help=f"scenario .toml files or folders of them (default: {BUILTIN_SCENARIOS})")
    p.add_argument("--out", type=_out_path, default=Path("reports"), help="output folder (default: reports)")
    p.add_argument("--seed", type=int, default=None, help="override every scenario's optimizer seed")
    p.add_argument("--workers", type=int, default=_cores(),
                   help="processes for planning and flights (default: number of cores)")
    p.add_argument("--quick", action="store_true", help="reduced budget for smoke runs ("
                   + ", ".join(f"{k} {v}" for k, v in QUICK_OPTIMIZER.items()) + ")")
    p.add_argument("--plan-only", action="store_true", help="plan, do not fly")
    p.add_argument("--dask", metavar="ADDRESS", default=None,
                   help="run the jobs on the Dask scheduler at ADDRESS (e.g. tcp://10.0.0.5:8786), or "
                   "'local' for a LocalCluster of --workers processes on 127.0.0.1 (needs the dask extra)")
    args = p.parse_args(argv)
    if args.seed is not None and not 0 <= args.seed < 2**63:
        raise UsageError(f"--seed: must be a non-negative integer, got {args.seed}")
    problem = outdir.out_problem(args.out)
    if problem:
        raise UsageError(f"--out: {problem}")
    if not 1 <= args.workers <= MAX_WORKERS:
        raise UsageError(f"--workers: must be in [1, {MAX_WORKERS}], got {args.workers}")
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
    measure the flight envelope of each aircraft setting (which checks that its model loads and
    gives the envelope limits a scenario leaves to the aircraft).
    Returns the scenarios and ``{envelope_key: FlightEnvelope}``."""
    scenarios, seen, envelopes = [], {}, {}
    for f in files:
        try:
            s = prepare(load_scenario(f), options)
        except ScenarioError as exc:  # --quick / --seed are validated again
            raise exc if exc.file else exc.in_file(f) from None
        problem = outdir.name_problem(s.name)
        if problem:
            raise UsageError(f"{f}: name: {problem}")
        if s.name in seen:
            raise UsageError(f"{f}: name: {s.name!r} is also the name of {seen[s.name]}")
        seen[s.name] = f
        try:
            key = envelope_key(s)
            if key not in envelopes:
                envelopes[key] = envelope(s)
        except FlightCheckError as exc:
            raise UsageError(f"{f}: aircraft: {exc}") from None
        try:
            scenarios.append(with_derived_limits(s, envelopes[key]))
        except ScenarioError as exc:  # limits derived from the aircraft are validated again
            a = s.aircraft
            raise ScenarioError(exc.field, f"{exc.problem} (derived from the measured envelope of "
                                f"{a.name} at {a.cruise_speed_mps:g} m/s, bank limit "
                                f"{a.bank_limit_deg:g} deg)", f) from None
        if not options.plan_only:
            check_flight_csv(scenarios[-1], flight_config(scenarios[-1]), len(FLIGHT_COLUMNS))
    return scenarios, envelopes


def _worker_init(numba_threads: int) -> None:
    """Pool worker start-up: share the cores between the workers instead of every worker's
    numba kernels starting one thread per core (results do not depend on the thread count:
    each parallel task computes one whole path)."""
    import numba

    numba.set_num_threads(numba_threads)
    warnings.simplefilter("ignore")  # as in the parent (_run_locked)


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

    poll = terminate = shutdown  # nothing runs in the background
    restarts = 0


def versions() -> dict:
    from importlib import metadata

    out = {"python": sys.version.split()[0]}
    for dist in ("uav-plan-then-fly", "numpy", "scipy", "pandas", "matplotlib", "pymoo", "jsbsim", "numba"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


class _Run:
    """The jobs of one batch run and what they produced so far (one instance per run)."""

    def __init__(self, pool, progress, bars: Bars, envelopes: dict, options: RunOptions,
                 out_dir: Path):
        self.pool, self.progress, self.bars = pool, progress, bars
        self.envelopes, self.options, self.out_dir = envelopes, options, out_dir
        self.info = versions()
        self.rows, self.plans, self.flights, self.pending = {}, {}, {}, {}
        self.mc = {}    # scenario -> its finished Monte Carlo runs
        self.mc_jobs = {}   # scenario -> label -> arguments of its Monte Carlo runs, until it is flown

    def submit(self, kind: str, name: str, label, fn, *args) -> None:
        self.pending[self.pool.submit(fn, *args)] = (kind, name, label)

    def finished(self, future) -> None:
        """Handle one completed job: queue the next stage of its scenario."""
        kind, name, label = self.pending.pop(future)
        if name in self.rows:
            return  # the scenario already failed
        try:  # the next stage's submission can fail too (e.g. a broken pool)
            getattr(self, f"_after_{kind}")(name, label, future.result())
        except Exception as exc:  # noqa: BLE001 - one scenario's failure must not stop the rest
            self.rows[name] = error_row(name, f"{type(exc).__name__}: {exc}")
            self.bars.write(f"{name}: internal error\n{''.join(traceback.format_exception(exc))}",
                            err=True)

    def _after_plan(self, name, _, stage) -> None:
        self.plans[name], self.flights[name] = stage, {}
        labels = () if self.options.plan_only else stage.plan.labels
        if not labels:
            return self._report(name)
        config = flight_config(stage.scenario)
        self.bars.update(name, "flights", 0, len(labels))
        for label, xyz, wp in zip(labels, stage.plan.track, stage.waypoints):  # the mission's legs
            self.submit("fly", name, label, fly_stage, label, wp.xyz_m, stage.scenario.terrain, config,
                        self.envelopes[envelope_key(stage.scenario)], xyz)
        # Monte Carlo flights in sampled wind, one job each, flown (like the calm flight) along the
        # mission's legs; they start from the calm flight's trim, so they are queued when it is done.
        self.mc[name], self.mc_jobs[name] = [], {label: [] for label in labels}
        legs = dict(zip(labels, (wp.xyz_m for wp in stage.waypoints)))
        curves = dict(zip(labels, stage.plan.track))
        for label, run, cond, xyz in montecarlo.jobs(stage.scenario, legs):
            self.mc_jobs[name][label].append((label, run, cond, xyz, stage.scenario.terrain, config,
                                              self.envelopes[envelope_key(stage.scenario)], curves[label]))

    def _after_fly(self, name, label, flight) -> None:
        self.flights[name][label] = flight
        for args in self.mc_jobs[name].pop(label):     # one trim per candidate for all its runs
            self.submit("mc", name, label, montecarlo.mc_stage, *args, flight.flight.start)
        self._flown(name)

    def _after_mc(self, name, label, run) -> None:
        self.mc[name].append(run)
        self._flown(name)

    def _flown(self, name) -> None:
        """Progress of a scenario's flights (calm and Monte Carlo); report once all are done."""
        labels, runs = self.plans[name].plan.labels, self.plans[name].scenario.wind.runs
        done, total = len(self.flights[name]) + len(self.mc[name]), len(labels) * (1 + runs)
        self.bars.update(name, "flights", done, total)
        if done == total:
            self._report(name)

    def _report(self, name) -> None:
        labels = self.plans[name].plan.labels
        flights = tuple(self.flights[name][k] for k in labels if k in self.flights[name])
        outcome = ScenarioOutcome(self.plans[name], flights, self.options, self.info,
                                  montecarlo=tuple(self.mc.get(name, ())))
        self.submit("report", name, None, write_scenario, outcome, self.out_dir)

    def _after_report(self, name, _, row) -> None:
        self.rows[name] = row
        flown = "" if row["flown_feasible"] is None else f", {row['flown_feasible']} flown-feasible"
        self.bars.write(f"{name}: {row['status']}, {row['candidates']} candidates, "
                        f"{row['planner_feasible']} planner-feasible{flown} -> {self.out_dir / name}")


def run_all(scenarios: list, envelopes: dict, options: RunOptions, out_dir: Path,
            workers: int, executor=None) -> list[dict]:
    """Run every scenario through plan -> fly -> report; one summary row each, in input order.
    ``executor``: a connected :class:`~plan_then_fly.dask_executor.DaskPool` (closed here), or
    None for the local pool of ``workers`` processes."""
    bars = Bars([s.name for s in scenarios])
    manager = queue = None
    if executor is not None:
        pool, progress, queue = executor, executor.progress, executor.queue
    elif workers > 1:
        spawn = multiprocessing.get_context("spawn")
        manager = SyncManager(ctx=spawn)
        manager.start(watch_parent, (os.getpid(),))  # gone within a second if we are killed
        queue = manager.Queue()
        threads = max(1, _cores() // workers)
        pool = RetryingPool(workers, spawn, initializer=_worker_init, initargs=(threads,))
        progress = QueueProgress(queue)
    else:
        pool, progress = _Inline(), bars.update
    run = _Run(pool, progress, bars, envelopes, options, out_dir)
    finished, restarts = False, 0
    try:
        for s in scenarios:
            run.submit("plan", s.name, None, plan_stage, s, progress)
        while run.pending:
            done, _ = wait(list(run.pending), timeout=0.2, return_when=FIRST_COMPLETED)
            pool.poll()  # rebuilds the pool if a worker died
            if pool.restarts > restarts:
                restarts = pool.restarts
                bars.write(getattr(pool, "died_note", "plan-then-fly: a worker process died (killed or "
                                   "out of memory); pool restarted, its job retried once"), err=True)
            bars.drain(queue)
            for future in done:
                run.finished(future)
        finished = True
    finally:
        if finished:
            pool.shutdown(wait=True)
        else:  # a signal or Ctrl-C: stop the running jobs now, do not wait for them
            pool.terminate()
        if manager is not None:
            manager.shutdown()
        bars.close()
    return [run.rows[s.name] for s in scenarios]


def _targets_free(scenarios: list, out: Path) -> None:
    """Refuse before anything runs when ``<out>/<name>`` is something this tool did not write."""
    for s in scenarios:
        problem = outdir.target_problem(out, s.name)
        if problem:
            raise UsageError(f"{s.source or s.name}: name: {problem}")


def _say(text: str) -> None:
    """Print to stdout; a closed stdout (``plan-then-fly | head -1``) silences the rest."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        silence_stdout()


def _write_and_report(rows: list[dict], args, options: RunOptions) -> int:
    note = "quick run (reduced budget). " if options.quick else ""
    note += "plan only (no flights). " if options.plan_only else ""
    summary = write_summary(rows, args.out, note + f"{len(rows)} scenario(s).")
    _say(summary.to_string(index=False))
    _say(f"reports in {args.out}/ (open {args.out / 'index.html'})")
    return 1 if (summary["status"] == "error").any() else 0


def _run_locked(scenarios: list, envelopes: dict, options: RunOptions, args, executor=None) -> int:
    """Hold the ``--out`` lock for the whole run; a run stopped early removes its temporary
    folders (its workers are dead by then and no other run can own them)."""
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        lock = outdir.RunLock(args.out).__enter__()
    except OSError as exc:
        raise UsageError(f"--out: cannot create or lock {args.out} ({exc.strerror or exc})") from None
    with lock, warnings.catch_warnings():
        # library warnings (numpy overflow notes in the optimiser's operators, rasterio, numba)
        # are not actionable by a user and would break the one-line-per-event output; our own
        # code raises errors instead, and results are judged by explicit checks
        warnings.simplefilter("ignore")
        try:
            rows = run_all(scenarios, envelopes, options, args.out, args.workers, executor)
        except BaseException:
            for s in scenarios:
                remove_leftovers(args.out, s.name)
            raise
        return _write_and_report(rows, args, options)


def main(argv: list[str] | None = None) -> int:
    """The console script; returns the exit status."""
    handlers, executor = {}, None
    try:
        args = parse_args(argv)
        options = RunOptions(seed=args.seed, quick=args.quick, plan_only=args.plan_only)
        with warnings.catch_warnings():  # the check that follows a numpy overflow note is the message
            warnings.simplefilter("ignore")
            scenarios, envelopes = load_all(scenario_files(args.paths), options)
        _targets_free(scenarios, args.out)
        if threading.current_thread() is threading.main_thread():
            handlers = {sig: signal.signal(sig, _stop) for sig in (signal.SIGTERM, signal.SIGHUP)}
        # reports are written here: a remote cluster's workers may not see --out
        executor = dask_executor.connect(args.dask, args.workers, here=(write_scenario,)) if args.dask else None
        if executor is not None and executor.dashboard:
            print(f"plan-then-fly: Dask dashboard at {executor.dashboard}", file=sys.stderr)
        return _run_locked(scenarios, envelopes, options, args, executor)
    except (UsageError, ScenarioError, FlightCheckError, outdir.OutDirError,
            dask_executor.DaskError) as exc:
        print(f"plan-then-fly: error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, Stopped) as exc:
        code = 128 + exc.signum if isinstance(exc, Stopped) else 130
        print(f"plan-then-fly: stopped (exit {code}); finished scenario folders are complete, "
              "summary.csv not updated", file=sys.stderr)
        return code
    finally:
        if executor is not None:
            executor.shutdown()  # when the run did not get to close it (nothing if it did)
        for sig, handler in handlers.items():
            signal.signal(sig, handler)


if __name__ == "__main__":
    sys.exit(main())
