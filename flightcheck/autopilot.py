"""Path-following autopilot: L1 guidance along the sampled curve with curvature feed-forward,
inverse-dynamics attitude loops, altitude/airspeed hold.  Pure Python on floats.

Guidance (lateral).  Park, Deyst & How (2004) as in ArduPlane: the lateral acceleration
is K V^2 / L1 sin(eta) with L1 = zeta T V / pi and K = 4 zeta^2, which makes the
linearised cross-track error a second-order system of period T and damping zeta.  eta is
taken against the planned curve itself (heading error to the local tangent plus
asin(cross-track / L1)), and the curve's own centripetal acceleration V^2 kappa is fed
forward from a point roll_lead_s ahead, so a circle is flown at the right bank with no
steady error; T = 15 s, zeta = 0.75 (ArduPlane NAVL1 defaults 17-20 s, 0.75; shorter
since our curves are smooth and known).  Bank command atan(a / g), clipped at the limit.

Attitude loops.  Each axis is written as the angular acceleration wanted, then divided by
the control effectiveness measured on the trimmed model (`aircraft.control_derivatives`),
so one design serves the Aerosonde and the c172p and no gain is hand-tuned per aircraft:
roll: pdot = w_r^2 (phi_c - phi) - (2 z w_r + L_p) p + integral, w_r chosen from the
model's own roll damping (fast-rolling UAV: up to 10 rad/s, well below the 20 rad/s servo);
pitch: qdot = w_p^2 (theta_c - theta) - (2 z w_p + M_q)(q - q_turn) - M_alpha (alpha_c -
alpha_trim) + integral, the M_alpha term feeding forward the extra elevator a turn or a
slower speed needs; yaw (turn coordination and yaw damper): rdot = N_beta beta - k_d (r -
r_turn), doubling the weathercock stiffness to drive sideslip to zero, with damping added
up to zeta 0.7.  Gains are scheduled with dynamic pressure (V_trim / V)^2.

Vertical.  gamma_c = planned slope (feed-forward) + (z_p - z) / (tau_h V) + integral;
theta_c = theta_trim + (gamma_c - gamma_trim) + (alpha_c - alpha_trim).  Airspeed by
throttle: udot wanted = k_v (V_c - V) + integral + g (sin gamma_c - sin gamma_trim), divided
by the measured thrust effectiveness; this splits total energy rate to the throttle and
its distribution (path angle) to the elevator, the core of TECS.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

G = 9.80665


def wrap_pi(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# A sampled planned path prepared for guidance: horizontal arc length s, tangent, curvature
# d(heading)/ds (positive turning right) and slope; queries use Python floats and lists.
class PathTrack:
    """Planned path `path_xyz_m` (n, 3), x east, y north, z up ASL, start -> goal."""

    def __init__(self, path_xyz_m):
        p = np.asarray(path_xyz_m, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2 or not np.all(np.isfinite(p)):
            raise ValueError(f"path_xyz_m must be a finite (n >= 2, 3) array, got shape {p.shape}")
        d = np.diff(p[:, :2], axis=0)
        seg = np.hypot(d[:, 0], d[:, 1])
        keep = np.concatenate([[True], seg > 1e-6])          # drop repeated points
        p = p[keep]
        d = np.diff(p[:, :2], axis=0)
        seg = np.hypot(d[:, 0], d[:, 1])
        if len(seg) == 0:
            raise ValueError("path_xyz_m has no horizontal extent")
        heading = np.arctan2(d[:, 0], d[:, 1])
        dturn = (np.diff(heading) + np.pi) % (2 * np.pi) - np.pi
        kappa_nodes = np.zeros(len(p))
        kappa_nodes[1:-1] = dturn / (0.5 * (seg[1:] + seg[:-1]))
        s = np.concatenate([[0.0], np.cumsum(seg)])
        self.xyz = p
        self.length_m = float(s[-1])
        self._x, self._y, self._z = p[:, 0].tolist(), p[:, 1].tolist(), p[:, 2].tolist()
        self._tx, self._ty = (d[:, 0] / seg).tolist(), (d[:, 1] / seg).tolist()
        self._seg, self._s = seg.tolist(), s.tolist()
        self._heading = heading.tolist()
        end_turn = (dturn[0], dturn[-1]) if len(dturn) else (0.0, 0.0)   # end tangents extrapolated
        node_heading = np.concatenate([[heading[0] - 0.5 * end_turn[0]], heading[:-1] + 0.5 * dturn,
                                       [heading[-1] + 0.5 * end_turn[1]]])
        self._node_heading = node_heading.tolist()
        self._kappa = kappa_nodes.tolist()
        self._slope = (np.diff(p[:, 2]) / seg).tolist()
        self.n_seg = len(seg)

    def project(self, x: float, y: float, k: int) -> tuple[int, float, float]:
        """Nearest segment near hint `k`: returns (k, s along track, signed cross-track, +right)."""
        best_k, best_d2, best_u = k, math.inf, 0.0
        lo, hi = max(0, k - 1), min(self.n_seg, k + 4)
        i = lo
        while i < hi:
            dx, dy = x - self._x[i], y - self._y[i]
            u = dx * self._tx[i] + dy * self._ty[i]
            if i > 0:                      # only the first segment extends backwards
                u = max(u, 0.0)
            if i < self.n_seg - 1:         # only the last extends beyond the goal
                u = min(u, self._seg[i])
            px, py = dx - u * self._tx[i], dy - u * self._ty[i]
            d2 = px * px + py * py
            if d2 < best_d2:
                best_k, best_d2, best_u = i, d2, u
            if i == hi - 1 and best_k == i and hi < self.n_seg:   # still approaching: look further
                hi = min(self.n_seg, hi + 4)
            i += 1
        i = best_k
        dx, dy = x - self._x[i], y - self._y[i]
        e = dx * self._ty[i] - dy * self._tx[i]
        return i, self._s[i] + best_u, e

    def at(self, k: int, s: float) -> tuple[float, float, float]:
        """(heading, planned z, slope dz/ds) of the reference point at arc length s on segment k.

        The reference is the path's own point: s is clamped to [0, L], so past the goal the
        planned height is the goal's and the slope 0 (level), and before the start it is the
        start's with the first slope (the aircraft is about to join the path).  Extrapolating
        the last slope instead made the "planned" height run away after an overshoot.
        """
        u = min(max(s - self._s[k], 0.0), self._seg[k])
        # Tangent heading interpolated between node tangents (mean of adjacent chords), so a
        # sampled circle gives its true tangent, not the chord's half-segment-early heading.
        f = u / self._seg[k]
        h0, h1 = self._node_heading[k], self._node_heading[k + 1]
        slope = 0.0 if s > self.length_m else self._slope[k]
        return h0 + f * wrap_pi(h1 - h0), self._z[k] + self._slope[k] * u, slope

    def offset(self, s: float, e: float) -> float:
        """Signed horizontal distance to the path itself from `project`'s (s, e): e along the
        path, the distance to the nearer end point beyond its ends (the sign is e's side)."""
        over = s - self.clamp(s)
        return e if over == 0.0 else math.copysign(math.hypot(e, over), e)

    def clamp(self, s: float) -> float:
        """Arc length s clamped to the path, [0, L]."""
        return min(max(s, 0.0), self.length_m)

    def curvature(self, s: float, k: int) -> float:
        """Curvature at arc length s (linear between nodes), starting the search at segment k."""
        n = self.n_seg
        while k < n - 1 and self._s[k + 1] < s:
            k += 1
        if s >= self.length_m:
            return self._kappa[-1]
        f = min(max((s - self._s[k]) / self._seg[k], 0.0), 1.0)
        return (1.0 - f) * self._kappa[k] + f * self._kappa[k + 1]

    def start_heading_rad(self) -> float:
        return self._node_heading[0]

    def start_gamma_rad(self) -> float:
        return math.atan(self._slope[0])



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
    """Everything the control laws need; see the module docstring for the reasoning."""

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
    l1_period_s: float = 15.0
    l1_damping: float = 0.75
    roll_lead_s: float = 0.4
    roll_zeta: float = 0.8
    pitch_omega: float = 5.0
    pitch_zeta: float = 0.8
    height_time_s: float = 4.0
    height_integral_s: float = 20.0
    speed_gain: float = 0.4          # 1/s: airspeed error -> acceleration wanted
    speed_integral: float = 0.05     # 1/s^2

    @property
    def roll_omega(self) -> float:
        # Critically damped with the airframe's own roll damping where that is fast, 4-10 rad/s.
        return min(max(-self.derivs.l_p / (2.0 * self.roll_zeta), 4.0), 10.0)


class Autopilot:
    """Stateful controller: call `step` at a fixed rate with the measured state."""

    def __init__(self, track: PathTrack, gains: AutopilotGains, cruise_speed_mps: float):
        self.track, self.g, self.v_cmd = track, gains, cruise_speed_mps
        self.k = 0
        self.i_roll = self.i_pitch = self.i_speed = self.i_height = 0.0
        self.xtrack = self.vertical_err = self.along = self.line_xtrack = 0.0

    def step(self, dt, x, y, z, vx, vy, vz, airspeed, phi, theta, p, q, r, alpha, beta):
        """One control update; returns (aileron, elevator, rudder, throttle) commands."""
        g, d, tr = self.g, self.g.derivs, self.track
        self.k, s, e = tr.project(x, y, self.k)
        heading_p, z_p, slope = tr.at(self.k, s)
        # Errors against the path itself (what is recorded and judged); the lateral guidance
        # steers onto the end segments' extensions (e, `line_xtrack`): past the goal it flies on.
        self.xtrack, self.vertical_err, self.along = tr.offset(s, e), z - z_p, tr.clamp(s)
        self.line_xtrack = e
        vg = math.hypot(vx, vy)
        v = max(airspeed, 1.0)
        sched = (g.trim_airspeed_mps / v) ** 2

        # Lateral: L1 on the curve plus curvature feed-forward.
        l1 = g.l1_damping * g.l1_period_s * vg / math.pi
        k_l1 = 4.0 * g.l1_damping ** 2
        eta = wrap_pi(heading_p - math.atan2(vx, vy)) - math.asin(min(max(e / max(l1, 1.0), -0.9), 0.9))
        eta = min(max(eta, -0.5 * math.pi), 0.5 * math.pi)
        kappa = tr.curvature(s + vg * g.roll_lead_s, self.k)
        a_lat = k_l1 * vg * vg / max(l1, 1.0) * math.sin(eta) + vg * vg * kappa
        phi_c = min(max(math.atan(a_lat / G), -g.bank_limit_rad), g.bank_limit_rad)
        w = g.roll_omega
        err_phi = phi_c - phi
        self.i_roll = min(max(self.i_roll + err_phi * dt, -0.2), 0.2)
        pdot = w * w * err_phi - max(2.0 * g.roll_zeta * w + d.l_p, 0.0) * p + 0.3 * w * w * self.i_roll
        aileron = g.trim_aileron + sched * pdot / d.b_aileron

        # Vertical: path slope feed-forward, height error, integral.
        dz = z_p - z
        self.i_height = min(max(self.i_height + dz * dt, -200.0), 200.0)
        gamma_c = math.atan(slope) + (dz + self.i_height / g.height_integral_s) / (g.height_time_s * v)
        gamma_c = min(max(gamma_c, g.max_descent_rad), g.max_climb_rad)
        cphi = max(math.cos(phi), 0.5)
        n_c = math.cos(gamma_c) / cphi
        alpha_c = g.trim_alpha_rad * n_c * sched
        theta_c = g.trim_theta_rad + (gamma_c - g.trim_gamma_rad) + (alpha_c - g.trim_alpha_rad)
        psidot = G * math.tan(phi) / v
        q_turn = psidot * math.sin(phi) * math.cos(theta)
        r_turn = psidot * math.cos(phi) * math.cos(theta)
        wp = g.pitch_omega
        err_th = theta_c - theta
        self.i_pitch = min(max(self.i_pitch + err_th * dt, -0.3), 0.3)
        qdot = (wp * wp * err_th - max(2.0 * g.pitch_zeta * wp + d.m_q, 0.0) * (q - q_turn)
                - d.m_alpha * (alpha_c - g.trim_alpha_rad) + 0.5 * wp * wp * self.i_pitch)
        elevator = g.trim_elevator + sched * qdot / d.b_elevator

        # Yaw: turn coordination (sideslip) and damper about the turn rate.
        n_beta = max(d.n_beta, 0.0)
        wd = math.sqrt(2.0 * n_beta) if n_beta > 0 else 1.0
        rdot = n_beta * beta - max(1.4 * wd + d.n_r, 0.0) * (r - r_turn)
        rudder = g.trim_rudder + sched * rdot / d.b_rudder

        # Airspeed by throttle with the climb's energy rate fed forward.
        dv = self.v_cmd - airspeed
        self.i_speed = min(max(self.i_speed + dv * dt, -50.0), 50.0)
        udot = (g.speed_gain * dv + g.speed_integral * self.i_speed
                + G * (math.sin(gamma_c) - math.sin(g.trim_gamma_rad)))
        throttle = g.trim_throttle + udot / d.b_throttle
        return (min(max(aileron, -1.0), 1.0), min(max(elevator, -1.0), 1.0),
                min(max(rudder, -1.0), 1.0), min(max(throttle, 0.0), 1.0))
