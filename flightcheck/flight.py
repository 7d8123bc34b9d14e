"""fly(path, terrain, config) -> FlightResult: one planned path flown in JSBSim.

JSBSim steps at `rate_hz`; the autopilot runs every `rate_hz / control_hz` steps; samples
are recorded every `rate_hz / output_hz` steps, plus the final state.  All metrics are
computed from the recorded samples, so they can be recomputed from `timeseries_frame()`
(flown_min_clearance_m == min(agl_m), ...).  Before every step JSBSim's terrain elevation
is set to our terrain under the aircraft, so its AGL is our clearance; ground contact
(AGL <= 0 or any contact-point force) ends the flight as a crash.
"""
from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field, fields

import numpy as np
import pandas as pd

from flightcheck import properties as P
from flightcheck.model import TrimPoint, control_derivatives, prepare, trim
from flightcheck.autopilot import Autopilot, AutopilotGains, PathTrack
from flightcheck.envelope import FlightEnvelope, flight_envelope
from flightcheck.errors import FlightCheckError
from flightcheck.geodesy import map_frame

SERIES = ("t_s", "x_m", "y_m", "z_m", "agl_m", "airspeed_mps", "roll_deg", "pitch_deg", "heading_deg",
          "throttle", "load_factor", "xtrack_m", "vertical_err_m", "along_track_m")


@dataclass(frozen=True)
class FlightConfig:
    """How to fly and judge one path.  SI units; angles in degrees only here, at the edge."""

    aircraft: str = "aerosonde"
    cruise_speed_mps: float = 25.0
    bank_limit_deg: float = 40.0
    clearance_margin_m: float = 20.0
    ceiling_m: float = math.inf
    rate_hz: float = 120.0
    control_hz: float = 20.0            # autopilot rate; contact forces are checked at this rate
    output_hz: float = 10.0
    # Goal capture: within capture_radius_m of the goal horizontally AND within capture_height_m
    # of its altitude (a cylinder), near the end of the path; passing over or under it is a miss.
    capture_radius_m: float = 30.0
    capture_height_m: float = 15.0
    timeout_factor: float = 2.0          # timeout = factor * length / speed + 30 s
    max_load_factor: float = 2.0
    stall_margin: float = 1.2            # airspeed must stay above margin * Vs * sqrt(n)
    bank_tolerance_deg: float = 5.0      # overshoot of the bank limit still accepted
    divergence_xtrack_m: float = 300.0
    default_origin_lat_deg: float = 47.0  # used when the terrain has no real origin
    default_origin_lon_deg: float = 8.0

    def __post_init__(self):
        for name in ("cruise_speed_mps", "bank_limit_deg", "rate_hz", "control_hz", "output_hz",
                     "capture_radius_m", "capture_height_m", "timeout_factor", "max_load_factor", "stall_margin",
                     "divergence_xtrack_m"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise FlightCheckError(f"FlightConfig.{name} must be a positive number, got {v!r}")
        if not 5.0 <= self.bank_limit_deg <= 75.0:
            raise FlightCheckError(f"FlightConfig.bank_limit_deg must be within 5..75, got {self.bank_limit_deg}")
        for name, base in (("control_hz", self.rate_hz), ("output_hz", self.control_hz)):
            ratio = base / getattr(self, name)
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise FlightCheckError(f"FlightConfig.{name} must divide {base} Hz evenly")


@dataclass(frozen=True)
class FlightResult:
    """Time series (equal-length arrays, SERIES) + metrics + verdict of one flight."""

    aircraft: str
    termination: str                 # "goal", "crash", "timeout", "diverged"
    reached_goal: bool
    xtrack_rms_m: float
    xtrack_max_m: float
    vertical_rms_m: float
    vertical_max_m: float
    flown_min_clearance_m: float
    planned_min_clearance_m: float
    flown_max_altitude_m: float
    max_bank_deg: float
    max_load_factor: float
    min_airspeed_mps: float
    flight_time_s: float
    energy_used_j: float
    flown_feasible: bool
    flown_reasons: list[str]
    crash_xyz_m: tuple[float, float, float]
    trim: TrimPoint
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
    xtrack_m: np.ndarray = field(repr=False)
    vertical_err_m: np.ndarray = field(repr=False)
    along_track_m: np.ndarray = field(repr=False)

    def timeseries_frame(self) -> pd.DataFrame:
        return pd.DataFrame({name: getattr(self, name) for name in SERIES})

    def metrics(self) -> dict:
        """The scalar columns of candidates.csv."""
        skip = set(SERIES) | {"trim", "crash_xyz_m", "aircraft", "termination"}
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name not in skip}


class TerrainLookup:
    """Scalar bilinear height, clamped at the edges, equal to `Terrain.height_m` (tested).

    Called before every JSBSim step, where a numpy call would cost more than the step.
    """

    def __init__(self, terrain):
        self._x, self._y = terrain.x_m.tolist(), terrain.y_m.tolist()
        self._z = terrain.z_m.tolist()
        self._nx, self._ny = len(self._x), len(self._y)
        self._cell = None

    def __call__(self, x: float, y: float) -> float:
        c = self._cell
        if c is None or not (c[0] <= x <= c[1] and c[2] <= y <= c[3]):
            c = self._cell = self._plane(x, y)
        return c[4] + c[5] * x + c[6] * y + c[7] * x * y

    def _plane(self, x: float, y: float):
        """The bilinear patch a + b x + c y + d x y of the cell under (x, y), with its bounds;
        outside the grid the patch is flat at the edge value (clamping), over a 1 m box."""
        xs, ys = self._x, self._y
        xc = min(max(x, xs[0]), xs[-1])
        yc = min(max(y, ys[0]), ys[-1])
        i = min(max(bisect_right(xs, xc) - 1, 0), self._nx - 2)
        j = min(max(bisect_right(ys, yc) - 1, 0), self._ny - 2)
        if xc != x or yc != y:
            h = self._bilinear(xc, yc, i, j)
            return (x - 0.5, x + 0.5, y - 0.5, y + 0.5, h, 0.0, 0.0, 0.0)
        x0, x1, y0, y1 = xs[i], xs[i + 1], ys[j], ys[j + 1]
        z00, z10 = self._z[j][i], self._z[j][i + 1]
        z01, z11 = self._z[j + 1][i], self._z[j + 1][i + 1]
        area = (x1 - x0) * (y1 - y0)
        d = (z00 - z10 - z01 + z11) / area
        b = (z10 - z00) / (x1 - x0) - d * y0
        c = (z01 - z00) / (y1 - y0) - d * x0
        a = z00 - b * x0 - c * y0 - d * x0 * y0
        return (x0, x1, y0, y1, a, b, c, d)

    def _bilinear(self, x, y, i, j):
        xs, ys = self._x, self._y
        fx = (x - xs[i]) / (xs[i + 1] - xs[i])
        fy = (y - ys[j]) / (ys[j + 1] - ys[j])
        r0, r1 = self._z[j], self._z[j + 1]
        return ((1 - fy) * ((1 - fx) * r0[i] + fx * r0[i + 1]) + fy * ((1 - fx) * r1[i] + fx * r1[i + 1]))


def _state(fdm):
    return (fdm[P.LAT_GEOD_DEG], fdm[P.LON_DEG], P.ft_to_m(fdm[P.H_SL_FT]), P.ft_to_m(fdm[P.V_NORTH_FPS]),
            P.ft_to_m(fdm[P.V_EAST_FPS]), P.ft_to_m(fdm[P.V_DOWN_FPS]), P.ft_to_m(fdm[P.VT_FPS]))


def fly(path_xyz_m, terrain, config: FlightConfig, envelope: FlightEnvelope | None = None) -> FlightResult:
    """Fly `path_xyz_m` (n, 3; x east, y north, z ASL, m) over `terrain` with `config`.

    `envelope` (from `flight_envelope`, same aircraft and speed) is measured if not given.
    Raises FlightCheckError only for set-up errors; a flight that goes wrong returns a
    result whose reasons say so.
    """
    try:
        track = PathTrack(path_xyz_m)
    except ValueError as exc:
        raise FlightCheckError(str(exc)) from None
    if envelope is None:
        envelope = flight_envelope(config.aircraft, config.cruise_speed_mps, config.bank_limit_deg)
    # The terrain's own map (its CRS), so the aircraft is over the terrain and path it is given.
    frame = map_frame(terrain, config.default_origin_lat_deg, config.default_origin_lon_deg)
    ground = TerrainLookup(terrain)
    x0, y0, z0 = (float(v) for v in track.xyz[0])
    lat, lon = frame.to_geodetic(x0, y0)
    fdm = prepare(config.aircraft, config.rate_hz, lat, lon, z0, ground(x0, y0))
    # Unmeasured limits (NaN) fall back to a generic 10 deg climb / 6 deg descent.
    max_climb = envelope.max_climb_rad if math.isfinite(envelope.max_climb_rad) else math.radians(10.0)
    max_descent = envelope.max_descent_rad if math.isfinite(envelope.max_descent_rad) else math.radians(-6.0)
    gamma0 = min(max(track.start_gamma_rad(), 0.8 * max_descent), 0.8 * max_climb)
    tp = _start_trim(fdm, config.cruise_speed_mps, gamma0,
                     frame.true_heading_rad(lat, lon, track.start_heading_rad()))
    derivs = control_derivatives(fdm, tp)
    gains = AutopilotGains(config.cruise_speed_mps, tp.alpha_rad, tp.theta_rad, tp.gamma_rad, tp.throttle,
                           tp.elevator, tp.aileron, tp.rudder, derivs, math.radians(config.bank_limit_deg),
                           max_climb, max_descent)
    autopilot = Autopilot(track, gains, config.cruise_speed_mps)
    rec, termination, crash_xyz, energy_j = _run(fdm, frame, ground, track, autopilot, config)
    planned_clear = float(np.min(track.xyz[:, 2] - terrain.height_m(track.xyz[:, 0], track.xyz[:, 1])))
    return _result(config, envelope, tp, rec, termination, crash_xyz, energy_j, planned_clear)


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


def _run(fdm, frame, ground, track, autopilot, config):
    """The flight loop; returns (recorded rows, termination, crash point, energy in J)."""
    dt = 1.0 / config.rate_hz
    n_ctl = round(config.rate_hz / config.control_hz)
    n_out = round(config.rate_hz / config.output_hz)
    n_axes = n_ctl * max(1, round(config.control_hz))
    t_max = config.timeout_factor * track.length_m / config.cruise_speed_mps + 30.0
    goal_x, goal_y, goal_z = (float(v) for v in track.xyz[-1])
    rows, energy_j, termination, crash_xyz = [], 0.0, "timeout", (math.nan, math.nan, math.nan)
    x = y = vx = vy = 0.0
    step, run, set_terrain, contact = 0, fdm.run, P.TERRAIN_ASL_FT, False
    try:
        while True:
            if step % n_ctl == 0:
                lat, lon, h, vn, ve, vd, vt = _state(fdm)
                x, y = frame.to_map(lat, lon)
                if step % n_axes == 0:      # local axes turn by V / R ~ 4e-6 rad/s: refresh at 1 Hz
                    (m00, m01, m02), (m10, m11, m12) = frame.velocity_matrix(lat, lon)
                vx, vy = m00 * vn + m01 * ve + m02 * vd, m10 * vn + m11 * ve + m12 * vd
                phi, theta = fdm[P.PHI_RAD], fdm[P.THETA_RAD]
                cmds = autopilot.step(n_ctl * dt, x, y, h, vx, vy, -vd, vt, phi, theta, fdm[P.P_RAD_S],
                                      fdm[P.Q_RAD_S], fdm[P.R_RAD_S], fdm[P.ALPHA_RAD], fdm[P.BETA_RAD])
                fdm[P.AILERON_CMD], fdm[P.ELEVATOR_CMD], fdm[P.RUDDER_CMD], fdm[P.THROTTLE_CMD] = cmds
                energy_j += P.hp_to_w(fdm[P.ENGINE_POWER_HP]) * n_ctl * dt
                ended = _ended(config, track, autopilot, step * dt > t_max, x - goal_x, y - goal_y,
                               h - goal_z, (h, vt, phi, theta, x, y), vt)
                if step % n_out == 0 or ended:      # the final state is always recorded
                    rows.append(_row(fdm, step * dt, x, y, h, autopilot))
                if ended:
                    termination = ended
                    break
                contact = fdm[P.GEAR_FZ_LBS] != 0.0 or fdm[P.GEAR_FX_LBS] != 0.0 or fdm[P.GEAR_FY_LBS] != 0.0
            else:
                x += vx * dt
                y += vy * dt
            fdm[set_terrain] = ground(x, y) / P.FT_M
            run()
            step += 1
            if fdm[P.H_AGL_FT] <= 0.0 or contact:
                termination = "crash"
                lat, lon, h = fdm[P.LAT_GEOD_DEG], fdm[P.LON_DEG], P.ft_to_m(fdm[P.H_SL_FT])
                crash_xyz = (*frame.to_map(lat, lon), h)
                autopilot.step(n_ctl * dt, *crash_xyz[:2], h, vx, vy, -P.ft_to_m(fdm[P.V_DOWN_FPS]),
                               P.ft_to_m(fdm[P.VT_FPS]), fdm[P.PHI_RAD], fdm[P.THETA_RAD], 0.0, 0.0, 0.0,
                               fdm[P.ALPHA_RAD], fdm[P.BETA_RAD])
                rows.append(_row(fdm, step * dt, crash_xyz[0], crash_xyz[1], h, autopilot))
                break
    except (RuntimeError, ValueError, ZeroDivisionError, OverflowError):
        termination = "diverged"
    if not rows:
        rows.append([math.nan] * len(SERIES))
    return rows, termination, crash_xyz, energy_j


def _ended(config, track, ap, late, dx, dy, dz, values, vt) -> str | None:
    """The termination this control step calls for, or None to fly on."""
    if not all(math.isfinite(v) for v in values) or abs(ap.line_xtrack) > config.divergence_xtrack_m or \
            not 0.3 * config.cruise_speed_mps < vt < 3.0 * config.cruise_speed_mps:
        return "diverged"
    if math.hypot(dx, dy) <= config.capture_radius_m and abs(dz) <= config.capture_height_m and \
            ap.along >= track.length_m - 2.0 * config.capture_radius_m:
        return "goal"
    return "timeout" if late else None


def _row(fdm, t, x, y, h, ap):
    return [t, x, y, h, P.ft_to_m(fdm[P.H_AGL_FT]), P.ft_to_m(fdm[P.VT_FPS]), math.degrees(fdm[P.PHI_RAD]),
            math.degrees(fdm[P.THETA_RAD]), math.degrees(fdm[P.PSI_RAD]) % 360.0, fdm[P.THROTTLE_POS],
            fdm[P.NZ], ap.xtrack, ap.vertical_err, ap.along]


def _result(config, envelope, tp, rows, termination, crash_xyz, energy_j, planned_clear) -> FlightResult:
    a = np.asarray(rows, dtype=float)
    series = {name: a[:, i].copy() for i, name in enumerate(SERIES)}

    def stat(fn, name):
        v = series[name]
        return float(fn(v)) if np.all(np.isfinite(v)) else math.nan

    m = dict(
        xtrack_rms_m=stat(lambda v: np.sqrt(np.mean(v ** 2)), "xtrack_m"),
        xtrack_max_m=stat(lambda v: np.max(np.abs(v)), "xtrack_m"),
        vertical_rms_m=stat(lambda v: np.sqrt(np.mean(v ** 2)), "vertical_err_m"),
        vertical_max_m=stat(lambda v: np.max(np.abs(v)), "vertical_err_m"),
        flown_min_clearance_m=stat(np.min, "agl_m"),
        flown_max_altitude_m=stat(np.max, "z_m"),
        max_bank_deg=stat(lambda v: np.max(np.abs(v)), "roll_deg"),
        max_load_factor=stat(np.max, "load_factor"),
        min_airspeed_mps=stat(np.min, "airspeed_mps"),
        flight_time_s=float(series["t_s"][-1]),
    )
    stall_ok = np.all(series["airspeed_mps"] >= config.stall_margin * envelope.stall_speed_mps
                      * np.sqrt(np.maximum(series["load_factor"], 1.0)))
    checks = [
        ("crash", termination == "crash"),
        ("diverged", termination == "diverged" or not math.isfinite(m["xtrack_rms_m"])),
        ("goal_not_reached", termination != "goal"),
        ("clearance_below_margin", not m["flown_min_clearance_m"] >= config.clearance_margin_m),
        ("ceiling_exceeded", not m["flown_max_altitude_m"] <= config.ceiling_m),
        ("bank_limit_exceeded", not m["max_bank_deg"] <= config.bank_limit_deg + config.bank_tolerance_deg),
        ("load_factor_exceeded", not m["max_load_factor"] <= config.max_load_factor),
        ("airspeed_below_stall_margin", not stall_ok),
        ("trim_failed", not tp.success),
    ]
    reasons = [name for name, bad in checks if bad]
    return FlightResult(config.aircraft, termination, termination == "goal", **m,
                        energy_used_j=float(energy_j), planned_min_clearance_m=planned_clear,
                        flown_feasible=not reasons, flown_reasons=reasons,
                        crash_xyz_m=tuple(float(v) for v in crash_xyz), trim=tp, **series)
