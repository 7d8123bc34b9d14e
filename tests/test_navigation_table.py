"""The [navigation] table: parsed into the flight check's navigation model and servos, bad
values named by field, the planner's preset names held equal to flightcheck's."""
import math

import pytest

from flightcheck.sensors import NAV_ERROR_P95_M, PRESETS, flight_settings
from flightcheck.servo import Servos
from planner.scenario.load import ScenarioError, load_scenario
from planner.scenario.sky_tables import NAVIGATION_PRESETS, NavigationSpec
from plan_then_fly.pipeline import flight_config

SCENARIO = """
name = "t"
[terrain]
kind = "analytic"
extent_x_m = 2000.0
extent_y_m = 2000.0
vertical_scale_m = 50.0
vertical_offset_m = 100.0
[path]
start_m = [300.0, 1000.0, 300.0]
goal_m = [1700.0, 1000.0, 300.0]
[constraints]
ceiling_m = 500.0
{navigation}
"""


def load(tmp_path, navigation):
    f = tmp_path / "s.toml"
    f.write_text(SCENARIO.format(navigation=navigation))
    return load_scenario(f)


def test_presets_are_the_same_on_both_sides():
    assert tuple(PRESETS) == NAVIGATION_PRESETS == tuple(NAV_ERROR_P95_M)


def test_absent_table_flies_gnss_estimates_through_servos(tmp_path):
    s = load(tmp_path, "")
    assert s.navigation == NavigationSpec()
    config = flight_config(s)
    assert config.navigation.preset == "gnss" and config.navigation.errors == PRESETS["gnss"]
    assert (config.servo.rate_deg_s, config.servo.delay_s) == (600.0, 0.015)


def test_ideal_with_no_servo_is_the_true_state_at_once(tmp_path):
    s = load(tmp_path, "[navigation]\npreset = \"ideal\"\nservo_rate_deg_s = 0.0\nloop_delay_s = 0.0")
    config = flight_config(s)
    assert config.navigation is None and config.servo is None


def test_table_reaches_the_flight_config(tmp_path):
    s = load(tmp_path, "[navigation]\npreset = \"degraded\"\noutage_s = 12.0\n"
                       "servo_rate_deg_s = 300.0\nloop_delay_s = 0.02")
    config = flight_config(s)
    assert config.navigation.preset == "degraded" and config.navigation.errors == PRESETS["degraded"]
    assert (config.navigation.outage_s, config.navigation.outage_start_s) == (12.0, 20.0)  # start: the preset's
    assert (config.servo.rate_deg_s, config.servo.delay_s) == (300.0, 0.02)
    assert config.servo.delay_steps(120.0) == 2


def test_deflection_fraction_reaches_the_servos_and_clips_the_commands(tmp_path):
    s = load(tmp_path, "[navigation]\nservo_deflection_fraction = 0.6")
    assert flight_config(s).servo.deflection_limit == 0.6 and flight_config(load(tmp_path, "")).servo.deflection_limit == 1
    # the ideal loop with a deflection share below 1: servos with no delay and no rate limit that clip
    servo = flight_settings(NavigationSpec("ideal", servo_rate_deg_s=0.0, loop_delay_s=0.0,
                                           servo_deflection_fraction=0.25))["servo"]
    assert (servo.rate_deg_s, servo.delay_s, servo.deflection_limit) == (math.inf, 0.0, 0.25)
    written = [[], [], [], []]
    servos = Servos(servo, 120.0, [w.append for w in written], (0.0, 0.0, 0.0))
    servos.command(0, 0.9, -0.1, -0.7, 0.5)
    servos.advance(0)
    assert [w[-1] for w in written] == [0.25, -0.1, -0.25, 0.5]


def test_delay_only_is_a_servo_without_slew_limit():
    settings = flight_settings(NavigationSpec("gnss", servo_rate_deg_s=0.0, loop_delay_s=0.01))
    assert settings["servo"].rate_deg_s == math.inf and settings["navigation"].preset == "gnss"
    assert settings["navigation"].outage_s == 0.0


@pytest.mark.parametrize("navigation, field", [
    ("[navigation]\npreset = \"galileo\"", "navigation.preset"),
    ("[navigation]\npreset = \"gnss\"\noutage_s = -3.0", "navigation.outage_s"),
    ("[navigation]\npreset = \"ideal\"\noutage_s = 10.0", "navigation.outage_s"),   # no estimator
    ("[navigation]\nservo_rate_deg_s = -1.0", "navigation.servo_rate_deg_s"),
    ("[navigation]\nloop_delay_s = 2.0", "navigation.loop_delay_s"),
    ("[navigation]\nservo_deflection_fraction = 0.0", "navigation.servo_deflection_fraction"),
    ("[navigation]\nservo_deflection_fraction = 1.5", "navigation.servo_deflection_fraction"),
    ("[navigation]\nsensors = \"good\"", "navigation.sensors"),
])
def test_bad_values_are_named(tmp_path, navigation, field):
    with pytest.raises(ScenarioError) as exc:
        load(tmp_path, navigation)
    assert field in str(exc.value)
