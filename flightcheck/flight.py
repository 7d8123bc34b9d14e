"""fly(path, terrain, config) -> FlightResult: one planned path flown in JSBSim and judged.

The stages: `model` loads and trims the aircraft at the path's start (:func:`prepare_start`: a
picklable :class:`~flightcheck.start.TrimmedStart`, made once per path and shared by all its
flights, e.g. a candidate's Monte Carlo runs); `start.restore` puts a fresh model in that
trimmed state (then the wind is injected); `autopilot` follows the path; `simulate.run_loop` steps JSBSim and keeps the running extrema of every judged quantity
at every step; `verdict.judge` compares them with the limits of :class:`FlightConfig`, all
named (:meth:`FlightConfig.limits`).  Every metric is recomputable from the recorded rows
(``timeseries_frame()``): extremal steps are recorded too, flagged in the ``event`` column.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np
import pandas as pd

from flightcheck import properties as P
from flightcheck.autopilot import Autopilot, AutopilotGains, PathTrack
from flightcheck.energy import EnergyStore, store_for
from flightcheck.envelope import FlightEnvelope, flight_envelope
from flightcheck.errors import FlightCheckError
from flightcheck.estimator import navigator_for
from flightcheck.geodesy import map_frame
from flightcheck.legs import turn_path
from flightcheck.model import TrimPoint, control_derivatives, never_exceed_speed_mps, prepare, structure_points_m, trim
from flightcheck.sensors import NavigationModel
from flightcheck.servo import ServoModel
from flightcheck.simulate import SERIES, LoopSettings, run_loop
from flightcheck.start import TrimmedStart, restore
from flightcheck.terrain_lookup import TerrainLookup
from flightcheck.turbulence import gusts_for
from flightcheck.verdict import Check, Extrema, FlightLimits, judge
from planner.limits import FlightTier

__all__ = ["SERIES", "FlightConfig", "FlightResult", "TerrainLookup", "TrimmedStart", "fly", "prepare_start"]


@dataclass(frozen=True)
class FlightConfig:
    """How to fly and judge one path.  SI units; angles in degrees only here, at the edge.

    Limits (every number the verdict uses; see :meth:`limits`): ``clearance_margin_m``,
    ``ceiling_m``, ``corridor_half_width_m`` (horizontal deviation from the path),
    ``bank_limit_deg``, the load factor (:attr:`max_load_factor`: the larger of
    ``structural_load_factor`` and ``load_factor_margin / cos(bank limit)``, so a bank the
    limit allows never fails on load factor alone), ``stall_margin`` (airspeed >= margin x
    the 1 g stall speed at the local density x sqrt(n)), ``flyable_extent_m`` (None: the
    terrain's extent, or the polygon's bounds), ``flyable_polygon_m`` (vertices ``((x, y), ...)``;
    None: the extent is the area; given, ``left_map`` is the greatest distance outside it) and
    the goal capture cylinder (``capture_radius_m``, ``capture_height_m``).
    ``divergence_xtrack_m`` only abandons a flight that is lost (reason ``diverged``).
    Guidance, not a limit: ``bank_guard_deg`` is the margin the autopilot's bank commands keep
    inside ``bank_limit_deg`` (gusts roll the aircraft past its command); the verdict still
    judges the full ``bank_limit_deg``, with no tolerance.
    The timeout is ``timeout_factor x length / slowest ground speed + 30 s``, the slowest ground
    speed being cruise minus the wind, at least ``min_ground_speed_fraction`` x cruise.
    Energy (``energy_reserve_below_margin``; :mod:`flightcheck.energy`): ``battery_wh``,
    ``usable_fraction``, ``reserve_fraction`` and ``motor_efficiency`` replace the model's own
    (None: its ``<flightcheck_energy>``, or for a fuel engine its tanks at the start).
    The autopilot's own view and limits: ``navigation`` (a :class:`flightcheck.sensors.NavigationModel`;
    None or "ideal": the true state) is what it flies on, drawn per run from the wind's seed (calm:
    seed 1); ``servo`` (a :class:`flightcheck.servo.ServoModel`; None: commands reach the surfaces
    at once) its loop delay and servo rate.  The verdict always judges the true state.
    """

    aircraft: str = "aerosonde"
    cruise_speed_mps: float = 25.0
    bank_limit_deg: float = 40.0
    # bank commands stop this far inside the limit: light gusts roll 5-6 deg.  None: 6 deg, at most
    # half the limit (the autopilot must still be able to turn), as planner.limit_terms.bank_guard_deg
    bank_guard_deg: float | None = None
    clearance_margin_m: float = 20.0
    ceiling_m: float = math.inf
    corridor_half_width_m: float = 25.0
    flyable_extent_m: tuple | None = None
    flyable_polygon_m: tuple | None = None
    # JSBSim's rate.  Roll transients grow with the step (any integrator): a paper-p1 candidate's
    # peak bank at 480 / 120 / 60 Hz was 16.5 / 18.0 / 19.5 deg calm and 21.0 / 23.1 / 24.9 in light;
    # 60 Hz saves ~1/3 of a flight's CPU but adds 2-5 deg to the bank the verdict judges (RMS: < 1 %).
    rate_hz: float = 120.0
    # autopilot rate; JSBSim's contact forces (models with ground reactions) are read at this rate,
    # the airframe points flightcheck checks itself (model.structure_points_m) at every step
    control_hz: float = 20.0
    output_hz: float = 10.0
    capture_radius_m: float = 30.0
    capture_height_m: float = 15.0
    timeout_factor: float = 2.0
    min_ground_speed_fraction: float = 0.25
    # FAR 23 normal-category limit load factor; the Aerosonde's own is not published.
    structural_load_factor: float = 3.8
    load_factor_margin: float = 1.25
    stall_margin: float = 1.2
    # the never-exceed equivalent airspeed judged (overspeed); None: the model's
    # (flightcheck.model.never_exceed_speed_mps: its file, or the published figure)
    never_exceed_speed_mps: float | None = None
    divergence_xtrack_m: float = 300.0
    # > 0: path_xyz_m are a mission's waypoints, flown as straight legs joined by turns of this
    # radius tangent to both legs, as a fixed-wing autopilot flies them (flightcheck.legs).
    waypoint_turn_radius_m: float = 0.0
    battery_wh: float | None = None
    usable_fraction: float | None = None
    reserve_fraction: float | None = None
    motor_efficiency: float | None = None
    navigation: NavigationModel | None = None
    servo: ServoModel | None = None
    default_origin_lat_deg: float = 47.0  # used when the terrain has no real origin
    default_origin_lon_deg: float = 8.0
    # no-fly volumes judged (planner.path.airspace.Volume: airspace_entered) and obstacles whose tops
    # are the surface under the aircraft, as the planner's clearance (planner.path.airspace.Obstacle)
    airspace: tuple = ()
    obstacles: tuple = ()

    def __post_init__(self):
        for name in ("cruise_speed_mps", "bank_limit_deg", "rate_hz", "control_hz", "output_hz",
                     "capture_radius_m", "capture_height_m", "timeout_factor", "structural_load_factor",
                     "load_factor_margin", "stall_margin", "divergence_xtrack_m", "corridor_half_width_m",
                     "min_ground_speed_fraction"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise FlightCheckError(f"FlightConfig.{name} must be a positive number, got {v!r}")
        if not (math.isfinite(self.waypoint_turn_radius_m) and self.waypoint_turn_radius_m >= 0):
            raise FlightCheckError(f"FlightConfig.waypoint_turn_radius_m must be >= 0, got {self.waypoint_turn_radius_m!r}")
        if not 5.0 <= self.bank_limit_deg <= 75.0:
            raise FlightCheckError(f"FlightConfig.bank_limit_deg must be within 5..75, got {self.bank_limit_deg}")
        if self.bank_guard_deg is None:
            object.__setattr__(self, "bank_guard_deg", min(6.0, 0.5 * self.bank_limit_deg))
        g = self.bank_guard_deg
        if not (isinstance(g, (int, float)) and math.isfinite(g) and 0.0 <= g < self.bank_limit_deg - 1.0):
            raise FlightCheckError(f"FlightConfig.bank_guard_deg must be >= 0 and < bank_limit_deg - 1 "
                                   f"({self.bank_limit_deg - 1.0:g}), got {g!r}")
        v = self.never_exceed_speed_mps
        if v is not None and not (isinstance(v, (int, float)) and v > 0):
            raise FlightCheckError(f"FlightConfig.never_exceed_speed_mps must be > 0 or None, got {v!r}")
        for name, kind in (("navigation", NavigationModel), ("servo", ServoModel)):
            if getattr(self, name) is not None and not isinstance(getattr(self, name), kind):
                raise FlightCheckError(f"FlightConfig.{name} must be a {kind.__name__} or None, got {getattr(self, name)!r}")
        if self.flyable_polygon_m is not None:
            self._set_polygon()
        if self.flyable_extent_m is not None:
            e = tuple(float(v) for v in self.flyable_extent_m)
            if len(e) != 4 or not (e[0] < e[1] and e[2] < e[3]):
                raise FlightCheckError(f"FlightConfig.flyable_extent_m must be (x_min, x_max, y_min, y_max), "
                                       f"got {self.flyable_extent_m!r}")
            object.__setattr__(self, "flyable_extent_m", e)
        for name, base in (("control_hz", self.rate_hz), ("output_hz", self.control_hz)):
            ratio = base / getattr(self, name)
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise FlightCheckError(f"FlightConfig.{name} must divide {base} Hz evenly")

    def _set_polygon(self) -> None:
        from planner.path.area import bounds_m, closed_open, polygon_problem

        problem = polygon_problem(self.flyable_polygon_m)
        if problem is not None:
            raise FlightCheckError(f"FlightConfig.flyable_polygon_m: {problem}")
        # without the closing copy polygon_problem allows: its zero-length edge would divide by 0
        v = tuple((float(x), float(y)) for x, y in closed_open(np.asarray(self.flyable_polygon_m, float)))
        object.__setattr__(self, "flyable_polygon_m", v)
        if self.flyable_extent_m is None:
            object.__setattr__(self, "flyable_extent_m", bounds_m(v))
        elif tuple(float(c) for c in self.flyable_extent_m) != bounds_m(v):
            raise FlightCheckError(f"FlightConfig.flyable_extent_m must be the polygon's bounds {bounds_m(v)} "
                                   f"(or None), got {self.flyable_extent_m!r}")

    @classmethod
    def from_limits(cls, flight: FlightTier, aircraft: str, cruise_speed_mps: float, **flying) -> "FlightConfig":
        """The config of a scenario's flights: every limit it sets and the bank guard from its flight
        tier (``Scenario.limits.flight``); ``flying`` sets the rest (energy store, navigation, ...)."""
        return cls(aircraft=aircraft, cruise_speed_mps=cruise_speed_mps, bank_limit_deg=flight.bank_limit_deg,
                   bank_guard_deg=flight.bank_guard_deg, clearance_margin_m=flight.clearance_margin_m,
                   ceiling_m=flight.ceiling_m, corridor_half_width_m=flight.corridor_half_width_m,
                   flyable_extent_m=flight.flyable_extent_m, flyable_polygon_m=flight.flyable_polygon_m or None,
                   waypoint_turn_radius_m=flight.waypoint_turn_radius_m, capture_radius_m=flight.capture_radius_m,
                   capture_height_m=flight.capture_height_m, **flying)

    @property
    def vne_mps(self) -> float:
        """The never-exceed speed judged: ``never_exceed_speed_mps``, or the model's."""
        if self.never_exceed_speed_mps is not None:
            return self.never_exceed_speed_mps
        return never_exceed_speed_mps(self.aircraft)

    @property
    def max_load_factor(self) -> float:
        return max(self.structural_load_factor,
                   self.load_factor_margin / math.cos(math.radians(self.bank_limit_deg)))

    def limits(self, terrain, store: EnergyStore | None = None) -> FlightLimits:
        """The verdict's limits for a flight over `terrain` drawing on `store` (None: unlimited)."""
        extent = self.flyable_extent_m or (terrain.x_min_m, terrain.x_max_m, terrain.y_min_m, terrain.y_max_m)
        store = store or EnergyStore()
        return FlightLimits(self.clearance_margin_m, self.ceiling_m, self.corridor_half_width_m,
                            self.bank_limit_deg, self.max_load_factor, self.stall_margin,
                            tuple(float(v) for v in extent), self.capture_radius_m, self.capture_height_m,
                            self.flyable_polygon_m or (), store.usable_wh, store.reserve_wh,
                            never_exceed_speed_mps=self.vne_mps,
                            airspace_names=tuple(v.name for v in self.airspace))

    def energy_store(self, fuel_kg: float | None = None) -> EnergyStore:
        """The aircraft's battery or tanks (``fuel_kg``: the tanks' contents at the start; None:
        unknown, then a fuel model's store is unlimited) with this config's overrides."""
        return store_for(self.aircraft, fuel_kg, self.battery_wh, self.usable_fraction, self.reserve_fraction,
                         self.motor_efficiency)


@dataclass(frozen=True)
class FlightResult:
    """Time series (equal-length arrays, :data:`SERIES`) + metrics + verdict of one flight.

    ``termination``: "goal", "missed_goal" (passed the goal outside the capture cylinder),
    "crash", "timeout" or "diverged".  ``checks``: every limit with the value it judged.
    ``energy_used_wh``: drawn from the battery (or the burned fuel's heating value) over the
    whole flight; ``fuel_used_kg``: burned (0 for electric engines); ``energy_left_wh``: usable
    energy left at the end (inf with no limit); ``energy_store``: what it was drawn from.
    """

    aircraft: str
    termination: str
    reached_goal: bool
    goal_miss_horizontal_m: float
    goal_miss_vertical_m: float
    xtrack_rms_m: float
    xtrack_max_m: float
    vertical_rms_m: float
    vertical_max_m: float
    flown_min_clearance_m: float
    flown_min_clearance_enroute_m: float
    flown_min_clearance_along_m: float
    planned_min_clearance_m: float
    flown_max_altitude_m: float
    max_bank_deg: float
    max_load_factor: float
    min_airspeed_mps: float
    min_stall_ratio: float
    max_outside_map_m: float
    flight_time_s: float
    energy_used_wh: float
    fuel_used_kg: float
    energy_left_wh: float
    flown_feasible: bool
    flown_reasons: list[str]
    crash_xyz_m: tuple[float, float, float]
    trim: TrimPoint
    limits: FlightLimits
    checks: tuple[Check, ...]
    start: TrimmedStart = field(repr=False)   # hand it to more flights of this path (fly(start=...))
    energy_store: EnergyStore = field(repr=False)
    t_s: np.ndarray = field(repr=False)
    x_m: np.ndarray = field(repr=False)
    y_m: np.ndarray = field(repr=False)
    z_m: np.ndarray = field(repr=False)
    agl_m: np.ndarray = field(repr=False)
    airspeed_mps: np.ndarray = field(repr=False)
    roll_deg: np.ndarray = field(repr=False)
    pitch_deg: np.ndarray = field(repr=False)
    heading_deg: np.ndarray = field(repr=False)
    throttle: np.ndarray = field(repr=False)
    load_factor: np.ndarray = field(repr=False)
    stall_speed_mps: np.ndarray = field(repr=False)
    xtrack_m: np.ndarray = field(repr=False)
    vertical_err_m: np.ndarray = field(repr=False)
    along_track_m: np.ndarray = field(repr=False)
    energy_drawn_wh: np.ndarray = field(repr=False)
    sampled: np.ndarray = field(repr=False)
    event: np.ndarray = field(repr=False)

    def timeseries_frame(self) -> pd.DataFrame:
        return pd.DataFrame({name: getattr(self, name) for name in SERIES})

    def metrics(self) -> dict:
        """The scalar columns of candidates.csv."""
        skip = set(SERIES) | {"trim", "start", "crash_xyz_m", "aircraft", "termination", "limits", "checks",
                                   "energy_store"}
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name not in skip}


def fly(path_xyz_m, terrain, config: FlightConfig, envelope: FlightEnvelope | None = None, *,
        reference_xyz_m=None, wind=None, start: TrimmedStart | None = None) -> FlightResult:
    """Fly `path_xyz_m` (n, 3; x east, y north, z ASL, m) over `terrain` with `config`.

    The autopilot follows `path_xyz_m` (with ``config.waypoint_turn_radius_m`` > 0: a mission's
    waypoints, flown as legs and turns); tracking errors are measured against `reference_xyz_m`
    (the planned curve; default the path itself).  `envelope` (from
    `flight_envelope`, same aircraft and speed) is measured if not given; `wind` is a
    :class:`flightcheck.wind.WindCondition` or None for calm air.  `start`: the trimmed start
    of this path and config (:func:`prepare_start`, or ``result.start`` of an earlier flight of
    it, in any process); None trims here.  The result is the same either way.  Raises
    FlightCheckError only for set-up errors; what happens in flight is in the result's verdict.
    """
    guide, reference = _tracks(path_xyz_m, config, reference_xyz_m)
    if envelope is None:
        envelope = flight_envelope(config.aircraft, config.cruise_speed_mps, config.bank_limit_deg)
    frame, ground, key = _place(guide, terrain, config, envelope)
    if start is None:
        start = _trimmed_start(config, key)
    elif not isinstance(start, TrimmedStart) or start.key != key:
        raise FlightCheckError("start: not the trimmed start of this path, aircraft and flight settings "
                               "(make it with prepare_start for the same path, terrain and config)")
    dt_ctl = round(config.rate_hz / config.control_hz) / config.rate_hz
    navigator = navigator_for(config.navigation, dt_ctl, wind.seed if wind is not None else 1)
    fdm = restore(start, None if navigator is None else _believed_on_path(guide, frame, ground, navigator))
    if wind is not None:
        from flightcheck.wind import inject_wind

        inject_wind(fdm, wind)
    tp = start.trim
    gains = AutopilotGains(config.cruise_speed_mps, tp.alpha_rad, tp.theta_rad, tp.gamma_rad, tp.throttle,
                           tp.elevator, tp.aileron, tp.rudder, start.derivs, math.radians(config.bank_limit_deg),
                           envelope.max_climb_rad, envelope.max_descent_rad,
                           bank_guard_rad=math.radians(config.bank_guard_deg))
    autopilot = Autopilot(guide, gains, config.cruise_speed_mps)
    store = config.energy_store(P.lb_to_kg(fdm[P.TOTAL_FUEL_LBS]))
    limits = config.limits(terrain, store)
    wind_mps = wind.speed_mps if wind is not None else 0.0
    slowest = max(config.cruise_speed_mps - wind_mps, config.min_ground_speed_fraction * config.cruise_speed_mps)
    settings = LoopSettings(config.rate_hz, config.control_hz, config.output_hz,
                            config.timeout_factor * guide.length_m / slowest + 30.0, config.cruise_speed_mps,
                            config.divergence_xtrack_m, config.capture_radius_m, config.capture_height_m,
                            limits.flyable_extent_m, envelope.stall_speed_mps, limits.flyable_polygon_m,
                            structure_points_m(config.aircraft), store.kind, store.efficiency, store.fuel_lhv_jpkg,
                            _airspace_probe(config, terrain))
    loop = run_loop(fdm, frame, ground, guide, reference, autopilot, settings, gusts_for(wind, dt_ctl),
                    navigator, config.servo)
    planned_clear = float(np.min(reference.xyz[:, 2] - terrain.height_m(reference.xyz[:, 0], reference.xyz[:, 1])))
    return _result(config, limits, start, loop, planned_clear, store)


def prepare_start(path_xyz_m, terrain, config: FlightConfig, envelope: FlightEnvelope | None = None) -> TrimmedStart:
    """The trimmed start of `path_xyz_m` over `terrain` with `config` (what :func:`fly` would
    trim), to hand to any number of flights of it (``fly(..., start=...)``), e.g. Monte Carlo
    runs in other processes: it is a plain picklable value."""
    guide, _ = _tracks(path_xyz_m, config, None)
    if envelope is None:
        envelope = flight_envelope(config.aircraft, config.cruise_speed_mps, config.bank_limit_deg)
    return _trimmed_start(config, _place(guide, terrain, config, envelope)[2])


def _believed_on_path(guide, frame, ground, navigator) -> tuple[float, float, float, float]:
    """Where the aircraft starts when its estimate puts it at the path's start: off it by minus
    the estimate's error (lat deg, lon deg, h m ASL, the terrain there m ASL).  It has flown on
    its estimate before: a start on the path with the error in the estimate would open the flight
    with an artificial capture of the estimated path (3-7 m: a bank transient of 5-15 deg in the
    first second)."""
    ex, ey, eh = navigator.position_error_m
    x0, y0, z0 = (float(v) for v in guide.xyz[0])
    lat, lon = frame.to_geodetic(x0 - ex, y0 - ey)
    return float(lat), float(lon), z0 - eh, float(ground(x0 - ex, y0 - ey))


def _tracks(path_xyz_m, config, reference_xyz_m):
    """(the track the autopilot follows, the one the errors are measured against)."""
    try:
        path = np.asarray(path_xyz_m, dtype=float)
        if config.waypoint_turn_radius_m > 0 and path.ndim == 2 and path.shape[1:] == (3,):
            path = turn_path(path, config.waypoint_turn_radius_m)
        guide = PathTrack(path)
        return guide, (guide if reference_xyz_m is None else PathTrack(reference_xyz_m))
    except ValueError as exc:
        raise FlightCheckError(str(exc)) from None


def _place(guide, terrain, config, envelope):
    """(map frame, terrain lookup, TrimmedStart.key of the path's start)."""
    # The terrain's own map (its CRS), so the aircraft is over the terrain and path it is given.
    frame = map_frame(terrain, config.default_origin_lat_deg, config.default_origin_lon_deg)
    ground = _surface(terrain, config)
    x0, y0, z0 = (float(v) for v in guide.xyz[0])
    lat, lon = frame.to_geodetic(x0, y0)
    gamma0 = min(max(guide.start_gamma_rad(), 0.8 * envelope.max_descent_rad), 0.8 * envelope.max_climb_rad)
    heading = frame.true_heading_rad(lat, lon, guide.start_heading_rad())
    return frame, ground, (config.aircraft, config.rate_hz, config.cruise_speed_mps, lat, lon, z0, ground(x0, y0),
                           heading, gamma0)


def _trimmed_start(config, key) -> TrimmedStart:
    aircraft, rate_hz, speed, lat, lon, z0, terrain_m, heading, gamma0 = key
    fdm = prepare(aircraft, rate_hz, lat, lon, z0, terrain_m)
    tp = _start_trim(fdm, speed, gamma0, heading)
    return TrimmedStart(*key, tp, control_derivatives(fdm, tp))


def _start_trim(fdm, speed_mps: float, gamma0: float, heading_rad: float) -> TrimPoint:
    """Trim at the path's initial path angle; where that does not trim at this start (the
    envelope is measured at ENVELOPE_ALTITUDE_M, and chords can be steeper than the curve), at
    the steepest angle between it and level that does (bisection to gamma0 / 256), leaving the
    autopilot to capture the slope.  It fails only if level flight does not trim either."""
    tp = trim(fdm, speed_mps, gamma0, 0.0, heading_rad=heading_rad)
    if tp.success or gamma0 == 0.0:
        return tp
    lo, hi = 0.0, 1.0
    for _ in range(8):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if trim(fdm, speed_mps, mid * gamma0, 0.0, heading_rad=heading_rad).success else (lo, mid)
    return trim(fdm, speed_mps, lo * gamma0, 0.0, heading_rad=heading_rad)   # leaves the FDM trimmed there


def _result(config, limits, start, loop, planned_clear, store) -> FlightResult:
    tp = start.trim
    numeric = np.array([r[:-1] for r in loop.rows], dtype=float)
    series = {name: numeric[:, i].copy() for i, name in enumerate(SERIES[:-1])}
    series["event"] = np.array([r[-1] for r in loop.rows], dtype=object)
    sampled = series["sampled"] == 1.0
    ex = loop.extrema

    def rms(name):
        return float(np.sqrt(np.mean(series[name][sampled] ** 2)))

    def finite(v):
        return float(v) if math.isfinite(v) else math.nan

    enroute_rows = np.flatnonzero([("min_agl_enroute" in str(e).split(";")) for e in series["event"]])
    extrema = Extrema(loop.termination, tp.success, ex["min_agl"], ex["max_altitude"], ex["max_xtrack"],
                      math.degrees(ex["max_bank"]), ex["max_load_factor"], ex["min_stall_ratio"],
                      ex["max_outside"], *loop.goal_miss_m, loop.energy_used_j / 3600.0, max_eas_mps=ex["max_eas"],
                      max_airspace_m=ex["max_airspace"])
    verdict = judge(extrema, limits)
    return FlightResult(
        config.aircraft, loop.termination, loop.termination == "goal",
        goal_miss_horizontal_m=finite(loop.goal_miss_m[0]), goal_miss_vertical_m=finite(loop.goal_miss_m[1]),
        xtrack_rms_m=rms("xtrack_m"), xtrack_max_m=ex["max_xtrack"], vertical_rms_m=rms("vertical_err_m"),
        vertical_max_m=ex["max_vertical"], flown_min_clearance_m=ex["min_agl"],
        flown_min_clearance_enroute_m=finite(ex["min_agl_enroute"]),
        flown_min_clearance_along_m=float(series["along_track_m"][enroute_rows[0]]) if len(enroute_rows) else math.nan,
        planned_min_clearance_m=planned_clear, flown_max_altitude_m=ex["max_altitude"],
        max_bank_deg=math.degrees(ex["max_bank"]), max_load_factor=ex["max_load_factor"],
        min_airspeed_mps=ex["min_airspeed"], min_stall_ratio=ex["min_stall_ratio"],
        max_outside_map_m=ex["max_outside"], flight_time_s=float(series["t_s"][-1]),
        energy_used_wh=loop.energy_used_j / 3600.0, fuel_used_kg=loop.fuel_used_kg,
        energy_left_wh=store.left_wh(loop.energy_used_j / 3600.0), flown_feasible=verdict.feasible,
        flown_reasons=list(verdict.reasons), crash_xyz_m=tuple(float(v) for v in loop.crash_xyz_m), trim=tp,
        limits=limits, checks=verdict.checks, start=start, energy_store=store, **series)


def _surface(terrain, config):
    """The lookup of the surface under the aircraft: the terrain, with the obstacles' tops."""
    if not config.obstacles:
        return TerrainLookup(terrain)
    from flightcheck.airspace import SurfaceLookup

    return SurfaceLookup(terrain, np.vstack([o.capsules(terrain) for o in config.obstacles]))


def _airspace_probe(config, terrain):
    if not config.airspace:
        return None
    from flightcheck.airspace import AirspaceProbe

    return AirspaceProbe(config.airspace, terrain)
