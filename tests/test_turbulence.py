"""MIL-F-8785C Dryden turbulence keyed to the height above the terrain (flightcheck.turbulence):
the spec's sigmas and scale lengths at hand-worked heights, the generated gust's sigma and
correlation, reproducibility per seed, and the height used in flight being the AGL."""
import math

import numpy as np
import pytest

from flightcheck import FlightCheckError
from flightcheck.turbulence import DrydenGusts, gusts_for, scales
from flightcheck.wind import WindCondition
from planner.scenario.sky_tables import WindSpec
from planner.scenario.tables import ScenarioError

FT = 0.3048
W20_LIGHT_FPS = 15.0 * 1852.0 / 3600.0 / FT      # 15 kt = 25.318 ft/s


@pytest.mark.parametrize("h_ft, sigma_uv_fps, sigma_w_fps, l_uv_ft, l_w_ft", [
    # 100 ft: k = 0.177 + 0.0823 = 0.2593; sigma_w = 0.1 W20 = 2.5318; sigma_u = 2.5318 / k^0.4
    # (k^0.4 = 0.58282) = 4.3440; L_w = h = 100; L_u = 100 / k^1.2 (k^1.2 = 0.19797) = 505.1.
    (100.0, 4.3440, 2.5318, 505.13, 100.0),
    # 1000 ft: k = 1, every sigma 0.1 W20 and every L = h.
    (1000.0, 2.5318, 2.5318, 1000.0, 1000.0),
    # 1500 ft: half way from the 1000 ft values to the 2000 ft ones (table 6.9 + 0.5 x 250 / 2000
    # = 6.9625 ft/s between 1750 and 3750 ft, L = 1750): sigma 4.7472, L 1375.
    (1500.0, 4.7472, 4.7472, 1375.0, 1375.0),
    # 3000 ft: the table between 1750 (6.9) and 3750 ft (7.4): 6.9 + 0.5 x 1250 / 2000 = 7.2125.
    (3000.0, 7.2125, 7.2125, 1750.0, 1750.0),
])
def test_light_sigmas_and_scale_lengths_are_the_specs(h_ft, sigma_uv_fps, sigma_w_fps, l_uv_ft, l_w_ft):
    su, sv, sw, lu, lv, lw = scales("light", h_ft * FT)
    assert (su / FT, sv / FT, sw / FT) == pytest.approx((sigma_uv_fps, sigma_uv_fps, sigma_w_fps), rel=2e-4)
    assert (lu / FT, lv / FT, lw / FT) == pytest.approx((l_uv_ft, l_uv_ft, l_w_ft), rel=2e-4)


def test_levels_scale_with_the_20ft_wind_and_the_exceedance_row():
    # Below 1000 ft sigma is 0.1 W20: moderate (30 kt) twice light, severe (45 kt) three times.
    light, mod, sev = (scales(level, 50.0)[2] for level in ("light", "moderate", "severe"))
    assert (mod / light, sev / light) == pytest.approx((2.0, 3.0))
    # Above 2000 ft the exceedance table: at 1750 ft rows 3 / 4 / 6 = 6.9 / 9.6 / 17.6 ft/s, at
    # 3750 ft 7.4 / 10.6 / 23.0: at 2750 ft half way.
    for level, expected in (("light", 7.15), ("moderate", 10.1), ("severe", 20.3)):
        assert scales(level, 2750.0 * FT)[0] / FT == pytest.approx(expected)
    # Below 10 ft the model's lower end.
    assert scales("light", 0.5) == scales("light", 10.0 * FT)


def test_no_turbulence_is_zero():
    assert scales("none", 100.0)[:3] == (0.0, 0.0, 0.0)
    g = DrydenGusts("none", 90.0, 0.05, np.random.default_rng(1))
    assert all(g.step(100.0, 25.0) == (0.0, 0.0, 0.0) for _ in range(100))
    assert gusts_for(WindCondition(5.0, 90.0, "none", 3), 0.05) is None
    assert gusts_for(WindCondition(5.0, 90.0, "light", 3, "jsbsim"), 0.05) is None   # JSBSim's own
    assert gusts_for(None, 0.05) is None


def gust_series(level, from_deg, h_m, v_mps, dt_s, n, seed=11):
    g = DrydenGusts(level, from_deg, dt_s, np.random.default_rng(seed))
    return np.array([g.step(h_m, v_mps) for _ in range(n)])


def autocorrelation(x, lag):
    x = x - x.mean()
    return float(np.dot(x[:-lag], x[lag:]) / np.dot(x, x))


def test_the_gust_has_the_specs_sigma_and_first_order_correlation():
    # 60 m above the ground at 25 m/s, 20 Hz: L_w = 60 m, L_u = L_v = 220 m; correlation length
    # T = L_u for u (Dryden's), L / 2 for v and w (the integral scale of Dryden's v, w spectra);
    # 300 000 steps are ~1700 correlation lengths of u: its sample sigma within ~3 %.
    h, v, dt = 60.0, 25.0, 0.05
    su, sv, sw, lu, lv, lw = scales("light", h)
    g = gust_series("light", 0.0, h, v, dt, 300_000)   # wind from the north: u blows south
    north, east, down = g.T
    assert np.std(north) == pytest.approx(su, rel=0.05)
    assert np.std(east) == pytest.approx(sv, rel=0.05)
    assert np.std(down) == pytest.approx(sw, rel=0.05)
    assert abs(np.mean(down)) < 0.05 * sw
    for x, T in ((north, lu), (east, 0.5 * lv), (down, 0.5 * lw)):
        for tau_s in (0.5 * T / v, T / v):
            lag = round(tau_s / dt)
            assert autocorrelation(x, lag) == pytest.approx(math.exp(-v * lag * dt / T), abs=0.04)
    # Dryden's v and w have integral scale L / 2: the sum of the correlations x V dt.
    lags = np.arange(1, round(6.0 * lw / (v * dt)))
    integral = (0.5 + sum(autocorrelation(down, k) for k in lags)) * v * dt
    assert integral == pytest.approx(0.5 * lw, rel=0.1)
    # The components are independent.
    assert abs(np.corrcoef(north, down)[0, 1]) < 0.03


def test_the_correlation_does_not_depend_on_the_step():
    # Exact discretisation: the correlation over 2 s is exp(-V tau / T), T = L_w / 2, at 20 Hz and at 5 Hz.
    h, v, lw = 60.0, 25.0, scales("light", 60.0)[5]
    for dt in (0.05, 0.2):
        down = gust_series("light", 0.0, h, v, dt, 200_000)[:, 2]
        assert autocorrelation(down, round(2.0 / dt)) == pytest.approx(math.exp(-v * 2.0 / (0.5 * lw)), abs=0.04)


def test_bad_turbulence_models_are_named():
    with pytest.raises(FlightCheckError, match="WindCondition.model"):
        WindCondition(5.0, 90.0, "light", 3, "dryden")
    with pytest.raises(ScenarioError, match="wind.turbulence_model"):
        WindSpec(speed_mps=5.0, turbulence="light", runs=2, turbulence_model="asl")


# --- in flight ------------------------------------------------------------------------------

def straight(ground_m, height_m=100.0, length_m=1500.0):
    s = np.linspace(0.0, length_m, 60)
    return np.c_[0.0 * s, s, np.full_like(s, ground_m + height_m)]


def fly_straight(envelope, ground_m, wind, monkeypatch=None, record=None):
    from flightcheck import FlightConfig, fly
    from planner.terrain.grid import flat_terrain

    if record is not None:          # keep the (height, gust) of every gust step of the flight
        import flightcheck.flight as flight_module

        def recording(w, dt_s):
            g = gusts_for(w, dt_s)
            step = g.step

            def wrapped(h_agl_m, airspeed_mps):
                out = step(h_agl_m, airspeed_mps)
                record.append((h_agl_m, *out))
                return out
            g.step = wrapped
            return g
        monkeypatch.setattr(flight_module, "gusts_for", recording)
    return fly(straight(ground_m), flat_terrain(ground_m, 20_000.0, 11),
               FlightConfig(clearance_margin_m=20.0, ceiling_m=ground_m + 1000.0), envelope, wind=wind)


def test_same_seed_reproduces_a_turbulent_flight_bit_for_bit_and_another_does_not(envelope):
    a, b, c = (fly_straight(envelope, 0.0, WindCondition(5.0, 240.0, "light", s)) for s in (7, 7, 8))
    cols = ("z_m", "x_m", "airspeed_mps", "roll_deg")
    assert all(np.array_equal(getattr(a, k), getattr(b, k)) for k in cols)
    assert not np.array_equal(a.z_m, c.z_m)
    # Light turbulence really moves the aircraft (a calm flight holds height within ~0.1 m).
    assert np.std(a.airspeed_mps) > 0.1


def test_the_height_used_in_flight_is_above_the_terrain(envelope, monkeypatch):
    # The same flight 100 m above flat ground at 0 m and at 1500 m: the gusts are stepped at
    # ~100 m in both, so their sigma is the low-altitude one (JSBSim's model would fly the
    # second in its high-altitude form, sigma_w 2.1 m/s instead of 0.77).
    wind = WindCondition(5.0, 240.0, "light", 7)
    low, high = [], []
    fly_straight(envelope, 0.0, wind, monkeypatch, low)
    fly_straight(envelope, 1500.0, wind, monkeypatch, high)
    low, high = np.array(low), np.array(high)
    for rec in (low, high):
        assert np.all(np.abs(rec[:, 0] - 100.0) < 10.0)
    sw = scales("light", 100.0)[2]
    assert np.std(low[:, 3]) == pytest.approx(np.std(high[:, 3]), rel=0.1)
    assert np.std(high[:, 3]) < 1.5 * sw
