"""The energy limit derived from the battery in the declared sky: its value worked by hand, the
worst steady case and its bounds on hand-worked tracks, a route too long for the battery made
infeasible, the file's max_energy_wh taking precedence, the whole mission's parts around the path,
and the track cut where a flight that captures the goal ends.  A hand-made power model: no JSBSim."""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from planner.evaluate.energy import PowerModel, energy_and_time, until_capture, wind_cases
from planner.evaluate.energy_limit import WorstEnergy, mission_extras
from planner.evaluate.objectives import Evaluator
from planner.limit_terms import ENERGY_EXCESS
from planner.limits import BatteryInputs
from planner.plan import plan
from planner.scenario.load import load_scenario

TINY = Path(__file__).parent / "scenarios" / "tiny.toml"
P1 = Path(__file__).parent.parent / "scenarios" / "paper-p1.toml"
MODEL = PowerModel(25.0, (-0.12, 0.0, 0.2), (-400.0, 0.0, 830.0), (0.0, 0.7), (0.0, 44.0), 292.0, 70.8, 1.167)


def level_w(z_m: float) -> float:
    """The model's level power at ``z_m``, from the ISA density written out."""
    rho = 1.225 * (1.0 - 2.25577e-5 * z_m) ** 4.25588
    return 292.0 * rho + 70.8 / rho


def tiny(battery, **constraints):
    s = load_scenario(TINY).with_power_model(MODEL, battery)
    if constraints:
        s = dataclasses.replace(s, constraints=dataclasses.replace(s.constraints, **constraints))
    return s


def test_the_limit_is_usable_less_reserve_less_the_turbulence_excess(tmp_path):
    # tiny declares no turbulence: (10 - 2) Wh / 1.05
    s = tiny(BatteryInputs(10.0, 2.0))
    assert ENERGY_EXCESS["none"] == 0.05
    assert s.limits.planned.max_energy_wh == pytest.approx(8.0 / 1.05)
    text = s.limits.explain("max_energy_wh")
    assert "usable energy" in text and "reserve left at the end" in text and "none turbulence" in text
    # paper-p1 declares 5 m/s and light turbulence: the Aerosonde's 666 Wh, 90 % usable, 20 % reserve
    p1 = load_scenario(P1).with_power_model(MODEL, BatteryInputs(666.0 * 0.9, 666.0 * 0.2))
    assert ENERGY_EXCESS["light"] == 0.17
    assert p1.limits.planned.max_energy_wh == pytest.approx((599.4 - 133.2) / 1.17)
    assert [t.value for t in p1.limits.terms if t.limit == "max_energy_wh"] == pytest.approx([599.4, 133.2, 0.17, 5.0])
    # no power model to predict with, or no battery: no limit
    assert load_scenario(TINY).limits.planned.max_energy_wh == 0.0
    assert dataclasses.replace(s, power_model=None).limits.planned.max_energy_wh == 0.0
    assert "energy" not in Evaluator(tiny(None)).constraint_names


def test_the_workflow_reads_the_battery_of_the_aircraft_file():
    from plan_then_fly.pipeline import battery

    b = battery(load_scenario(P1))           # aircraft/aerosonde: 666 Wh, 90 % usable, 20 % reserve
    assert (b.usable_wh, b.reserve_wh) == pytest.approx((599.4, 133.2))


def test_the_worst_case_is_the_headwind_and_its_bounds_hold():
    # 10 km east, level at sea level, 5 m/s from any direction: the worst is the headwind (from
    # 90 deg, one of the 16 directions), 10,000 m at 20 m/s over the ground
    track = np.c_[np.linspace(0.0, 10000.0, 101), np.zeros(101), np.zeros(101)]
    w = WorstEnergy(MODEL, wind_cases((5.0, 5.0), "any", 1, 16), np.zeros(16))
    exact = level_w(0.0) * 500.0 / 3600.0
    assert w(track[None])[0] == pytest.approx(exact, rel=1e-9)
    # every segment already in its headwind: the segment bound is exact; the quick one adds the
    # model's largest turn power over the time
    assert w.bound_wh(track[None])[0] == pytest.approx(exact, rel=1e-9)
    assert w.quick_bound_wh(track[None])[0] == pytest.approx((level_w(0.0) + 44.0) * 500.0 / 3600.0, rel=1e-9)
    # any track: quick >= segment bound >= exact, and screening gives the exact value above the limit
    rng = np.random.default_rng(3)
    tracks = np.cumsum(rng.normal(0.0, [60.0, 60.0, 6.0], (40, 30, 3)), axis=1) + [0.0, 0.0, 500.0]
    tracks[:, :, 0] += np.linspace(0.0, 3000.0, 30)
    ex, b, q = w(tracks), w.bound_wh(tracks), w.quick_bound_wh(tracks)
    assert np.all(b >= ex * (1 - 1e-12)) and np.all(q >= b * (1 - 1e-12))
    limit = float(np.median(ex))
    screened = w.screened(tracks, limit)
    over = screened > limit
    np.testing.assert_allclose(screened[over], ex[over], rtol=1e-12)
    assert np.all(screened[~over] >= ex[~over]) and np.array_equal(over, ex > limit)


def test_a_route_too_long_for_the_battery_is_infeasible():
    # any path from start to goal is at least the 1,600 m straight line: 64 s at level power, and
    # climbs cost more than the descents give back: half that energy is below every path's
    straight_wh = level_w(300.0) * 1600.0 / 25.0 / 3600.0
    short = tiny(BatteryInputs(0.5 * straight_wh + 1.0, 1.0))
    result = plan(short)
    assert not result.success and "energy" in result.never_satisfied
    assert "max_energy_wh" in result.message and "usable energy" in result.message
    ample = tiny(BatteryInputs(3.0 * straight_wh, 0.0))
    ok = plan(ample)
    assert ok.success
    ev = Evaluator(ample)
    worst, _ = energy_and_time(ok.samples, MODEL)          # calm: one steady case, the worst
    column = ok.G[:, ev.constraint_names.index("energy")]
    assert np.all(column <= 0.0)
    assert np.all((column + 1.0) * ample.limits.planned.max_energy_wh >= worst - 1e-9)   # a bound or exact


def test_a_declared_headwind_faster_than_cruise_leaves_no_path_and_says_so(tmp_path):
    f = tmp_path / "gale.toml"
    f.write_text(TINY.read_text() + '\n[wind]\nspeed_mps = 28.0\nfrom_deg = 90.0\n')
    result = plan(load_scenario(f).with_power_model(MODEL, BatteryInputs(599.4, 133.2)))
    assert not result.success and "energy" in result.never_satisfied
    assert "held against the worst case in the strongest mean wind 28 m/s" in result.message


def test_max_energy_wh_in_the_file_wins_and_holds_the_mean():
    s = tiny(BatteryInputs(100.0, 10.0), max_energy_wh=7.5)
    assert s.limits.planned.max_energy_wh == 7.5
    assert not [t for t in s.limits.terms if t.limit == "max_energy_wh"]
    ev = Evaluator(s)
    X = ev.encoding.straight_line_seed(100.0)[None]
    mean, _ = energy_and_time(ev.encoding.sample(X), MODEL)
    assert ev.evaluate(X).G[0, ev.constraint_names.index("energy")] == pytest.approx((mean[0] - 7.5) / 7.5, rel=1e-12)


def test_the_whole_missions_climb_out_and_end_turn(tmp_path):
    f = tmp_path / "whole.toml"
    text = TINY.read_text().replace("min_segment_angle_deg = 150.0", "min_segment_angle_deg = 150.0\n"
                                    "max_climb_angle_deg = 4.0\nmax_descent_angle_deg = 4.0")
    f.write_text(text + '\n[mission]\nflight = "whole"\n')
    s = load_scenario(f)
    from planner.scenario.mission import mission_settings

    m = mission_settings(s)
    climb, end = mission_extras(s)
    # home under the start: whole turns of a circle through the start, from the launch up to it
    assert climb[0, 2] == pytest.approx(m.home_xyz_m[2] + m.launch_height_agl_m) and climb[-1, 2] == 300.0
    np.testing.assert_allclose(climb[-1, :2], s.path.start_m[:2], atol=1e-6)
    rise = np.diff(climb[:, 2]) / np.hypot(*np.diff(climb[:, :2], axis=0).T)
    assert np.all(rise <= math.tan(math.radians(m.climb_angle_deg)) + 1e-9)
    # one turn of the goal's loiter circle, at its altitude
    length = np.sum(np.hypot(*np.diff(end[:, :2], axis=0).T))
    assert length == pytest.approx(2 * math.pi * m.loiter_radius_m, rel=5e-4) and np.all(end[:, 2] == 300.0)
    assert mission_extras(load_scenario(TINY)) == ()


def test_a_track_is_cut_where_it_enters_the_capture_radius_for_the_last_time():
    # a loiter turn from the goal back to it: the flight captures the goal at the turn's end
    phi = np.linspace(0.0, 2 * math.pi, 361)
    turn = np.c_[100.0 * np.sin(phi), 100.0 - 100.0 * np.cos(phi), np.zeros_like(phi)]
    track = np.vstack([np.c_[np.linspace(-1000.0, 0.0, 11), np.zeros(11), np.zeros(11)], turn[1:]])
    cut = until_capture(track, 30.0)
    np.testing.assert_allclose(np.hypot(*cut[-1, :2]), 30.0, atol=1e-3)   # on the last chord
    length = np.sum(np.hypot(*np.diff(cut[:, :2], axis=0).T))
    # 1,000 m in + the turn less the last 30 m of chord (an arc of 2 asin(0.15) x 100 m)
    assert length == pytest.approx(1000.0 + 100.0 * (2 * math.pi - 2 * math.asin(0.15)), abs=0.1)


def test_the_violations_of_a_path_report_its_exact_energy_and_airspace(tmp_path):
    from plan_then_fly.report.violations import find_violations

    straight_wh = level_w(300.0) * 1600.0 / 25.0 / 3600.0
    f = tmp_path / "zone.toml"
    f.write_text(TINY.read_text() + '\n[[airspace]]\nname = "zone"\nshape = "circle"\n'
                 'centre_m = [1000.0, 1000.0]\nradius_m = 150.0\n')
    s = load_scenario(f).with_power_model(MODEL, BatteryInputs(0.5 * straight_wh + 1.0, 1.0))
    ev = Evaluator(s)
    X = ev.encoding.straight_line_seed(100.0)
    checks = {c.name: c for c in find_violations(s, X).checks}
    exact, _ = energy_and_time(ev.encoding.sample(X[None]), MODEL)      # calm: the worst case is the one
    assert checks["energy"].worst == pytest.approx(exact[0], rel=1e-12)
    assert checks["energy"].limit == pytest.approx(0.5 * straight_wh / 1.05) and checks["energy"].g > 0
    assert checks["airspace"].worst > 0 and checks["airspace"].g > 0      # the straight line crosses the zone
