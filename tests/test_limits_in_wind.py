"""A turn at the derived radius, flown in a steady crosswind: the bank it needs at the worst
ground speed (downwind) is the commanded share of the bank cap, inside the bank limit.  Measured
from what was flown (the recorded positions and roll), not from the radius formula."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from flightcheck.flight import FlightConfig, fly
from flightcheck.wind import WindCondition
from planner.limits import planned_limits
from planner.scenario.sky_tables import AircraftSpec, WindSpec
from planner.scenario.tables import ConstraintSpec


def test_a_crosswind_turn_at_the_derived_radius_stays_inside_the_bank_limit(flat, envelope):
    wind_mps = 10.0
    spec = WindSpec(speed_mps=wind_mps, from_deg="any", turbulence="none")
    p = planned_limits(ConstraintSpec(ceiling_m=2000.0), AircraftSpec(), spec, SimpleNamespace(z_min_m=0.0, z_max_m=0.0),
                       envelope.inputs())
    radius = p.min_turn_radius_m
    # 1.25 turns of a circle, entered heading east with the wind from the north (a crosswind):
    # the aircraft flies every heading, downwind (ground speed 35 m/s) among them
    th = np.linspace(0.0, 2.5 * math.pi, 500)
    path = np.c_[radius * np.sin(th), radius * np.cos(th) - radius, np.full_like(th, 300.0)]
    r = fly(path, flat, FlightConfig(clearance_margin_m=20.0, ceiling_m=2000.0), envelope,
            wind=WindCondition(speed_mps=wind_mps, from_deg=0.0))
    assert r.reached_goal and r.flown_feasible, r.flown_reasons
    t, x, y = r.t_s, r.x_m, r.y_m
    steady = (t > 15.0) & (t < t[-1] - 5.0) & (r.sampled == 1.0)
    gs = np.hypot(np.gradient(x[steady], t[steady]), np.gradient(y[steady], t[steady]))
    bank = np.abs(r.roll_deg[steady])
    assert gs.max() == pytest.approx(25.0 + wind_mps, abs=1.5)          # it flew downwind
    assert gs.min() == pytest.approx(25.0 - wind_mps, abs=1.5)          # and upwind
    # downwind the ground-track circle needs atan(Vg^2 / (g R)): 0.8 tan(34 deg) = 28.4 deg
    downwind = bank[gs > gs.max() - 1.0]
    assert np.median(downwind) == pytest.approx(math.degrees(math.atan(0.8 * math.tan(math.radians(34.0)))), abs=3.0)
    assert r.max_bank_deg < 40.0 - 2.0           # inside the limit, with room to spare


def test_the_calm_radius_cannot_be_flown_downwind(flat, envelope):
    # Without the wind's term the radius is the calm one, 118 m: downwind at 35 m/s its circle
    # needs atan(35^2 / (g 118)) = 46.6 deg, beyond the 34 deg the autopilot commands: it cannot
    # hold the circle and leaves the corridor.
    spec = WindSpec(speed_mps=0.0, turbulence="none")
    radius = planned_limits(ConstraintSpec(ceiling_m=2000.0), AircraftSpec(), spec,
                            SimpleNamespace(z_min_m=0.0, z_max_m=0.0), envelope.inputs()).min_turn_radius_m
    assert math.degrees(math.atan(35.0 ** 2 / (9.80665 * radius))) > 34.0
    th = np.linspace(0.0, 2.5 * math.pi, 500)
    path = np.c_[radius * np.sin(th), radius * np.cos(th) - radius, np.full_like(th, 300.0)]
    r = fly(path, flat, FlightConfig(clearance_margin_m=20.0, ceiling_m=2000.0), envelope,
            wind=WindCondition(speed_mps=10.0, from_deg=0.0))
    assert "corridor_exceeded" in r.flown_reasons
