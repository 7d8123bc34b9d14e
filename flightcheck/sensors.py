"""Navigation sensor errors: what the autopilot's sensors get wrong, per preset.

The autopilot flies on estimates (:mod:`flightcheck.estimator`), the verdict judges the true
state.  Each error is one of three kinds, per axis (east, north, up):

* white noise of ``*_noise`` (standard deviation, drawn at every sample);
* a first-order Gauss-Markov bias of stationary ``*_bias`` and correlation time ``*_tau_s``:
  b <- a b + sqrt(1 - a^2) ``*_bias`` n, a = exp(-dt / tau), started from its stationary
  distribution (the receiver has been on for long before the flight);
* a constant per flight drawn once (the barometer's bias and drift rate, the airspeed scale).

Sensors: GNSS position and velocity at ``gnss_hz``; the barometric altitude (bias + linear drift
+ noise); the airspeed (scale error + noise); the attitude estimate (roll, pitch and heading:
Gauss-Markov bias + noise, an AHRS's output).  Body rates and sideslip are read true: rate-gyro
noise (0.13 deg/s in [BM]) is small against the rates the loops damp, and the sideslip loop
stands for a lateral accelerometer.

Presets (:data:`PRESETS`; sources in docs/navigation.md):

* ``"ideal"``: no errors and no estimator (the autopilot reads JSBSim's state: today's flights).
* ``"gnss"``: a single-frequency GPS/GLONASS receiver with SBAS of the u-blox M8 class (datasheet:
  2.5 m CEP horizontal = 2.1 m per axis, velocity 0.05 m/s), its slow error as a Gauss-Markov
  bias with the 1100 s correlation of Beard & McLain [BM] section 7.5; height from a MEMS
  barometer zeroed at launch (MS5611 class); a pitot airspeed with a 3 % scale error; an AHRS
  with 0.5 deg roll / pitch and 1 deg heading bias (the heading bias is [BM]'s magnetometer bias).
* ``"rtk"``: a dual-frequency RTK receiver of the u-blox ZED-F9P class (datasheet: 0.01 m + 1 ppm
  CEP, fixed solution), height from the GNSS; the other sensors as ``"gnss"``.
* ``"degraded"``: the ``"gnss"`` receiver without SBAS under poor geometry and multipath (errors
  x 2.5), a worse AHRS (1 deg / 3 deg), and a GNSS outage of ``outage_s`` from ``outage_start_s``
  flown by dead reckoning (airspeed + heading + the last wind estimate).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from flightcheck.errors import FlightCheckError

HEIGHT_SOURCES = ("baro", "gnss")


@dataclass(frozen=True)
class SensorErrors:
    """Error magnitudes of one sensor suite (1-sigma, SI units, rad for angles)."""

    gnss_hz: float = 5.0                    # ArduPilot's default GNSS rate (GPS_RATE_MS = 200)
    position_bias_m: tuple[float, float] = (0.0, 0.0)   # (horizontal per axis, vertical)
    position_noise_m: tuple[float, float] = (0.0, 0.0)
    position_tau_s: float = 1100.0          # [BM] 7.5: 1 / k_GPS
    velocity_bias_mps: tuple[float, float] = (0.0, 0.0)
    velocity_noise_mps: tuple[float, float] = (0.0, 0.0)
    velocity_tau_s: float = 100.0
    height_source: str = "baro"
    baro_bias_m: float = 0.0                # per flight: launch zeroing and temperature
    baro_drift_mps: float = 0.0             # per flight: pressure tendency + sensor drift
    baro_noise_m: float = 0.0
    airspeed_scale: float = 0.0             # per flight: pitot calibration, fraction of the airspeed
    airspeed_noise_mps: float = 0.0
    attitude_bias_rad: tuple[float, float] = (0.0, 0.0)  # (roll and pitch, heading)
    attitude_noise_rad: tuple[float, float] = (0.0, 0.0)
    attitude_tau_s: float = 300.0            # AHRS and magnetometer biases drift over minutes
    # A constant error of the position fix (east, north, up), m: a datum or antenna offset, a
    # wrong altimeter setting with height_source "baro" (its up part then shifts the baro too).
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        pairs = ("position_bias_m", "position_noise_m", "velocity_bias_mps", "velocity_noise_mps",
                 "attitude_bias_rad", "attitude_noise_rad")
        for name in pairs:
            v = tuple(float(c) for c in getattr(self, name))
            if len(v) != 2 or not all(math.isfinite(c) and c >= 0.0 for c in v):
                raise FlightCheckError(f"SensorErrors.{name} must be two numbers >= 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        for name in ("baro_bias_m", "baro_drift_mps", "baro_noise_m", "airspeed_scale", "airspeed_noise_mps"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise FlightCheckError(f"SensorErrors.{name} must be a number >= 0, got {v!r}")
        for name in ("gnss_hz", "position_tau_s", "velocity_tau_s", "attitude_tau_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise FlightCheckError(f"SensorErrors.{name} must be a positive number, got {v!r}")
        if self.height_source not in HEIGHT_SOURCES:
            raise FlightCheckError(f"SensorErrors.height_source must be one of {HEIGHT_SOURCES}, "
                                   f"got {self.height_source!r}")
        off = tuple(float(c) for c in self.offset_m)
        if len(off) != 3 or not all(math.isfinite(c) for c in off):
            raise FlightCheckError(f"SensorErrors.offset_m must be three finite numbers, got {self.offset_m!r}")
        object.__setattr__(self, "offset_m", off)


_DEG = math.pi / 180.0
#: preset -> its sensor suite (module doc; sources and derivations in docs/navigation.md)
PRESETS = {
    "ideal": SensorErrors(),
    "gnss": SensorErrors(position_bias_m=(2.0, 3.5), position_noise_m=(0.5, 1.0),
                         velocity_bias_mps=(0.02, 0.04), velocity_noise_mps=(0.05, 0.1),
                         baro_bias_m=1.0, baro_drift_mps=0.005, baro_noise_m=0.5,
                         airspeed_scale=0.03, airspeed_noise_mps=0.3,
                         attitude_bias_rad=(0.5 * _DEG, 1.0 * _DEG), attitude_noise_rad=(0.1 * _DEG, 0.3 * _DEG)),
    "rtk": SensorErrors(position_bias_m=(0.012, 0.015), position_noise_m=(0.005, 0.01),
                        velocity_bias_mps=(0.02, 0.04), velocity_noise_mps=(0.05, 0.1), height_source="gnss",
                        baro_bias_m=1.0, baro_drift_mps=0.005, baro_noise_m=0.5,
                        airspeed_scale=0.03, airspeed_noise_mps=0.3,
                        attitude_bias_rad=(0.5 * _DEG, 1.0 * _DEG), attitude_noise_rad=(0.1 * _DEG, 0.3 * _DEG)),
    "degraded": SensorErrors(position_bias_m=(5.0, 8.75), position_noise_m=(1.25, 2.5),
                             velocity_bias_mps=(0.05, 0.1), velocity_noise_mps=(0.125, 0.25),
                             baro_bias_m=1.0, baro_drift_mps=0.005, baro_noise_m=0.5,
                             airspeed_scale=0.03, airspeed_noise_mps=0.5,
                             attitude_bias_rad=(1.0 * _DEG, 3.0 * _DEG), attitude_noise_rad=(0.2 * _DEG, 0.5 * _DEG)),
}
#: the outage "degraded" flies by default: 30 s (~750 m at cruise) starting 20 s into the flight
DEGRADED_OUTAGE_S, DEGRADED_OUTAGE_START_S = 30.0, 20.0


@dataclass(frozen=True)
class EstimatorGains:
    """The complementary filter's correction gains (:mod:`flightcheck.estimator`): the fraction of
    the innovation taken at each GNSS fix (position, velocity) or autopilot update (height from
    the baro, airspeed), and the wind estimate's time constant for dead reckoning."""

    position: float = 0.2          # ~1 s at 5 Hz: smooths the fix noise, re-converges after an outage
    velocity: float = 0.5
    baro_time_s: float = 2.0       # the baro's noise filtered over ~2 s
    airspeed_time_s: float = 1.0   # as ArduPilot's TECS airspeed filter, ~1 s
    wind_time_s: float = 20.0      # the wind estimate dead reckoning uses
    # the baro's bias and drift estimated against the GNSS height over this time (inf: never, the
    # height then drifts with the baro; 0.005 m/s is 8 m after a 27 min flight); docs/navigation.md
    baro_gnss_time_s: float = 600.0

    def __post_init__(self):
        for name in ("position", "velocity"):
            if not 0.0 < getattr(self, name) <= 1.0:
                raise FlightCheckError(f"EstimatorGains.{name} must be in (0, 1], got {getattr(self, name)!r}")
        for name in ("baro_time_s", "airspeed_time_s", "wind_time_s", "baro_gnss_time_s"):
            if not getattr(self, name) > 0.0:
                raise FlightCheckError(f"EstimatorGains.{name} must be > 0, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class NavigationModel:
    """How the autopilot knows where it is: a preset's sensor errors (or ``errors`` given), the
    estimator's gains and a GNSS outage (``outage_s`` > 0 from ``outage_start_s``, flown by dead
    reckoning).  ``preset`` "ideal" with its own (zero) errors and no outage: the autopilot reads
    the true state, with no estimator."""

    preset: str = "ideal"
    outage_s: float = 0.0
    outage_start_s: float = 0.0
    errors: SensorErrors | None = None      # None: PRESETS[preset]
    gains: EstimatorGains = EstimatorGains()

    def __post_init__(self):
        if self.preset not in PRESETS:
            raise FlightCheckError(f"NavigationModel.preset must be one of {tuple(PRESETS)}, got {self.preset!r}")
        for name in ("outage_s", "outage_start_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise FlightCheckError(f"NavigationModel.{name} must be a number >= 0, got {v!r}")
        if self.errors is None:
            object.__setattr__(self, "errors", PRESETS[self.preset])

    @property
    def ideal(self) -> bool:
        """True when the autopilot reads the true state (no errors, no outage)."""
        return self.preset == "ideal" and self.errors == PRESETS["ideal"] and self.outage_s == 0.0


def navigation_model(preset: str = "ideal", outage_s: float | None = None,
                     outage_start_s: float | None = None) -> NavigationModel:
    """The model of ``preset`` with its default outage ("degraded": :data:`DEGRADED_OUTAGE_S` from
    :data:`DEGRADED_OUTAGE_START_S`; the others none) unless given."""
    degraded = preset == "degraded"
    if outage_s is None:
        outage_s = DEGRADED_OUTAGE_S if degraded else 0.0
    if outage_start_s is None:
        outage_start_s = DEGRADED_OUTAGE_START_S if degraded else 0.0
    return NavigationModel(preset, float(outage_s), float(outage_start_s))


def with_errors(model: NavigationModel, **changes) -> NavigationModel:
    """``model`` with some of its sensor errors changed (e.g. ``offset_m``)."""
    return dataclasses.replace(model, errors=dataclasses.replace(model.errors, **changes))


#: preset -> ((flight duration s, horizontal p95 m, vertical p95 m), ...): the p95 of the per-flight
#: largest estimate error over a flight that long, what the planner's navigation allowances need.
#: Measured by ``python benchmarks/bench_navigation.py --runs 300 --duration S`` (the sensor and
#: estimator model alone, no JSBSim: 25 m/s in a 3 m/s wind, a 180 deg turn out and one back every
#: 150 s; horizontal = the error's magnitude, an upper bound of its cross-track part; 3600 s with
#: --runs 200).  The vertical error grows with the flight: the baro's drift, until the GNSS
#: correction (``EstimatorGains.baro_gnss_time_s``) holds it near the GNSS's own vertical bias.
#: "degraded" includes its 30 s outage over the first turn: dead reckoning through a turn carries
#: the heading bias and the airspeed scale error round with it.
NAV_ERROR_P95_M = {
    "ideal": ((150.0, 0.0, 0.0),),
    "gnss": ((150.0, 5.5, 2.6), (600.0, 6.1, 5.5), (1800.0, 7.0, 7.9), (3600.0, 7.2, 9.0)),
    "rtk": ((150.0, 0.03, 0.04), (600.0, 0.04, 0.05), (1800.0, 0.04, 0.05), (3600.0, 0.05, 0.06)),
    "degraded": ((150.0, 50.1, 3.6), (600.0, 50.1, 11.0), (1800.0, 50.1, 15.8), (3600.0, 47.1, 18.1)),
}
#: the duration the navigation errors are read at when none is given: the measurement's shortest
NAV_SHORT_FLIGHT_S = 150.0


def _nav_p95_m(preset: str, duration_s: float, axis: int) -> float:
    """:data:`NAV_ERROR_P95_M` of ``preset`` at ``duration_s`` (linear between the measured
    durations; outside them the nearest, never below the shortest's), m."""
    rows = NAV_ERROR_P95_M[preset]
    d = [r[0] for r in rows]
    return round(float(np.interp(duration_s, d, [r[axis] for r in rows])), 2)


def nav_horizontal_p95_m(preset: str, duration_s: float = NAV_SHORT_FLIGHT_S) -> float:
    """The p95 horizontal navigation error of ``preset`` over a ``duration_s`` flight, m."""
    return _nav_p95_m(preset, duration_s, 1)


def nav_vertical_p95_m(preset: str, duration_s: float = NAV_SHORT_FLIGHT_S) -> float:
    """The p95 vertical navigation error of ``preset`` over a ``duration_s`` flight, m."""
    return _nav_p95_m(preset, duration_s, 2)


def flight_settings(spec) -> dict:
    """FlightConfig's ``navigation`` and ``servo`` from a scenario's ``[navigation]`` table (a
    planner.scenario.sky_tables.NavigationSpec): None where the table asks for the ideal loop."""
    from flightcheck.servo import ServoModel

    model = navigation_model(spec.preset, spec.outage_s, spec.outage_start_s)
    servo = None
    if spec.servo_rate_deg_s > 0 or spec.loop_delay_s > 0 or spec.servo_deflection_fraction < 1:
        servo = ServoModel(rate_deg_s=spec.servo_rate_deg_s or math.inf, delay_s=spec.loop_delay_s,
                           deflection_limit=spec.servo_deflection_fraction)
    return {"navigation": None if model.ideal else model, "servo": servo}
