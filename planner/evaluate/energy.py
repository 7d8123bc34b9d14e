"""Predicted energy of a planned path: a power model of the aircraft, flown along the track in wind.

The aircraft flies the track at its cruise airspeed V.  Along each segment of the dense track
(horizontal length ds, slope dz/ds, direction t) the declared mean wind w sets the ground speed
Vg = w.t + sqrt((V cos g)^2 - (w x t)^2) and the air-relative path angle g (sin g = Vg slope / V,
solved by fixed-point iteration from the calm angle); the time is ds / Vg.  The power drawn from
the battery (or the fuel's heating value per second) is the model's:

    P = level(rho) + climb(g) + turn(bank),  level(rho) = a rho + b / rho,

with ``rho`` the ISA density at the segment's height (parasite power grows with rho, induced power
with 1/rho at a fixed true airspeed), ``climb`` the extra power of a path angle and ``turn`` of a
coordinated bank (tan bank = V Vg kappa / g0, kappa the track's horizontal curvature), each
interpolated in a table measured by trimming the JSBSim model (:mod:`flightcheck.power`; the
planner never trims).  Below the idle descent the power is 0 (it is never negative).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

G0_MPS2 = 9.80665
#: fixed-point iterations of the ground speed and air-relative path angle in wind: 3 leave the
#: ground speed within 3e-4 (relative) and the angle within 1.2e-4 rad of the converged values
#: (measured on 10,000 segments of slope sd 0.1 in 5 m/s from every direction; 4: 4e-5, 1.6e-5)
ITERATIONS = 3


def isa_density_kgm3(h_m):
    """ISA troposphere density at geopotential height ``h_m`` (m), kg/m^3."""
    return 1.225 * (1.0 - 2.25577e-5 * np.asarray(h_m, float)) ** 4.25588


@dataclass(frozen=True)
class PowerModel:
    """Battery (or fuel) power of steady flight at ``speed_mps`` (W), measured by trimming.

    ``gamma_rad`` (k,) ascending with ``climb_w`` (k,): extra power over level flight at that
    path angle (at density ``rho_ref_kgm3``; 0 at gamma 0); ``bank_rad`` (m,) ascending from 0
    with ``turn_w`` (m,): extra power of a level coordinated turn at that bank;
    ``level_a``, ``level_b``: level power ``a rho + b / rho``.
    """

    speed_mps: float
    gamma_rad: tuple
    climb_w: tuple
    bank_rad: tuple
    turn_w: tuple
    level_a: float
    level_b: float
    rho_ref_kgm3: float

    def __post_init__(self):
        for g, p in ((self.gamma_rad, self.climb_w), (self.bank_rad, self.turn_w)):
            if len(g) != len(p) or len(g) < 2 or np.any(np.diff(g) <= 0):
                raise ValueError("PowerModel: angle tables must be ascending, with one power per angle")
        if not (self.speed_mps > 0 and self.rho_ref_kgm3 > 0):
            raise ValueError("PowerModel: speed_mps and rho_ref_kgm3 must be > 0")

    def power_w(self, gamma_rad, bank_rad, rho_kgm3):
        """Power at air-relative path angle, bank and density (arrays broadcast), >= 0."""
        rho = np.asarray(rho_kgm3, float)
        return self.power_at(gamma_rad, np.tan(bank_rad) ** 2, self.level_a * rho + self.level_b / rho)

    def power_at(self, gamma_rad, tan2_bank, level_w):
        """:meth:`power_w` from tan^2(bank) and the level power: a turn's extra (induced) power
        grows with n^2 - 1 = tan^2(bank), and is interpolated in it."""
        t2 = np.tan(np.asarray(self.bank_rad)) ** 2
        p = level_w + np.interp(gamma_rad, self.gamma_rad, self.climb_w) + np.interp(tan2_bank, t2, self.turn_w)
        return np.maximum(p, 0.0)


def _geometry(tracks_xyz_m):
    """Per segment of ``tracks_xyz_m`` (..., n, 3) -> (..., n - 1) each: horizontal length,
    direction (east, north), slope, horizontal curvature (the mean of the turns at its two ends
    over the half-lengths around them) and mid height.  Segments without horizontal length take
    no time."""
    p = np.asarray(tracks_xyz_m, float)
    d = np.diff(p, axis=-2)
    ds = np.hypot(d[..., 0], d[..., 1])
    safe = np.maximum(ds, 1e-9)
    tx, ty, slope = d[..., 0] / safe, d[..., 1] / safe, d[..., 2] / safe
    turn = (np.diff(np.arctan2(tx, ty), axis=-1) + math.pi) % (2.0 * math.pi) - math.pi   # at inner vertices
    kappa_v = turn / np.maximum(0.5 * (ds[..., 1:] + ds[..., :-1]), 1e-9)
    kappa = np.zeros_like(ds)
    kappa[..., :-1] += 0.5 * kappa_v
    kappa[..., 1:] += 0.5 * kappa_v
    return ds, tx, ty, slope, kappa, 0.5 * (p[..., 1:, 2] + p[..., :-1, 2])


def _ground_speed(speed_mps, along, cross, slope, iterations: int = ITERATIONS):
    """(ground speed, air-relative path angle) on segments of ``slope`` with the wind's ``along``
    and ``cross`` track components: Vg = along + sqrt((V cos g)^2 - cross^2), sin g = Vg slope / V
    by fixed-point iteration from the calm angle."""
    sin2 = slope * slope / (1.0 + slope * slope)            # sin^2 of the calm angle
    v2, c2 = speed_mps * speed_mps, cross * cross
    for _ in range(iterations):                              # (V cos g)^2 = V^2 (1 - sin^2 g)
        vg = along + np.sqrt(np.maximum(v2 * (1.0 - sin2) - c2, 1e-6))
        sin2 = np.minimum((vg * slope / speed_mps) ** 2, 1.0)
    return np.maximum(vg, 1e-3), np.arcsin(np.clip(vg * slope / speed_mps, -1.0, 1.0))


def segment_times(track_xyz_m, speed_mps: float, wind_en_mps=(0.0, 0.0)):
    """(air-relative path angle, bank, time, height) of every segment of ``track_xyz_m``
    (..., n, 3) -> (..., n - 1) each, flown at airspeed ``speed_mps`` in the horizontal wind
    ``wind_en_mps`` (east, north; the velocity of the air)."""
    ds, tx, ty, slope, kappa, z = _geometry(track_xyz_m)
    wx, wy = float(wind_en_mps[0]), float(wind_en_mps[1])
    vg, gamma = _ground_speed(speed_mps, wx * tx + wy * ty, wx * ty - wy * tx, slope)
    return gamma, np.arctan(speed_mps * vg * np.abs(kappa) / G0_MPS2), ds / vg, z


def until_capture(track_xyz_m, capture_radius_m: float) -> np.ndarray:
    """The track up to where it comes within ``capture_radius_m`` (horizontally) of its end for
    the last time, where a flight that captures the goal ends (the crossing point interpolated):
    the flight check captures on the final approach only, so a whole mission whose loiter turn
    starts at its goal and ends there flies the turn (cut at its first pass, its prediction
    missed one loiter turn: 8-10 Wh of Jacksboro's 150-330 Wh)."""
    p = np.asarray(track_xyz_m, float)
    if capture_radius_m <= 0 or len(p) < 2:
        return p
    d = np.hypot(p[:, 0] - p[-1, 0], p[:, 1] - p[-1, 1])
    outside = np.flatnonzero(d > capture_radius_m)
    k = int(outside[-1]) + 1 if len(outside) else 0
    if k == 0:
        return p[:1].repeat(2, axis=0)
    a, b = d[k - 1], d[k]
    u = (a - capture_radius_m) / (a - b) if a > b else 1.0
    return np.vstack([p[:k], p[k - 1] + u * (p[k] - p[k - 1])])


def distinct(track_xyz_m) -> np.ndarray:
    """The track without points at the horizontal place of the one before (no heading there)."""
    p = np.asarray(track_xyz_m, float)
    keep = np.r_[True, np.hypot(*np.diff(p[:, :2], axis=0).T) > 1e-9]
    return p[keep]


def wind_cases(speed_range_mps=(0.0, 0.0), from_deg="any", n_speeds: int = 5, n_directions: int = 16) -> np.ndarray:
    """Steady winds ``(k, 2)`` (east, north velocity of the air) standing for a declared wind:
    speeds the midpoints of ``n_speeds`` equal bins of ``speed_range_mps`` (uniform), direction
    ``from_deg`` (degrees true it blows from) or, for "any", ``n_directions`` equally spaced.
    Calm: one case, (0, 0)."""
    lo, hi = (float(v) for v in speed_range_mps)
    speeds = lo + (hi - lo) * (np.arange(n_speeds) + 0.5) / n_speeds if hi > lo else np.array([lo])
    if not np.any(speeds > 0):
        return np.zeros((1, 2))
    dirs = np.arange(n_directions) * (2.0 * math.pi / n_directions) if from_deg == "any" else \
        np.array([math.radians(float(from_deg))])
    s, f = np.meshgrid(speeds, dirs, indexing="ij")      # blowing from f: towards f + 180 deg
    return np.c_[(-s * np.sin(f)).ravel(), (-s * np.cos(f)).ravel()]


def energy_and_time(tracks_xyz_m, model: PowerModel, winds=((0.0, 0.0),)) -> tuple[np.ndarray, np.ndarray]:
    """Mean energy (Wh) and flight time (s) over the steady ``winds`` (k, 2) of each track of
    ``tracks_xyz_m`` (..., n, 3) -> two (...) arrays."""
    energy, time_s = energy_per_wind(tracks_xyz_m, model, winds)
    return energy.mean(axis=0), time_s.mean(axis=0)


def energy_per_wind(tracks_xyz_m, model: PowerModel, winds=((0.0, 0.0),)) -> tuple[np.ndarray, np.ndarray]:
    """Energy (Wh) and flight time (s) of each track of ``tracks_xyz_m`` (..., n, 3) in each
    steady wind of ``winds`` (k, 2) -> two (k, ...) arrays.  The geometry and the density are
    worked out once; the winds are a leading axis of one array computation."""
    ds, tx, ty, slope, kappa, z = _geometry(tracks_xyz_m)
    rho = isa_density_kgm3(z)
    level = model.level_a * rho + model.level_b / rho
    w = np.asarray(winds, float).reshape((-1, 2) + (1,) * ds.ndim)
    wx, wy = w[:, 0], w[:, 1]
    v = model.speed_mps
    vg, gamma = _ground_speed(v, wx * tx + wy * ty, wx * ty - wy * tx, slope)
    tan2 = (v * vg * kappa / G0_MPS2) ** 2
    dt = ds / vg
    power = model.power_at(gamma, tan2, level)
    return np.sum(power * dt, axis=-1) / 3600.0, np.sum(dt, axis=-1)


def predict_energy_wh(track_xyz_m, model: PowerModel, wind_en_mps=(0.0, 0.0)) -> float:
    """Energy (Wh) to fly ``track_xyz_m`` (n, 3; x east, y north, z ASL) in a steady wind."""
    return float(energy_and_time(distinct(track_xyz_m), model, (wind_en_mps,))[0])


def predicted_wh(scenario, track_xyz_m, capture_radius_m: float) -> tuple[float, float]:
    """(calm, expected in the declared ``[wind]``) energy of one planned track of ``scenario``
    (Wh; NaN without a power model), flown until the goal is captured."""
    model = scenario.power_model
    if model is None:
        return math.nan, math.nan
    track = until_capture(track_xyz_m, capture_radius_m)
    w = scenario.wind
    return predict_energy_wh(track, model), predict_in_wind_wh(track, model, w.speed_range_mps, w.from_deg)


def predict_in_wind_wh(track_xyz_m, model: PowerModel, speed_range_mps=(0.0, 0.0), from_deg="any",
                       n_speeds: int = 5, n_directions: int = 16) -> float:
    """Expected energy (Wh) over a declared wind (:func:`wind_cases`): the mean of the
    steady-wind predictions."""
    winds = wind_cases(speed_range_mps, from_deg, n_speeds, n_directions)
    return float(energy_and_time(distinct(track_xyz_m), model, winds)[0])
