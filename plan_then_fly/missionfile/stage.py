"""Mission files as the candidates of a scenario: the plan stage when nothing is planned.

Each file becomes one candidate labelled by its file name; its waypoints are flown (calm and
Monte Carlo) exactly as a planned candidate's are, with the scenario's terrain, aircraft,
constraints and wind, and judged by the same verdict.  What the planner would say of it is
measured on its waypoints (:func:`polyline_evaluation`), so candidates.csv has the same columns;
the optimiser's fields of the :class:`~planner.plan.PlanResult` are empty (nothing was
optimised) and its message says where the candidates came from.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plan_then_fly.missionfile.convert import Imported, Settings, convert
from plan_then_fly.missionfile.items import MissionFileError
from plan_then_fly.missionfile.leg_checks import leg_table
from plan_then_fly.missionfile.read import read_mission_file
from planner.evaluate.energy import distinct
from planner.evaluate.kernels import line_metrics, min_clearance, self_crossings
from planner.evaluate.objectives import Evaluation, Evaluator
from planner.optimize.nsga2 import OptimizationResult
from planner.path.waypoints import check_waypoints, fillet_radius_m
from planner.plan import PlanResult
from planner.select.steps import LocalSearchResult


@dataclass(frozen=True, eq=False)
class MissionCandidates:
    """The mission files of one run, read and converted (picklable, for the plan job)."""

    files: tuple[str, ...]
    imported: tuple[Imported, ...]


def conversion_settings(scenario) -> Settings:
    """What the conversion takes from the scenario (see :class:`~.convert.Settings`): the
    ``[mission]`` loiter radius, climb/descent limits and decision height, as the export."""
    from planner.scenario.mission import mission_settings

    m = mission_settings(scenario)     # the loiter radius and decision height the export uses
    return Settings(m.loiter_radius_m, scenario.aircraft.cruise_speed_mps, m.climb_angle_deg,
                    m.descent_angle_deg, m.decision_height_agl_m)


def read_missions(paths, scenario) -> MissionCandidates:
    """Read and convert every mission file over the scenario's terrain (a user error raises
    :class:`MissionFileError` before anything runs); labels (file names) must differ."""
    settings, seen, out = conversion_settings(scenario), {}, []
    for p in paths:
        p = Path(p)
        if p.name in seen:
            raise MissionFileError(None, f"the same file name as {seen[p.name]}: candidates are labelled by "
                                   "file name", p)
        seen[p.name] = p
        out.append(convert(read_mission_file(p), scenario.terrain, settings))
    return MissionCandidates(tuple(str(p) for p in paths), tuple(out))


def resampled(xyz_m: np.ndarray, n: int) -> np.ndarray:
    """``n`` points equally spaced by 3-D arc length along a polyline (its ends kept)."""
    xyz = np.asarray(xyz_m, float)
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))]
    t = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(t, s, xyz[:, k]) for k in range(3)])


def polyline_evaluation(evaluator: Evaluator, missions) -> Evaluation:
    """The planner's objectives and constraints of each mission's waypoint polyline: f1 its 3-D
    length, f2 eq. (2) over ``n_line`` points equally spaced along it (as many as a planned
    curve's), the exact least clearance of its legs, the least angle between those points, the
    extent over its legs densified, crossings of its en-route legs (a loiter circles on purpose),
    the turn radius of its fillets, the steepest leg up and down."""
    n_line = evaluator.encoding.n_line
    rows = []
    for m in missions:
        w = m.waypoints_xyz_m
        line = resampled(w, n_line)
        d = np.diff(w, axis=0)
        gamma = np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1]))
        radius = fillet_radius_m(w)
        enroute = np.ascontiguousarray(m.phase("enroute").xyz_m[None])
        rows.append((float(np.sum(np.linalg.norm(d, axis=1))),
                     float(evaluator.risk(np.ascontiguousarray(line[None]))[0]),
                     float(min_clearance(np.ascontiguousarray(w[None]), *(evaluator.terrain.x_m,
                                         evaluator.terrain.y_m, evaluator.terrain.z_m))[0]),
                     float(line_metrics(np.ascontiguousarray(line[None]))[0, 1]), float(w[:, 2].max()),
                     float(np.max(evaluator.outside_m(m.reference_xyz_m[:, :2]))),
                     float(self_crossings(enroute)[0]) if len(enroute[0]) > 3 else 0.0,
                     0.0 if not np.isfinite(radius) else 1.0 / radius,
                     float(max(0.0, gamma.max())), float(max(0.0, -gamma.min()))))
    cols = np.array(rows, float).reshape(-1, 10).T
    # a mission's end is its own legs, which ``extent`` already measures: no turn after them to plan
    end_turn = np.zeros(len(missions)) if evaluator.end_loiter_radius_m is not None else None
    # the energy limit on the whole mission as flown (its reference: nothing around it to add)
    limited = None
    if "energy" in evaluator.constraint_names:
        limited = np.array([float(evaluator.limited_energy_wh(distinct(m.reference_xyz_m)[None], whole=True)[0])
                            for m in missions])
    if evaluator.airspace is None:
        return evaluator.assemble(*cols, end_turn_m=end_turn, limited_wh=limited)
    # with airspace: the legs' penetration of the volumes, and their height above the obstacles
    pen, above = np.array([evaluator.airspace.polyline(m.waypoints_xyz_m) for m in missions]).reshape(-1, 2).T
    cols[2] = np.minimum(cols[2], above)
    return evaluator.assemble(*cols, pen, end_turn_m=end_turn, limited_wh=limited)


def _empty_plan_parts(n_var: int, n_con: int):
    z = np.zeros
    ga = OptimizationResult(z((0, n_var)), z((0, 2)), z((0, n_con)), z(0), z(0, int), 0, 0, 0.0, False)
    ls = LocalSearchResult(z((0, n_var)), z((0, 2)), z((0, n_con)), z((0, n_var)), z((0, 2)), z((0, n_con)),
                           z((0, 2)), z(0), z(0), z(0, int), z(0, int), z(0, int), 0, 0.0)
    return ga, ls


def mission_plan_stage(candidates: MissionCandidates, scenario, progress=None):
    """The :class:`~plan_then_fly.pipeline.PlanStage` of mission files (a plan job's place)."""
    missions = [imp.mission for imp in candidates.imported]
    names = ", ".join(m.label for m in missions)
    stage = candidate_stage(scenario, missions, f"{len(missions)} candidates from mission files ({names}), "
                            "not planned", imported=candidates.imported)
    if progress is not None:
        progress(scenario.name, "plan", 1, 1)
    return stage


def candidate_stage(scenario, missions, message: str, **fields):
    """A :class:`~plan_then_fly.pipeline.PlanStage` whose candidates are the given whole
    missions (labels theirs): nothing optimised, the planner's measures of their waypoints,
    the waypoints re-checked, the energy predicted along them; ``fields``: more PlanStage fields."""
    from plan_then_fly.pipeline import PlanStage, flight_config
    from planner.evaluate.energy import predicted_wh

    t0 = time.perf_counter()
    ev = Evaluator(scenario)
    planned = polyline_evaluation(ev, missions)
    labels = tuple(m.label for m in missions)
    samples = np.stack([resampled(m.waypoints_xyz_m, ev.encoding.n_line) for m in missions])
    ga, ls = _empty_plan_parts(ev.n_var, ev.n_con)
    plan = PlanResult(
        scenario_name=scenario.name, seed=scenario.seed, success=True, message=message,
        constraint_names=ev.constraint_names, nsga2=ga, clustered=np.zeros(0, int), local=ls, labels=labels,
        X=np.zeros((len(labels), 0)), control_points=np.zeros((len(labels), 0, 3)), samples=samples,
        track=tuple(m.reference_xyz_m for m in missions), F=planned.F, G=planned.G, never_satisfied=(),
        never_together=(), least_violating_X=np.zeros(0), least_violating_G=planned.G[0],
        least_violating_samples=samples[0], seeds_X=np.zeros((0, 0)), seed_kinds=(), lattice_found=None,
        archive_F=np.zeros((0, 2)), n_evaluations_nsga2=0, n_evaluations_local_search=0,
        wall_time_nsga2_s=0.0, wall_time_clustering_s=0.0, wall_time_local_search_s=0.0,
        wall_time_total_s=time.perf_counter() - t0)
    waypoints = tuple(check_waypoints(m.waypoints_xyz_m, scenario.terrain, scenario.limits.waypoint)
                      for m in missions)
    capture_m = flight_config(scenario).capture_radius_m
    energy = [predicted_wh(scenario, m.reference_xyz_m, capture_m) for m in missions]
    return PlanStage(scenario, plan, planned, time.perf_counter() - t0, waypoints, tuple(e[0] for e in energy),
                     tuple(e[1] for e in energy), missions=tuple(missions), **fields)


def legs_frame(stage):
    """legs.csv of mission-file candidates: every leg of every candidate (:mod:`.leg_checks`)."""
    import pandas as pd

    s = stage.scenario
    frames = [leg_table(m.label, m.waypoints_xyz_m, imp.item, imp.asked_agl_m,
                        m.waypoint_phase_names, s.terrain, s.limits.planned.clearance_margin_m,
                        s.limits.waypoint.tolerance_m) for m, imp in zip(stage.missions, stage.imported)]
    return pd.concat(frames, ignore_index=True)


def mission_stages(scenario, paths):
    """The run's job functions with the plan job replaced by the mission files' (read and
    converted now: a bad file raises :class:`MissionFileError` before anything runs)."""
    from functools import partial

    from plan_then_fly.schedule import Stages

    return Stages(plan=partial(mission_plan_stage, read_missions(paths, scenario)))
