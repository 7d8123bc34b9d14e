"""Envelope limits a scenario leaves out are derived from the aircraft by the workflow (the
model's trimmed envelope, keeping envelope_keep_fraction; planner.limits); an explicit 0 keeps a
limit off."""

import math
from pathlib import Path

import pytest

from flightcheck import flight_envelope
from flightcheck.turbulence import scales
from plan_then_fly.cli.scenarios import load_all
from plan_then_fly.pipeline import RunOptions
from planner.limit_terms import ground_angle_deg, reserved_angle_deg
from planner.scenario.load import load_scenario

SCENARIOS = sorted((Path(__file__).parent.parent / "scenarios").glob("*.toml"))
LIMITS = ("min_turn_radius_m", "max_climb_angle_deg", "max_descent_angle_deg")


@pytest.fixture(scope="module")
def env():
    return flight_envelope("aerosonde", 25.0, 40.0)


def test_builtins_leave_the_envelope_to_the_aircraft_and_get_it(env):
    scenarios, envelopes = load_all(SCENARIOS, RunOptions(quick=True, plan_only=True))
    assert len(envelopes) == 1                   # one aircraft setting: measured once
    for f, s in zip(SCENARIOS, scenarios):
        assert load_scenario(f).constraints.envelope_derived == LIMITS, f.name
        assert s.envelope == env.inputs()
        p = s.limits.planned
        # The gust reserve is sized at the ceiling's height above the lowest terrain.
        sigma_w = scales(s.wind.turbulence, s.constraints.ceiling_m - float(s.terrain.z_m.min()))[2]
        assert s.sky.gust_sigma_w_mps == sigma_w
        ratio = s.wind.speed_range_mps[1] / 25.0
        climb = reserved_angle_deg(0.8 * env.max_climb_angle_deg, 25.0, env.max_climb_rad, sigma_w)
        descent = reserved_angle_deg(0.8 * abs(env.max_descent_angle_deg), 25.0, abs(env.max_descent_rad),
                                     0.5 * sigma_w)
        assert p.max_climb_angle_deg == pytest.approx(ground_angle_deg(climb, ratio), rel=1e-12), f.name
        assert p.max_descent_angle_deg == pytest.approx(ground_angle_deg(descent, ratio), rel=1e-12), f.name
        if f.stem == "jacksboro":
            # 907 m above its lowest terrain, light sigma_w 2.197 m/s: climb 25 sin 11.66 deg -
            # 2.197 = 2.85 m/s (6.55 deg air, 5.46 over the ground in a 5 m/s tailwind), below
            # the kept 9.3 deg; descent 25 sin 7.05 - 1.10 = 1.97 m/s (4.51 deg air).
            assert climb == pytest.approx(6.55, abs=0.02)
            assert p.max_climb_angle_deg == pytest.approx(5.46, abs=0.02)
            assert descent == pytest.approx(4.51, abs=0.02)
        # The radius is for the bank the autopilot commands, 40 - 6 deg guard, keeping 80 % of
        # its tangent: 25^2 / (9.81 x 0.8 x tan 34) = 118.1 m calm, x ((25 + w + 2 sigma_u) / 25)^2
        # at the worst ground speed: the strongest wind and the along-track gust, whose sigma_u is
        # the spec's at the lowest height a plan flies (margin + allowance above the terrain).
        w = s.wind.speed_range_mps[1]
        sigma_u = scales(s.wind.turbulence, s.constraints.clearance_margin_m + p.clearance_allowance_m)[0]
        assert s.sky.gust_sigma_u_mps == sigma_u
        vg = 25.0 + w + 2.0 * sigma_u
        assert p.min_turn_radius_m == pytest.approx(118.11 * (vg / 25.0) ** 2, abs=0.01), f.name
        if f.stem == "paper-p1":
            # light: sigma_w = 0.1 x 15 kt = 0.772 m/s; the clearance allowance 5.0 + the "gnss"
            # navigation's over a 2 x 3500 / 20 = 350 s flight, 3.89 vertical + 0.237 (steepest
            # slope) x 5.77 horizontal = 10.26 m, so 40.26 m = 132.1 ft: sigma_u = sigma_w /
            # (0.177 + 0.000823 x 132.1)^0.4 = 1.274 m/s; (32.55 / 25)^2 x 118.1 = 200.2 m
            assert p.clearance_allowance_m == pytest.approx(5.0 + 3.89 + 0.237 * 5.77, abs=0.01)
            assert sigma_u == pytest.approx(1.274, abs=1e-3)
            assert p.min_turn_radius_m == pytest.approx(200.2, abs=0.1)
        assert s.limits.flight.waypoint_turn_radius_m == p.min_turn_radius_m
        assert s.limits.waypoint.min_turn_radius_m == p.min_turn_radius_m
    # The measured Aerosonde at 25 m/s and 40 deg: 76 m, 11.7 deg, 7.0 deg.
    assert env.min_turn_radius_m == pytest.approx(75.95, abs=0.4)
    assert env.max_climb_angle_deg == pytest.approx(11.66, abs=0.1)
    assert env.max_descent_angle_deg == pytest.approx(-7.05, abs=0.1)


def test_explicit_limits_and_zero_stay(tmp_path, env):
    text = SCENARIOS[0].read_text().replace(
        "[constraints]", "[constraints]\nmin_turn_radius_m = 0.0\nmax_climb_angle_deg = 5.0\nenvelope_keep_fraction = 0.5", 1)
    f = tmp_path / "own.toml"
    f.write_text(text)
    (s,), _ = load_all([f], RunOptions(quick=True, plan_only=True))
    p = s.limits.planned
    assert p.min_turn_radius_m == 0.0 and p.max_climb_angle_deg == 5.0
    assert s.limits.flight.waypoint_turn_radius_m == 0.0         # off: the legs are flown without turns
    # the descent keeps half the idle descent, less its gust reserve, over the ground in the wind
    ratio = s.wind.speed_range_mps[1] / 25.0
    descent = reserved_angle_deg(0.5 * abs(env.max_descent_angle_deg), 25.0, abs(env.max_descent_rad),
                                 0.5 * s.sky.gust_sigma_w_mps)
    assert p.max_descent_angle_deg == pytest.approx(ground_angle_deg(descent, ratio))


def test_not_measured_the_envelope_limits_are_off(tmp_path):
    s = load_scenario(SCENARIOS[0])
    assert s.envelope is None
    p = s.limits.planned
    assert (p.min_turn_radius_m, p.max_climb_angle_deg, p.max_descent_angle_deg) == (0.0, 0.0, 0.0)


def test_ground_angle_and_reserve_by_hand():
    # 10 deg in a tailwind of 0.2 x V: atan(sin 10 / (cos 10 + 0.2)) = 8.39 deg; no wind: itself.
    assert ground_angle_deg(10.0, 0.2) == pytest.approx(math.degrees(math.atan2(math.sin(math.radians(10.0)),
                                                                                 math.cos(math.radians(10.0)) + 0.2)))
    assert ground_angle_deg(10.0, 0.0) == pytest.approx(10.0)
    # full-throttle climb 12 deg at 20 m/s = 4.158 m/s; 2 m/s reserved: asin(2.158 / 20) = 6.19 deg
    assert reserved_angle_deg(9.6, 20.0, math.radians(12.0), 2.0) == pytest.approx(6.194, abs=1e-3)
    assert reserved_angle_deg(5.0, 20.0, math.radians(12.0), 2.0) == 5.0          # already leaves it
    assert reserved_angle_deg(9.6, 20.0, math.radians(12.0), 20.0) == pytest.approx(1.0)   # never below 1 deg
