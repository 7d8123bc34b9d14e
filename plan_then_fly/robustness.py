"""Why no candidate of a run is robust: the verdict reasons its flights failed on and the derived
limit terms behind them.

The planner's own diagnosis (``PlanResult.message``) names the terms when no path is feasible as
planned.  When paths are, but every planner-feasible candidate fails as flown (its calm flight)
or in its Monte Carlo runs, :func:`robustness_diagnosis` counts the reasons those flights gave
and names the terms of the limits behind them (:meth:`planner.limits.Limits.flown_diagnosis`): a
turn radius at the worst ground speed that the aircraft still overbanks on, a clearance
allowance the gusts and the navigation error spend, a goal cylinder the baro's drift misses.
It goes where the planner's diagnosis goes: ``run.json`` (``robustness_diagnosis``), the page's
decision and the terminal line.
"""
from __future__ import annotations

from collections import Counter

from planner.evaluate.objectives import feasible


def robustness_diagnosis(outcome) -> str:
    """The diagnosis of a run none of whose planner-feasible candidates passes its calm flight
    and is robust in its Monte Carlo runs; empty when one does, when nothing was flown, or when
    no path is planner-feasible (the planner's message says why)."""
    plan = outcome.plan
    ok = feasible(plan.G) if len(plan.labels) else ()
    planned = {label for label, good in zip(plan.labels, ok) if good}
    flights = {f.label: f.flight for f in outcome.flights if f.label in planned}
    if not planned or not flights:
        return ""
    runs = {}
    for r in outcome.montecarlo:
        if r.label in planned:
            runs.setdefault(r.label, []).append(r)
    required = outcome.scenario.wind.required_success
    for label, flight in flights.items():
        mine = runs.get(label, [])
        if flight.flown_feasible and (not mine or sum(r.flown_feasible for r in mine) / len(mine) >= required):
            return ""
    calm = Counter(str(x) for f in flights.values() for x in f.flown_reasons)
    mc = Counter(x for rs in runs.values() for r in rs for x in r.flown_reasons)
    n_runs = sum(len(rs) for rs in runs.values())
    said = []
    if calm:
        said.append("calm flights failed " + _counts(calm, len(flights)))
    if mc:
        said.append("Monte Carlo runs failed " + _counts(mc, n_runs))
    reasons = [k for k, _ in (calm + mc).most_common()]
    s = outcome.scenario
    w, v = s.wind.speed_range_mps[1], s.aircraft.cruise_speed_mps
    if w >= v:      # no limit can make up for it: into that wind the aircraft makes no headway
        said.append(f"the strongest mean wind {w:g} m/s is not below the cruise airspeed {v:g} m/s")
    return (f"no candidate is robust: of {len(flights)} planner-feasible candidates flown, "
            + "; ".join(said) + s.limits.flown_diagnosis(reasons))


def _counts(counts: Counter, n: int) -> str:
    """"bank_limit_exceeded in 34 of 40, ..." most frequent first."""
    return ", ".join(f"{k} in {v} of {n}" for k, v in counts.most_common())
