"""The scenario's tables of the aircraft and the sky it flies in: ``[aircraft]``, ``[wind]`` and
``[navigation]``, frozen dataclasses with their range checks (:mod:`planner.scenario.tables` has the
others).
"""

from __future__ import annotations

from dataclasses import dataclass

from planner.scenario.tables import _require


@dataclass(frozen=True)
class AircraftSpec:
    """What flies the plan (flight check): JSBSim model name, cruise speed, bank limit, and the
    energy store it draws on.  ``battery_wh`` (capacity), ``usable_fraction`` (the part that may
    be drawn at all), ``reserve_fraction`` (the part of the capacity to be left at the end) and
    ``motor_efficiency`` (shaft / battery power): None takes the model's own (the Aerosonde's
    battery in its aircraft file, a fuel model's tanks; docs/energy.md)."""

    name: str = "aerosonde"
    cruise_speed_mps: float = 25.0
    bank_limit_deg: float = 40.0
    battery_wh: float | None = None
    usable_fraction: float | None = None
    reserve_fraction: float | None = None
    motor_efficiency: float | None = None

    def __post_init__(self):
        _require(bool(self.name), "aircraft.name", "must not be empty")
        _require(self.cruise_speed_mps > 0, "aircraft.cruise_speed_mps", "must be > 0")
        _require(5 <= self.bank_limit_deg <= 75, "aircraft.bank_limit_deg", "must be in [5, 75] degrees")
        _require(self.battery_wh is None or self.battery_wh > 0, "aircraft.battery_wh", "must be > 0")
        _require(self.usable_fraction is None or 0 < self.usable_fraction <= 1, "aircraft.usable_fraction",
                 "must be in (0, 1]")
        _require(self.reserve_fraction is None or 0 <= self.reserve_fraction < 1, "aircraft.reserve_fraction",
                 "must be in [0, 1)")
        _require(self.usable_fraction is None or self.reserve_fraction is None
                 or self.reserve_fraction < self.usable_fraction, "aircraft.reserve_fraction",
                 "must be below usable_fraction")
        _require(self.motor_efficiency is None or 0 < self.motor_efficiency <= 1, "aircraft.motor_efficiency",
                 "must be in (0, 1]")


WIND_TURBULENCE = ("none", "light", "moderate", "severe")
#: "agl": MIL-F-8785C keyed to the height above the terrain (flightcheck.turbulence); "jsbsim":
#: JSBSim's own model, keyed to the altitude above sea level (for comparison)
TURBULENCE_MODELS = ("agl", "jsbsim")
MAX_WIND_MPS = 60.0      # beyond any small UAV's cruise speed: a typo, not weather
MAX_WIND_RUNS = 1000     # Monte Carlo flights per candidate: 1000 already gives +-3 % at 95 %


@dataclass(frozen=True)
class WindSpec:
    """The weather the candidates are flown in ([wind]; absent = calm, no Monte Carlo).

    ``speed_mps``: mean wind, a number or ``[min, max]`` sampled uniformly per run;
    ``from_deg``: meteorological direction it blows from, degrees true, or ``"any"`` (uniform per
    run); ``turbulence``: MIL-spec level; ``runs``: Monte Carlo flights per candidate (0 = none,
    only the calm flight), or ``"auto"``: batches of runs until the Wilson 95 % interval of the
    success fraction lies above or below ``required_success``, or a cap
    (:func:`plan_then_fly.montecarlo.decided`); ``required_success``: the fraction of runs that must be flown-feasible
    for a candidate to be ``robust_feasible``; ``turbulence_model``: a key of
    :data:`TURBULENCE_MODELS`.
    """

    speed_mps: float | tuple[float, ...] = 0.0
    from_deg: float | str = "any"
    turbulence: str = "none"
    runs: int | str = 0
    required_success: float = 0.95
    turbulence_model: str = "agl"

    def __post_init__(self):
        lo, hi = self.speed_range_mps
        _require(0 <= lo <= hi <= MAX_WIND_MPS, "wind.speed_mps",
                 f"must be a number or [min, max] with 0 <= min <= max <= {MAX_WIND_MPS:g} m/s")
        if isinstance(self.from_deg, str):
            _require(self.from_deg == "any", "wind.from_deg",
                     f"must be a number (deg) or \"any\", got {self.from_deg!r}")
        else:
            _require(0 <= self.from_deg <= 360, "wind.from_deg", "must be in [0, 360] degrees or \"any\"")
        _require(self.turbulence in WIND_TURBULENCE, "wind.turbulence",
                 f"{self.turbulence!r} is not one of {', '.join(WIND_TURBULENCE)}")
        if isinstance(self.runs, str):
            _require(self.runs == "auto", "wind.runs", f"must be a number of runs or \"auto\", got {self.runs!r}")
        else:
            _require(0 <= self.runs <= MAX_WIND_RUNS, "wind.runs", f"must be in [0, {MAX_WIND_RUNS}]")
        _require(0 < self.required_success <= 1, "wind.required_success", "must be in (0, 1]")
        _require(self.turbulence_model in TURBULENCE_MODELS, "wind.turbulence_model",
                 f"{self.turbulence_model!r} is not one of {', '.join(TURBULENCE_MODELS)}")

    @property
    def speed_range_mps(self) -> tuple[float, float]:
        """(min, max) mean wind speed; equal for a fixed speed."""
        s = self.speed_mps
        if isinstance(s, tuple):
            _require(len(s) == 2, "wind.speed_mps", "a range must be [min, max]")
            return float(s[0]), float(s[1])
        return float(s), float(s)


#: the navigation presets of [navigation] (flightcheck.sensors.PRESETS: the sensor suites)
NAVIGATION_PRESETS = ("ideal", "gnss", "rtk", "degraded")
MAX_OUTAGE_S = 3600.0        # an hour without GNSS is no longer a navigation preset's outage


@dataclass(frozen=True)
class NavigationSpec:
    """What the autopilot flies on, and how its commands reach the surfaces ([navigation];
    docs/navigation.md).

    ``preset``: the sensor suite and estimator (:data:`NAVIGATION_PRESETS`): "ideal" flies on the
    true state; "gnss" (a u-blox M8 class receiver + barometer), "rtk" (centimetric GNSS) and
    "degraded" (poor GNSS and a GNSS outage flown by dead reckoning) on estimates, their errors
    drawn per flight from the run's seed.  ``outage_s`` / ``outage_start_s``: a GNSS outage of
    that length from that time into the flight (None: the preset's, 30 s from 20 s for
    "degraded", none otherwise).  ``servo_rate_deg_s``: the servos' slew rate over their +-45 deg
    travel (0: no servo model; 600: 60 deg in 0.1 s, a typical hobby / light industrial servo);
    ``loop_delay_s``: the sensor-to-servo delay of the loop (15 ms: 10-20 ms on a small-UAV
    autopilot); ``servo_deflection_fraction``: the share of each surface's full travel (the
    aircraft file's, the Aerosonde's +-25 deg) the servos are set up to reach (1: all of it, as an
    autopilot's servo end points set to the surface's mechanical travel).  The defaults are a real small UAV's: GNSS + barometer, servos, delay; "ideal"
    with 0 and 0 is the true state with commands at once.  The verdict judges the true state
    whatever the preset.
    """

    preset: str = "gnss"
    outage_s: float | None = None
    outage_start_s: float | None = None
    servo_rate_deg_s: float = 600.0
    loop_delay_s: float = 0.015
    servo_deflection_fraction: float = 1.0

    def __post_init__(self):
        _require(self.preset in NAVIGATION_PRESETS, "navigation.preset",
                 f"{self.preset!r} is not one of {', '.join(NAVIGATION_PRESETS)}")
        for name in ("outage_s", "outage_start_s"):
            v = getattr(self, name)
            if v is not None:
                _require(0 <= v <= MAX_OUTAGE_S, f"navigation.{name}", f"must be in [0, {MAX_OUTAGE_S:g}] s")
        if self.outage_s:
            _require(self.preset != "ideal", "navigation.outage_s",
                     "an outage needs an estimator: choose preset \"gnss\", \"rtk\" or \"degraded\"")
        _require(0 <= self.servo_rate_deg_s <= 1e5, "navigation.servo_rate_deg_s",
                 "must be in [0, 100000] deg/s (0 = no servo model)")
        _require(0 <= self.loop_delay_s <= 0.5, "navigation.loop_delay_s", "must be in [0, 0.5] s")
        _require(0 < self.servo_deflection_fraction <= 1, "navigation.servo_deflection_fraction",
                 "must be in (0, 1] (the share of the surfaces' full travel)")
