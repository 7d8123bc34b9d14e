"""A whole mission's flight by phase: the ``phase`` of every recorded row and phases.csv.

The phase of a row follows from its along-track distance on the mission's reference
(:meth:`planner.path.mission.Mission.phase_of_along_m`).  phases.csv gives, per candidate and
phase, the time span and the extremes of the judged quantities over its recorded rows (10 Hz,
plus every step where a running extremum of the whole flight was set, so the phase holding
each of the flight's extremes has it exactly), and the verdict's reasons that those rows alone
break (``crash`` in the phase where the flight ended).  ``phase_reasons`` of candidates.csv
lists the phases whose reasons differ from the whole flight's (``none``: a phase that broke
none of them).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

PHASE_COLUMNS = ("label", "phase", "start_s", "end_s", "min_clearance_m", "max_altitude_m", "max_xtrack_m",
                 "max_bank_deg", "max_load_factor", "min_stall_ratio", "reasons")


#: the verdict's reasons a phase's rows are judged on (the others are the whole flight's)
PHASE_CHECKED = ("crash", "left_map", "clearance_below_margin", "ceiling_exceeded", "corridor_exceeded", "bank_limit_exceeded",
                 "load_factor_exceeded", "airspeed_below_stall_margin")


def with_phase(table: pd.DataFrame, mission) -> pd.DataFrame:
    """A flight's rows with the ``phase`` of each (after ``along_track_m``'s column order)."""
    return table.assign(phase=mission.phase_of_along_m(table["along_track_m"].to_numpy()))


def _outside_m(rows: pd.DataFrame, limits) -> float:
    """The greatest distance of the rows outside the flyable area (<= 0: inside), as the verdict's."""
    import numpy as np

    from planner.path.area import signed_distance_m

    xy = rows[["x_m", "y_m"]].to_numpy()
    if limits.flyable_polygon_m:
        return float(np.max(signed_distance_m(xy, limits.flyable_polygon_m)))
    x0, x1, y0, y1 = limits.flyable_extent_m
    return float(np.max([x0 - xy[:, 0], xy[:, 0] - x1, y0 - xy[:, 1], xy[:, 1] - y1]))


def _reasons(rows: pd.DataFrame, limits, crashed_here: bool) -> list[str]:
    stall = rows["airspeed_mps"] / rows["stall_speed_mps"]
    broken = [("crash", crashed_here), ("left_map", _outside_m(rows, limits) > 0.0),
              ("clearance_below_margin", rows["agl_m"].min() < limits.clearance_margin_m),
              ("ceiling_exceeded", rows["z_m"].max() > limits.ceiling_m),
              ("corridor_exceeded", rows["xtrack_m"].abs().max() > limits.corridor_half_width_m),
              ("bank_limit_exceeded", rows["roll_deg"].abs().max() > limits.bank_limit_deg),
              ("load_factor_exceeded", rows["load_factor"].max() > limits.max_load_factor),
              ("airspeed_below_stall_margin", stall.min() < limits.stall_margin)]
    return [name for name, bad in broken if bad]


def phase_table(label: str, table: pd.DataFrame, flight) -> pd.DataFrame:
    """phases.csv's rows of one flight (``table`` with its ``phase`` column)."""
    rows, last = [], table["phase"].iloc[-1]
    for phase in dict.fromkeys(table["phase"]):
        r = table[table["phase"] == phase]
        rows.append({"label": label, "phase": phase, "start_s": float(r["t_s"].iloc[0]),
                     "end_s": float(r["t_s"].iloc[-1]), "min_clearance_m": float(r["agl_m"].min()),
                     "max_altitude_m": float(r["z_m"].max()), "max_xtrack_m": float(r["xtrack_m"].abs().max()),
                     "max_bank_deg": float(r["roll_deg"].abs().max()), "max_load_factor": float(r["load_factor"].max()),
                     "min_stall_ratio": float((r["airspeed_mps"] / r["stall_speed_mps"]).min()),
                     "reasons": ";".join(_reasons(r, flight.limits,
                                                  flight.termination == "crash" and phase == last))})
    return pd.DataFrame(rows, columns=list(PHASE_COLUMNS))


def phase_reasons(phases: pd.DataFrame, flight_reasons: str) -> str:
    """``phase: reasons`` of each phase whose reasons differ from the whole flight's (of those
    in :data:`PHASE_CHECKED`)."""
    whole = set(filter(None, flight_reasons.split(";"))) & set(PHASE_CHECKED)
    parts = [f"{p.phase}: {p.reasons or 'none'}" for p in phases.itertuples()
             if set(filter(None, p.reasons.split(";"))) != whole]
    return "; ".join(parts)


def along_offset_m(mission, planned_xyz) -> float:
    """What to subtract from a flight's ``along_track_m`` (on ``mission``'s reference) to read it
    along the planned curve ``planned_xyz (n, 3)``: the reference's length before its en-route
    phase less where that phase joins the planned curve.  En route the two then agree; the
    climb-out comes before the join (below 0 when it is longer than the path before it), the
    end after the goal.  0 for a mission that starts en route."""
    from plan_then_fly.report.figures import along_projected_m

    i = mission.phase_names.index("enroute")
    if i == 0:
        return 0.0
    join = mission.phases[i].reference_xyz_m[0]
    return float(mission.phase_start_along_m[i] - along_projected_m(np.asarray(planned_xyz, float), join))


def along_offsets_m(outcome) -> dict:
    """label -> :func:`along_offset_m` of each candidate whose whole mission was flown (none: {})."""
    from plan_then_fly.pipeline import flies_whole

    stage = getattr(outcome, "plan_stage", None)     # None: a stand-in outcome (figures alone)
    if stage is None or not getattr(outcome.plan, "success", True) or not flies_whole(stage):
        return {}
    samples = dict(zip(outcome.plan.labels, outcome.plan.samples))
    return {m.label: along_offset_m(m, samples[m.label]) for m in outcome.plan_stage.missions if m.label in samples}


def phase_of_rows(tables: dict, missions: dict) -> dict:
    """``tables`` (label -> flight rows) with the phase column where the label has a mission."""
    return {k: (with_phase(t, missions[k]) if k in missions else t) for k, t in tables.items()}


def flight_phase_reasons(label: str, flight, mission) -> str:
    """:func:`phase_reasons` of one flight of ``mission``."""
    table = with_phase(flight.timeseries_frame(), mission)
    return phase_reasons(phase_table(label, table, flight), ";".join(flight.flown_reasons))
