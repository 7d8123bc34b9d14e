"""The built-in scenarios' envelope constraints are the ones the aircraft model really has."""

from pathlib import Path

import pytest

from flightcheck import flight_envelope
from planner.scenario import load_scenario

SCENARIOS = sorted((Path(__file__).parent.parent / "scenarios").glob("*.toml"))


def test_builtin_envelope_limits_match_the_trimmed_model():
    envelopes = {}
    for f in SCENARIOS:
        sc = load_scenario(f)
        a = sc.aircraft
        key = (a.name, a.cruise_speed_mps, a.bank_limit_deg)
        if key not in envelopes:
            envelopes[key] = flight_envelope(*key).planner_limits(0.8)
        limits, c = envelopes[key], sc.constraints
        # the files round to 0.1 deg / 1 m; the model must not have drifted further than that
        assert c.min_turn_radius_m == pytest.approx(limits["min_turn_radius_m"], abs=1.0), f.name
        assert c.max_climb_angle_deg == pytest.approx(limits["max_climb_angle_deg"], abs=0.1), f.name
        assert c.max_descent_angle_deg == pytest.approx(limits["max_descent_angle_deg"], abs=0.1), f.name
