"""Flights on estimated navigation and through a real loop's servos: "ideal" is today's flight
bit for bit, sensor errors are reproducible by seed, and the verdict judges the true state (a
navigation error that puts the aircraft below the margin over a ridge fails)."""
import dataclasses
import math

import numpy as np
import pytest

from flightcheck.flight import SERIES, FlightConfig, fly
from flightcheck.sensors import NavigationModel, SensorErrors, navigation_model, with_errors
from flightcheck.servo import ServoModel
from flightcheck.wind import WindCondition
from planner.terrain.grid import terrain_from_grid

CONFIG = FlightConfig(clearance_margin_m=20.0, ceiling_m=2000.0)
NUMERIC = [c for c in SERIES if c != "event"]


def arc(radius=250.0, turn=0.6 * math.pi, z=300.0):
    """A right turn from heading north, ~470 m: 19 s of flight."""
    th = np.linspace(0.0, turn, 120)
    return np.c_[radius * (1.0 - np.cos(th)), radius * np.sin(th), np.full_like(th, z)]


def same_flight(a, b) -> bool:
    return all(np.array_equal(getattr(a, c), getattr(b, c)) for c in NUMERIC) and list(a.event) == list(b.event)


def test_ideal_and_a_zero_error_loop_reproduce_the_flight_bit_for_bit(flat, envelope):
    plain = fly(arc(), flat, CONFIG, envelope)
    ideal = fly(arc(), flat, dataclasses.replace(CONFIG, navigation=navigation_model("ideal")), envelope,
                start=plain.start)
    # the estimator run with every error zero, and servos with no delay and no rate limit: the
    # same arithmetic path as the true state (x + 0.0 == x), so the same flight to the bit
    zero = dataclasses.replace(CONFIG, navigation=NavigationModel("gnss", errors=SensorErrors()),
                               servo=ServoModel(rate_deg_s=1e12, delay_s=0.0))
    through = fly(arc(), flat, zero, envelope, start=plain.start)
    assert same_flight(plain, ideal) and same_flight(plain, through)
    assert plain.reached_goal and plain.flown_feasible


def test_the_same_seed_reproduces_sensor_errors_another_does_not(flat, envelope):
    config = dataclasses.replace(CONFIG, navigation=navigation_model("gnss"))
    a = fly(arc(), flat, config, envelope, wind=WindCondition(seed=5))
    b = fly(arc(), flat, config, envelope, wind=WindCondition(seed=5), start=a.start)
    c = fly(arc(), flat, config, envelope, wind=WindCondition(seed=6), start=a.start)
    plain = fly(arc(), flat, CONFIG, envelope, start=a.start)
    assert same_flight(a, b)
    assert not np.array_equal(a.x_m, c.x_m) and not np.array_equal(a.x_m, plain.x_m)
    # metre-level errors: the flown track is off the plan by about the GNSS error, not by tens of m
    assert 0.3 < a.xtrack_max_m < 15.0 and a.flown_feasible, a.flown_reasons


def test_a_navigation_error_below_the_margin_over_a_ridge_fails_honestly(envelope):
    # a ridge 120 m high across the path; the path 32 m above its crest (margin 20 m)
    axis = np.linspace(-3000.0, 3000.0, 121)
    xx, yy = np.meshgrid(axis, axis)
    terrain = terrain_from_grid(axis, axis, 120.0 * np.exp(-((yy - 500.0) / 200.0) ** 2) + 0.0 * xx)
    s = np.linspace(0.0, 1000.0, 60)
    path = np.c_[np.zeros_like(s), s, np.full_like(s, 152.0)]
    honest = fly(path, terrain, CONFIG, envelope)
    assert honest.flown_feasible, honest.flown_reasons
    # the estimate reads 15 m high (a wrong altimeter setting): the autopilot holds the planned
    # height on its estimate, so the aircraft flies 15 m lower, 17 m above the crest
    low = with_errors(navigation_model("gnss"), offset_m=(0.0, 0.0, 15.0))
    r = fly(path, terrain, dataclasses.replace(CONFIG, navigation=low), envelope, start=honest.start)
    assert "clearance_below_margin" in r.flown_reasons
    assert r.flown_min_clearance_m < 20.0 < honest.flown_min_clearance_m
    assert abs(r.flown_min_clearance_m - (honest.flown_min_clearance_m - 15.0)) < 4.0   # baro errors ~1-2 m


def test_a_start_moved_by_the_navigation_error_has_the_terrain_under_it(envelope):
    # the estimate 20 m north of the truth: the aircraft starts 20 m south of the path's start,
    # over ground 6 m lower on a 0.3 slope; JSBSim's AGL there is the height above that ground
    axis = np.linspace(-3000.0, 3000.0, 61)
    xx, yy = np.meshgrid(axis, axis)
    terrain = terrain_from_grid(axis, axis, 1000.0 + 0.3 * yy + 0.0 * xx)
    s = np.linspace(0.0, 400.0, 30)
    path = np.c_[np.zeros_like(s), s, 1100.0 + 0.3 * s]
    north = with_errors(NavigationModel("gnss", errors=SensorErrors()), offset_m=(0.0, 20.0, 0.0))
    r = fly(path, terrain, dataclasses.replace(CONFIG, navigation=north), envelope)
    assert r.y_m[0] == pytest.approx(-20.0, abs=0.01) and r.z_m[0] == pytest.approx(1100.0, abs=0.01)
    agl = r.z_m - terrain.height_m(r.x_m, r.y_m)
    np.testing.assert_allclose(r.agl_m, agl, atol=0.25)
    assert r.agl_m[0] == pytest.approx(1100.0 - (1000.0 - 0.3 * 20.0), abs=0.05)


def test_a_slower_later_loop_overshoots_the_roll_in_more(flat, envelope):
    # rolling into the arc: a delayed, rate-limited aileron lets the bank run past its command
    # further, the more so the slower the loop (the hobby servo of the default vs 100 deg/s, 50 ms)
    plain = fly(arc(), flat, CONFIG, envelope)
    real = fly(arc(), flat, dataclasses.replace(CONFIG, servo=ServoModel()), envelope, start=plain.start)
    slow = fly(arc(), flat, dataclasses.replace(CONFIG, servo=ServoModel(rate_deg_s=100.0, delay_s=0.05)),
               envelope, start=plain.start)
    assert plain.max_bank_deg < real.max_bank_deg < slow.max_bank_deg
    assert slow.reached_goal and slow.flown_feasible, slow.flown_reasons


def test_a_servo_deflection_limit_slows_the_roll_into_a_turn(flat, envelope):
    # the arc's roll-in asks for more aileron than 10 % of the Aerosonde's +-25 deg: clipped there,
    # the aircraft rolls slower (measured from the flown bank) and lags the turn further
    full = fly(arc(), flat, dataclasses.replace(CONFIG, servo=ServoModel()), envelope)
    short = fly(arc(), flat, dataclasses.replace(CONFIG, servo=ServoModel(deflection_limit=0.1)), envelope,
                start=full.start)

    def roll_rate(r):
        return np.max(np.abs(np.diff(r.roll_deg) / np.diff(r.t_s)))

    assert roll_rate(short) < 0.6 * roll_rate(full)
    assert short.xtrack_max_m > full.xtrack_max_m
