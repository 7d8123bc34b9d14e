"""Monte Carlo flights: per-run weather from SeedSequence (deterministic, distinct per candidate and
run), the Wilson bound, and mc_* columns recomputable from montecarlo.csv of real flights."""
import math

import numpy as np
import pandas as pd
import pytest

from plan_then_fly.montecarlo import MC_COLUMNS, RUN_COLUMNS, conditions, mc_stage, runs_table, summary, \
    wilson_lower95
from planner.scenario.sky_tables import WindSpec


def test_conditions_are_seeded_per_scenario_candidate_and_run():
    wind = WindSpec(speed_mps=(2.0, 8.0), from_deg="any", turbulence="light", runs=50)
    a, again = conditions(wind, 7, 3), conditions(wind, 7, 3)
    assert a == again and len(a) == 50
    assert conditions(wind, 7, 4) != a and conditions(wind, 8, 3) != a
    assert len({c.seed for c in a}) == 50                      # every run its own turbulence
    speeds, dirs = np.array([c.speed_mps for c in a]), np.array([c.from_deg for c in a])
    assert np.all((speeds >= 2.0) & (speeds <= 8.0)) and np.ptp(speeds) > 3.0
    assert np.all((dirs >= 0.0) & (dirs < 360.0)) and np.ptp(dirs) > 180.0
    fixed = conditions(WindSpec(speed_mps=5.0, from_deg=90.0, runs=3), 7, 0)
    assert [(c.speed_mps, c.from_deg, c.turbulence) for c in fixed] == [(5.0, 90.0, "none")] * 3
    # The turbulence model goes with every run; the weather drawn does not depend on it.
    assert {c.model for c in a} == {"agl"}
    jsb = conditions(WindSpec(speed_mps=(2.0, 8.0), turbulence="light", runs=50, turbulence_model="jsbsim"), 7, 3)
    assert {c.model for c in jsb} == {"jsbsim"}
    assert [(c.speed_mps, c.from_deg, c.seed) for c in jsb] == [(c.speed_mps, c.from_deg, c.seed) for c in a]


def test_wilson_lower_bound_known_values():
    # Hand-worked: 10/10 -> 1 / (1 + z^2/10) = 0.7225; 5/10 -> 0.2366; 0/n -> 0.
    assert wilson_lower95(10, 10) == pytest.approx(0.72246, abs=1e-4)
    assert wilson_lower95(5, 10) == pytest.approx(0.23659, abs=1e-4)
    assert wilson_lower95(0, 20) == 0.0
    assert math.isnan(wilson_lower95(0, 0))


@pytest.fixture(scope="module")
def runs():
    from flightcheck import FlightConfig, flight_envelope
    from planner.terrain.grid import flat_terrain

    s = np.linspace(0.0, 800.0, 60)
    path = np.c_[s, 0.3 * s, 300.0 + 0.02 * s]
    env = flight_envelope("aerosonde", 25.0, 40.0)
    # The ceiling sits 2 m above the path's end: some gusty runs exceed it, some do not.
    config = FlightConfig(clearance_margin_m=20.0, ceiling_m=318.0)
    terrain = flat_terrain(0.0, 5_000.0, 11)
    conds = conditions(WindSpec(speed_mps=5.0, turbulence="moderate", runs=4), 1, 0)
    out = [mc_stage("B", i, c, path, terrain, config, env) for i, c in enumerate(conds)]
    return out + [mc_stage("A", 0, conds[0], path, terrain, config, env)]


def test_mc_columns_are_recomputable_from_montecarlo_csv(runs, tmp_path):
    from plan_then_fly.report.write import write_csv

    write_csv(runs_table(runs, ["B", "A"]), tmp_path / "montecarlo.csv")
    table = pd.read_csv(tmp_path / "montecarlo.csv", keep_default_na=False)
    assert list(table.columns) == list(RUN_COLUMNS)
    assert list(zip(table.label, table.run)) == [("B", 0), ("B", 1), ("B", 2), ("B", 3), ("A", 0)]
    b = table[table.label == "B"]
    got = summary([r for r in runs if r.label == "B"], required_success=0.5)
    assert set(got) == set(MC_COLUMNS)
    assert got["mc_runs"] == 4
    assert got["mc_success_fraction"] == pytest.approx(b.flown_feasible.mean())
    assert got["robust_feasible"] == (b.flown_feasible.mean() >= 0.5)
    for col, metric, q in [("mc_min_clearance_p05_m", "flown_min_clearance_m", 5),
                           ("mc_max_altitude_p95_m", "flown_max_altitude_m", 95),
                           ("mc_xtrack_p95_m", "xtrack_max_m", 95), ("mc_vertical_p95_m", "vertical_max_m", 95),
                           ("mc_max_bank_p95_deg", "max_bank_deg", 95), ("mc_energy_p95_wh", "energy_used_wh", 95),
                           ("mc_energy_left_p05_wh", "energy_left_wh", 5)]:
        assert got[col] == pytest.approx(np.percentile(b[metric], q), abs=2e-6), col
    reasons = {}
    for text in b.flown_reasons:
        for reason in filter(None, text.split(";")):
            reasons[reason] = reasons.get(reason, 0) + 1
    assert got["mc_reasons"] == ";".join(f"{k}:{v}" for k, v in sorted(reasons.items()))
    assert got["mc_energy_mean_wh"] == pytest.approx(b.energy_used_wh.mean(), abs=2e-6)
    # Turbulence differs between the runs: their flights do too.
    assert b.vertical_max_m.nunique() == 4


def test_same_run_reproduces_its_flight(runs):
    a = [r for r in runs if r.label == "A"][0]
    b0 = [r for r in runs if r.label == "B" and r.run == 0][0]
    assert a.metrics == b0.metrics and np.array_equal(a.track_xyz_m, b0.track_xyz_m)


def _start_in_this_process(path, terrain, config, env):
    from flightcheck.flight import prepare_start

    return prepare_start(path, terrain, config, env)


def test_runs_from_a_start_made_in_another_process_are_the_runs_trimmed_here(runs):
    # One trim per candidate: its runs start from a TrimmedStart made (and pickled) elsewhere.
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from flightcheck import FlightConfig, flight_envelope
    from planner.terrain.grid import flat_terrain

    s = np.linspace(0.0, 800.0, 60)
    path = np.c_[s, 0.3 * s, 300.0 + 0.02 * s]
    env = flight_envelope("aerosonde", 25.0, 40.0)
    config, terrain = FlightConfig(clearance_margin_m=20.0, ceiling_m=318.0), flat_terrain(0.0, 5_000.0, 11)
    conds = conditions(WindSpec(speed_mps=5.0, turbulence="moderate", runs=4), 1, 0)
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        remote = pool.submit(_start_in_this_process, path, terrain, config, env).result()
    here = _start_in_this_process(path, terrain, config, env)
    assert remote == here
    for i in (0, 3):
        trimmed_in_run = [r for r in runs if r.label == "B" and r.run == i][0]
        for start in (remote, here):
            r = mc_stage("B", i, conds[i], path, terrain, config, env, None, start)
            assert r.metrics == trimmed_in_run.metrics and r.flown_reasons == trimmed_in_run.flown_reasons
            assert np.array_equal(r.track_xyz_m, trimmed_in_run.track_xyz_m)


def test_altitude_band_is_the_percentiles_over_the_runs():
    from plan_then_fly.montecarlo import MonteCarloRun
    from plan_then_fly.report.dispersion import altitude_band

    def run(z):     # a level flight 0..400 m along track at height z (samples out of order)
        along = np.array([0.0, 200.0, 100.0, 400.0, 300.0])
        return MonteCarloRun("A", 0, None, True, (), {}, np.c_[along, 0 * along, np.full(5, z)], along, 0.0)

    s, lo, hi = altitude_band([run(10.0), run(20.0), run(30.0)], 400.0)
    assert s[0] == 0.0 and s[-1] == pytest.approx(400.0)
    # numpy's linear percentiles of (10, 20, 30): 5 % -> 11, 95 % -> 29
    np.testing.assert_allclose(lo, 11.0)
    np.testing.assert_allclose(hi, 29.0)


def test_workflow_writes_the_same_montecarlo_csv_for_any_worker_count(tmp_path):
    # The tiny scenario with 2 runs per candidate in light turbulence, once inline and once in a
    # pool: montecarlo.csv and dispersion.png byte-identical; candidates.csv's mc_* agree with it.
    from pathlib import Path

    from plan_then_fly.cli import main

    text = (Path(__file__).parent / "scenarios" / "tiny.toml").read_text()
    scenario = tmp_path / "windy.toml"
    scenario.write_text(text.replace('name = "tiny"', 'name = "windy"')
                        + '\n[wind]\nspeed_mps = [2.0, 6.0]\nturbulence = "light"\nruns = 2\n')
    assert main([str(scenario), "--out", str(tmp_path / "one"), "--workers", "1"]) == 0
    assert main([str(scenario), "--out", str(tmp_path / "two"), "--workers", "2"]) == 0
    one, two = tmp_path / "one" / "windy", tmp_path / "two" / "windy"
    assert (one / "montecarlo.csv").read_bytes() == (two / "montecarlo.csv").read_bytes()
    assert (one / "dispersion.png").stat().st_size > 10_000
    # the runs are drawn in candidate and run order, whichever finished first
    assert (one / "dispersion.png").read_bytes() == (two / "dispersion.png").read_bytes()
    runs = pd.read_csv(one / "montecarlo.csv", keep_default_na=False)
    cands = pd.read_csv(one / "candidates.csv", keep_default_na=False)
    assert len(runs) == 2 * len(cands) and set(runs.turbulence) == {"light"}
    assert runs.wind_speed_mps.between(2.0, 6.0).all()
    for _, c in cands.iterrows():
        mine = runs[runs.label == c.label]
        assert c.mc_runs == 2
        assert c.mc_success_fraction == pytest.approx(mine.flown_feasible.mean())
        assert c.mc_vertical_p95_m == pytest.approx(np.percentile(mine.vertical_max_m, 95), abs=2e-6)


def test_altitude_band_reads_a_whole_missions_runs_along_the_planned_path():
    # The runs' along-track starts 300 m earlier on the planned path (offset 300 m): the band's
    # grid covers only where the shifted runs are, and each point's height is the run's there.
    from plan_then_fly.montecarlo import MonteCarloRun
    from plan_then_fly.report.dispersion import altitude_band

    along = np.array([0.0, 300.0, 700.0])
    z = np.array([100.0, 400.0, 800.0])          # climbs 1 m per metre along its own track
    r = MonteCarloRun("A", 0, None, True, (), {}, np.c_[along, 0 * along, z], along, 0.0)
    s, lo, hi = altitude_band([r], 600.0, offset_m=300.0)
    assert s[0] == 0.0 and s[-1] == pytest.approx(400.0)   # 700 - 300: the run ends there
    np.testing.assert_allclose(lo, 400.0 + s)               # planned 0 m = the run's 300 m
    np.testing.assert_allclose(hi, lo)
