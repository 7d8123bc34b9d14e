"""One run: the jobs of every scenario (:func:`plan_then_fly.schedule.run_all`) under the
``--out`` lock, then summary.csv and the lines on stdout."""

from __future__ import annotations

import warnings
from pathlib import Path

from plan_then_fly import journal, outdir
from plan_then_fly.cli.args import UsageError
from plan_then_fly.output import remove_leftovers, write_summary
from plan_then_fly.pipeline import plan_stage
from plan_then_fly.schedule import Stages, run_all, versions


def run_locked(scenarios: list, envelopes: dict, options, args, executor=None, stages=None) -> int:
    """Hold the ``--out`` lock for the whole run; a run stopped early removes its temporary
    folders (its workers are dead by then and no other run can own them).  Returns the exit
    status.  ``stages``: the job functions (None: the pipeline's, with this module's
    ``plan_stage`` looked up at each run: tests swap in one that fails)."""
    out: Path = args.out
    try:
        out.mkdir(parents=True, exist_ok=True)
        lock = outdir.RunLock(out).__enter__()
    except OSError as exc:
        raise UsageError(f"--out: cannot create or lock {out} ({exc.strerror or exc})") from None
    with lock, warnings.catch_warnings():
        # library warnings (numpy overflow notes in the optimiser's operators, rasterio, numba)
        # are not actionable by a user and would break the one-line-per-event output; our own
        # code raises errors instead, and results are judged by explicit checks
        warnings.simplefilter("ignore")
        journals = {} if options.plan_only else open_journals(scenarios, options, args)
        try:
            rows = run_all(scenarios, envelopes, options, out, args.workers, executor,
                           stages or Stages(plan=plan_stage), journals)
        except BaseException:
            for s in scenarios:
                remove_leftovers(out, s.name)
            raise
        return _write_and_report(rows, out, options)


def open_journals(scenarios: list, options, args) -> dict:
    """Each scenario's flight journal in ``args.out`` (:mod:`plan_then_fly.journal`): read back
    with ``args.resume`` (refused, exit 2, when it was written for other settings), else new.
    What the flights depend on beyond the scenario and ``options``: the package versions, the
    packages' own files (:func:`plan_then_fly.journal.source_digest`) and the mission files flown
    (``--mission``)."""
    extra = (sorted(versions().items()), journal.source_digest(),
             tuple(Path(m).read_bytes() for m in args.missions))
    prints = {s.name: journal.fingerprint(s, options, extra) for s in scenarios}
    return journal.open_all(args.out, prints, args.resume)


def _say(text: str) -> None:
    """Print to stdout; a closed stdout (``plan-then-fly | head -1``) silences the rest."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        from plan_then_fly.progress import silence_stdout

        silence_stdout()


def _write_and_report(rows: list[dict], out: Path, options) -> int:
    note = "quick run (reduced budget). " if options.quick else ""
    note += "plan only (no flights). " if options.plan_only else ""
    summary = write_summary(rows, out, note + f"{len(rows)} scenario(s).")
    _say(summary.to_string(index=False))
    _say(f"reports in {out}/ (open {out / 'index.html'})")
    return 1 if (summary["status"] == "error").any() else 0
