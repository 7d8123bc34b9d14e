"""The command line of ``plan-then-fly``: parsed and checked before anything heavy is imported.

Standard library only (argparse itself is imported on use), so that ``--help`` and argument
errors answer at once and a signal during parsing is the one-line stop.
"""

from __future__ import annotations

from pathlib import Path

#: More processes than this is a typo, not a machine (each worker is a Python process of
#: ~200 MB with numba and JSBSim loaded).
MAX_WORKERS = 256


class UsageError(Exception):
    """Bad command-line input (argparse errors included)."""


def builtin_scenarios() -> Path:
    """The repo's scenarios/ folder, installed as package data (pyproject.toml)."""
    from importlib.resources import files

    return Path(files("plan_then_fly.scenarios"))


def _out_path(text: str) -> Path:
    if not text:
        import argparse

        raise argparse.ArgumentTypeError("must not be empty")  # Path("") would mean "."
    return Path(text)


def parse_args(argv):
    """The parsed arguments (an ``argparse.Namespace``); raises :class:`UsageError`."""
    import argparse

    from plan_then_fly import outdir  # these three import only standard modules
    from plan_then_fly.options import QUICK_OPTIMIZER
    from plan_then_fly.workers import cores

    class Parser(argparse.ArgumentParser):
        def error(self, message):  # raise instead of exiting, so main() handles every user error once
            raise UsageError(message)

    p = Parser(prog="plan-then-fly", description="Plan every scenario (NSGA-II over B-splines), "
                "fly every candidate in JSBSim, write CSV/PNG/HTML reports.")
    p.add_argument("paths", nargs="*", type=Path, metavar="SCENARIO_FILE_OR_DIR",
                   help=f"scenario .toml files or folders of them (default: {builtin_scenarios()})")
    p.add_argument("--out", type=_out_path, default=Path("reports"), help="output folder (default: reports)")
    p.add_argument("--seed", type=int, default=None, help="override every scenario's optimizer seed")
    p.add_argument("--workers", type=int, default=cores(),
                   help="processes for planning and flights (default: number of cores)")
    p.add_argument("--quick", action="store_true", help="reduced budget for smoke runs ("
                   + ", ".join(f"{k} {v}" for k, v in QUICK_OPTIMIZER.items()) + ")")
    p.add_argument("--plan-only", action="store_true", help="plan, do not fly")
    p.add_argument("--mission", action="append", type=Path, default=[], dest="missions", metavar="FILE",
                   help="do not plan: fly this mission file (QGroundControl .plan or QGC WPL 110 .waypoints) "
                   "as a candidate labelled by its file name; repeat for more (one scenario file only)")
    p.add_argument("--dask", metavar="ADDRESS", default=None,
                   help="run the jobs on the Dask scheduler at ADDRESS (e.g. tcp://10.0.0.5:8786), or "
                   "'local' for a LocalCluster of --workers processes on 127.0.0.1 (needs the dask extra)")
    p.add_argument("--resume", action="store_true",
                   help="continue a run that was stopped or killed: the flights it finished (kept in "
                   "<out>/.<scenario>.journal) are read back, not flown again; refused when the scenario, "
                   "--seed, --quick or the package versions changed")
    args = p.parse_args(argv)
    if args.seed is not None and not 0 <= args.seed < 2**63:
        raise UsageError(f"--seed: must be a non-negative integer, got {args.seed}")
    problem = outdir.out_problem(args.out)
    if problem:
        raise UsageError(f"--out: {problem}")
    if not 1 <= args.workers <= MAX_WORKERS:
        raise UsageError(f"--workers: must be in [1, {MAX_WORKERS}], got {args.workers}")
    if args.missions and (args.plan_only or len(args.paths) != 1 or args.paths[0].is_dir()):
        raise UsageError("--mission: give exactly one scenario file (the terrain, aircraft, constraints and wind "
                         "the missions are flown with), without --plan-only")
    if args.resume and args.plan_only:
        raise UsageError("--resume: a --plan-only run flies nothing, so there is nothing to resume")
    return args
