"""Path-following autopilot: L1 guidance along the sampled curve with curvature feed-forward,
inverse-dynamics attitude loops, and a total-energy (TECS) height/airspeed controller.  Pure
Python on floats; every gain and clamp is a named field of `AutopilotGains` with its reason.

Guidance (lateral).  Park, Deyst & How (2004) as in ArduPlane: the lateral acceleration
is K V^2 / L1 sin(eta) with L1 = zeta T V / pi and K = 4 zeta^2, which makes the
linearised cross-track error a second-order system of period T and damping zeta.  eta is
taken against the planned curve itself (heading error to the local tangent plus
asin(cross-track / L1)), and the curve's own centripetal acceleration Vg^2 kappa is fed
forward from a point roll_lead_s ahead (kappa its mean over curvature_window_s of flight
around that point), at the *ground* speed Vg (a tailwind turn over the ground needs more
bank).  Bank command atan(a / g), clipped at the limit.

Attitude loops.  Each axis is written as the angular acceleration wanted, then divided by
the control effectiveness measured on the trimmed model (`model.control_derivatives`), so
one design serves the Aerosonde and the c172p: roll pdot = w_r^2 (phi_c - phi) - (2 z w_r +
L_p) p + integral; pitch qdot = w_p^2 (theta_c - theta) - (2 z w_p + M_q)(q - q_turn) -
M_alpha (alpha_c - alpha_trim) + integral; yaw rdot = N_beta beta - k_d (r - r_turn).  Gains
are scheduled with dynamic pressure (V_trim / V)^2.  Every integrator stops integrating while
its output is saturated in the direction the error pushes (conditional anti-windup): an
S-turn at 34 m/s ground speed saturated the aileron and overshot a 40 deg bank to 50 deg.

Height and airspeed (Lambregts' total energy control).  Rates are per unit weight, in m/s:
the total energy rate is hdot + V Vdot / g, its distribution (balance) hdot - V Vdot / g.
* The climb-rate demand is the path slope times the ground speed along it (in a tailwind the
  air-relative path angle needed is steeper by Vg / V) plus the height error over
  height_time_s and its integral.  The demanded airspeed change is speed_gain (V_c - V).
* Throttle <- total energy rate: the thrust that the demanded energy rate needs (feed-forward
  through the measured thrust effectiveness) plus PI on the energy-rate error, so updrafts and
  tailwind gusts are absorbed by the throttle, not by a height error.
* Pitch <- energy balance: the air-relative path angle the climb-rate demand needs, plus PI
  on the balance-rate error weighted towards height (speed_weight < 1): height has priority
  because terrain clearance and the ceiling are what the verdict judges, airspeed only has to
  stay inside its band.  When the throttle saturates (idle in an updraft, full in a downdraft)
  pitch keeps the height and the airspeed absorbs the energy; the path-angle command may then
  dive beyond the calm-air idle descent (dive_factor) until the airspeed reaches
  overspeed_ratio V_c, or climb beyond the full-throttle climb (zoom_factor) while the climb
  command falls to the idle descent as the airspeed falls to underspeed_ratio V_c.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from flightcheck.track import PathTrack, wrap_pi

__all__ = ["Autopilot", "AutopilotGains", "ControlDerivatives", "PathTrack", "wrap_pi", "G"]

G = 9.80665
_HALF_PI = 0.5 * math.pi
# Clamps in the step are conditional expressions, not min(max(...)): each builtin call costs about
# 0.1 us and a step made ~35 of them.  Same value (lo <= hi; a NaN passes through either way).


@dataclass(frozen=True)
class ControlDerivatives:
    """Measured at a trim point; angular in rad/s^2 per unit (normalised command or rad, rad/s)."""

    b_aileron: float      # dpdot / d(aileron cmd)
    l_p: float            # dpdot / dp
    b_elevator: float     # dqdot / d(elevator cmd)
    m_q: float            # dqdot / dq
    m_alpha: float        # dqdot / dalpha
    b_rudder: float       # drdot / d(rudder cmd)
    n_r: float            # drdot / dr
    n_beta: float         # drdot / dbeta
    b_throttle: float     # dudot / d(throttle), m/s^2


@dataclass(frozen=True)
class AutopilotGains:
    """Everything the control laws need; the trim and envelope first, then the gains."""

    trim_airspeed_mps: float
    trim_alpha_rad: float
    trim_theta_rad: float
    trim_gamma_rad: float
    trim_throttle: float
    trim_elevator: float
    trim_aileron: float
    trim_rudder: float
    derivs: ControlDerivatives
    bank_limit_rad: float
    max_climb_rad: float
    max_descent_rad: float
    # ArduPlane 17-20 s; ours shorter.  Calm missions (four worst built-in candidates): 0.23-0.34 m
    # RMS off the legs (turns, pitch-overs) at 15 s, 0.16-0.25 at 12, 0.12-0.19 at 10; light turbulence
    # (bench_dispersion) banked 36.9 / 38.7 / 39.9 / 41.2 deg at 15 / 13 / 12 / 10 s (limit 40,
    # 3 of 60 flights over it at 10 s); 13 s: cross-track p95 5.2 -> 4.6 m, moderate 38.9 deg.
    l1_period_s: float = 13.0
    l1_damping: float = 0.75         # ArduPlane's default
    roll_lead_s: float = 0.4         # curvature read ahead by the roll response time
    # The curvature feed-forward is the mean over this much flight around the lead point (0: the
    # point's own).  A bend flown as short legs (40-55 m) with a fillet at each waypoint is a train
    # of curvature pulses: the point value rolled 0 -> 20 -> 0 deg every 2 s, and in light
    # turbulence gusts on top of a pulse reached 40.0 deg (Jacksboro J, run 10).  1.5 s (~40 m)
    # spans a pulse and its gap: that run 30.5 deg, calm peaks 23.6-23.9 -> 18.5-22.4 deg on the
    # built-ins, calm cross-track RMS within +-0.02 m (2.5 s: 33.1 deg on that run).
    curvature_window_s: float = 1.5
    roll_zeta: float = 0.8
    bank_guard_rad: float = math.radians(6.0)  # commands stop inside the limit: gusts roll 5-6 deg (light)
    roll_integral_gain: float = 0.3  # fraction of w_r^2 per rad s: trims the aileron in long turns
    roll_integral_max_rad_s: float = 0.2
    pitch_omega: float = 5.0         # rad/s, a quarter of the 20 rad/s servo bandwidth
    pitch_zeta: float = 0.8
    pitch_integral_gain: float = 0.5  # fraction of w_p^2 per rad s: the elevator a turn needs
    pitch_integral_max_rad_s: float = 0.3
    height_time_s: float = 1.5       # height error -> climb rate; tuned on light/moderate gusts (4 s: 4x the RMS)
    height_integral_s: float = 20.0  # removes steady height errors (a steady vertical wind)
    height_integral_max_m_s: float = 200.0
    climb_rate_gain: float = 3.0     # balance-rate error -> path angle: answers a gust's hdot at once
    balance_integral_per_s: float = 0.1
    balance_integral_max_rad: float = 0.1
    speed_weight: float = 0.1        # 0: pitch holds height only; 1: height and speed alike
    speed_gain: float = 0.4          # 1/s: airspeed error -> acceleration wanted
    speed_rate_max_mps2: float = 1.5  # the speed demand's rate; a gust's speed error is not chased
    energy_rate_gain: float = 0.5    # of the energy-rate error, put on the throttle at once
    energy_integral_per_s: float = 0.1
    energy_integral_max_mps: float = 3.0  # m/s of climb rate, ~the full-throttle climb rate
    vdot_filter_s: float = 0.3       # low-pass on the differentiated airspeed (turbulence)
    # x the idle descent angle (7 deg for the Aerosonde): pitch may dive while the speed allows.  At
    # 2 an updraft at idle throttle lifted Jacksboro candidates 25-40 m above the path with the
    # airspeed still at 27-29 m/s (overspeed at 33.75).  Candidate F's run 0 there: vertical RMS
    # 2.6 / 1.3 / 0.9 m at 2 / 3 / 4; the 24 worst of the 200 light-turbulence runs: RMS above 3 m
    # on 16 at 2, 10 at 4 (the rest downdrafts in full-throttle climbs: wind.GUST_CLIMB_RESERVE_SIGMA).
    dive_factor: float = 4.0
    zoom_factor: float = 1.5         # x the full-throttle climb angle: may climb while speed allows
    overspeed_ratio: float = 1.35    # V / V_c where the dive is limited to the idle descent
    underspeed_ratio: float = 0.75   # V / V_c where the climb command is cut back

    @property
    def roll_omega(self) -> float:
        # Critically damped with the airframe's own roll damping where that is fast, 4-10 rad/s.
        return min(max(-self.derivs.l_p / (2.0 * self.roll_zeta), 4.0), 10.0)


def _integrate(i: float, rate: float, dt: float, limit: float, pushing: float) -> float:
    """Anti-windup integration: hold `i` while the output is saturated (`pushing` = +1 at its
    upper limit, -1 at the lower, 0 free) in the direction `rate` would drive it further."""
    if pushing * rate > 0.0:
        return i
    v = i + rate * dt
    return -limit if v < -limit else (limit if v > limit else v)


def _saturation(value: float, lo: float, hi: float, sign: float) -> float:
    """+1 / -1 if a command is at its upper / lower limit, in the direction of its effect."""
    return sign if value >= hi else (-sign if value <= lo else 0.0)


class Autopilot:
    """Stateful controller: call `step` at a fixed rate with the measured state."""

    def __init__(self, track: PathTrack, gains: AutopilotGains, cruise_speed_mps: float):
        self.track, self.g, self.v_cmd = track, gains, cruise_speed_mps
        self.k = 0
        self.i_roll = self.i_pitch = self.i_height = self.i_energy = self.i_balance = 0.0
        self.sat_roll = self.sat_pitch = self.sat_throttle = self.sat_gamma = 0.0
        self.v_prev, self.vdot = None, 0.0
        self.xtrack = self.vertical_err = self.along = self.line_xtrack = 0.0
        # Products of gains only, formed once (in the order the laws multiply them, so every
        # command is the same number as when they were formed at each step).
        g, d = gains, gains.derivs
        self._l1_per_vg = g.l1_damping * g.l1_period_s
        self._l1_gain = 4.0 * g.l1_damping ** 2
        self._half_window_s = 0.5 * g.curvature_window_s     # x 0.5 is exact: the same half-window
        self._bank_cmd_max = g.bank_limit_rad - g.bank_guard_rad
        w = g.roll_omega
        self._roll_w2, self._roll_damp = w * w, max(2.0 * g.roll_zeta * w + d.l_p, 0.0)
        self._roll_ki, self._aileron_sign = g.roll_integral_gain * w * w, math.copysign(1.0, d.b_aileron)
        wp = g.pitch_omega
        self._pitch_w2, self._pitch_damp = wp * wp, max(2.0 * g.pitch_zeta * wp + d.m_q, 0.0)
        self._pitch_ki, self._elevator_sign = g.pitch_integral_gain * wp * wp, math.copysign(1.0, d.b_elevator)
        n_beta = max(d.n_beta, 0.0)
        wd = math.sqrt(2.0 * n_beta) if n_beta > 0 else 1.0
        self._n_beta, self._yaw_damp = n_beta, max(1.4 * wd + d.n_r, 0.0)

    def step(self, dt, x, y, z, vx, vy, vz, airspeed, phi, theta, p, q, r, alpha, beta):
        """One control update; returns (aileron, elevator, rudder, throttle) commands.
        vx, vy, vz: ground velocity east, north, up (m/s); airspeed true (m/s)."""
        tr = self.track
        self.k, s, e = tr.project(x, y, self.k)
        heading_p, z_p, slope = tr.at(self.k, s)
        # Errors against the path itself (what is recorded and judged); the lateral guidance
        # steers onto the end segments' extensions (e, `line_xtrack`): past the goal it flies on.
        self.xtrack, self.vertical_err, self.along = tr.offset(s, e), z - z_p, tr.clamp(s)
        self.line_xtrack = e
        v = 1.0 if airspeed < 1.0 else airspeed
        sched = (self.g.trim_airspeed_mps / v) ** 2
        f = dt / self.g.vdot_filter_s
        self.vdot += (((v - self.v_prev) / dt if self.v_prev is not None else 0.0) - self.vdot) \
            * (1.0 if f > 1.0 else f)
        self.v_prev = v
        aileron = self._roll(dt, s, e, heading_p, vx, vy, phi, p, sched)
        vg_along = vx * math.sin(heading_p) + vy * math.cos(heading_p)
        gamma_c, throttle = self._energy(dt, z_p - z, slope * vg_along, vz, v)
        elevator = self._pitch(dt, gamma_c, phi, theta, q, v, sched)
        rudder = self._yaw(phi, theta, r, beta, v, sched)
        return aileron, elevator, rudder, throttle

    def _roll(self, dt, s, e, heading_p, vx, vy, phi, p, sched):
        g = self.g
        vg = math.hypot(vx, vy)
        l1 = self._l1_per_vg * vg / math.pi
        l1 = 1.0 if l1 < 1.0 else l1
        r = e / l1
        eta = wrap_pi(heading_p - math.atan2(vx, vy)) - math.asin(-0.9 if r < -0.9 else (0.9 if r > 0.9 else r))
        eta = -_HALF_PI if eta < -_HALF_PI else (_HALF_PI if eta > _HALF_PI else eta)
        ahead = s + vg * g.roll_lead_s
        if self._half_window_s > 0.0:
            half = (vg if vg > 1.0 else 1.0) * self._half_window_s
            kappa = self.track.mean_curvature(ahead - half, ahead + half, self.k)
        else:
            kappa = self.track.curvature(ahead, self.k)
        a_lat = self._l1_gain * vg * vg / l1 * math.sin(eta) + vg * vg * kappa
        limit = self._bank_cmd_max
        phi_c = math.atan(a_lat / G)
        phi_c = -limit if phi_c < -limit else (limit if phi_c > limit else phi_c)
        err = phi_c - phi
        self.i_roll = _integrate(self.i_roll, err, dt, g.roll_integral_max_rad_s, self.sat_roll)
        pdot = self._roll_w2 * err - self._roll_damp * p + self._roll_ki * self.i_roll
        raw = g.trim_aileron + sched * pdot / g.derivs.b_aileron
        self.sat_roll = _saturation(raw, -1.0, 1.0, self._aileron_sign)
        return -1.0 if raw < -1.0 else (1.0 if raw > 1.0 else raw)

    def _energy(self, dt, dz, hdot_path, vz, v):
        """TECS: (air-relative path-angle command, throttle) from the height and speed errors."""
        g = self.g
        self.i_height = _integrate(self.i_height, dz, dt, g.height_integral_max_m_s, self.sat_gamma)
        hdot_dem = hdot_path + (dz + self.i_height / g.height_integral_s) / g.height_time_s
        vdot_dem, top = g.speed_gain * (self.v_cmd - v), g.speed_rate_max_mps2
        vdot_dem = -top if vdot_dem < -top else (top if vdot_dem > top else vdot_dem)
        kin_dem, kin = v * vdot_dem / G, v * self.vdot / G          # kinetic energy rates, m/s
        # Throttle: total energy rate, feed-forward of the demand plus PI on its error.
        e_err = (hdot_dem + kin_dem) - (vz + kin)
        self.i_energy = _integrate(self.i_energy, g.energy_integral_per_s * e_err, dt,
                                   g.energy_integral_max_mps, self.sat_throttle)
        e_dem = hdot_dem + kin_dem + g.energy_rate_gain * e_err + self.i_energy
        raw_thr = g.trim_throttle + G * (e_dem / v - math.sin(g.trim_gamma_rad)) / g.derivs.b_throttle
        self.sat_throttle = _saturation(raw_thr, 0.0, 1.0, 1.0)
        # Pitch: the path angle the climb-rate demand needs, plus PI on the balance-rate error.
        w_h, w_v = 2.0 - g.speed_weight, g.speed_weight
        b_err = (w_h * (hdot_dem - vz) - w_v * (kin_dem - kin)) / (2.0 * v)
        self.i_balance = _integrate(self.i_balance, g.balance_integral_per_s * b_err, dt,
                                    g.balance_integral_max_rad, self.sat_gamma)
        r = hdot_dem / v
        gamma_c = math.asin(-0.9 if r < -0.9 else (0.9 if r > 0.9 else r)) + g.climb_rate_gain * b_err + self.i_balance
        over = (v / self.v_cmd - 1.0) / (g.overspeed_ratio - 1.0)
        over = 0.0 if over < 0.0 else (1.0 if over > 1.0 else over)
        under = (1.0 - v / self.v_cmd) / (1.0 - g.underspeed_ratio)
        under = 0.0 if under < 0.0 else (1.0 if under > 1.0 else under)
        lo = g.max_descent_rad * (g.dive_factor - (g.dive_factor - 1.0) * over)
        hi = g.max_climb_rad * g.zoom_factor * (1.0 - under) + g.max_descent_rad * under
        self.sat_gamma = 1.0 if gamma_c >= hi else (-1.0 if gamma_c <= lo else 0.0)
        return (lo if gamma_c < lo else (hi if gamma_c > hi else gamma_c),
                0.0 if raw_thr < 0.0 else (1.0 if raw_thr > 1.0 else raw_thr))

    def _pitch(self, dt, gamma_c, phi, theta, q, v, sched):
        g = self.g
        c = math.cos(phi)
        n_c = math.cos(gamma_c) / (0.5 if c < 0.5 else c)
        alpha_c = g.trim_alpha_rad * n_c * sched
        theta_c = g.trim_theta_rad + (gamma_c - g.trim_gamma_rad) + (alpha_c - g.trim_alpha_rad)
        q_turn = G * math.tan(phi) / v * math.sin(phi) * math.cos(theta)
        err = theta_c - theta
        self.i_pitch = _integrate(self.i_pitch, err, dt, g.pitch_integral_max_rad_s, self.sat_pitch)
        qdot = (self._pitch_w2 * err - self._pitch_damp * (q - q_turn)
                - g.derivs.m_alpha * (alpha_c - g.trim_alpha_rad) + self._pitch_ki * self.i_pitch)
        raw = g.trim_elevator + sched * qdot / g.derivs.b_elevator
        self.sat_pitch = _saturation(raw, -1.0, 1.0, self._elevator_sign)
        return -1.0 if raw < -1.0 else (1.0 if raw > 1.0 else raw)

    def _yaw(self, phi, theta, r, beta, v, sched):
        """Turn coordination (sideslip) and damper about the turn rate."""
        r_turn = G * math.tan(phi) / v * math.cos(phi) * math.cos(theta)
        rdot = self._n_beta * beta - self._yaw_damp * (r - r_turn)
        raw = self.g.trim_rudder + sched * rdot / self.g.derivs.b_rudder
        return -1.0 if raw < -1.0 else (1.0 if raw > 1.0 else raw)
