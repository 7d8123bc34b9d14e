"""MIL-F-8785C Dryden turbulence keyed to the height above the terrain under the aircraft.

JSBSim's own MIL-spec model (``atmosphere/turb-type`` 3) reads its scale lengths and
intensities at the altitude above *sea level*, so over any terrain above ~600 m it flies the
high-altitude form (L = 1750 ft, sigma ~2.1 m/s in light turbulence) even 50 m above the ground.
The spec defines its low-altitude model on the height above the *ground*; this module does that
and the flight loop injects the gust velocity through ``atmosphere/gust-{north,east,down}-fps``
with JSBSim's own turbulence off.

Spec (h in ft above the ground, clamped to >= 10 ft, the model's lower end; W20 = wind at 20 ft):

* h <= 1000 ft: sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4;
  L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2; u along the mean wind, v across, w down.
* h >= 2000 ft: sigma from the probability-of-exceedance table (Fig. 7), L = 1750 ft, isotropic.
* between: sigma and L linear from their 1000 ft values to their 2000 ft values.

Light / moderate / severe are W20 = 15 / 30 / 45 kt and exceedance 1e-2 / 1e-3 / 1e-5.

Each component is an exact discrete first-order Gauss-Markov process at the autopilot rate:
a = exp(-V dt / T), z <- a z + sqrt(1 - a^2) n, gust = sigma(h) z with z of unit variance, so the
gust has the spec's sigma at the current height at once (the terrain changes h quickly) and the
correlation exp(-V tau / T) for any dt.  For u, T = L_u: Dryden's u spectrum exactly.  Dryden's
v and w spectra are second order, sigma^2 (L / pi) (1 + 3 (L W)^2) / (1 + (L W)^2)^2 (W the spatial
frequency), with integral scale L / 2; the first-order process with T = L / 2 has the same sigma,
the same integral scale and zero-frequency level (the slow gusts that make the height and track
errors the allowance covers) and 4/3 of Dryden's level at high frequencies (which the airframe
filters); with T = L it would have twice the slow power (measured: light turbulence at 600 m
AGL then gave a 44 m p95 vertical error).  Lost against JSBSim's model: its turbulence angular
rates p, q, r (the gust gradients over the span, ~3 m for the Aerosonde, small against scale
lengths of 15-530 m); their share of the bank excursions is not in the measured bank guard.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from flightcheck.properties import FT_M

KT_MPS = 1852.0 / 3600.0
#: level -> wind speed at 20 ft (kt) and the exceedance-table row's sigma (ft/s) at TABLE_ALT_FT
W20_KT = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
TABLE_ALT_FT = (500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0,
                75000.0, 80000.0)
SIGMA_TABLE_FPS = {
    "light": (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),        # 1e-2
    "moderate": (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),   # 1e-3
    "severe": (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),  # 1e-5
}
LOW_FT, HIGH_FT, MIN_FT = 1000.0, 2000.0, 10.0
HIGH_SCALE_FT = 1750.0
NOISE_BLOCK = 4096          # normal draws made at once (x 3 components)


def w20_mps(level: str) -> float:
    """The spec's wind at 20 ft of ``level`` (:data:`W20_KT`) in m/s: the one conversion both
    turbulence models use (flightcheck.wind gives it to JSBSim's)."""
    return W20_KT[level] * KT_MPS


_TABLE_ALT = np.array(TABLE_ALT_FT)
_TABLE_SIGMA = {level: np.array(row) for level, row in SIGMA_TABLE_FPS.items()}


@nb.njit(cache=True)
def _table_sigma_fps(alt, sig, h_ft):
    """The exceedance table's sigma at h (linear, end values outside)."""
    if h_ft <= alt[0]:
        return sig[0]
    i = np.searchsorted(alt, h_ft, side="right")
    if i >= len(alt):
        return sig[-1]
    f = (h_ft - alt[i - 1]) / (alt[i] - alt[i - 1])
    return sig[i - 1] + f * (sig[i] - sig[i - 1])


@nb.njit(cache=True)
def _low_fps_ft(w20_fps, h_ft):
    """(sigma_u = sigma_v, sigma_w, L_u = L_v, L_w) of the low-altitude form, ft/s and ft."""
    k = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * w20_fps
    return sigma_w / k ** 0.4, sigma_w, h_ft / k ** 1.2, h_ft


@nb.njit(cache=True)
def _scales_ft(w20, sig, h_agl_m):
    """(sigma_u = sigma_v, sigma_w, L_u = L_v, L_w) in ft/s and ft at ``h_agl_m`` of a level with
    W20 ``w20`` (ft/s) and exceedance-table row ``sig``."""
    h = h_agl_m / FT_M
    h = MIN_FT if h < MIN_FT else h
    if h <= LOW_FT:
        return _low_fps_ft(w20, h)
    high_sigma = _table_sigma_fps(_TABLE_ALT, sig, h if h > HIGH_FT else HIGH_FT)
    if h >= HIGH_FT:
        return high_sigma, high_sigma, HIGH_SCALE_FT, HIGH_SCALE_FT
    f = (h - LOW_FT) / (HIGH_FT - LOW_FT)
    su0, sw0, lu0, lw0 = _low_fps_ft(w20, LOW_FT)
    return (su0 + f * (high_sigma - su0), sw0 + f * (high_sigma - sw0),
            lu0 + f * (HIGH_SCALE_FT - lu0), lw0 + f * (HIGH_SCALE_FT - lw0))


def scales(level: str, h_agl_m: float) -> tuple[float, float, float, float, float, float]:
    """(sigma_u, sigma_v, sigma_w) in m/s and (L_u, L_v, L_w) in m at ``h_agl_m`` above the
    ground (clamped to >= 10 ft); "none": zero sigmas (scale lengths 1 m)."""
    if level == "none":
        return 0.0, 0.0, 0.0, 1.0, 1.0, 1.0
    su, sw, lu, lw = _scales_ft(w20_mps(level) / FT_M, _TABLE_SIGMA[level], float(h_agl_m))
    return su * FT_M, su * FT_M, sw * FT_M, lu * FT_M, lu * FT_M, lw * FT_M


@nb.njit(cache=True)
def _gust_step(z, n, w20, sig, c, s, dt_s, h_agl_m, airspeed_mps):
    """Advance the unit state ``z`` (3,) in place by the draws ``n`` (3,); the gust (north, east,
    down) m/s for the level of W20 ``w20`` (ft/s; 0: none) and table row ``sig``."""
    if w20 > 0.0:
        su, sw, lu, lw = _scales_ft(w20, sig, h_agl_m)
        su, sv, sw, lu, lv, lw = su * FT_M, su * FT_M, sw * FT_M, lu * FT_M, lu * FT_M, lw * FT_M
    else:
        su = sv = sw = 0.0
        lu = lv = lw = 1.0
    vdt = (1.0 if airspeed_mps < 1.0 else airspeed_mps) * dt_s
    au, av, aw = math.exp(-vdt / lu), math.exp(-2.0 * vdt / lv), math.exp(-2.0 * vdt / lw)   # T = L_u, L_v / 2, L_w / 2
    z[0] = au * z[0] + math.sqrt(1.0 - au * au) * n[0]
    z[1] = av * z[1] + math.sqrt(1.0 - av * av) * n[1]
    z[2] = aw * z[2] + math.sqrt(1.0 - aw * aw) * n[2]
    u, v = su * z[0], sv * z[1]
    return u * c - v * s, u * s + v * c, sw * z[2]


class DrydenGusts:
    """The gust velocity of one flight, stepped every ``dt_s``: ``step(h_agl_m, airspeed_mps)``
    -> (north, east, down) m/s.  u blows along the mean wind (towards ``from_deg`` + 180), v
    to its right, w down.  Normal draws come from ``rng`` in blocks of :data:`NOISE_BLOCK`; the
    state starts from its stationary distribution (turbulent from t = 0).  The update is a
    numba kernel (interpreted it was ~6 % of a turbulent flight's loop)."""

    def __init__(self, level: str, from_deg: float, dt_s: float, rng: np.random.Generator):
        towards = math.radians(from_deg) + math.pi
        self.level, self.dt_s, self.rng = level, dt_s, rng
        self._w20_fps = 0.0 if level == "none" else w20_mps(level) / FT_M
        self._sig = _TABLE_SIGMA["light" if level == "none" else level]
        self.c, self.s = math.cos(towards), math.sin(towards)
        self._noise, self._i = np.zeros((0, 3)), 0
        self.z = self._draw().copy()

    def _draw(self) -> np.ndarray:
        if self._i == len(self._noise):
            self._noise, self._i = self.rng.standard_normal((NOISE_BLOCK, 3)), 0
        self._i += 1
        return self._noise[self._i - 1]

    def step(self, h_agl_m: float, airspeed_mps: float) -> tuple[float, float, float]:
        return _gust_step(self.z, self._draw(), self._w20_fps, self._sig, self.c, self.s, self.dt_s,
                          h_agl_m, airspeed_mps)


def gusts_for(wind, dt_s: float) -> DrydenGusts | None:
    """The gust source of a :class:`flightcheck.wind.WindCondition` (None: calm, or JSBSim's
    own model), its generator made from the condition's seed."""
    if wind is None or not wind.turbulent or wind.model != "agl":
        return None
    return DrydenGusts(wind.turbulence, wind.from_deg, dt_s, np.random.default_rng(wind.seed))
