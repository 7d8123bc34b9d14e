"""The report of one scenario: CSV tables, plots, run.json, report.html, into a given folder.

CSV files hold no timings or dates and use one float format, so the same scenario and seed give
byte-identical CSVs; timings live in ``run.json`` (and ``summary.csv`` across scenarios).
"""

from __future__ import annotations

import json
import math
import shutil
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd

from plan_then_fly import montecarlo
from plan_then_fly.report import airspace
from plan_then_fly.export import area_vertices_m as _area_vertices  # the box's corners or the polygon
from plan_then_fly.pipeline import ScenarioOutcome, flies_whole
from plan_then_fly.report import phases
from planner.evaluate import kernels
from planner.evaluate.objectives import feasible
FLOAT_FORMAT = "%.6f"

CANDIDATE_COLUMNS = (
    "label", "f1_length_m", "f2_risk", "planned_min_clearance_m", "planned_min_turn_angle_deg",
    "planned_max_altitude_m", "planner_feasible", "flown_feasible", "flown_reasons", "reached_goal",
    "goal_miss_horizontal_m", "goal_miss_vertical_m",
    "xtrack_rms_m", "xtrack_max_m", "vertical_rms_m", "vertical_max_m", "flown_min_clearance_m",
    "flown_max_altitude_m", "max_bank_deg", "max_load_factor", "min_airspeed_mps", "min_stall_ratio",
    "max_outside_map_m", "flight_time_s", "energy_used_wh", "fuel_used_kg", "energy_left_wh",
)
#: flight metrics copied from the FlightResult into candidates.csv
FLOWN_METRICS = CANDIDATE_COLUMNS[CANDIDATE_COLUMNS.index("reached_goal"):]
#: columns after the required ones
EXTRA_CANDIDATE_COLUMNS = ("planned_min_turn_radius_m", "planned_max_climb_angle_deg",
                           "planned_max_descent_angle_deg", "planned_min_clearance_enroute_m",
                           "planned_min_clearance_along_m", "flown_min_clearance_enroute_m",
                           "flown_min_clearance_along_m", "recommended", "n_waypoints",
                           "waypoint_tolerance_m", "waypoint_problems", "mission_problems", "energy_reserve_wh",
                           "energy_predicted_wh", "energy_predicted_wind_wh") + montecarlo.MC_COLUMNS
#: en-route clearance leaves out the departure and arrival: track points within this horizontal
#: distance of the start or the goal (the flight check's default goal capture radius)
ENROUTE_EXCLUSION_M = 30.0
FLIGHT_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "agl_m", "airspeed_mps", "roll_deg", "pitch_deg",
                  "heading_deg", "throttle", "load_factor", "stall_speed_mps", "xtrack_m", "vertical_err_m",
                  "along_track_m", "energy_drawn_wh", "sampled", "event")
#: verdict.csv: every limit of every flight next to the value it judged
VERDICT_COLUMNS = ("label", "reason", "value", "limit", "kind", "passed")
FRONT_COLUMNS = ("stage", "label", "f1_length_m", "f2_risk", "feasible")


# -- the flight result (flightcheck.flight.FlightResult) -----------------------------------------
def flight_metric(flight, name: str):
    """One scalar metric of a FlightResult, by its candidates.csv column name."""
    return getattr(flight, name)


def flight_table(flight) -> pd.DataFrame:
    """The time series of a FlightResult with exactly :data:`FLIGHT_COLUMNS`, in that order."""
    return flight.timeseries_frame()[list(FLIGHT_COLUMNS)]


def flight_reasons(flight) -> str:
    return ";".join(str(r) for r in flight.flown_reasons)


def verdict_table(outcome: ScenarioOutcome) -> pd.DataFrame:
    """verdict.csv: for every flight, every limit the verdict compared and the value it judged
    (``kind`` max: passed when value <= limit; min: value >= limit; flag: 1 is a failure)."""
    rows = [{"label": f.label, "reason": c.reason, "value": c.value, "limit": c.limit, "kind": c.kind,
             "passed": c.passed} for f in outcome.flights for c in f.flight.checks]
    return pd.DataFrame(rows, columns=list(VERDICT_COLUMNS))


# -- tables -------------------------------------------------------------------------------------
def candidates_table(outcome: ScenarioOutcome) -> pd.DataFrame:
    """One row per final candidate, columns :data:`CANDIDATE_COLUMNS` then the extras."""
    p, ev = outcome.plan, outcome.planned
    flights = {f.label: f.flight for f in outcome.flights}
    rows, planner_ok = [], feasible(p.G)
    for i, label in enumerate(p.labels):
        row = {"label": label, "f1_length_m": p.F[i, 0], "f2_risk": p.F[i, 1],
               "planned_min_clearance_m": ev.min_clearance_m[i],
               "planned_min_turn_angle_deg": ev.min_turn_angle_deg[i],
               "planned_max_altitude_m": ev.max_altitude_m[i],
               "planner_feasible": bool(planner_ok[i])}
        flight = flights.get(label)
        row["flown_feasible"] = bool(flight.flown_feasible) if flight else None
        row["flown_reasons"] = flight_reasons(flight) if flight else ""
        for name in FLOWN_METRICS:
            row[name] = flight_metric(flight, name) if flight else None
        if flight:
            row["reached_goal"] = bool(row["reached_goal"])
        row["planned_min_turn_radius_m"] = ev.min_turn_radius_m[i]
        row["planned_max_climb_angle_deg"] = ev.max_climb_angle_deg[i]
        row["planned_max_descent_angle_deg"] = ev.max_descent_angle_deg[i]
        row["planned_min_clearance_enroute_m"], row["planned_min_clearance_along_m"] = \
            enroute_clearance(p.track[i], outcome.scenario.terrain)
        for name in ("flown_min_clearance_enroute_m", "flown_min_clearance_along_m"):
            row[name] = getattr(flight, name, None)  # FlightResult fields of the flight check
        row["energy_reserve_wh"] = flight.limits.energy_reserve_wh if flight else None
        stage = outcome.plan_stage
        if stage.energy_predicted_wh:
            row["energy_predicted_wh"] = stage.energy_predicted_wh[i]
            row["energy_predicted_wind_wh"] = stage.energy_predicted_wind_wh[i]
        if outcome.plan_stage.waypoints:  # the mission's legs (planner.path.waypoints), what is flown
            wp = outcome.plan_stage.waypoints[i]
            row.update(n_waypoints=wp.n_waypoints, waypoint_tolerance_m=wp.tolerance_m,
                       waypoint_problems="; ".join(wp.problems))
        if outcome.plan_stage.mission_plans:   # what the checks of the whole mission found
            row["mission_problems"] = "; ".join(outcome.plan_stage.mission_plans[i].problems)
        rows.append(row)
    df = pd.DataFrame(rows, columns=list(CANDIDATE_COLUMNS + EXTRA_CANDIDATE_COLUMNS))
    df["recommended"] = recommended_mask(outcome)
    for col, values in airspace.nearest_columns(outcome).items():   # only with [[airspace]] volumes
        df[col] = values
    for col, values in montecarlo.candidate_columns(outcome).items():   # [wind].runs flights
        df[col] = values
    if flies_whole(outcome.plan_stage):  # the phases whose verdict differs from the flight's
        missions = {m.label: m for m in outcome.plan_stage.missions}
        df["phase_reasons"] = [phases.flight_phase_reasons(k, flights[k], missions[k]) if k in flights else ""
                               for k in df["label"]]
    return df


def phases_frame(outcome: ScenarioOutcome, tables: dict) -> pd.DataFrame:
    """phases.csv: every flight of a whole mission by phase (:mod:`.phases`)."""
    frames = [phases.phase_table(f.label, tables[f.label], f.flight) for f in outcome.flights]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(phases.PHASE_COLUMNS))


def recommended_mask(outcome: ScenarioOutcome) -> np.ndarray:
    """``recommended`` of candidates.csv: True for exactly one candidate when any is eligible --
    planner-feasible and, when flown, passing the flight check (and the robust verdict of its
    Monte Carlo flights when the scenario has them) -- chosen by
    :func:`planner.select.clustering.recommend` (knee, or the scenario's ``[selection] weights``)."""
    from planner.select.clustering import recommend

    p = outcome.plan
    flown = {f.label: bool(f.flight.flown_feasible) for f in outcome.flights}
    robust = montecarlo.candidate_columns(outcome)["robust_feasible"]
    planner_ok = feasible(p.G)
    eligible = np.array([bool(planner_ok[i]) and flown.get(label, not outcome.flights)
                         and robust[i] is not False for i, label in enumerate(p.labels)], bool)
    mask = np.zeros(len(p.labels), bool)
    best = recommend(p.F, eligible, outcome.scenario.selection.weights)
    if best is not None:
        mask[best] = True
    return mask


def enroute_clearance(track_xyz_m: np.ndarray, terrain,
                      exclusion_m: float = ENROUTE_EXCLUSION_M) -> tuple[float, float]:
    """Closest terrain approach of a planned track ``(n, 3)`` en route, and where it is.

    The clearance above the bilinear terrain is minimised exactly on each segment (the planner's
    kernel); the approach is the lowest dip of that profile (a segment lower than the one before
    and not higher than the one after) whose both ends lie more than ``exclusion_m``
    horizontally from the start and from the goal.  A dip, not the least value there: on a
    climb-out from a low start that would be the edge of the exclusion.  Returns
    ``(min_clearance_m, along_track_m)`` (horizontal distance from the start to the segment's
    middle); NaN, NaN when there is no dip en route (the clearance only grows away from the ends)."""
    xyz = np.asarray(track_xyz_m, float)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xyz[:, :2], axis=0).T))])
    far = np.ones(len(xyz), bool)
    for end in (xyz[0], xyz[-1]):
        far &= np.hypot(xyz[:, 0] - end[0], xyz[:, 1] - end[1]) > exclusion_m
    segments = np.ascontiguousarray(np.stack([xyz[:-1], xyz[1:]], axis=1))
    c = kernels.min_clearance(segments, terrain.x_m, terrain.y_m, terrain.z_m)
    dip = np.zeros(len(c), bool)
    dip[1:-1] = (c[1:-1] < c[:-2]) & (c[1:-1] <= c[2:])
    keep = np.flatnonzero(dip & far[:-1] & far[1:])
    if keep.size == 0:
        return math.nan, math.nan
    k = keep[int(np.argmin(c[keep]))]
    return float(c[k]), float(0.5 * (s[k] + s[k + 1]))


def front_table(outcome: ScenarioOutcome) -> pd.DataFrame:
    """Every solution of each planner step: nsga2 front, local-search starts (the clustered paths in
    the paper's procedure, the archive's hypervolume pick in the default) and ends, final."""
    p = outcome.plan
    ga, ls = p.nsga2, p.local
    parts = [("nsga2", [""] * len(ga.front), ga.F[ga.front], feasible(ga.G[ga.front])),
             ("local_search_start", [""] * len(ls.F_start), ls.F_start, feasible(ls.G_start)),
             ("local_search", [""] * len(ls.F_end), ls.F_end, feasible(ls.G_end)),
             ("final", list(p.labels), p.F, feasible(p.G))]
    rows = [{"stage": stage, "label": lab, "f1_length_m": f[0], "f2_risk": f[1], "feasible": bool(ok)}
            for stage, labels, F, oks in parts for lab, f, ok in zip(labels, F, oks)]
    return pd.DataFrame(rows, columns=list(FRONT_COLUMNS))


def with_latlon(df: pd.DataFrame, terrain) -> pd.DataFrame:
    """``df`` (with ``x_m, y_m, z_m``) plus ``lat_deg, lon_deg, alt_amsl_m`` when the terrain is
    georeferenced (else unchanged).  Degrees are written with 9 decimals (0.1 mm), not the
    6 of the other columns (0.1 m)."""
    if terrain.crs is None:
        return df
    lat, lon = terrain.crs.to_latlon(df["x_m"].to_numpy(), df["y_m"].to_numpy())
    return df.assign(lat_deg=[f"{v:.9f}" for v in np.atleast_1d(lat)],
                     lon_deg=[f"{v:.9f}" for v in np.atleast_1d(lon)], alt_amsl_m=df["z_m"])


def write_csv(df: pd.DataFrame, path: Path) -> None:
    """``df.to_csv(path, index=False, float_format=FLOAT_FORMAT, lineterminator="\\n")``, its bytes
    built a column at a time (:mod:`.csv_text`: 3x faster on the flight tables)."""
    from plan_then_fly.report.csv_text import csv_text

    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(csv_text(df, FLOAT_FORMAT))


# -- metadata -----------------------------------------------------------------------------------
def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return value


def scenario_settings(scenario) -> dict:
    """Every table of the scenario as plain values (as it ran: seed and --quick applied)."""
    from dataclasses import asdict

    return {"name": scenario.name, "description": scenario.description,
            "source": str(scenario.source) if scenario.source else None,
            "terrain": asdict(scenario.terrain_spec), "path": asdict(scenario.path),
            "constraints": asdict(scenario.constraints), "aircraft": asdict(scenario.aircraft),
            "optimizer": asdict(scenario.optimizer), "wind": asdict(scenario.wind),
            "navigation": asdict(scenario.navigation)}


def _limits(outcome: ScenarioOutcome) -> dict | None:
    """The flight verdict's limits (the same for every candidate of a scenario)."""
    from dataclasses import asdict

    return asdict(outcome.flights[0].flight.limits) if outcome.flights else None


def _derived_limits(scenario) -> dict:
    """Every derived limit (planner.limits: planned, waypoint and flight tiers) and what it was
    derived from (the measured envelope and the declared sky's numbers)."""
    from dataclasses import asdict

    return {"planned": asdict(scenario.limits.planned), "waypoint": asdict(scenario.limits.waypoint),
            "flight": asdict(scenario.limits.flight), "terms": [asdict(t) for t in scenario.limits.terms],
            "envelope": asdict(scenario.envelope) if scenario.envelope is not None else None,
            "sky": asdict(scenario.sky)}


def run_metadata(outcome: ScenarioOutcome) -> dict:
    """The contents of run.json: settings, seed, budget, counts, versions and wall times, and why
    no candidate is robust when none is (:func:`plan_then_fly.robustness.robustness_diagnosis`)."""
    from plan_then_fly.robustness import robustness_diagnosis

    p, o = outcome.plan, outcome.options
    return _jsonable({
        "tool": "uav-plan-then-fly",  # the signature plan_then_fly.outdir looks for
        "scenario": outcome.scenario.name, "seed": p.seed, "quick": o.quick,
        "run_date_utc": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M:%S"),
        "budget": "quick run (reduced budget)" if o.quick else "full budget",
        "plan_only": o.plan_only, "seed_override": o.seed, "success": p.success, "message": p.message,
        "labels": list(p.labels), "constraint_names": list(p.constraint_names),
        "flyable_extent_m": list(outcome.scenario.flyable_extent_m),
        "flyable_polygon_m": [list(v) for v in _area_vertices(outcome.scenario)],
        "terrain_crs": outcome.scenario.terrain.crs_description,
        "terrain_cell_m": [float(np.diff(outcome.scenario.terrain.x_m).mean()),
                           float(np.diff(outcome.scenario.terrain.y_m).mean())],
        "n_evaluations": {"nsga2": p.n_evaluations_nsga2, "local_search": p.n_evaluations_local_search},
        "flight_limits": _limits(outcome),
        "limits": _derived_limits(outcome.scenario),
        "robustness_diagnosis": robustness_diagnosis(outcome),
        "wall_time_s": {"plan": outcome.plan_stage.wall_time_s, "nsga2": p.wall_time_nsga2_s,
                        "clustering": p.wall_time_clustering_s,
                        "local_search": p.wall_time_local_search_s,
                        "fly_total": outcome.fly_wall_time_s,
                        "fly": {f.label: f.wall_time_s for f in outcome.flights}},
        "versions": outcome.versions, "settings": scenario_settings(outcome.scenario),
    })


# -- the whole folder ---------------------------------------------------------------------------
def write_report(outcome: ScenarioOutcome, folder: Path) -> dict:
    """Write every file of one scenario's report into ``folder`` (which must exist); returns the
    run metadata.  Nothing is written outside ``folder``."""
    from plan_then_fly import export
    from plan_then_fly.report import dispersion, html, interactive, plots, violations

    folder = Path(folder)
    candidates = candidates_table(outcome)
    write_csv(candidates, folder / "candidates.csv")
    write_csv(front_table(outcome), folder / "front.csv")
    (folder / "paths").mkdir()
    terrain = outcome.scenario.terrain
    for label, samples in zip(outcome.plan.labels, outcome.plan.samples):
        write_csv(with_latlon(pd.DataFrame(samples, columns=["x_m", "y_m", "z_m"]), terrain),
                  folder / "paths" / f"{label}.csv")
    if outcome.plan_stage.imported:  # candidates from mission files: every leg against the terrain
        from plan_then_fly.missionfile.stage import legs_frame

        write_csv(legs_frame(outcome.plan_stage), folder / "legs.csv")
    tables = {f.label: flight_table(f.flight) for f in outcome.flights}
    if flies_whole(outcome.plan_stage):  # the whole mission flown: the phase of every row
        tables = phases.phase_of_rows(tables, {m.label: m for m in outcome.plan_stage.missions})
    if outcome.flights:
        (folder / "flights").mkdir()
        for label, table in tables.items():
            write_csv(with_latlon(table, terrain), folder / "flights" / f"{label}.csv")
        write_csv(verdict_table(outcome), folder / "verdict.csv")
        if flies_whole(outcome.plan_stage):
            write_csv(phases_frame(outcome, tables), folder / "phases.csv")
    if outcome.montecarlo:
        write_csv(montecarlo.runs_table(outcome.montecarlo, outcome.plan.labels), folder / "montecarlo.csv")
    found = None
    if not outcome.plan.success:  # where the least-violating path breaks which limit
        found = violations.find_violations(outcome.scenario, outcome.plan.least_violating_X)
        write_csv(violations.violations_table(found), folder / "violations.csv")
    images = plots.write_plots(outcome, tables, folder, candidates, found)
    if outcome.montecarlo:  # the fan of tracks and the altitude band of the runs in wind
        images.append(dispersion.write(outcome, folder))
    meta = run_metadata(outcome)
    meta["images"] = images
    meta["missions"] = export.write_missions(outcome, tables, folder)
    (folder / "run.json").write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
    source = outcome.scenario.source
    if source is not None and Path(source).is_file():
        # a fixed name: a scenario file called run.json must not shadow the report's own
        shutil.copyfile(source, folder / "scenario.toml")
    views = interactive.report_section(outcome, tables, candidates, found)  # the plotly views
    html.write_scenario_page(outcome, candidates, meta, folder, found, views)
    return meta
