"""Why a scenario has no feasible path, on its page: the planner's diagnosis (constraints no
evaluated path met, pairs no path met together) and the least-violating path's table -- each
constraint's worst value, its limit, how far beyond it, where along the path and over how much of
it (the numbers of ``violations.csv``)."""

from __future__ import annotations

import math
from html import escape as esc

from plan_then_fly.report.fmt import number
# the planner's own sentence, so that the page and the planner's message say the same
from planner.diagnosis import ceiling_conflict

#: planner constraint -> what its worst value is, in words
MEANING = {
    "clearance": "least height above the terrain",
    "turn_angle": "least angle between successive path segments (180 = straight)",
    "ceiling": "highest altitude",
    "extent": "greatest distance outside the flyable area less the flight corridor",
    "self_crossing": "crossings of the ground track with itself",
    "turn_radius": "least ground-track turn radius",
    "climb_angle": "steepest climb",
    "descent_angle": "steepest descent",
    "end_turn": "greatest distance outside the flyable area less the corridor of the loiter circle at the goal",
    "airspace": "deepest penetration of a no-fly volume widened by the corridor and the tracking allowance",
    "energy": "predicted energy: the worst steady case of the declared wind (the limit from the battery) or "
              "its mean (max_energy_wh given)",
}


#: the column headings as plain text: each cell's label when a narrow screen stacks the table
HEAD_TEXT = ("constraint", "worst value", "limit", "unit", "beyond the limit by", "where (km along)",
             "share of the path beyond the limit")


def _names(names) -> str:
    return ", ".join(f"<code>{esc(n)}</code>" for n in names)


def conflict_text(plan, scenario=None) -> str:
    """The diagnosis in words, as the planner's message gives it: clearance against the ceiling
    when no altitude fits over the lowest crossing of the terrain (``scenario`` given), what was
    never met at all, else what was never met together."""
    parts = []
    if scenario is not None and "clearance" in plan.never_satisfied:
        conflict = ceiling_conflict(scenario)
        if conflict:
            parts.append(esc(conflict) + " (the altitude bounds keep every path under the "
                         "ceiling, so it is clearance that no path meets)")
    if plan.never_satisfied:
        parts.append(f"no evaluated path met {_names(plan.never_satisfied)}")
    if plan.never_together:
        pairs = "; ".join(f"{_names(pair)}" for pair in plan.never_together)
        parts.append(f"no evaluated path met these pairs together: {pairs}")
    if not parts:
        parts.append("every constraint and every pair was met by some path, never all together")
    return "; ".join(parts)


def _row(check) -> str:
    sign = "&ge; " if check.kind == "min" else "&le; "
    bad = check.violated
    where = "" if not math.isfinite(check.along_m) else number(check.along_m / 1000.0, 3, 2)
    share = "" if not (bad and math.isfinite(check.fraction)) else f"{100.0 * check.fraction:.0f} %"
    cells = [number(check.worst), sign + number(check.limit), esc(check.unit),
             number(check.beyond_m) if bad else "", where, share]
    worst = " class='bad'" if bad else ""  # on the worst value's cell only
    tds = "".join(f"<td{worst if k == 0 else ''} data-label='{label}'>{v}</td>"
                  for k, (label, v) in enumerate(zip(HEAD_TEXT[1:], cells)))
    return (f"<tr class='{'bad' if bad else 'ok'}'><td class='l'><code>{esc(check.name)}</code><br>"
            f"<small>{esc(MEANING.get(check.name, ''))}</small></td>{tds}</tr>")


def diagnosis_section(plan, violations, scenario) -> str:
    """HTML of the section; ``violations``: :class:`.violations.Violations` of the plan's
    least-violating path."""
    c = scenario.limits.planned
    head = ("<tr class='head'><th>constraint</th><th>worst value</th><th>limit</th><th>unit</th>"
            "<th>beyond the limit by</th><th>where<br><small>(km along)</small></th>"
            "<th>share of the path<br><small>beyond the limit</small></th></tr>")
    rows = "".join(_row(check) for check in violations.checks)
    broken = [check.name for check in violations.checks if check.violated]
    return ("<h2>Why there is no feasible path</h2>"
            f"<p class='note'><b>Conflicting constraints</b>: {conflict_text(plan, scenario)}.</p>"
            "<p>The least-violating path the planner evaluated (the smallest sum of positive "
            f"constraint values) breaks {_names(broken) or 'no constraint'}. "
            f"Limits as the planner applies them: clearance = margin {c.clearance_margin_m:g} m + "
            f"tracking allowance {c.ground_allowance_m:g} m; ceiling {c.ceiling_m:g} m - allowance {c.allowance_m:g} m. "
            "Where: the worst value's horizontal distance from the start; its stretches are drawn on "
            "map.png and profiles.png. Also in <a href='violations.csv'>violations.csv</a>.</p>"
            f"<div class='scroll'><table class='stack violations'>{head}{rows}</table></div>")
