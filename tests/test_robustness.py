"""Why no candidate is robust: the reasons its flights failed on and the derived limit terms behind
them, on constructed outcomes (counts worked by hand) and on a tiny scenario whose declared wind
is stronger than the aircraft's cruise airspeed (real flights through the command)."""
import json
from types import SimpleNamespace

import numpy as np
import pytest

from flightcheck.verdict import REASONS
from planner.limits import REASON_LIMITS, EnvelopeInputs, SkyInputs
from planner.scenario.load import load_scenario
from plan_then_fly.robustness import robustness_diagnosis

TINY = """
name = "tiny"
[terrain]
kind = "analytic"
extent_x_m = 2000.0
extent_y_m = 2000.0
vertical_scale_m = 30.0
vertical_offset_m = 100.0
[path]
start_m = [300.0, 1000.0, 300.0]
goal_m = [1700.0, 1000.0, 300.0]
free_control_points = 3
order = 4
n_line = 40
[constraints]
ceiling_m = 500.0
clearance_margin_m = 30.0
[optimizer]
pop_size = 8
generations = 3
n_clusters = 2
local_search_h = 2
seed = 3
[navigation]
preset = "ideal"
servo_rate_deg_s = 0.0
loop_delay_s = 0.0
[wind]
{wind}
"""


def tiny(tmp_path, wind):
    f = tmp_path / "tiny.toml"
    f.write_text(TINY.format(wind=wind))
    return f


def outcome(scenario, runs, calm=(("A", ()), ("B", ())), g=-1.0):
    """An outcome of two planner-feasible (``g`` <= 0) candidates: calm flights ``(label, reasons)``
    and Monte Carlo runs ``(label, reasons)``."""
    flights = tuple(SimpleNamespace(label=k, flight=SimpleNamespace(flown_feasible=not r, flown_reasons=r))
                    for k, r in calm)
    mc = tuple(SimpleNamespace(label=k, flown_feasible=not r, flown_reasons=r) for k, r in runs)
    plan = SimpleNamespace(labels=("A", "B"), G=np.full((2, 1), g))
    return SimpleNamespace(plan=plan, flights=flights, montecarlo=mc, scenario=scenario)


@pytest.fixture
def windy(tmp_path):
    s = load_scenario(tiny(tmp_path, 'speed_mps = 12.0\nfrom_deg = "any"\nturbulence = "moderate"\nruns = 4'))
    return s.with_measured(EnvelopeInputs(40.0, 11.6, -7.0), SkyInputs(gust_sigma_u_mps=1.5))


def test_every_candidate_fragile_names_the_reasons_and_their_terms(windy):
    bank, corridor = ("bank_limit_exceeded",), ("corridor_exceeded",)
    runs = [("A", bank)] * 3 + [("A", ())] + [("B", bank)] * 2 + [("B", corridor), ("B", ())]
    d = robustness_diagnosis(outcome(windy, runs))
    assert d.startswith("no candidate is robust: of 2 planner-feasible candidates flown, Monte Carlo runs "
                        "failed bank_limit_exceeded in 5 of 8, corridor_exceeded in 1 of 8; derived limits: "
                        "min_turn_radius_m ")
    # the turn radius at the worst ground speed, with the declared wind in it; then the guard, the corridor
    assert "strongest mean wind 12 m/s" in d and "2 sigma_u horizontal gust 3 m/s" in d
    assert d.index("min_turn_radius_m") < d.index("bank_guard_deg 6") < d.index("corridor_half_width_m")


def test_calm_failures_count_and_one_robust_candidate_is_no_diagnosis(windy):
    d = robustness_diagnosis(outcome(windy, [("B", ())] * 4, calm=(("A", ("clearance_below_margin",)), ("B", ()))))
    assert d == ""                                              # B is robust: 4 of 4
    d = robustness_diagnosis(outcome(windy, [("B", ("goal_not_reached",))] * 4,
                                     calm=(("A", ("clearance_below_margin",)), ("B", ()))))
    assert "calm flights failed clearance_below_margin in 1 of 2; Monte Carlo runs failed goal_not_reached in 4 of 4" in d
    assert "clearance_allowance_m" in d and "capture_height_m 15: goal capture cylinder with ideal navigation 15 m" in d
    # no path planner-feasible: the planner's own message says why, not this
    assert robustness_diagnosis(outcome(windy, [("A", ("crash",))], g=1.0)) == ""


def test_the_reasons_mapped_are_verdict_reasons():
    assert set(REASON_LIMITS) <= set(REASONS)


def test_a_declared_wind_stronger_than_cruise_is_diagnosed_in_run_json_and_on_stderr(tmp_path, capsys):
    from plan_then_fly.cli import main

    # 28 m/s from the east against a 25 m/s cruise eastwards: every run loses ground and fails.  The
    # planner's energy limit refuses such paths (tests/test_energy_limit.py); a battery large enough
    # to let them through leaves the failing to the flights, whose diagnosis is tested here
    f = tiny(tmp_path, "speed_mps = 28.0\nfrom_deg = 90.0\nruns = 2\n[aircraft]\nbattery_wh = 1e9")
    assert main([str(f), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    meta = json.loads((tmp_path / "out" / "tiny" / "run.json").read_text())
    d = meta["robustness_diagnosis"]
    assert d.startswith("no candidate is robust") and "Monte Carlo runs failed" in d
    assert "strongest mean wind 28 m/s is not below the cruise airspeed 25 m/s" in d
    assert f"tiny: {d}" in capsys.readouterr().err
    assert "Why none is robust" in (tmp_path / "out" / "tiny" / "report.html").read_text()
