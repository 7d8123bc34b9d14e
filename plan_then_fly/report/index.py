"""summary.csv and index.html across every scenario report present in ``--out``, newest first.

A report folder describes itself (``run.json`` and ``candidates.csv``), so the index is rebuilt
from the folders on disk: reports of earlier runs into the same ``--out`` stay listed.  Scenarios
of this run that failed with an internal error have no new folder and are listed from their
summary row instead (with the previous report, if any, still linked).
"""

from __future__ import annotations

import json
from datetime import datetime, timezone
from pathlib import Path
from urllib.parse import quote

import pandas as pd

from plan_then_fly.report.decision import recommended_label
from plan_then_fly.report.fmt import esc, number
from plan_then_fly.report.html import page


def robust_count(column) -> int | None:
    """How many candidates are robust_feasible; None when none was judged (no [wind], plan only)."""
    judged = pd.Series(column).astype(str).str.lower()
    judged = judged[judged.isin(("true", "false"))]
    return int(judged.eq("true").sum()) if len(judged) else None


INDEX_COLUMNS = ("scenario", "status", "error", "run_date_utc", "recommended", "candidates",
                 "planner_feasible", "flown_feasible", "robust_feasible", "min_f1_length_m", "min_f2_risk",
                 "plan_wall_time_s", "fly_wall_time_s")


def folder_row(folder: Path) -> dict | None:
    """The summary row of one report folder, None when ``folder`` is not a report of ours."""
    try:
        meta = json.loads((folder / "run.json").read_text(encoding="utf-8"))
        c = pd.read_csv(folder / "candidates.csv", keep_default_na=False, na_values=[""])
    except (OSError, ValueError):
        return None
    if not isinstance(meta, dict) or meta.get("scenario") != folder.name:
        return None
    flown = c["flown_feasible"].astype(str).str.lower() if len(c) else pd.Series([], dtype=str)
    wall = meta.get("wall_time_s", {})
    return {"scenario": folder.name, "status": "ok" if meta.get("success") else "infeasible",
            "error": "" if meta.get("success") else meta.get("message", ""),
            "run_date_utc": meta.get("run_date_utc") or _mtime(folder / "run.json"),
            "recommended": recommended_label(c) or "", "candidates": len(c),
            "planner_feasible": int(c["planner_feasible"].astype(str).str.lower().eq("true").sum()),
            "flown_feasible": int(flown.eq("true").sum()) if not meta.get("plan_only") else None,
            "robust_feasible": robust_count(c["robust_feasible"]) if "robust_feasible" in c else None,
            "min_f1_length_m": float(c["f1_length_m"].min()) if len(c) else None,
            "min_f2_risk": float(c["f2_risk"].min()) if len(c) else None,
            "plan_wall_time_s": wall.get("plan"), "fly_wall_time_s": wall.get("fly_total")}


def _mtime(path: Path) -> str:
    return datetime.fromtimestamp(path.stat().st_mtime, timezone.utc).strftime("%Y-%m-%d %H:%M:%S")


def collect(rows: list[dict], out_dir: Path) -> pd.DataFrame:
    """This run's scenarios first (``rows``' order; error rows as given), then every other report
    in ``out_dir``, newest run first (then by name)."""
    now = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M:%S")
    found = {f.name: folder_row(f) for f in sorted(Path(out_dir).iterdir())
             if f.is_dir() and not f.name.startswith(".")}
    current = [dict(r, run_date_utc=now) if r.get("status") == "error" or not found.get(r["scenario"])
               else found[r["scenario"]] for r in rows]
    names = {r["scenario"] for r in rows}
    older = sorted((r for n, r in found.items() if r and n not in names), key=lambda r: r["scenario"])
    older.sort(key=lambda r: r["run_date_utc"], reverse=True)  # stable: names stay sorted in a run
    table = pd.DataFrame(current + older, columns=list(INDEX_COLUMNS))
    for name in ("candidates", "planner_feasible", "flown_feasible", "robust_feasible"):  # counts stay integers
        table[name] = table[name].astype("Int64")
    return table


def index_page(summary: pd.DataFrame, out_dir: Path | None = None, note: str = "") -> str:
    """index.html: one row per scenario report with its thumbnail, newest run first."""
    rows = []
    for r in summary.to_dict("records"):
        name = esc(r["scenario"])
        folder = esc(quote(r["scenario"]))      # a name like 'a#b c' is a path, not a fragment
        has_page = out_dir is not None and (Path(out_dir) / r["scenario"] / "report.html").is_file()
        link = f"<a href='{folder}/report.html'>{name}</a>" if has_page else name
        picture = next((p for p in ("thumb.png", "map.png")  # older reports have no thumb.png
                        if has_page and (Path(out_dir) / r["scenario"] / p).is_file()), None)
        thumb = (f"<a href='{folder}/report.html'><img src='{folder}/{picture}' alt='map of {name}' "
                 "class='thumb'></a>" if picture else "")
        cls = "ok" if r["status"] == "ok" else "bad"
        rec = esc(r["recommended"]) if isinstance(r["recommended"], str) else ""
        counts = [_count(r[k]) for k in ("candidates", "planner_feasible", "flown_feasible", "robust_feasible")]
        rows.append(f"<tr class='{cls}'><td class='l'>{link}</td><td>{thumb}</td>"
                    f"<td class='l msg'>{esc(r['status'])}<br><small>{esc(r['error'] or '')}</small></td>"
                    f"<td>{esc(r['run_date_utc'])}</td><td><b>{rec}</b></td>"
                    + "".join(f"<td>{c}</td>" for c in counts)
                    + f"<td>{number(_km(r['min_f1_length_m']), 3)}</td>"
                      f"<td>{number(_float(r['min_f2_risk']), 3)}</td></tr>")
    head = ["scenario", "map", "status", "run (UTC)", "recommended", "candidates",
            "planner-feasible", "flown-feasible", "robust in wind", "shortest (km)", "least risk f2"]
    table = ("<div class='scroll'><table><tr>" + "".join(f"<th>{h}</th>" for h in head) + "</tr>"
             + "".join(rows) + "</table></div>")
    return page("plan-then-fly reports", [
        "<h1>plan-then-fly reports</h1>", f"<p>{esc(note)}</p>" if note else "",
        f"<p>{len(summary)} scenario report(s) in this folder, newest run first. Data: "
        "<a href='summary.csv'>summary.csv</a>.</p>", table])


def _float(value) -> float | None:
    return None if value is None or pd.isna(value) else float(value)


def _km(value) -> float | None:
    v = _float(value)
    return None if v is None else v / 1000.0


def _count(value) -> str:
    return "" if value is None or pd.isna(value) else str(int(value))
