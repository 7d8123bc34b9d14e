"""Energy: measured in flight at every step, judged against the battery, predicted by the planner.

The measured energy is checked against independent answers: a trim of the model (its power x
the flight time), the potential energy of a climb, the ground-speed ratio of a headwind and a
tailwind leg, a c172p's trimmed fuel flow.  The prediction is checked by hand-worked tracks and
against the flights.
"""
import dataclasses
import math

import numpy as np
import pytest

from flightcheck import FlightConfig, fly
from flightcheck import properties as P
from flightcheck.energy import AVGAS_LHV_JPKG, EnergyStore, store_for
from flightcheck.model import prepare, trim
from flightcheck.verdict import Extrema, FlightLimits, judge
from flightcheck.wind import WindCondition
from planner.evaluate.energy import PowerModel, isa_density_kgm3, predict_energy_wh, until_capture

CONFIG = FlightConfig(clearance_margin_m=20.0, ceiling_m=3000.0)
LENGTH_M, Z0_M, CLIMB_DEG = 1500.0, 300.0, 4.0


def straight(length_m, z0, climb_deg=0.0, heading_deg=0.0, n=100):
    s = np.linspace(0.0, length_m, n)
    h = math.radians(heading_deg)
    return np.c_[s * math.sin(h), s * math.cos(h), z0 + s * math.tan(math.radians(climb_deg))]


@pytest.fixture(scope="module")
def flights(flat, envelope):
    """Level, climbing, headwind and tailwind flights of the same 1.5 km leg (north)."""
    head, tail = (WindCondition(5.0, d, "none", 1) for d in (0.0, 180.0))   # from the north / south
    return {"level": fly(straight(LENGTH_M, Z0_M), flat, CONFIG, envelope),
            "climb": fly(straight(LENGTH_M, Z0_M, CLIMB_DEG), flat, CONFIG, envelope),
            "head": fly(straight(LENGTH_M, Z0_M), flat, CONFIG, envelope, wind=head),
            "tail": fly(straight(LENGTH_M, Z0_M), flat, CONFIG, envelope, wind=tail)}


def test_level_flight_draws_the_trimmed_power_for_the_flight_time(flights):
    r = flights["level"]
    assert r.flown_feasible, r.flown_reasons
    # independent: trim the model once at the start's height, integrate by hand
    fdm = prepare("aerosonde", 120.0, 47.0, 8.0, Z0_M, 0.0)
    assert trim(fdm, 25.0).success
    battery_w = P.hp_to_w(fdm[P.ENGINE_POWER_HP]) / 0.81          # the Aerosonde's efficiency
    assert r.energy_used_wh == pytest.approx(battery_w * r.flight_time_s / 3600.0, rel=0.005)
    series = r.energy_drawn_wh
    assert series[0] == 0.0 and np.all(np.diff(series) >= 0) and series[-1] == r.energy_used_wh
    assert r.fuel_used_kg == 0.0


def test_a_climb_costs_at_least_its_potential_energy_over_the_efficiency(flights):
    level, climb = flights["level"], flights["climb"]
    assert climb.flown_feasible, climb.flown_reasons
    h = climb.z_m[-1] - level.z_m[-1]           # both end at the goal's capture
    assert h == pytest.approx(LENGTH_M * math.tan(math.radians(CLIMB_DEG)), abs=8.0)
    fdm = prepare("aerosonde", 120.0, 47.0, 8.0, Z0_M, 0.0)
    mgh_wh = P.slug_to_kg(fdm[P.MASS_SLUGS]) * P.G0_MPS2 * h / 3600.0
    extra = climb.energy_used_wh - level.energy_used_wh
    assert extra >= mgh_wh / 0.81
    assert extra < 1.5 * mgh_wh / 0.81          # the propeller's losses, not a different flight


def test_a_headwind_leg_costs_more_than_downwind_by_the_ground_speed_ratio(flights):
    head, tail = flights["head"], flights["tail"]
    assert head.reached_goal and tail.reached_goal
    ratio = head.energy_used_wh / tail.energy_used_wh
    assert ratio == pytest.approx((25.0 + 5.0) / (25.0 - 5.0), rel=0.05)


def test_a_short_reserve_fails_and_enough_passes(flat, envelope, flights):
    used = flights["level"].energy_used_wh                 # ~6.7 Wh
    path = straight(LENGTH_M, Z0_M)
    # 9 Wh x 0.9 usable - used ~ 1.4 Wh left, below the 20 % reserve (1.8 Wh); 20 Wh: 11 left >= 4
    short = fly(path, flat, dataclasses.replace(CONFIG, battery_wh=9.0), envelope)
    enough = fly(path, flat, dataclasses.replace(CONFIG, battery_wh=20.0), envelope)
    assert short.flown_reasons == ["energy_reserve_below_margin"]
    check = {c.reason: c for c in short.checks}["energy_reserve_below_margin"]
    assert check.value == pytest.approx(9.0 * 0.9 - used, rel=1e-6) and check.limit == pytest.approx(1.8)
    assert enough.flown_feasible and enough.energy_left_wh == pytest.approx(18.0 - used, rel=1e-6)


def test_the_reserve_limit_has_no_tolerance():
    lim = FlightLimits(20.0, 1000.0, 25.0, 40.0, 3.8, 1.2, (0.0, 1.0, 0.0, 1.0), 30.0, 15.0,
                       energy_usable_wh=100.0, energy_reserve_wh=20.0)
    e = Extrema("goal", True, 30.0, 100.0, 1.0, 10.0, 1.1, 2.0, 0.0, 1.0, 0.0, energy_used_wh=80.0)
    assert judge(e, lim).feasible
    beyond = dataclasses.replace(e, energy_used_wh=math.nextafter(80.0, math.inf))
    assert judge(beyond, lim).reasons == ("energy_reserve_below_margin",)


def test_the_stores_of_the_models():
    a = store_for("aerosonde", None)
    assert (a.kind, a.capacity_wh, a.usable_fraction, a.reserve_fraction, a.efficiency) == \
        ("electric", 666.0, 0.9, 0.2, 0.81)
    c = store_for("c172p", 90.0)                # the c172p burns fuel: its tanks are the store
    assert c.kind == "fuel" and c.capacity_wh == pytest.approx(90.0 * AVGAS_LHV_JPKG / 3600.0)
    assert store_for("aerosonde", None, capacity_wh=100.0, reserve_fraction=0.3).reserve_wh == pytest.approx(30.0)
    with pytest.raises(Exception, match="reserve_fraction"):
        EnergyStore(usable_fraction=0.5, reserve_fraction=0.6)


def test_a_fuel_engine_reports_the_fuel_burned_from_its_tanks(flat):
    from flightcheck import flight_envelope

    env = flight_envelope("c172p", 50.0, 30.0)
    config = FlightConfig(aircraft="c172p", cruise_speed_mps=50.0, bank_limit_deg=30.0, clearance_margin_m=20.0,
                          ceiling_m=3000.0, corridor_half_width_m=60.0)
    r = fly(straight(2000.0, 600.0), flat, config, env)
    assert r.reached_goal, r.flown_reasons
    fdm = prepare("c172p", 120.0, 47.0, 8.0, 600.0, 0.0)
    assert trim(fdm, 50.0).success
    flow_kgps = P.lb_to_kg(fdm[P.FUEL_FLOW_PPS])
    assert r.fuel_used_kg == pytest.approx(flow_kgps * r.flight_time_s, rel=0.05)
    assert r.energy_used_wh == pytest.approx(r.fuel_used_kg * AVGAS_LHV_JPKG / 3600.0, rel=1e-9)
    assert r.energy_store.kind == "fuel" and r.energy_left_wh < r.energy_store.usable_wh


# -- prediction --------------------------------------------------------------------------------
MODEL = PowerModel(25.0, (-0.1, 0.0, 0.2), (-300.0, 0.0, 800.0), (0.0, 0.7), (0.0, 50.0), 300.0, 70.0, 1.2)


def test_prediction_of_hand_worked_tracks():
    track = straight(1000.0, 0.0)
    level_w = 300.0 * 1.225 + 70.0 / 1.225                      # ISA sea level
    assert predict_energy_wh(track, MODEL) == pytest.approx(level_w * 40.0 / 3600.0, rel=1e-9)
    # a 5 m/s headwind (air moving south): 1000 m at 20 m/s; a crosswind: sqrt(25^2 - 5^2)
    assert predict_energy_wh(track, MODEL, (0.0, -5.0)) == pytest.approx(level_w * 50.0 / 3600.0, rel=1e-9)
    assert predict_energy_wh(track, MODEL, (5.0, 0.0)) == pytest.approx(
        level_w * 1000.0 / math.sqrt(600.0) / 3600.0, rel=1e-6)
    # a climb at 0.1 rad (99 segments, 1000 m horizontally at 25 cos 0.1 m/s): half-way up the table,
    # 400 W more;
    # the height changes the density
    up = straight(1000.0, 0.0, math.degrees(0.1))
    z = 0.5 * (up[1:, 2] + up[:-1, 2])
    rho = isa_density_kgm3(z)
    expect = np.sum((300.0 * rho + 70.0 / rho + 400.0) * (1000.0 / 99 / (25.0 * math.cos(0.1)))) / 3600.0
    assert predict_energy_wh(up, MODEL) == pytest.approx(expect, rel=1e-6)


def test_prediction_of_a_circle_uses_the_bank_it_needs():
    r = 200.0
    th = np.linspace(0.0, 2.0 * math.pi, 2001)
    circle = np.c_[r * np.sin(th), r - r * np.cos(th), np.zeros_like(th)]
    bank = math.atan(25.0 ** 2 / (9.80665 * r))
    turn_w = 50.0 * math.tan(bank) ** 2 / math.tan(0.7) ** 2    # interpolated in tan^2(bank)
    level_w = 300.0 * 1.225 + 70.0 / 1.225
    t = 2.0 * math.pi * r / 25.0
    assert predict_energy_wh(circle, MODEL) == pytest.approx((level_w + turn_w) * t / 3600.0, rel=1e-4)


def test_until_capture_cuts_the_track_at_the_capture_radius():
    cut = until_capture(straight(1000.0, 0.0), 30.0)
    assert cut[-1, 1] == pytest.approx(970.0) and len(cut) <= 100


def test_predicted_energy_matches_the_flights(flights, envelope):
    from flightcheck.power import measure_power_model

    model = measure_power_model(envelope, CONFIG.energy_store())
    for name, climb in (("level", 0.0), ("climb", CLIMB_DEG)):
        track = until_capture(straight(LENGTH_M, Z0_M, climb), 30.0)
        assert predict_energy_wh(track, model) == pytest.approx(flights[name].energy_used_wh, rel=0.02), name
    for name, wind in (("head", (0.0, -5.0)), ("tail", (0.0, 5.0))):
        track = until_capture(straight(LENGTH_M, Z0_M), 30.0)
        assert predict_energy_wh(track, model, wind) == pytest.approx(flights[name].energy_used_wh, rel=0.03), name


def test_the_aircraft_table_takes_the_battery_and_names_bad_fields(tmp_path):
    from pathlib import Path

    from plan_then_fly.pipeline import flight_config
    from planner.scenario.load import ScenarioError, load_scenario

    tiny = (Path(__file__).parent / "scenarios" / "tiny.toml").read_text()
    f = tmp_path / "s.toml"
    f.write_text(tiny.replace('bank_limit_deg = 40.0', 'bank_limit_deg = 40.0\nbattery_wh = 120.0\n'
                              'usable_fraction = 0.8\nreserve_fraction = 0.25\nmotor_efficiency = 0.7'))
    store = flight_config(load_scenario(f)).energy_store()
    assert (store.capacity_wh, store.usable_wh, store.reserve_wh, store.efficiency) == (120.0, 96.0, 30.0, 0.7)
    f.write_text(tiny.replace('bank_limit_deg = 40.0', 'bank_limit_deg = 40.0\nusable_fraction = 0.2\n'
                              'reserve_fraction = 0.3'))
    with pytest.raises(ScenarioError, match=r"s\.toml.*aircraft\.reserve_fraction: must be below usable_fraction"):
        load_scenario(f)


def test_the_decision_line_shows_energy_used_and_the_headroom_to_the_reserve():
    from plan_then_fly.report import decision as dec

    limits = dec.Limits(ceiling_m=500.0, clearance_margin_m=30.0, bank_limit_deg=40.0, cruise_speed_mps=25.0)
    row = {"label": "A", "f1_length_m": 4000.0, "f2_risk": 1.0, "planner_feasible": True, "flown_feasible": False,
           "flown_reasons": "energy_reserve_below_margin", "flight_time_s": 160.0, "energy_used_wh": 90.0,
           "energy_left_wh": 10.0, "energy_reserve_wh": 20.0, "energy_predicted_wh": 88.0, "mc_energy_p95_wh": 97.5}
    r = dec.headroom_row(row, limits)
    assert (r["energy_used_wh"], r["reserve_headroom_wh"], r["energy_wind_p95_wh"]) == (90.0, -10.0, 97.5)
    assert r["verdict"] == "fails: energy_reserve_below_margin"
    planned = dec.headroom_row({**row, "flown_feasible": None, "energy_left_wh": None}, limits)
    assert planned["energy_used_wh"] == 88.0 and math.isnan(planned["reserve_headroom_wh"])


def test_the_robust_verdict_counts_the_runs_short_of_the_reserve(flat, envelope):
    from plan_then_fly.montecarlo import conditions, mc_stage, summary
    from planner.scenario.sky_tables import WindSpec

    path = straight(LENGTH_M, Z0_M)
    # 8 Wh: at most 8 x (0.9 - 0.2) = 5.6 Wh may be drawn; a 3 m/s tailwind still needs ~6 Wh
    config = dataclasses.replace(CONFIG, battery_wh=8.0)
    runs = [mc_stage("A", r, c, path, flat, config, envelope)
            for r, c in enumerate(conditions(WindSpec(speed_mps=3.0, runs=2), 1, 0))]
    assert all("energy_reserve_below_margin" in r.flown_reasons for r in runs)
    s = summary(runs, required_success=0.5)
    assert not s["robust_feasible"] and "energy_reserve_below_margin:2" in s["mc_reasons"]
    assert s["mc_energy_p95_wh"] == pytest.approx(np.percentile([r.metrics["energy_used_wh"] for r in runs], 95))
