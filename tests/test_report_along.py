"""A whole mission's flight drawn along the planned path: the projection of a point onto a
polyline and the shift of the flight's along-track (hand-worked geometry)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from plan_then_fly.report.figures import along_projected_m
from plan_then_fly.report.phases import along_offset_m
from planner.path.mission import Mission, Phase


def test_a_point_projects_onto_its_nearest_segment():
    # an L: 0 -> (1000, 0) -> (1000, 500)
    xyz = np.array([[0.0, 0.0, 0.0], [1000.0, 0.0, 0.0], [1000.0, 500.0, 0.0]])
    assert along_projected_m(xyz, (400.0, 30.0)) == pytest.approx(400.0)
    assert along_projected_m(xyz, (1040.0, 200.0)) == pytest.approx(1200.0)
    assert along_projected_m(xyz, (-50.0, 10.0)) == pytest.approx(0.0)      # before the start
    assert along_projected_m(xyz, (1000.0, 900.0)) == pytest.approx(1500.0)  # beyond the end


def test_the_offset_is_the_climb_out_less_the_path_before_the_join():
    # Planned: straight east 0..5000 m.  The climb-out: a 200 m circle (1256.6 m) then a leg to
    # the join at x = 800 m; en route from there.  The offset = climb-out length - 800.
    planned = np.c_[np.linspace(0.0, 5000.0, 51), np.zeros(51), np.full(51, 500.0)]
    t = np.linspace(0.0, 2.0 * math.pi, 361)
    circle = np.c_[200.0 * np.sin(t), 200.0 - 200.0 * np.cos(t), np.linspace(100.0, 500.0, 361)]
    climb = np.vstack([circle, [[800.0, 0.0, 500.0]]])
    climb_m = float(np.sum(np.hypot(*np.diff(climb[:, :2], axis=0).T)))
    enroute = planned[8:]
    mission = Mission("A", planned[0], (Phase("climb_out", climb[[0, -1]], climb), Phase("enroute", enroute, enroute)))
    assert climb_m == pytest.approx(2.0 * math.pi * 200.0 + 800.0, rel=1e-4)
    offset = along_offset_m(mission, planned)
    assert offset == pytest.approx(climb_m - 800.0)
    # a point flown en route 1 km past the join reads 1.8 km along the planned path
    assert mission.phase_start_along_m[1] + 1000.0 - offset == pytest.approx(1800.0)


def test_a_mission_that_starts_en_route_is_not_shifted():
    planned = np.c_[np.linspace(0.0, 5000.0, 51), np.zeros(51), np.full(51, 500.0)]
    assert along_offset_m(Mission.enroute_only("A", planned, planned), planned) == 0.0


def test_the_profile_reads_a_whole_missions_rows_along_the_planned_path():
    import pandas as pd

    from plan_then_fly.report.scene import flown_data

    n = 50
    table = pd.DataFrame({"t_s": np.arange(n) * 0.1, "x_m": np.arange(n) * 2.5, "y_m": 0.0, "z_m": 500.0,
                          "along_track_m": 1000.0 + np.arange(n) * 2.5, "agl_m": 80.0, "roll_deg": 0.0})
    plain, shifted = flown_data(table), flown_data(table, offset_m=1500.0)
    assert "p_km" not in plain and shifted["s_km"] == plain["s_km"]      # the hover keeps the CSV's
    np.testing.assert_allclose(shifted["p_km"], np.asarray(plain["s_km"]) - 1.5, atol=1e-9)
