"""The sensor errors and the estimator without JSBSim: a long straight flight's estimate errors
against the configured sigmas (the filter's stationary variance, worked out below), the
per-flight constants across seeds, dead reckoning's known drift, determinism, bad input."""
import dataclasses
import math

import numpy as np
import pytest

from flightcheck.errors import FlightCheckError
from flightcheck.estimator import STATE_NAMES, Navigator, sensor_rng
from flightcheck.sensors import (PRESETS, EstimatorGains, NavigationModel, SensorErrors, nav_horizontal_p95_m,
                                 nav_vertical_p95_m, navigation_model, with_errors)
from flightcheck.servo import ServoModel, Servos

DT = 0.05          # the autopilot's update (20 Hz); GNSS at 5 Hz = every 4th update
V = 25.0


def fly_straight(model, seed, seconds, heading=0.6, theta=0.03, wind=(0.0, 0.0), turn=None, heading_bias=None):
    """Estimate errors (n, 9) along a straight (or, with ``turn`` = (t0, t1, rate), turning)
    synthetic flight at V: estimate minus truth for (x, y, h, vx, vy, vz, airspeed, phi, theta).
    ``heading_bias``: the heading bias's value (rad), set instead of drawn."""
    nav = Navigator(model, DT, sensor_rng(seed))
    if heading_bias is not None:
        nav.state[STATE_NAMES.index("b_psi")] = heading_bias
    n = int(round(seconds / DT))
    out = np.empty((n, 9))
    x = y = 0.0
    psi = heading
    for k in range(n):
        t = k * DT
        if turn is not None and turn[0] <= t < turn[1]:
            psi += turn[2] * DT
        vx, vy = V * math.cos(theta) * math.sin(psi) + wind[0], V * math.cos(theta) * math.cos(psi) + wind[1]
        truth = (x, y, 500.0, vx, vy, 0.0, V, 0.0, theta)
        out[k] = np.subtract(nav.step(t, *truth, psi), truth)
        x, y = x + vx * DT, y + vy * DT
    return out, nav


def filtered_sigma(k, sigma_white=0.0, sigma_markov=0.0, rho=0.0):
    """Stationary sigma of e <- (1 - k) e + k m for m = white noise + an AR(1) of step
    correlation rho: white k^2 s^2 / (1 - c^2) = s^2 k / (2 - k); AR(1) k^2 s^2 (1 + c rho) /
    ((1 - c^2)(1 - c rho)), c = 1 - k."""
    c = 1.0 - k
    return math.sqrt(sigma_white ** 2 * k / (2.0 - k)
                     + sigma_markov ** 2 * k * k * (1.0 + c * rho) / ((1.0 - c * c) * (1.0 - c * rho)))


def test_estimate_errors_of_a_long_straight_flight_match_the_sigmas():
    # the "gnss" suite with its correlation times shortened to 5 s, so that one 2000 s flight
    # holds ~200 independent bias samples (sampling error of a sigma ~5 %, tolerance 4 x that)
    # (the baro alone: its GNSS correction is tested below)
    e = dataclasses.replace(PRESETS["gnss"], position_tau_s=5.0, velocity_tau_s=5.0, attitude_tau_s=5.0)
    model = NavigationModel("gnss", errors=e, gains=EstimatorGains(baro_gnss_time_s=math.inf))
    err, _ = fly_straight(model, 3, 2000.0)
    g = model.gains
    rho_fix = math.exp(-4 * DT / 5.0)                  # a bias's correlation from one fix to the next
    pos = filtered_sigma(g.position, e.position_noise_m[0], e.position_bias_m[0], rho_fix)
    vel = filtered_sigma(g.velocity, e.velocity_noise_mps[0], e.velocity_bias_mps[0], rho_fix)
    vel_up = filtered_sigma(g.velocity, e.velocity_noise_mps[1], e.velocity_bias_mps[1], rho_fix)
    att = math.hypot(e.attitude_bias_rad[0], e.attitude_noise_rad[0])     # the AHRS output as it is
    for column, sigma in ((0, pos), (1, pos), (3, vel), (4, vel), (5, vel_up), (7, att), (8, att)):
        assert np.std(err[:, column]) == pytest.approx(sigma, rel=0.2), column
    # baro: bias + drift t + noise low-passed over 2 s; airspeed: scale V + noise over 1 s
    t = np.arange(len(err)) * DT
    baro_residual = err[:, 2] - np.polyval(np.polyfit(t, err[:, 2], 1), t)
    assert np.std(baro_residual) == pytest.approx(filtered_sigma(DT / 2.0, e.baro_noise_m), rel=0.1)
    assert np.std(err[:, 6]) == pytest.approx(filtered_sigma(DT / 1.0, e.airspeed_noise_mps), rel=0.1)


def test_the_slow_bias_at_the_real_correlation_time_is_drawn_stationary():
    # 1100 s: a flight sees one bias draw; over seeds the draws have the configured sigma
    model = navigation_model("gnss")
    e = model.errors
    columns = [STATE_NAMES.index(n) for n in ("b_x", "b_y", "baro_bias", "airspeed_scale")]
    first = np.array([Navigator(model, DT, sensor_rng(seed)).state[columns] for seed in range(1, 801)])
    se = 1.0 / math.sqrt(2 * 800)                      # relative sampling error of a sigma
    expected = (e.position_bias_m[0], e.position_bias_m[0], e.baro_bias_m, e.airspeed_scale)
    for column, sigma in enumerate(expected):
        assert np.std(first[:, column]) == pytest.approx(sigma, rel=4 * se)


def test_rtk_flies_on_gnss_height_and_is_centimetric():
    err, _ = fly_straight(navigation_model("rtk"), 5, 120.0)
    assert np.max(np.abs(err[:, :3])) < 0.1
    assert nav_horizontal_p95_m("rtk", 3600.0) < 0.1 and nav_vertical_p95_m("rtk", 3600.0) < 0.1
    assert (nav_horizontal_p95_m("ideal", 3600.0), nav_vertical_p95_m("ideal", 3600.0)) == (0.0, 0.0)


def test_the_gnss_height_holds_the_baro_drift_to_drift_times_its_time_constant():
    # only a baro drift d (set, not drawn): the correction c' = (baro - c) / tau leaves baro - c =
    # d tau once settled, so the height error stops at d tau = 12 m instead of growing as d t
    # (80 m after 4000 s, less the 2 s baro filter's lag)
    d, tau = 0.02, 600.0
    for gains, expected in ((EstimatorGains(baro_gnss_time_s=tau), d * tau),
                            (EstimatorGains(baro_gnss_time_s=math.inf), d * (4000.0 - DT - 2.0))):
        nav = Navigator(NavigationModel("gnss", errors=SensorErrors(), gains=gains), DT, sensor_rng(1))
        nav.state[STATE_NAMES.index("baro_drift")] = d
        for k in range(int(4000.0 / DT)):
            h = nav.step(k * DT, 0.0, k * DT * V, 500.0, 0.0, V, 0.0, V, 0.0, 0.03, 0.0)[2]
        assert h - 500.0 == pytest.approx(expected, rel=0.02)


def test_navigation_p95_grows_with_the_flight_between_the_measured_durations():
    assert nav_vertical_p95_m("gnss") == 2.6 and nav_vertical_p95_m("gnss", 1800.0) == 7.9
    assert nav_vertical_p95_m("gnss", 375.0) == pytest.approx((2.6 + 5.5) / 2, abs=0.01)
    assert nav_vertical_p95_m("gnss", 1e5) == nav_vertical_p95_m("gnss", 3600.0)
    assert nav_vertical_p95_m("gnss", 10.0) == nav_vertical_p95_m("gnss", 150.0)


#: no sensor errors but the heading bias fly_straight sets (constant: no drive, a = 1 - 5e-11),
#: and an outage 200 s into the flight for 40 s
HEADING_ONLY = NavigationModel("degraded", outage_s=40.0, outage_start_s=200.0,
                               errors=SensorErrors(attitude_tau_s=1e9))
BIAS = math.radians(3.0)


def test_dead_reckoning_straight_in_steady_wind_cancels_a_heading_bias():
    err, _ = fly_straight(HEADING_ONLY, 2, 240.0, wind=(4.0, -2.0), heading_bias=BIAS)
    outage = slice(int(200 / DT), int(240 / DT))
    # the wind estimate (converged over 10 time constants) holds the same bias: no drift
    assert np.max(np.hypot(err[outage, 0], err[outage, 1])) < 0.05


def test_dead_reckoning_after_a_half_turn_drifts_at_four_v_sin_half_the_bias():
    # the velocity error V (u(psi + b) - u(psi)) - V (u(psi0 + b) - u(psi0)) is reversed after
    # 180 deg: its magnitude is 2 V |u(psi0 + b) - u(psi0)| = 4 V sin(|b| / 2)
    err, _ = fly_straight(HEADING_ONLY, 2, 250.0, theta=0.0, turn=(205.0, 205.0 + math.pi / 0.2, 0.2),
                          heading_bias=BIAS)
    k = int(235 / DT)                                  # on the return leg, still in the outage
    assert math.hypot(err[k, 3], err[k, 4]) == pytest.approx(4.0 * V * math.sin(BIAS / 2.0), rel=1e-3)
    assert math.hypot(err[k, 0], err[k, 1]) > 10.0     # ~2.6 m/s for ~15 s
    # 10 s after the outage the fixes have pulled the estimate back (gain 0.2 at 5 Hz: 0.8^50)
    assert math.hypot(err[-1, 0], err[-1, 1]) < 0.01


def test_same_seed_same_errors_another_seed_others():
    a, _ = fly_straight(navigation_model("degraded"), 11, 60.0)
    b, _ = fly_straight(navigation_model("degraded"), 11, 60.0)
    c, _ = fly_straight(navigation_model("degraded"), 12, 60.0)
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_offset_is_added_to_the_fix_and_the_baro():
    model = with_errors(NavigationModel("gnss", errors=SensorErrors()), offset_m=(1.0, -2.0, 15.0))
    err, _ = fly_straight(model, 1, 5.0)
    assert np.allclose(err[-1, :3], (1.0, -2.0, 15.0), atol=1e-9)


@pytest.mark.parametrize("make", [lambda: NavigationModel(preset="galileo"), lambda: NavigationModel(outage_s=-1.0),
                                  lambda: SensorErrors(height_source="laser"), lambda: SensorErrors(baro_noise_m=-1),
                                  lambda: ServoModel(rate_deg_s=0.0), lambda: ServoModel(delay_s=1.0)])
def test_bad_navigation_settings_raise(make):
    with pytest.raises(FlightCheckError):
        make()


def test_servo_delays_then_slews_at_its_rate():
    written = [[], [], [], []]
    setters = [w.append for w in written]
    model = ServoModel(rate_deg_s=600.0, travel_deg=45.0, delay_s=0.015)   # 2 steps at 120 Hz
    servos = Servos(model, 120.0, setters, (0.0, 0.1, 0.0))
    servos.command(0, 1.0, 0.1, -0.05, 0.7)
    for step in range(6):
        servos.advance(step)
    per_step = 600.0 / 45.0 / 120.0                    # 0.111 of the command range per step
    assert written[3] == [0.7]                         # throttle: delayed only
    assert written[0] == pytest.approx([per_step, 2 * per_step, 3 * per_step, 4 * per_step])  # from step 2
    assert written[1] == [] and written[2] == [-0.05]  # unchanged: not written; small: at once
    assert ServoModel(delay_s=0.015).delay_steps(120.0) == 2
