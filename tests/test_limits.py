"""planner.limits: one typed set of limits derived once from the scenario, the aircraft's
measured envelope and the declared sky.  Hand-worked values of each derivation step; the three
tiers consistent with each other; a copy with other tables re-derives."""
import dataclasses
import math
from pathlib import Path
from types import SimpleNamespace

import pytest

from planner import allowance
from planner.limit_terms import (BANK_GUARD_DEG, G0_MPS2, GUST_CLIMB_RESERVE_SIGMA, GUST_DESCENT_RESERVE_SIGMA,
                                 bank_guard_deg, commanded_turn_radius_m, ground_angle_deg, reserved_angle_deg)
from planner.limits import EnvelopeInputs, PlannedLimits, SkyInputs, planned_limits, waypoint_limits
from planner.scenario.load import load_scenario
from planner.scenario.run_tables import ExportSpec
from planner.scenario.sky_tables import AircraftSpec, WindSpec
from planner.scenario.tables import ConstraintSpec

P1 = Path(__file__).parent.parent / "scenarios" / "paper-p1.toml"
#: the Aerosonde's measured envelope at 25 m/s and 40 deg, rounded (flightcheck.envelope)
AEROSONDE = EnvelopeInputs(max_bank_trimmed_deg=40.0, max_climb_angle_deg=11.66, max_descent_angle_deg=-7.05)
FLAT = SimpleNamespace(z_min_m=0.0, z_max_m=100.0)


def test_a_mean_wind_scales_the_radius_and_flattens_climbs_and_descents():
    # Hand-worked: a 9.3 deg air path with a 5 m/s tailwind at 25 m/s climbs 25 sin 9.3 = 4.04 m/s
    # over 25 cos 9.3 + 5 = 29.67 m/s of ground: 7.75 deg; 5.6 deg -> 4.667 deg.
    assert ground_angle_deg(9.3, 5.0 / 25.0) == pytest.approx(7.754, abs=1e-3)
    assert ground_angle_deg(5.6, 5.0 / 25.0) == pytest.approx(4.667, abs=1e-3)
    assert ground_angle_deg(9.3, 0.0) == pytest.approx(9.3)


def test_climb_and_descent_leave_the_vertical_gusts_a_reserve():
    assert (GUST_CLIMB_RESERVE_SIGMA, GUST_DESCENT_RESERVE_SIGMA) == (1.0, 0.5)
    # At 20 m/s a full-throttle climb of asin(0.25) climbs 5 m/s, an idle descent of asin(0.2)
    # sinks 4 m/s.  sigma_w 2 m/s: climb 5 - 2 = 3 m/s, descent 4 - 0.5 x 2 = 3 m/s, both
    # asin(3 / 20) = 8.627 deg, below the kept 12 and 9 deg.
    climb, descent = math.asin(0.25), math.asin(0.2)
    assert reserved_angle_deg(12.0, 20.0, climb, 1.0 * 2.0) == pytest.approx(8.627, abs=1e-3)
    assert reserved_angle_deg(9.0, 20.0, descent, 0.5 * 2.0) == pytest.approx(8.627, abs=1e-3)
    assert reserved_angle_deg(12.0, 20.0, climb, 0.0) == 12.0           # calm air: the kept angle
    assert reserved_angle_deg(5.0, 20.0, climb, 2.0) == 5.0             # leaves the reserve already
    assert reserved_angle_deg(12.0, 20.0, climb, 20.0) == pytest.approx(1.0)   # it must still climb


def test_turn_radius_is_for_the_commanded_bank_and_the_guard_follows_the_turbulence():
    # Hand-worked: 25^2 / (9.80665 x 0.8 x tan 34 deg) = 625 / 5.2918 = 118.11 m.
    assert commanded_turn_radius_m(25.0, 34.0, 0.8) == pytest.approx(118.11, abs=0.01)
    # A 118 m turn flown at 30 m/s of ground speed (5 m/s tailwind) after scaling by (30/25)^2
    # needs atan(30^2 / (9.81 x 170.0)) = 28.4 deg: 80 % of tan 34 deg, inside the command.
    r = commanded_turn_radius_m(25.0, 34.0, 0.8) * (30.0 / 25.0) ** 2
    assert math.degrees(math.atan(30.0 ** 2 / (G0_MPS2 * r))) == pytest.approx(28.35, abs=0.02)
    assert bank_guard_deg("light", 40.0) == BANK_GUARD_DEG["light"]
    assert BANK_GUARD_DEG["none"] <= BANK_GUARD_DEG["light"] <= BANK_GUARD_DEG["moderate"] <= BANK_GUARD_DEG["severe"]
    assert bank_guard_deg("severe", 10.0) == 5.0    # at most half the limit: it must still turn
    assert bank_guard_deg("none", 8.0) == 4.0


def test_the_planned_tier_from_tables_envelope_and_sky():
    c = ConstraintSpec(ceiling_m=500.0, clearance_margin_m=30.0)
    wind = WindSpec(speed_mps=5.0, turbulence="light")
    p = planned_limits(c, AircraftSpec(), wind, FLAT, AEROSONDE, SkyInputs(gust_sigma_w_mps=1.0))
    # radius: the bank commanded at most, 40 - 6 deg, keeping 80 %, at 30 m/s over the ground
    assert p.min_turn_radius_m == pytest.approx(commanded_turn_radius_m(25.0, 34.0, 0.8) * 1.2 ** 2)
    climb = reserved_angle_deg(0.8 * 11.66, 25.0, math.radians(11.66), 1.0)
    assert p.max_climb_angle_deg == pytest.approx(ground_angle_deg(climb, 0.2))
    # allowances: light turbulence, keyed to 500 m above the lowest terrain and 30 + a above it
    assert p.tracking_allowance_m == allowance.ceiling_allowance_m("light", 500.0, 0.0)
    assert p.clearance_allowance_m == allowance.clearance_allowance_m("light", 500.0, 30.0, 0.0, 100.0)
    assert p.planned_clearance_m == 30.0 + p.clearance_allowance_m
    assert p.planned_ceiling_m == 500.0 - p.tracking_allowance_m
    assert p.corridor_half_width_m == 5.0 * max(allowance.CALM_ALLOWANCE_M, allowance.CROSS_TRACK_DISPERSION_M["light"])
    # not measured: the envelope limits are off; given in the file: kept as given
    off = planned_limits(c, AircraftSpec(), wind, FLAT)
    assert (off.min_turn_radius_m, off.max_climb_angle_deg, off.max_descent_angle_deg) == (0.0, 0.0, 0.0)
    given = planned_limits(dataclasses.replace(c, min_turn_radius_m=0.0, max_climb_angle_deg=5.0), AircraftSpec(),
                           wind, FLAT, AEROSONDE)
    assert (given.min_turn_radius_m, given.max_climb_angle_deg) == (0.0, 5.0)


def test_waypoint_legs_keep_the_autopilots_share_of_each_allowance():
    # The legs keep half of the allowance, and all of it beyond the legs' share of 2.5 m (the
    # curve kept all of it): 5 m -> 2.5 m, 17.9 m -> 15.4 m; the tolerance at most 1 m.
    for a, kept in ((5.0, 2.5), (17.9, 15.4), (2.0, 1.0)):
        p = PlannedLimits(30.0, 500.0, a, a, 25.0, 150.0)
        w = waypoint_limits(p, ExportSpec())
        assert (w.clearance_margin_m, w.ceiling_m) == pytest.approx((30.0 + kept, 500.0 - kept))
        assert w.tolerance_m == min(0.5 * a, 1.0)
    w = waypoint_limits(PlannedLimits(30.0, 600.0, 17.9, 11.4, 25.0, 150.0, 120.0, 6.0, 4.0), ExportSpec())
    assert (w.clearance_margin_m, w.ceiling_m) == pytest.approx((30.0 + 8.9, 600.0 - 15.4))
    assert (w.min_turn_radius_m, w.max_climb_angle_deg, w.max_descent_angle_deg) == (120.0, 6.0, 4.0)


def test_a_scenario_derives_its_limits_once_and_a_copy_re_derives():
    s = load_scenario(P1)
    assert s.limits.planned.ceiling_m == s.constraints.ceiling_m
    assert s.limits.flight.corridor_half_width_m == s.limits.planned.corridor_half_width_m
    assert s.limits.flight.bank_guard_deg == bank_guard_deg(s.wind.turbulence, s.aircraft.bank_limit_deg)
    assert s.limits.flight.flyable_extent_m == s.flyable_extent_m
    measured = s.with_measured(AEROSONDE, SkyInputs(gust_sigma_w_mps=0.5))
    assert measured.limits.planned.min_turn_radius_m > 0 and s.limits.planned.min_turn_radius_m == 0.0
    # a copy with another ceiling re-derives every tier (the planned ceiling, the legs', the flight's)
    low = dataclasses.replace(measured, constraints=dataclasses.replace(s.constraints, ceiling_m=450.0))
    assert low.limits.planned.ceiling_m == low.limits.flight.ceiling_m == 450.0
    assert low.limits.waypoint.ceiling_m < 450.0 and low.envelope == AEROSONDE


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError, match="gust_sigma_w_mps"):
        SkyInputs(gust_sigma_w_mps=-1.0)
    with pytest.raises(ValueError, match="nav_vertical_p95_m"):
        SkyInputs(nav_vertical_p95_m=math.nan)
    with pytest.raises(ValueError, match="corridor_half_width_m"):
        PlannedLimits(30.0, 500.0, 5.0, 5.0, 0.0, 150.0)


def test_planned_turns_need_no_more_than_the_commanded_bank():
    # The built-ins' derived radius, flown at the worst ground speed (cruise + wind + 2 sigma_u of
    # along-track gust), needs envelope_keep_fraction of tan(bank limit - the autopilot's guard).
    from plan_then_fly.pipeline import envelope, flight_config, with_derived_limits

    s = load_scenario(P1)
    d = with_derived_limits(s, envelope(s))
    cfg = flight_config(d)
    vg = s.aircraft.cruise_speed_mps + s.wind.speed_range_mps[1] + 2.0 * d.sky.gust_sigma_u_mps
    needed = vg ** 2 / (G0_MPS2 * d.limits.planned.min_turn_radius_m)
    commanded = math.tan(math.radians(cfg.bank_limit_deg - cfg.bank_guard_deg))
    assert cfg.bank_guard_deg == 6.0 and needed == pytest.approx(0.8 * commanded, rel=1e-9)
    assert cfg.waypoint_turn_radius_m == d.limits.planned.min_turn_radius_m
    assert (cfg.corridor_half_width_m, cfg.ceiling_m) == (d.limits.flight.corridor_half_width_m, s.constraints.ceiling_m)


def test_the_worst_ground_speed_adds_the_along_track_gust():
    # 10 m/s wind, sigma_u 2.5 m/s: 25 + 10 + 2 x 2.5 = 40 m/s over the ground, (40 / 25)^2 x 118.1 m
    c = ConstraintSpec(ceiling_m=500.0)
    wind = WindSpec(speed_mps=10.0, turbulence="moderate")
    p = planned_limits(c, AircraftSpec(), wind, FLAT, AEROSONDE, SkyInputs(gust_sigma_u_mps=2.5))
    assert p.min_turn_radius_m == pytest.approx(commanded_turn_radius_m(25.0, 34.0, 0.8) * (40.0 / 25.0) ** 2)
    # the path angles follow the mean wind only (a gust does not last a climb)
    calm_gust = planned_limits(c, AircraftSpec(), wind, FLAT, AEROSONDE)
    assert p.max_climb_angle_deg == calm_gust.max_climb_angle_deg


def test_the_navigation_error_widens_the_allowances_and_the_corridor():
    from planner.terrain.grid import terrain_from_grid
    import numpy as np

    # a plane rising 0.5 m per m eastwards: the steepest slope 0.5
    x = np.linspace(0.0, 1000.0, 11)
    ramp = terrain_from_grid(x, x, np.tile(0.5 * x, (11, 1)))
    c = ConstraintSpec(ceiling_m=900.0, clearance_margin_m=30.0)
    wind = WindSpec(turbulence="none")
    ideal = planned_limits(c, AircraftSpec(), wind, ramp)
    gnss = planned_limits(c, AircraftSpec(), wind, ramp, sky=SkyInputs(nav_horizontal_p95_m=5.6, nav_vertical_p95_m=2.6))
    assert (ideal.tracking_allowance_m, ideal.clearance_allowance_m, ideal.corridor_half_width_m) == (5.0, 5.0, 25.0)
    assert gnss.tracking_allowance_m == pytest.approx(5.0 + 2.6)                 # vertical p95 below the ceiling
    assert gnss.clearance_allowance_m == pytest.approx(5.0 + 2.6 + 0.5 * 5.6)    # + the ground under the true position
    assert gnss.corridor_half_width_m == pytest.approx(25.0 + 5.6)               # horizontal p95 on the corridor
    # given in the file, an allowance is the whole allowance
    own = planned_limits(dataclasses.replace(c, tracking_allowance_m=3.0), AircraftSpec(), wind, ramp,
                         sky=SkyInputs(nav_vertical_p95_m=2.6))
    assert own.tracking_allowance_m == 3.0


def test_terms_say_what_each_derived_limit_is_made_of():
    s = load_scenario(P1).with_measured(AEROSONDE, SkyInputs(gust_sigma_u_mps=1.3, nav_vertical_p95_m=2.6))
    lim = s.limits
    text = lim.explain("min_turn_radius_m")
    assert text.startswith(f"min_turn_radius_m {lim.planned.min_turn_radius_m:.4g}: ")
    assert "strongest mean wind 5 m/s" in text and "2 sigma_u horizontal gust 2.6 m/s" in text
    ceiling = [t for t in lim.terms if t.limit == "tracking_allowance_m"]
    assert sum(t.value for t in ceiling) == pytest.approx(lim.planned.tracking_allowance_m)
    # a diagnosis names the terms behind the constraints a plan could not meet
    d = lim.diagnosis(["ceiling", "turn_radius", "self_crossing"])
    assert d.startswith("; derived limits: tracking_allowance_m") and "navigation error, vertical p95 2.6 m" in d
    assert "min_turn_radius_m" in d and lim.diagnosis(["self_crossing"]) == ""
    # limits the file gives have no terms
    given = dataclasses.replace(s, constraints=dataclasses.replace(s.constraints, min_turn_radius_m=150.0))
    assert given.limits.explain("min_turn_radius_m") == ""


def test_the_navigation_preset_reaches_the_limits_through_the_workflow(tmp_path):
    from flightcheck.sensors import nav_horizontal_p95_m, nav_vertical_p95_m
    from plan_then_fly.pipeline import envelope, flight_config, with_derived_limits

    def with_preset(preset):
        f = tmp_path / f"{preset}.toml"
        f.write_text(P1.read_text() + f'\n[navigation]\npreset = "{preset}"\n')
        s = load_scenario(f)
        return with_derived_limits(s, envelope(s))

    d, ideal = with_preset("gnss"), with_preset("ideal")
    # paper-p1: 3,500 m start to goal, 25 m/s in at most 5 m/s: 2 x 3500 / 20 = 350 s
    assert d.sky.nav_duration_s == pytest.approx(350.0)
    h, v = nav_horizontal_p95_m("gnss", 350.0), nav_vertical_p95_m("gnss", 350.0)
    assert (d.sky.nav_horizontal_p95_m, d.sky.nav_vertical_p95_m) == (h, v) and v > nav_vertical_p95_m("gnss")
    assert (ideal.sky.nav_horizontal_p95_m, ideal.sky.nav_vertical_p95_m) == (0.0, 0.0)
    p, q = d.limits.planned, ideal.limits.planned
    assert p.tracking_allowance_m == pytest.approx(q.tracking_allowance_m + v)
    assert p.corridor_half_width_m == pytest.approx(q.corridor_half_width_m + h)
    assert p.clearance_allowance_m > q.clearance_allowance_m + v   # + the slope term
    assert d.limits.flight.corridor_half_width_m == p.corridor_half_width_m
    # the goal is captured on the estimate: the cylinder judged on the true state grows by the error
    assert (d.limits.flight.capture_radius_m, d.limits.flight.capture_height_m) == (30.0 + h, 15.0 + v)
    assert (ideal.limits.flight.capture_radius_m, ideal.limits.flight.capture_height_m) == (30.0, 15.0)
    assert "vertical p95 over a 350 s flight" in d.limits.explain("capture_height_m")
    config = flight_config(d)
    assert (config.capture_radius_m, config.capture_height_m) == (30.0 + h, 15.0 + v)


def test_navigation_duration_and_capture_cylinder_hand_worked():
    from flightcheck.flight import FlightConfig
    from planner.limit_terms import CAPTURE_HEIGHT_M, CAPTURE_RADIUS_M, capture_limits, navigation_duration_s

    # Jacksboro: 31,241 m start to goal at 25 - 5 m/s; a wind faster than cruise: 0.25 x cruise
    assert navigation_duration_s(31241.0, 25.0, 5.0) == pytest.approx(3124.1)
    assert navigation_duration_s(1000.0, 25.0, 30.0) == pytest.approx(2 * 1000.0 / 6.25)
    assert (CAPTURE_RADIUS_M, CAPTURE_HEIGHT_M) == (FlightConfig.capture_radius_m, FlightConfig.capture_height_m)
    terms = []
    assert capture_limits(SkyInputs(nav_horizontal_p95_m=7.0, nav_vertical_p95_m=8.5, nav_duration_s=3000.0),
                          terms) == (37.0, 23.5)
    assert [t.value for t in terms] == [30.0, 7.0, 15.0, 8.5] and "over a 3000 s flight" in terms[-1].name
    assert capture_limits(SkyInputs(), []) == (30.0, 15.0)
