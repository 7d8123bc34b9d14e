"""One scenario through the pipeline: plan it, fly every candidate, keep everything in one result.

The stage functions are pure and module-level so that a process pool (spawn context) can run them;
they take and return plain picklable objects.  The batch command (:mod:`plan_then_fly.cli`) decides
where each stage runs; the results do not depend on that.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

# --help reads QUICK_OPTIMIZER from plan_then_fly.options (standard library only, no numpy)
from plan_then_fly.options import QUICK_OPTIMIZER, RunOptions  # noqa: F401 - re-exported
from planner.limits import SkyInputs, gust_heights_m
from planner.evaluate.energy import predicted_wh
from planner.evaluate.objectives import Evaluation, Evaluator
from planner.plan import PlanResult, plan
from planner.scenario.load import Scenario
from planner.path.waypoints import waypoints_for

#: ``progress(scenario_name, stage, done, total)``; stage is "plan", "local search" or "flights".
Progress = Callable[[str, str, int, int], None]


def prepare(scenario: Scenario, options: RunOptions) -> Scenario:
    """The scenario as it will run: ``--seed`` and ``--quick`` applied (validated again)."""
    changes = dict(QUICK_OPTIMIZER) if options.quick else {}
    if options.quick:
        changes["n_clusters"] = min(scenario.optimizer.n_clusters, 5)
    if options.seed is not None:
        changes["seed"] = options.seed
    return scenario.with_optimizer(**changes) if changes else scenario


@dataclass(frozen=True, eq=False)
class PlanStage:
    """Planner output for one scenario plus the planned-path quantities of its candidates
    (``planned``: an :class:`Evaluation` with one row per candidate, in label order)."""

    scenario: Scenario
    plan: PlanResult
    planned: Evaluation
    wall_time_s: float
    #: :class:`planner.path.waypoints.Waypoints` of each candidate, in label order: what is flown
    waypoints: tuple = ()
    #: predicted energy of each candidate (Wh, label order; NaN without a power model): calm,
    #: and the mean over the declared [wind] (planner.evaluate.energy.predicted_wh)
    energy_predicted_wh: tuple = ()
    energy_predicted_wind_wh: tuple = ()
    #: :class:`planner.path.mission.Mission` of each candidate, in label order (empty: the
    #: en-route waypoints alone)
    missions: tuple = ()
    #: candidates read from mission files (:class:`plan_then_fly.missionfile.convert.Imported`
    #: each, in label order); empty when they were planned
    imported: tuple = ()
    #: :class:`planner.path.mission_plan.PlannedMission` of each planned candidate (its whole
    #: mission's exported items and problems), in label order; empty for mission files
    mission_plans: tuple = ()


@dataclass(frozen=True, eq=False)
class FlightStage:
    """One candidate flown: ``flight`` is the :class:`flightcheck.flight.FlightResult`."""

    label: str
    flight: object
    wall_time_s: float


@dataclass(frozen=True, eq=False)
class ScenarioOutcome:
    """Everything the report of one scenario is made from; ``flights`` in label order
    (empty with ``--plan-only``)."""

    plan_stage: PlanStage
    flights: tuple[FlightStage, ...]
    options: RunOptions
    versions: dict = field(default_factory=dict)
    montecarlo: tuple = ()   # montecarlo.MonteCarloRun of every candidate, any order

    scenario = property(lambda self: self.plan_stage.scenario)
    plan = property(lambda self: self.plan_stage.plan)
    planned = property(lambda self: self.plan_stage.planned)

    @property
    def fly_wall_time_s(self) -> float:
        return float(sum(f.wall_time_s for f in self.flights))


class _MeteredEvaluator(Evaluator):
    """The scenario's evaluator, also counting the rows it evaluates once NSGA-II has finished,
    i.e. the local search's, so that its progress bar moves (plan() reports NSGA-II generations
    only).  ``report(rows)`` is called after each batch."""

    def __init__(self, scenario: Scenario, report: Callable[[int], None] | None):
        super().__init__(scenario)
        self.report, self.local, self.rows = report, False, 0

    def __call__(self, X: np.ndarray):
        out = super().__call__(X)
        if self.local and self.report is not None:
            self.rows += len(X)
            self.report(self.rows)
        return out


def plan_stage(scenario: Scenario, progress: Progress | None = None) -> PlanStage:
    """Run the planner; ``progress`` hears every NSGA-II generation and every local-search batch
    (against its budget: :func:`planner.hybrid.local_search_budget` once NSGA-II has ended)."""
    from planner.hybrid import hybrid_settings, local_search_budget, nsga2_settings

    t0 = time.perf_counter()
    name = scenario.name
    hybrid = hybrid_settings(scenario)
    paper = nsga2_settings(scenario, hybrid)
    budget = [0]

    def local(rows: int) -> None:
        progress(name, "local search", min(rows, budget[0]), budget[0])

    evaluator = _MeteredEvaluator(scenario, local if progress is not None else None)

    def callback(generation, n_generations, n_evaluations, n_feasible):
        if progress is not None:
            progress(name, "plan", generation, n_generations)
        if generation == n_generations:
            evaluator.local = True
            budget[0] = local_search_budget(scenario.local_search_h, hybrid.nsga2_share, paper, n_evaluations)
            if progress is not None:
                local(0)

    result = plan(scenario, callback=callback, evaluator=evaluator)
    planned = evaluator.evaluate(result.X) if len(result.X) else _empty_evaluation(evaluator)
    if progress is not None:
        local(budget[0])
    waypoints = tuple(waypoints_for(track, scenario.terrain, scenario.limits.waypoint) for track in result.track)
    capture_m = flight_config(scenario).capture_radius_m
    plans = planned_missions(scenario, result.labels, waypoints, result.track)
    # the energy of what is flown: the whole mission's reference with [mission] flight = "whole"
    flown = [p.mission.reference_xyz_m for p in plans] if scenario.mission.flight == "whole" else result.track
    energy = [predicted_wh(scenario, track, capture_m) for track in flown]
    return PlanStage(scenario, result, planned, time.perf_counter() - t0, waypoints,
                     tuple(e[0] for e in energy), tuple(e[1] for e in energy),
                     missions=tuple(p.mission for p in plans), mission_plans=plans)


def planned_missions(scenario: Scenario, labels, waypoints, tracks) -> tuple:
    """The whole mission of every candidate around its waypoints (``[mission]``:
    :func:`planner.path.mission_plan.plan_mission`)."""
    from planner.optimize.lattice_seeds import scenario_limits as lattice_limits
    from planner.path.mission_plan import plan_mission
    from planner.scenario.mission import mission_settings

    if not labels:
        return ()
    settings, limits = mission_settings(scenario), lattice_limits(scenario)
    return tuple(plan_mission(label, wp.xyz_m, track, scenario.terrain, limits, settings)
                 for label, wp, track in zip(labels, waypoints, tracks))


def flies_whole(stage: PlanStage) -> bool:
    """Whether the flight check flies each candidate's whole mission (see :func:`flown_paths`)."""
    return bool(stage.imported) or (stage.scenario.mission.flight == "whole" and bool(stage.missions))


def flown_paths(stage: PlanStage) -> dict:
    """``{label: (waypoints the autopilot flies (n, 3), the curve its errors are measured
    against (m, 3))}``: the whole mission (mission files always; planned candidates with
    ``[mission] flight = "whole"``), else the en-route waypoints and the planned track."""
    if flies_whole(stage):
        return {m.label: (m.waypoints_xyz_m, m.reference_xyz_m) for m in stage.missions}
    return {label: (wp.xyz_m, track) for label, wp, track in zip(stage.plan.labels, stage.waypoints, stage.plan.track)}


def _empty_evaluation(evaluator: Evaluator) -> Evaluation:
    e = np.zeros(0)
    return Evaluation(np.zeros((0, 2)), np.zeros((0, evaluator.n_con)), e, e, e, e, e, e)


def flight_config(scenario: Scenario):
    """The flight check's settings: every limit from the scenario's flight tier (``limits.flight``)."""
    from flightcheck.flight import FlightConfig
    from flightcheck.sensors import flight_settings

    a = scenario.aircraft
    return FlightConfig.from_limits(scenario.limits.flight, a.name, a.cruise_speed_mps,
                                    airspace=scenario.airspace, obstacles=scenario.obstacles, battery_wh=a.battery_wh,
                                    usable_fraction=a.usable_fraction, reserve_fraction=a.reserve_fraction,
                                    motor_efficiency=a.motor_efficiency, **flight_settings(scenario.navigation))


def envelope_key(scenario: Scenario) -> tuple:
    """What a measured envelope depends on: aircraft, cruise speed, bank limit."""
    a = scenario.aircraft
    return (a.name, a.cruise_speed_mps, a.bank_limit_deg)


def envelope(scenario: Scenario):
    """The aircraft's measured flight envelope (once per :func:`envelope_key`)."""
    from flightcheck.envelope import flight_envelope

    return flight_envelope(*envelope_key(scenario))


def power_model_key(scenario: Scenario) -> tuple:
    """What a measured power model depends on: the envelope's key and the motor efficiency."""
    return (*envelope_key(scenario), scenario.aircraft.motor_efficiency)


def power_model(scenario: Scenario, env):
    """The aircraft's power model (flightcheck.power: 12 trims, once per :func:`power_model_key`),
    for the scenario's energy store; raises FlightCheckError for an inconsistent store.  None when
    the model does not trim enough to measure one (its energy is then not predicted)."""
    from flightcheck.errors import FlightCheckError
    from flightcheck.power import measure_power_model

    store = flight_config(scenario).energy_store(None)
    try:
        return measure_power_model(env, store)
    except FlightCheckError:
        return None


def battery(scenario: Scenario):
    """What the scenario's battery may give (:class:`planner.limits.BatteryInputs`: usable and
    reserve Wh of the flight check's energy store), or None when the planner cannot know it (no
    limit, or fuel tanks whose contents are read at the flight's start)."""
    from planner.limits import BatteryInputs

    store = flight_config(scenario).energy_store(None)
    if not np.isfinite(store.capacity_wh):
        return None
    return BatteryInputs(store.usable_wh, store.reserve_wh)


def with_derived_limits(scenario: Scenario, env) -> Scenario:
    """The scenario with its limits derived for the aircraft's measured envelope ``env``
    (:meth:`flightcheck.envelope.FlightEnvelope.inputs`) and the declared sky: the p95 errors of
    its ``[navigation]`` preset over the flight's duration (:mod:`flightcheck.sensors`,
    :func:`planner.limit_terms.navigation_duration_s`) and the gust sigmas of its ``[wind]``
    turbulence (:func:`flightcheck.turbulence.scales`), the vertical one at the highest height a
    plan may fly, the horizontal one at the lowest (:func:`planner.limits.gust_heights_m`).  The
    derivation itself is :func:`planner.limits.derive_limits`."""
    from flightcheck.flight import FlightConfig
    from flightcheck.sensors import nav_horizontal_p95_m, nav_vertical_p95_m
    from flightcheck.turbulence import scales
    from planner.limit_terms import navigation_duration_s

    c, w, preset = scenario.constraints, scenario.wind, scenario.navigation.preset
    straight_m = float(np.hypot(*(np.asarray(scenario.path.goal_m[:2]) - np.asarray(scenario.path.start_m[:2]))))
    t_s = navigation_duration_s(straight_m, scenario.aircraft.cruise_speed_mps, w.speed_range_mps[1],
                                FlightConfig.timeout_factor, FlightConfig.min_ground_speed_fraction)
    nav = SkyInputs(nav_horizontal_p95_m=nav_horizontal_p95_m(preset, t_s),
                    nav_vertical_p95_m=nav_vertical_p95_m(preset, t_s), nav_duration_s=t_s)
    planned = scenario.with_measured(None, nav).limits.planned       # the allowances, with the navigation's
    low_m, high_m = gust_heights_m(c, planned, scenario.terrain.z_min_m, scenario.terrain.z_max_m,
                                   w.turbulence_model)
    sky = dataclasses.replace(nav, gust_sigma_w_mps=scales(w.turbulence, high_m)[2],
                              gust_sigma_u_mps=scales(w.turbulence, low_m)[0])
    return scenario.with_measured(env.inputs(), sky)


def fly_stage(label: str, path_xyz_m: np.ndarray, terrain, config, env=None,
              reference_xyz_m: np.ndarray | None = None) -> FlightStage:
    """Fly one candidate over ``terrain``: ``path_xyz_m (n, 3)`` is what the autopilot follows (its
    waypoints), ``reference_xyz_m`` the planned curve the tracking errors are measured against
    (its dense ``track``; default the path); ``env`` from :func:`envelope` (measured when None).
    This calm flight is the nominal one: calm air and no sensor errors (the autopilot reads the
    true state, through ``config``'s servos); sensor errors are drawn per Monte Carlo run, with
    its turbulence (:func:`plan_then_fly.montecarlo.mc_stage`)."""
    from flightcheck.flight import fly

    t0 = time.perf_counter()
    reference = None if reference_xyz_m is None else np.asarray(reference_xyz_m, float)
    nominal = dataclasses.replace(config, navigation=None)
    result = fly(np.asarray(path_xyz_m, float), terrain, nominal, env, reference_xyz_m=reference)
    return FlightStage(label, result, time.perf_counter() - t0)
