"""report.html: one page per scenario, decision first; the images are the PNG files beside it.

The page links its own folder's files only (relative links), so a report folder can be moved or
served as it is.  The index across scenarios is :mod:`plan_then_fly.report.index`.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from plan_then_fly.export import missions_html
from plan_then_fly.report import decision as dec
from plan_then_fly.report.diagnosis_html import diagnosis_section
from plan_then_fly.report.verdict_html import verdict_section
from plan_then_fly.report.fmt import cell, esc, header, number
from planner.terrain.dem_checks import DEFAULT_MAX_MEMORY_MB

PAPER = ("Pal, Deb et al., <i>Three-Dimensional Offline Path Planning for UAVs Using "
         "Multiobjective Evolutionary Algorithms</i>")

STYLE = """
*{box-sizing:border-box}
body{font-family:system-ui,sans-serif;margin:0 auto;padding:8px 16px 32px;max-width:1200px;
color:#222;line-height:1.4;overflow-wrap:anywhere}
.scroll{overflow-x:auto;max-width:100%;margin:0.5em 0 1.2em}
table{border-collapse:separate;border-spacing:0;font-size:0.85em}
th,td{border-right:1px solid #ccc;border-bottom:1px solid #ccc;padding:3px 6px;text-align:right;
overflow-wrap:normal}
tr>:first-child{position:sticky;left:0;z-index:1;text-align:left;border-left:1px solid #ccc;
background:inherit}
tr{background:#fff}
th,tr>th:first-child{background:#eee;vertical-align:bottom;border-top:1px solid #ccc}td.l{text-align:left}tr.ok{background:#e3f5e1}tr.bad{background:#fbe3e3}tr.warn{background:#fff4d6}td.bad{background:#f6c4c4;font-weight:bold}
tr.rec{font-weight:bold}tr.rec>:first-child{box-shadow:inset 4px 0 #1f5fbf}
figure{margin:1em 0}figcaption{font-size:0.9em;color:#444}
img{max-width:100%;height:auto;border:1px solid #ddd}img.thumb{max-width:none;width:180px}td.msg{min-width:16em;max-width:30em}
.note{background:#fff4d6;border:1px solid #e0c060;padding:0.5em 1em}
.decision{background:#eef4ff;border:1px solid #9bb6e6;padding:0.6em 1em}
pre{background:#f6f6f6;padding:0.7em;font-size:0.8em;white-space:pre-wrap}
summary{cursor:pointer;font-weight:bold}.neg{color:#b00000;font-weight:bold}
@media (max-width:600px){table.stack,table.stack tbody,table.stack tr,table.stack td{display:block}
table.stack{border-left:1px solid #ccc}table.stack tr.head{display:none}
table.stack tr>td{position:static;text-align:left;border-left:0;border-top:0}
table.stack tr>td:first-child{border-top:1px solid #ccc}table.stack td:empty{display:none}
table.stack td[data-label]::before{content:attr(data-label) ": ";color:#555}}
"""

CAPTIONS = {
    "front3.png": "Three-objective front: NSGA-II's feasible non-dominated paths (grey) and the candidates "
                  "(triangles, picked for 3-D hypervolume) in 3-D and projected on each pair of objectives.",
    "pareto.png": "Pareto front: NSGA-II (grey circles), local-search starts (boxes), its moves "
                  "(arrows) to the final candidates (triangles, each in its candidate's colour).",
    "map.png": "Terrain from above with every candidate: planned (solid, in its colour) and flown "
               "in JSBSim (thin black dashes); the dot on each is its closest terrain approach en "
               "route (the lowest dip of its clearance beyond the goal capture radius of start and "
               "goal; none where the clearance only grows away from them); hatched: terrain above "
               "ceiling - margin; dash-dot: the flyable area.",
    "paths3d.png": "Paths in 3-D over the terrain (vertical exaggeration stated in the plot).",
    "profiles.png": "Altitude against along-track distance: planned, flown, terrain under the "
                    "planned path, terrain + clearance margin, ceiling, via points and the closest "
                    "approach en route.  A whole mission's flight is drawn along the planned path: "
                    "its climb-out before the point where it joins it, its end beyond the goal.",
    "tracking.png": "Tracking error of each flight: the vertical error against the tracking "
                    "allowance the planner kept (grey band), the cross-track error against the "
                    "flight check's corridor (dotted): one panel per candidate.",
    "dispersion.png": "The Monte Carlo flights in wind: the fan of flown tracks over the terrain and, "
                      "per candidate, the 5-95 % band of flown altitude relative to the plan against "
                      "terrain + margin and the ceiling, with the number of runs that passed.",
}
#: the captions of a scenario without a feasible path (nothing flown; one path: the least-violating)
INFEASIBLE_CAPTIONS = {
    "pareto.png": "NSGA-II's final population, coloured by its constraint violation; the star is "
                  "the least-violating path evaluated (the one drawn on the other plots).",
    "map.png": "Terrain from above (contours; hatched: terrain above ceiling - margin; dash-dot: the "
               "flyable area) with the least-violating path evaluated; over it, in each limit's "
               "colour, the stretches that break it, and a ringed dot where each violated limit is "
               "worst.",
    "paths3d.png": "The least-violating path in 3-D over the terrain (vertical exaggeration stated).",
    "profiles.png": "Altitude of the least-violating path against along-track distance: terrain, "
                    "terrain + margin (+ allowance), ceiling (- allowance); filled: where it is "
                    "below the clearance limit or above the ceiling limit; ringed dots: the worst "
                    "value of each violated limit.",
}


def page(title: str, body: list[str]) -> str:
    """A complete HTML document with the shared style and a viewport for phones."""
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{esc(title)}</title><style>{STYLE}</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")


def table(columns: list[str], rows: list[list[str]], classes: list[str] | None = None,
          keys: list[str] | None = None) -> str:
    """An HTML table (cells already HTML) inside its own horizontal scroller; ``keys``: each row's
    candidate label (``data-candidate``: the interactive views select it on a click)."""
    head = "".join(f"<th>{c}</th>" for c in columns)
    key = (lambda i: f" data-candidate='{esc(keys[i])}'" if keys else "")
    body = "".join(f"<tr class='{classes[i] if classes else ''}'{key(i)}>" + "".join(
        f"<td class='l'>{v}</td>" if j == 0 else f"<td>{v}</td>" for j, v in enumerate(r)) + "</tr>"
        for i, r in enumerate(rows))
    return f"<div class='scroll'><table><tr>{head}</tr>{body}</table></div>"


def _row_class(row, recommended) -> str:
    flown, planned = row.get("flown_feasible"), bool(row.get("planner_feasible"))
    robust = row.get("robust_feasible")          # absent or None without Monte Carlo runs
    fragile = robust is not None and not pd.isna(robust) and not bool(robust)
    cls = ("ok" if (flown is True and not fragile) or (flown not in (True, False) and planned) else
           "warn" if planned else "bad")
    return cls + (" rec" if row["label"] == recommended else "")


def _headroom(value: float) -> str:
    """A headroom cell; beyond the limit (negative) in red."""
    text = number(value, 3)
    return f"<span class='neg'>{text}</span>" if value < 0 else text


def decision_html(candidates: pd.DataFrame, limits: dec.Limits, weights=()) -> str:
    """The decision summary: the recommendation and why, then every candidate's headroom."""
    if not len(candidates):
        return "<div class='decision'><b>No candidate to fly</b>: the planner found no feasible path.</div>"
    d = dec.decision_table(candidates, limits)
    rec = dec.recommended_label(candidates)
    if rec is None:
        say = ("<b>No recommendation</b>: no candidate is planner-feasible and passes the flight "
               "check.")
    else:
        say = (f"<b>Recommended: candidate {esc(rec)}</b>, chosen as {esc(dec.rule_text(weights))}. "
               f"Its facts: {esc(dec.why(d, rec))}")
    wind = bool(d["wind"].astype(bool).any())
    airspace = "nearest_volume" in d.columns
    cols = ["candidate", "length<br><small>(km)</small>", "flight time<br><small>(min)</small>",
            "risk f2", "verdict<br><small>(calm air)</small>"] + (["wind"] if wind else []) + [
        "closest terrain en route<br><small>(m)</small>", "where<br><small>(km along)</small>",
        f"below ceiling<br><small>({limits.ceiling_m:.0f} m ASL; m)</small>",
        f"above margin<br><small>(lowest point; {limits.clearance_margin_m:g} m; m)</small>",
        f"inside bank limit<br><small>({limits.bank_limit_deg:g} deg; deg)</small>",
        "energy used<br><small>(Wh)</small>", "left above reserve<br><small>(Wh)</small>"] + (
        ["energy in wind<br><small>(95th pct, Wh)</small>"] if wind else []) + (
        ["nearest airspace<br><small>(distance kept, m)</small>"] if airspace else []) + ["values<br><small>from</small>"]
    rows = []
    for r in d.to_dict("records"):
        star = " &#9733;" if r["label"] == rec else ""
        rows.append([esc(r["label"]) + star, number(r["length_km"], 3), number(r["flight_time_min"], 3),
                     number(r["risk"], 3), esc(r["verdict"])] + ([esc(r["wind"])] if wind else []) + [
            number(r["clearance_enroute_m"], 3), number(r["clearance_along_km"], 3, max_decimals=2),
            _headroom(r["ceiling_headroom_m"]), _headroom(r["margin_headroom_m"]),
            _headroom(r["bank_headroom_deg"]), number(r["energy_used_wh"], 3), _headroom(r["reserve_headroom_wh"])] + (
            [number(r["energy_wind_p95_wh"], 3)] if wind else []) + (
            [f"{esc(r['nearest_volume'])}: {_headroom(r['volume_distance_m'])}"] if airspace else []) + [r["source"]])
    classes = [_row_class(r, rec) for r in candidates.to_dict("records")]
    return (f"<div class='decision'><p>{say}</p><p>Limits: {esc(limits.text())}. Headroom = distance "
            "to each limit (negative: beyond it); 'planned' rows were not flown (flight time "
            "estimated at cruise speed, bank needed for the tightest planned turn).</p>"
            + table(cols, rows, classes, [str(v) for v in d["label"]]) + "</div>")


def metrics_html(candidates: pd.DataFrame) -> str:
    """Every column of candidates.csv, readable, in a collapsible section."""
    rec = dec.recommended_label(candidates)
    rows = [[cell(c, r[c]) for c in candidates.columns] for r in candidates.to_dict("records")]
    classes = [_row_class(r, rec) for r in candidates.to_dict("records")]
    return ("<details><summary>All metrics of every candidate (candidates.csv)</summary>"
            "<p>Green: feasible as planned and as flown (and robust in wind when it was flown in "
            "wind); yellow: feasible as planned, not as flown or not robust; red: infeasible.</p>"
            + table([header(c) for c in candidates.columns], rows, classes,
                    [str(v) for v in candidates["label"]]) + "</details>")


def _figure(name: str, captions: dict = CAPTIONS) -> str:
    # click to enlarge: the image links to itself at full size
    return (f"<figure><a href='{esc(name)}'><img src='{esc(name)}' alt='{esc(name)}'>"
            f"</a><figcaption><b>{esc(name)}</b>: {esc(captions.get(name, ''))}</figcaption></figure>")


ANALYTIC_ONLY = ("constants", "u_range", "v_range", "extent_x_m", "extent_y_m", "nx", "ny",
                 "vertical_scale_m", "vertical_offset_m")
DEM_ONLY = {"file": "", "spacing_m": 0.0, "crop": [], "max_memory_mb": DEFAULT_MAX_MEMORY_MB}


def settings_for_page(settings: dict) -> dict:
    """The settings dump without the fields that do not apply to the terrain kind, and with the
    scenario file named relative to the report (its copy sits beside the page)."""
    out = dict(settings)
    terrain = dict(out.get("terrain", {}))
    analytic = terrain.get("kind") == "analytic"

    def applies(key, value) -> bool:
        if key in ("kind", "decimate", "risk_decimate"):  # every kind
            return True
        if key in ANALYTIC_ONLY:
            return analytic
        # DEM fields (file, crop, CRS, bounds, ...) only when set: at their defaults they are noise
        return not analytic and value not in ("", [], (), None, False, DEM_ONLY.get(key, ""))

    out["terrain"] = {k: v for k, v in terrain.items() if applies(k, v)}
    if out.get("source"):
        out["source"] = Path(out["source"]).name
    return out


def _facts(outcome, meta: dict, folder: Path | None) -> str:
    s, p = outcome.scenario, outcome.plan
    v = meta.get("versions", {})
    versions = ", ".join(f"{k} {val}" for k, val in v.items() if val)
    wall = meta["wall_time_s"]
    n_fly = len(outcome.flights)
    flights = (f"; {n_fly} calm-air flight simulations took {wall['fly_total']:.1f} s of computing in total"
               if n_fly else "")
    n_mc = len(outcome.montecarlo)
    if n_mc:  # timed in run.json with the calm ones only: counted here so they are not forgotten
        flights += f"; {n_mc} Monte Carlo flights in wind (montecarlo.csv, dispersion.png)"
    copies = sorted(Path(folder).glob("*.toml")) if folder is not None else []
    source = copies[0].name if copies else None  # the scenario file's copy beside the page
    scenario_link = f" (<a href='{esc(source)}'>{esc(source)}</a>)" if source else ""
    how = ("Nothing was planned: the candidates are the mission files given with --mission" if outcome.plan_stage.imported
           else f"Planning followed {PAPER}")
    return (f"<p>Run {esc(meta.get('run_date_utc', 'date unknown'))} UTC; scenario "
            f"{esc(s.name)}{scenario_link}; seed {p.seed}; {esc(meta['budget'])}. {how}"
            + (", with every candidate then flown in JSBSim" if n_fly else "") + ".</p>"
            f"<p><b>Planner:</b> {esc(p.message)}; {p.n_evaluations} evaluations in "
            f"{wall['plan']:.1f} s{flights}.</p><p><small>Versions: {esc(versions)}</small></p>")


def scenario_page(outcome, candidates: pd.DataFrame, meta: dict, folder: Path | None = None,
                  violations=None, views: str = "") -> str:
    """The HTML text of one scenario's report written into ``folder`` (None: not linked);
    ``violations`` (:mod:`.violations`) explains a plan without a feasible path; ``views`` the
    interactive views' section (:func:`.interactive.section`), after the decision."""
    s, o = outcome.scenario, outcome.options
    body = ["<p><a href='../index.html'>&larr; all scenarios (index)</a></p>",
            f"<h1>plan-then-fly: {esc(s.name)}</h1><p>{esc(s.description)}</p>"]
    if o.quick:
        body.append("<p class='note'><b>quick run (reduced budget)</b>: "
                    f"pop_size {s.optimizer.pop_size}, generations {s.optimizer.generations}, "
                    f"local_search_h {s.optimizer.local_search_h}. Not the paper's budget.</p>")
    if o.plan_only:
        body.append("<p class='note'><b>plan only</b>: no flights were flown.</p>")
    body += ["<h2>Decision</h2>", decision_html(candidates, dec.Limits.of(s), s.selection.weights)]
    if meta.get("robustness_diagnosis"):     # every candidate failed as flown or in its wind
        body.append(f"<p class='note'><b>Why none is robust</b>: {esc(meta['robustness_diagnosis'])}</p>")
    body += [_facts(outcome, meta, folder), views]
    if violations is not None:
        body.append(diagnosis_section(outcome.plan, violations, s))
    files = ["candidates.csv", "front.csv", "paths/"] + (["flights/", "verdict.csv"] if outcome.flights else []) + (
        ["montecarlo.csv"] if outcome.montecarlo else []) + (
        ["violations.csv"] if violations is not None else []) + (
        ["legs.csv"] if outcome.plan_stage.imported else []) + ["run.json"]
    body.append("<h2>Candidates</h2><p>Files: "
                + ", ".join(f"<a href='{f}'>{f}</a>" for f in files) + ".</p>")
    body.append(missions_html(meta.get("missions")))  # plan_then_fly.export
    from plan_then_fly.missionfile.report import imported_html, planned_html

    body.append(planned_html(outcome.plan_stage))  # the whole missions exported
    if outcome.plan_stage.imported:  # candidates read from mission files: their items and legs
        from plan_then_fly.missionfile.stage import legs_frame

        body.append(imported_html(outcome.plan_stage, legs_frame(outcome.plan_stage)))
    body.append(metrics_html(candidates) if len(candidates) else "<p>No candidates.</p>")
    body.append(verdict_section(outcome.flights))  # every limit beside every flight's value
    body.append("<h2>Plots</h2><p>Click a plot to open it at full size.</p>"
                + "".join(_figure(n, CAPTIONS if outcome.plan.success else INFEASIBLE_CAPTIONS)
                          for n in meta["images"]))
    settings = json.dumps(settings_for_page(meta["settings"]), indent=2)
    body.append("<details><summary>Scenario settings (as run)</summary>"
                f"<pre>{esc(settings)}</pre></details>")
    return page(f"plan-then-fly: {s.name}", body)


def write_scenario_page(outcome, candidates: pd.DataFrame, meta: dict, folder: Path,
                        violations=None, views: str = "") -> None:
    (Path(folder) / "report.html").write_text(
        scenario_page(outcome, candidates, meta, folder, violations, views), encoding="utf-8")
