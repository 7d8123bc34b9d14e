"""Atomic output: a scenario folder appears only complete; summary.csv and index.html by rename.

A scenario's report is written into ``<out>/.<name>.tmp-XXXX/`` and swapped into ``<out>/<name>/``
only once every file is there (old folder renamed away, new one renamed in, old one deleted), so an
interrupted run leaves either the previous report or the new one, never half of one.  Only a
previous report of this tool is replaced (:mod:`plan_then_fly.outdir`); anything else of that name
is left alone and the write fails.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from plan_then_fly.outdir import OLD, TMP, is_report, temp_names
from plan_then_fly.pipeline import ScenarioOutcome
from plan_then_fly.report.index import robust_count
from plan_then_fly.report.interactive import write_shared
from plan_then_fly.report.write import FLOAT_FORMAT, candidates_table, write_report

SUMMARY_COLUMNS = ("scenario", "status", "error", "candidates", "planner_feasible", "flown_feasible",
                   "robust_feasible", "min_f1_length_m", "min_f2_risk", "plan_wall_time_s", "fly_wall_time_s")


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8, newlines as given) to a temporary file next to ``path``, then rename
    it over ``path``."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to a temporary file next to ``path``, then rename it over ``path``."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def replace_dir(new: Path, final: Path) -> None:
    """Move the finished folder ``new`` to ``final``, replacing a previous report there (anything
    else at ``final`` raises FileExistsError and is left untouched)."""
    old = None
    if os.path.lexists(final):
        if not is_report(final, final.name):
            raise FileExistsError(f"{final} exists and is not a plan-then-fly report; left untouched")
        old = Path(tempfile.mkdtemp(prefix=f".{final.name}{OLD}", dir=final.parent))
        os.rename(final, old / final.name)
    os.rename(new, final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def write_scenario(outcome: ScenarioOutcome, out_dir: Path) -> dict:
    """The complete report of one scenario into ``out_dir/<name>/`` (atomically); returns its
    summary row."""
    out_dir = Path(out_dir)
    tmp = Path(tempfile.mkdtemp(prefix=f".{outcome.scenario.name}{TMP}", dir=out_dir))
    try:
        os.chmod(tmp, 0o755)
        meta = write_report(outcome, tmp)
        write_shared(out_dir)   # the plotly.js every report page of out_dir loads
        replace_dir(tmp, out_dir / outcome.scenario.name)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    remove_leftovers(out_dir, outcome.scenario.name)
    return summary_row(outcome, meta)


def remove_leftovers(out_dir: Path, name: str) -> None:
    """Delete the temporary folders of ``name`` (exact names, :func:`outdir.temp_names`) that a
    killed earlier run left behind.  The caller holds the :class:`outdir.RunLock` of
    ``out_dir``, so no live run owns them."""
    for stale in temp_names(out_dir, name):
        if stale.is_dir() and not stale.is_symlink():
            shutil.rmtree(stale, ignore_errors=True)


def summary_row(outcome: ScenarioOutcome, meta: dict) -> dict:
    """One line of summary.csv for a scenario that ran to the end."""
    c = candidates_table(outcome)
    flown = c["flown_feasible"]
    return {"scenario": outcome.scenario.name,
            "status": "ok" if outcome.plan.success else "infeasible",
            "error": "" if outcome.plan.success else outcome.plan.message,
            "candidates": len(c), "planner_feasible": int(c["planner_feasible"].sum()),
            "flown_feasible": int((flown == True).sum()) if outcome.flights else None,  # noqa: E712
            "robust_feasible": robust_count(c["robust_feasible"]) if "robust_feasible" in c else None,
            "min_f1_length_m": float(c["f1_length_m"].min()) if len(c) else np.nan,
            "min_f2_risk": float(c["f2_risk"].min()) if len(c) else np.nan,
            "plan_wall_time_s": meta["wall_time_s"]["plan"],
            "fly_wall_time_s": meta["wall_time_s"]["fly_total"],
            "robustness_diagnosis": meta.get("robustness_diagnosis", "")}   # the terminal's, not summary.csv's


def error_row(name: str, message: str) -> dict:
    """summary.csv line of a scenario that failed with an internal error."""
    row = dict.fromkeys(SUMMARY_COLUMNS, None)
    row.update(scenario=name, status="error", error=message)
    return row


def write_summary(rows: list[dict], out_dir: Path, note: str = "") -> pd.DataFrame:
    """summary.csv and index.html over every report in ``out_dir`` (earlier runs' too, newest
    first), each by temp file + rename.  Returns this run's rows (``rows``' scenarios, in their
    order), missing values as empty strings, for the terminal."""
    from plan_then_fly.report import index

    summary = index.collect(rows, Path(out_dir))
    atomic_write_text(Path(out_dir) / "summary.csv",
                      summary.to_csv(index=False, float_format=FLOAT_FORMAT, lineterminator="\n"))
    atomic_write_text(Path(out_dir) / "index.html",
                      index.index_page(summary, Path(out_dir), f"This run: {note}" if note else ""))
    from plan_then_fly.report.fmt import number

    names = [r["scenario"] for r in rows]
    mine = summary.set_index("scenario").reindex(names).reset_index()
    mine = mine.astype(object).where(mine.notna(), "")
    for name in ("min_f1_length_m", "min_f2_risk", "plan_wall_time_s", "fly_wall_time_s"):
        mine[name] = [number(v) if isinstance(v, float) else v for v in mine[name]]
    # the whole message is in summary.csv and on the page; a terminal line needs its start
    mine["error"] = [e if len(str(e)) <= 60 else str(e)[:57] + "..." for e in mine["error"]]
    return mine
