"""The navigation estimator: sensor errors (:mod:`flightcheck.sensors`) in, the state the
autopilot flies on out.

A complementary filter, written in error form: the estimate is the true state plus the filter's
error e.  Between corrections the filter propagates with the inertial increments (the IMU), taken
exact over one update (an accelerometer bias of 0.05 m/s^2 moves 1 mm in the 0.2 s between
fixes), so e changes only where a measurement corrects it or dead reckoning replaces it:

* horizontal position and velocity, at each GNSS fix: e <- e + k (m - e), m the fix's error
  (Gauss-Markov bias + noise + offset), k ``gains.position`` / ``gains.velocity``: the error is
  the fix error low-passed (a slow bias passes whole, white noise shrinks to sigma sqrt(k / (2 - k)));
* height: the same at every autopilot update from the barometer (bias + drift t + noise, gain
  dt / ``baro_time_s``), or at each fix from the GNSS (``height_source = "gnss"``);
* airspeed: the pitot's error (scale x V + noise) low-passed over ``airspeed_time_s``;
* roll, pitch, heading: the AHRS output, bias + noise, used as they are;
* during a GNSS outage (dead reckoning): ground velocity = estimated airspeed x cos(pitch) along
  the estimated heading + the wind estimate (the fixes' ground velocity minus that air velocity,
  low-passed over ``wind_time_s`` before the outage, then frozen); position integrates it.  On a
  straight leg in a steady wind a heading bias cancels (it is in the wind estimate too); turns and
  a wind that changes are what the dead-reckoned position drifts by.  The vertical channel stays
  on the barometer.

Errors not modelled: the IMU's own (see above), GNSS latency, multipath jumps, magnetic
disturbances of the heading.  One update is a numba kernel over a state and a parameter array
(< 1 us); normal draws come in blocks from the run's generator, as the turbulence's.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from flightcheck.sensors import NavigationModel

NOISE_BLOCK = 4096
#: normal draws per update: Gauss-Markov drives and white noise of position (3 + 3), velocity
#: (3 + 3), attitude (roll, pitch, heading: 3 + 3), then the baro's and the airspeed's noise
N_NOISE = 20
#: the state array: biases (position e/n/u, velocity e/n/u, roll/pitch/heading), per-flight
#: constants (baro bias, baro drift, airspeed scale), the estimator's errors, the wind estimate,
#: started flag, update count
STATE_NAMES = ("b_x", "b_y", "b_z", "b_vx", "b_vy", "b_vz", "b_phi", "b_theta", "b_psi",
               "baro_bias", "baro_drift", "airspeed_scale",
               "e_x", "e_y", "e_h", "e_vx", "e_vy", "e_vz", "e_v", "wind_x", "wind_y", "started", "count",
               "baro_corr")
PARAM_NAMES = ("dt", "a_pos", "q_pos_h", "q_pos_v", "n_pos_h", "n_pos_v", "a_vel", "q_vel_h", "q_vel_v",
               "n_vel_h", "n_vel_v", "a_att", "q_att_rp", "q_att_psi", "n_att_rp", "n_att_psi", "n_baro",
               "n_airspeed", "k_pos", "k_vel", "k_baro", "k_airspeed", "k_wind", "height_gnss",
               "off_x", "off_y", "off_z", "fix_every", "outage_from_s", "outage_to_s", "k_baro_gnss")


# Index constants of the two arrays (numba reads module-level ints as compile-time constants).
(_S_BX, _S_BY, _S_BZ, _S_BVX, _S_BVY, _S_BVZ, _S_BPHI, _S_BTHETA, _S_BPSI, _S_BARO_BIAS, _S_BARO_DRIFT,
 _S_SCALE, _S_EX, _S_EY, _S_EH, _S_EVX, _S_EVY, _S_EVZ, _S_EV, _S_WX, _S_WY, _S_STARTED, _S_COUNT,
 _S_BARO_CORR) = range(24)
(_P_DT, _P_A_POS, _P_Q_POS_H, _P_Q_POS_V, _P_N_POS_H, _P_N_POS_V, _P_A_VEL, _P_Q_VEL_H, _P_Q_VEL_V, _P_N_VEL_H,
 _P_N_VEL_V, _P_A_ATT, _P_Q_ATT_RP, _P_Q_ATT_PSI, _P_N_ATT_RP, _P_N_ATT_PSI, _P_N_BARO, _P_N_AIRSPEED, _P_K_POS,
 _P_K_VEL, _P_K_BARO, _P_K_AIRSPEED, _P_K_WIND, _P_HEIGHT_GNSS, _P_OFF_X, _P_OFF_Y, _P_OFF_Z, _P_FIX_EVERY,
 _P_OUTAGE_FROM, _P_OUTAGE_TO, _P_K_BARO_GNSS) = range(31)
assert len(STATE_NAMES) == 24 and len(PARAM_NAMES) == 31


@nb.njit(cache=True)
def _markov(b, a, q, n):
    return a * b + q * n


@nb.njit(cache=True)
def _nav_step(s, p, noise, i, t, x, y, h, vx, vy, vz, v, phi, theta, psi):
    """One update: advance the errors by ``noise[i]``; (x, y, h, vx, vy, vz, airspeed, roll,
    pitch) as the autopilot gets them."""
    n = noise[i]
    a, qh, qv = p[_P_A_POS], p[_P_Q_POS_H], p[_P_Q_POS_V]
    s[_S_BX], s[_S_BY], s[_S_BZ] = _markov(s[_S_BX], a, qh, n[0]), _markov(s[_S_BY], a, qh, n[1]), \
        _markov(s[_S_BZ], a, qv, n[2])
    a, qh, qv = p[_P_A_VEL], p[_P_Q_VEL_H], p[_P_Q_VEL_V]
    s[_S_BVX], s[_S_BVY], s[_S_BVZ] = _markov(s[_S_BVX], a, qh, n[6]), _markov(s[_S_BVY], a, qh, n[7]), \
        _markov(s[_S_BVZ], a, qv, n[8])
    a, qh, qv = p[_P_A_ATT], p[_P_Q_ATT_RP], p[_P_Q_ATT_PSI]
    s[_S_BPHI], s[_S_BTHETA], s[_S_BPSI] = _markov(s[_S_BPHI], a, qh, n[12]), _markov(s[_S_BTHETA], a, qh, n[13]), \
        _markov(s[_S_BPSI], a, qv, n[14])
    e_phi = s[_S_BPHI] + p[_P_N_ATT_RP] * n[15]
    e_theta = s[_S_BTHETA] + p[_P_N_ATT_RP] * n[16]
    e_psi = s[_S_BPSI] + p[_P_N_ATT_PSI] * n[17]
    baro = s[_S_BARO_BIAS] + s[_S_BARO_DRIFT] * t + p[_P_N_BARO] * n[18] + p[_P_OFF_Z]
    pitot = s[_S_SCALE] * v + p[_P_N_AIRSPEED] * n[19]
    k = int(s[_S_COUNT])
    fix = k % int(p[_P_FIX_EVERY]) == 0
    outage = p[_P_OUTAGE_FROM] <= t < p[_P_OUTAGE_TO]
    s[_S_COUNT] = k + 1
    # this sample's GNSS errors (used at a fix): position, velocity
    gx = s[_S_BX] + p[_P_N_POS_H] * n[3] + p[_P_OFF_X]
    gy = s[_S_BY] + p[_P_N_POS_H] * n[4] + p[_P_OFF_Y]
    gz = s[_S_BZ] + p[_P_N_POS_V] * n[5] + p[_P_OFF_Z]
    gvx, gvy, gvz = s[_S_BVX] + p[_P_N_VEL_H] * n[9], s[_S_BVY] + p[_P_N_VEL_H] * n[10], s[_S_BVZ] + p[_P_N_VEL_V] * n[11]
    if s[_S_STARTED] == 0.0:            # converged at the start (the rest set by Navigator)
        s[_S_EV] = s[_S_SCALE] * v
    s[_S_EV] += p[_P_K_AIRSPEED] * (pitot - s[_S_EV])
    air = (v + s[_S_EV]) * math.cos(theta + e_theta)      # estimated horizontal air speed
    ax, ay = air * math.sin(psi + e_psi), air * math.cos(psi + e_psi)
    if outage and s[_S_STARTED] != 0.0:
        # dead reckoning: air velocity + the wind estimate; its error integrates into the position's
        s[_S_EVX], s[_S_EVY] = ax + s[_S_WX] - vx, ay + s[_S_WY] - vy
        s[_S_EX] += s[_S_EVX] * p[_P_DT]
        s[_S_EY] += s[_S_EVY] * p[_P_DT]
        s[_S_EH] += p[_P_K_BARO] * (baro - s[_S_BARO_CORR] - s[_S_EH])
    else:
        if p[_P_HEIGHT_GNSS] == 0.0:
            if fix:     # the baro's own error, estimated slowly against the GNSS height
                s[_S_BARO_CORR] += p[_P_K_BARO_GNSS] * (baro - gz - s[_S_BARO_CORR])
            s[_S_EH] += p[_P_K_BARO] * (baro - s[_S_BARO_CORR] - s[_S_EH])
        if fix:
            s[_S_EX] += p[_P_K_POS] * (gx - s[_S_EX])
            s[_S_EY] += p[_P_K_POS] * (gy - s[_S_EY])
            s[_S_EVX] += p[_P_K_VEL] * (gvx - s[_S_EVX])
            s[_S_EVY] += p[_P_K_VEL] * (gvy - s[_S_EVY])
            s[_S_EVZ] += p[_P_K_VEL] * (gvz - s[_S_EVZ])
            if p[_P_HEIGHT_GNSS] > 0.0:
                s[_S_EH] += p[_P_K_POS] * (gz - s[_S_EH])
            wx, wy = vx + gvx - ax, vy + gvy - ay           # the fix's ground velocity - air velocity
            if s[_S_STARTED] == 0.0:
                s[_S_WX], s[_S_WY] = wx, wy
            else:
                s[_S_WX] += p[_P_K_WIND] * (wx - s[_S_WX])
                s[_S_WY] += p[_P_K_WIND] * (wy - s[_S_WY])
    s[_S_STARTED] = 1.0
    return (x + s[_S_EX], y + s[_S_EY], h + s[_S_EH], vx + s[_S_EVX], vy + s[_S_EVY], vz + s[_S_EVZ], v + s[_S_EV],
            phi + e_phi, theta + e_theta)


def _params(model: NavigationModel, dt_s: float) -> np.ndarray:
    e, g = model.errors, model.gains

    def gm(sigma, tau):
        a = math.exp(-dt_s / tau)
        return a, sigma * math.sqrt(1.0 - a * a)

    a_pos, q_pos_h = gm(e.position_bias_m[0], e.position_tau_s)
    a_vel, q_vel_h = gm(e.velocity_bias_mps[0], e.velocity_tau_s)
    a_att, q_att_rp = gm(e.attitude_bias_rad[0], e.attitude_tau_s)
    fix_every = max(1, round(1.0 / (dt_s * e.gnss_hz)))
    values = dict(dt=dt_s, a_pos=a_pos, q_pos_h=q_pos_h, q_pos_v=gm(e.position_bias_m[1], e.position_tau_s)[1],
                  n_pos_h=e.position_noise_m[0], n_pos_v=e.position_noise_m[1], a_vel=a_vel, q_vel_h=q_vel_h,
                  q_vel_v=gm(e.velocity_bias_mps[1], e.velocity_tau_s)[1], n_vel_h=e.velocity_noise_mps[0],
                  n_vel_v=e.velocity_noise_mps[1], a_att=a_att, q_att_rp=q_att_rp,
                  q_att_psi=gm(e.attitude_bias_rad[1], e.attitude_tau_s)[1], n_att_rp=e.attitude_noise_rad[0],
                  n_att_psi=e.attitude_noise_rad[1], n_baro=e.baro_noise_m, n_airspeed=e.airspeed_noise_mps,
                  k_pos=g.position, k_vel=g.velocity, k_baro=min(1.0, dt_s / g.baro_time_s),
                  k_airspeed=min(1.0, dt_s / g.airspeed_time_s), k_wind=min(1.0, fix_every * dt_s / g.wind_time_s),
                  height_gnss=1.0 if e.height_source == "gnss" else 0.0, off_x=e.offset_m[0], off_y=e.offset_m[1],
                  off_z=e.offset_m[2], fix_every=float(fix_every), outage_from_s=model.outage_start_s,
                  outage_to_s=model.outage_start_s + model.outage_s,
                  k_baro_gnss=min(1.0, fix_every * dt_s / g.baro_gnss_time_s))
    return np.array([values[name] for name in PARAM_NAMES], dtype=float)


def sensor_rng(seed: int) -> np.random.Generator:
    """The sensor errors' generator of a run with (turbulence) seed ``seed``: a child stream of the
    same seed, so the turbulence's own draws (``default_rng(seed)``) are the same with or without
    sensor errors."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))


class Navigator:
    """The estimator of one flight, updated at the autopilot rate (every ``dt_s``):
    ``step(t, x, y, h, vx, vy, vz, airspeed, phi, theta, psi)`` with the true state (m, m/s, rad;
    x east, y north, vz up, psi the true heading) -> the estimated (x, y, h, vx, vy, vz, airspeed,
    phi, theta).  The biases start from their stationary distribution, the per-flight constants
    drawn once, all from ``rng``."""

    def __init__(self, model: NavigationModel, dt_s: float, rng: np.random.Generator):
        e = model.errors
        self.model, self.rng, self.params = model, rng, _params(model, dt_s)
        self.state = np.zeros(len(STATE_NAMES))
        sigma = np.array([*e.position_bias_m[:1] * 2, e.position_bias_m[1], *e.velocity_bias_mps[:1] * 2,
                          e.velocity_bias_mps[1], *e.attitude_bias_rad[:1] * 2, e.attitude_bias_rad[1],
                          e.baro_bias_m, e.baro_drift_mps, e.airspeed_scale])
        s = self.state
        s[:12] = sigma * rng.standard_normal(12)
        # converged at the start: the filter holds the sensors' errors
        off = e.offset_m
        s[_S_EX], s[_S_EY], s[_S_EVX], s[_S_EVY], s[_S_EVZ] = s[_S_BX] + off[0], s[_S_BY] + off[1], s[_S_BVX], \
            s[_S_BVY], s[_S_BVZ]
        s[_S_EH] = (s[_S_BZ] if e.height_source == "gnss" else s[_S_BARO_BIAS]) + off[2]
        self._noise, self._i = np.zeros((0, N_NOISE)), 0

    @property
    def position_error_m(self) -> tuple[float, float, float]:
        """The estimate's error now (east, north, up), m."""
        return float(self.state[_S_EX]), float(self.state[_S_EY]), float(self.state[_S_EH])

    def step(self, t, x, y, h, vx, vy, vz, v, phi, theta, psi):
        i = self._i
        if i == len(self._noise):
            self._noise, i = self.rng.standard_normal((NOISE_BLOCK, N_NOISE)), 0
        self._i = i + 1
        return _nav_step(self.state, self.params, self._noise, i, t, x, y, h, vx, vy, vz, v, phi, theta, psi)


def navigator_for(model: NavigationModel | None, dt_s: float, seed: int) -> Navigator | None:
    """The estimator of a flight with ``model`` (None or ideal: none, the autopilot reads the
    true state) and run seed ``seed``."""
    if model is None or model.ideal:
        return None
    return Navigator(model, dt_s, sensor_rng(seed))
