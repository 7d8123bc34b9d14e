"""``plan-then-fly``: plan every scenario, fly every candidate in JSBSim, write the reports.

Exit status: 0 every scenario ran (infeasible paths are results), 2 user error (bad arguments or
scenario file: one line on stderr, nothing written), 1 a scenario failed internally (the others
still ran; summary.csv lists it with its error).

The command in steps, one module each: :mod:`~plan_then_fly.cli.args` reads the command line,
:mod:`~plan_then_fly.cli.scenarios` loads and checks every scenario before anything runs,
:mod:`~plan_then_fly.cli.executors` chooses where the jobs execute (a Dask cluster, else the
local pool of :mod:`plan_then_fly.workers`), :mod:`~plan_then_fly.cli.run` runs them
(:mod:`plan_then_fly.schedule`) under the ``--out`` lock and writes the summary;
:mod:`~plan_then_fly.cli.signals` turns Ctrl-C, SIGTERM and SIGHUP into the one-line stop.
"""

from __future__ import annotations

import signal
import sys
import threading
import warnings

# Only small standard modules here and in .args and .signals: everything else (argparse too, and
# above all numpy, pandas, numba, pymoo and JSBSim: ~1.3 s) is imported inside main() once its
# signal handlers are in place, so that a Ctrl-C or SIGTERM in the first second of a run is the
# one-line stop message, not a traceback from an import.
from plan_then_fly.cli.args import UsageError, parse_args
from plan_then_fly.cli.signals import Stopped, deferred_signals, stop, stop_line

__all__ = ["main"]


def _user_errors() -> tuple:
    """The exceptions a user can cause: one line on stderr, exit 2."""
    from flightcheck.errors import FlightCheckError
    from plan_then_fly import dask_executor, journal, outdir
    from planner.scenario.load import ScenarioError

    return (UsageError, ScenarioError, FlightCheckError, outdir.OutDirError, dask_executor.DaskError,
            journal.JournalError)


def main(argv: list[str] | None = None) -> int:
    """The console script; returns the exit status."""
    handlers, executor = {}, None
    try:
        # before any heavy import (SIGINT: Python's own handler raises KeyboardInterrupt)
        if threading.current_thread() is threading.main_thread():
            handlers = {sig: signal.signal(sig, stop) for sig in (signal.SIGTERM, signal.SIGHUP)}
        try:  # --help and argument errors answer before the heavy imports (~1 s)
            args = parse_args(argv)
        except UsageError as exc:
            print(f"plan-then-fly: error: {exc}", file=sys.stderr)
            return 2
        user_errors = deferred_signals(_user_errors)  # the first of the heavy imports
        try:
            from plan_then_fly.cli import executors, run, scenarios
            from plan_then_fly.options import RunOptions

            options = RunOptions(seed=args.seed, quick=args.quick, plan_only=args.plan_only)
            with warnings.catch_warnings():  # the check that follows a numpy overflow note is the message
                warnings.simplefilter("ignore")
                loaded, envelopes = scenarios.load_all(scenarios.scenario_files(args.paths), options)
            scenarios.targets_free(loaded, args.out)
            stages = None
            if args.missions:  # read and converted here: a bad file stops the run before anything is written
                from plan_then_fly.missionfile.stage import mission_stages

                stages = mission_stages(loaded[0], args.missions)
            executor = executors.connect(args)
            return run.run_locked(loaded, envelopes, options, args, executor, stages)
        except user_errors as exc:
            print(f"plan-then-fly: error: {exc}", file=sys.stderr)
            return 2
    except (KeyboardInterrupt, Stopped) as exc:
        code = 128 + exc.signum if isinstance(exc, Stopped) else 130
        print(stop_line(code), file=sys.stderr)
        return code
    finally:
        if executor is not None:
            executor.shutdown()  # when the run did not get to close it (nothing if it did)
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
