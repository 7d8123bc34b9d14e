"""report.html (one self-contained page per scenario: images inlined) and index.html."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import pandas as pd

STYLE = """
body{font-family:system-ui,sans-serif;margin:1.5em auto;max-width:1200px;color:#222}
table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0 1.5em}
th,td{border:1px solid #bbb;padding:3px 6px;text-align:right}
th{background:#eee}td.l{text-align:left}
tr.ok{background:#dff5dd}tr.bad{background:#fbe3e3}tr.warn{background:#fff4d6}
img{max-width:100%;border:1px solid #ddd;margin:0.3em 0}
.note{background:#fff4d6;border:1px solid #e0c060;padding:0.5em 1em;display:inline-block}
pre{background:#f6f6f6;padding:0.7em;overflow-x:auto;font-size:0.8em}
"""

CAPTIONS = {
    "pareto.png": "Pareto front: NSGA-II (circles), clustered (boxes), local search (arrows to "
                  "triangles), final candidates (dashed).",
    "map.png": "Terrain from above with every candidate: planned (solid), flown in JSBSim (dotted).",
    "paths3d.png": "Paths over the terrain in 3-D.",
    "profiles.png": "Altitude against along-track distance: planned, flown, terrain under the planned "
                    "path and terrain + clearance margin.",
    "tracking.png": "Cross-track and vertical tracking error of each flight.",
}


def _esc(value) -> str:
    return html.escape("" if value is None else str(value))


def _cell(value) -> str:
    if isinstance(value, float):
        text = "" if value != value else f"{value:.6g}"
        return f"<td>{text}</td>"
    cls = ' class="l"' if isinstance(value, str) else ""
    return f"<td{cls}>{_esc(value)}</td>"


def table_html(df: pd.DataFrame, row_class=None) -> str:
    """A DataFrame as an HTML table; ``row_class(row) -> css class`` highlights rows."""
    head = "".join(f"<th>{_esc(c)}</th>" for c in df.columns)
    body = []
    for _, row in df.iterrows():
        cls = f' class="{row_class(row)}"' if row_class else ""
        body.append(f"<tr{cls}>" + "".join(_cell(v) for v in row.tolist()) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def _candidate_class(row) -> str:
    if row["flown_feasible"] is True and row["planner_feasible"]:
        return "ok"
    if row["flown_feasible"] is None:
        return "ok" if row["planner_feasible"] else "bad"
    return "warn" if row["planner_feasible"] else "bad"


def _image(folder: Path, name: str) -> str:
    data = base64.b64encode((folder / name).read_bytes()).decode("ascii")
    return (f'<h3>{_esc(name)}</h3><p>{_esc(CAPTIONS.get(name, ""))}</p>'
            f'<img alt="{_esc(name)}" src="data:image/png;base64,{data}">')


def scenario_page(outcome, candidates: pd.DataFrame, meta: dict, folder: Path) -> str:
    """The HTML text of one scenario's report (images read from ``folder`` and inlined)."""
    s, p, o = outcome.scenario, outcome.plan, outcome.options
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{_esc(s.name)}</title>"
             f"<style>{STYLE}</style></head><body>",
             f"<h1>plan-then-fly: {_esc(s.name)}</h1><p>{_esc(s.description)}</p>"]
    if o.quick:
        parts.append("<p class='note'><b>quick run (reduced budget)</b>: "
                     f"pop_size {s.optimizer.pop_size}, generations {s.optimizer.generations}, "
                     f"local_search_h {s.optimizer.local_search_h}. Not the paper's budget.</p>")
    if o.plan_only:
        parts.append("<p class='note'><b>plan only</b>: no flights were flown.</p>")
    parts.append(f"<p><b>Planner:</b> {_esc(p.message)}. Seed {p.seed}; "
                 f"{p.n_evaluations} evaluations; plan {meta['wall_time_s']['plan']:.1f} s, "
                 f"flights {meta['wall_time_s']['fly_total']:.1f} s (summed).</p>")
    parts.append("<h2>Candidates</h2><p>Green: feasible as planned and as flown; yellow: feasible as "
                 "planned, not as flown; red: infeasible. Files: "
                 "<a href='candidates.csv'>candidates.csv</a>, <a href='front.csv'>front.csv</a>, "
                 "<a href='paths/'>paths/</a>, "
                 + ("<a href='flights/'>flights/</a>, " if outcome.flights else "")
                 + "<a href='run.json'>run.json</a>.</p>")
    parts.append(table_html(candidates, _candidate_class) if len(candidates) else "<p>No candidates.</p>")
    parts.append("<h2>Plots</h2>" + "".join(_image(folder, n) for n in meta["images"]))
    parts.append("<h2>Scenario settings (as run)</h2><pre>"
                 f"{_esc(json.dumps(meta['settings'], indent=2))}</pre>")
    parts.append("<h2>Versions and timings</h2><pre>"
                 f"{_esc(json.dumps({'versions': meta['versions'], 'wall_time_s': meta['wall_time_s'], 'n_evaluations': meta['n_evaluations']}, indent=2))}"
                 "</pre></body></html>")
    return "\n".join(parts) + "\n"


def write_scenario_page(outcome, candidates: pd.DataFrame, meta: dict, folder: Path) -> None:
    (Path(folder) / "report.html").write_text(scenario_page(outcome, candidates, meta, folder),
                                              encoding="utf-8")


def index_page(summary: pd.DataFrame, note: str = "") -> str:
    """index.html text: the summary table with each scenario linking to its report."""
    def link(row):
        name = _esc(row["scenario"])
        return f"<a href='{name}/report.html'>{name}</a>" if row["status"] != "error" else name

    rows = []
    for _, row in summary.iterrows():
        cls = "ok" if row["status"] == "ok" else "bad"
        cells = [f"<td class='l'>{link(row)}</td>"] + [_cell(v) for v in row.tolist()[1:]]
        rows.append(f"<tr class='{cls}'>{''.join(cells)}</tr>")
    head = "".join(f"<th>{_esc(c)}</th>" for c in summary.columns)
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>plan-then-fly reports</title>"
            f"<style>{STYLE}</style></head><body><h1>plan-then-fly reports</h1>"
            f"<p>{_esc(note)}</p><table><tr>{head}</tr>{''.join(rows)}</table>"
            "<p>Data: <a href='summary.csv'>summary.csv</a></p></body></html>\n")
