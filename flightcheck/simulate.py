"""The JSBSim loop: terrain under the aircraft, the autopilot, running extrema at every step.

JSBSim steps at ``rate_hz``; the autopilot runs every ``rate_hz / control_hz`` steps.  At *every*
step the judged quantities are read and their running extrema kept (clearance, altitude, bank,
load factor, stall ratio, airspeed, cross-track and vertical deviation from the reference path,
distance outside the flyable extent, en-route clearance), together with the whole recorded row
of the step where each occurred.  Rows are recorded every ``rate_hz / output_hz`` steps
(``sampled`` = 1), at the final state (also sampled), and at every extremal step (``event`` names
the extrema; ``sampled`` = 0 unless it is also a regular sample), so every metric of the flight is
recomputable from its rows.

Between autopilot updates the horizontal position is dead-reckoned from the last measured ground
velocity (at most 50 ms, about 1 cm at 8 m/s^2 of lateral acceleration); the terrain under that
position is written to JSBSim before every step, so JSBSim's AGL is our clearance.  The air
density for the stall speed is read at the autopilot rate (it changes by < 1e-4 in 50 ms).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightcheck import properties as P

#: Recorded columns of one flight, in order (``event`` is text, the rest numbers).
SERIES = ("t_s", "x_m", "y_m", "z_m", "agl_m", "airspeed_mps", "roll_deg", "pitch_deg", "heading_deg",
          "throttle", "load_factor", "stall_speed_mps", "xtrack_m", "vertical_err_m", "along_track_m",
          "sampled", "event")
#: The running extrema kept at every step (bank, cross-track and vertical as absolute values;
#: stall ratio = airspeed / (local 1 g stall speed x sqrt(max(n, 1))); outside = horizontal
#: distance outside the flyable extent; en route = beyond capture_radius_m of start and goal).
EXTREMA = ("min_agl", "min_agl_enroute", "max_altitude", "max_bank", "max_load_factor",
           "min_airspeed", "min_stall_ratio", "max_xtrack", "max_vertical", "max_outside")
_MIN = tuple(i for i, n in enumerate(EXTREMA) if n.startswith("min"))
_MAX = tuple(i for i, n in enumerate(EXTREMA) if n.startswith("max"))


@dataclass(frozen=True)
class LoopSettings:
    """What the loop needs besides the models (derived by `flight.fly` from its FlightConfig)."""

    rate_hz: float
    control_hz: float
    output_hz: float
    t_max_s: float
    cruise_speed_mps: float
    divergence_xtrack_m: float
    capture_radius_m: float
    capture_height_m: float
    flyable_extent_m: tuple[float, float, float, float]
    stall_speed_sl_mps: float


@dataclass(frozen=True)
class LoopResult:
    """Recorded rows (tuples in :data:`SERIES` order, by time), the extrema's values, how the
    flight ended, the goal miss (horizontal, vertical; at the capture or the closest approach),
    the crash point and the shaft energy used."""

    rows: list
    extrema: dict
    termination: str
    goal_miss_m: tuple[float, float]
    crash_xyz_m: tuple[float, float, float]
    energy_used_j: float


class _Reference:
    """Distance to the reference path at every step, cheaply: the foot point is found by
    `PathTrack.project` whenever it leaves the current segment, and within a segment the signed
    cross-track and the planned height are linear in the position (the same numbers
    `project` / `offset` / `at` would give there)."""

    def __init__(self, track):
        p = track.xyz
        d = p[1:, :2] - p[:-1, :2]
        seg = np.hypot(d[:, 0], d[:, 1])
        self.track, self.n = track, len(seg)
        self.geometry = list(zip(p[:-1, 0].tolist(), p[:-1, 1].tolist(), (d[:, 0] / seg).tolist(),
                                 (d[:, 1] / seg).tolist(), seg.tolist(),
                                 np.concatenate([[0.0], np.cumsum(seg)[:-1]]).tolist(), p[:-1, 2].tolist(),
                                 (np.diff(p[:, 2]) / seg).tolist()))
        self.k = 0

    def errors(self, x: float, y: float, h: float) -> tuple[float, float, float]:
        """(signed cross-track, height above the planned point, along-track clamped to [0, L])."""
        x0, y0, tx, ty, seg, s0, z0, slope = self.geometry[self.k]
        dx, dy = x - x0, y - y0
        u = dx * tx + dy * ty
        if 0.0 <= u <= seg:
            return dx * ty - dy * tx, h - (z0 + slope * u), s0 + u
        tr = self.track
        self.k, s, e = tr.project(x, y, self.k)
        return tr.offset(s, e), h - tr.at(self.k, s)[1], tr.clamp(s)


def run_loop(fdm, frame, ground, guide, reference, autopilot, st: LoopSettings) -> LoopResult:
    """Fly until the goal is captured or passed, a crash, divergence or the timeout."""
    pm = fdm.get_property_manager()
    get = {n: pm.get_node(n).get_double_value for n in (P.H_AGL_FT, P.H_SL_FT, P.PHI_RAD, P.THETA_RAD,
                                                        P.PSI_RAD, P.NZ, P.VT_FPS, P.THROTTLE_POS)}
    get_agl, get_h, get_phi, get_theta = get[P.H_AGL_FT], get[P.H_SL_FT], get[P.PHI_RAD], get[P.THETA_RAD]
    get_psi, get_nz, get_vt, get_thr = get[P.PSI_RAD], get[P.NZ], get[P.VT_FPS], get[P.THROTTLE_POS]
    set_terrain = pm.get_node(P.TERRAIN_ASL_FT).set_double_value
    ft, dt = P.FT_M, 1.0 / st.rate_hz
    n_ctl = round(st.rate_hz / st.control_hz)
    n_out = round(st.rate_hz / st.output_hz)
    n_axes = n_ctl * max(1, round(st.control_hz))
    x0m, x1m, y0m, y1m = st.flyable_extent_m
    sx, sy = (float(v) for v in reference.xyz[0, :2])
    gx, gy, gz = (float(v) for v in reference.xyz[-1])
    tfx, tfy = _final_tangent(reference)
    final_from = reference.length_m - 2.0 * st.capture_radius_m
    r_end2 = st.capture_radius_m ** 2
    ref = _Reference(reference)
    # Running extrema (see EXTREMA), the row where each occurred, the regular rows.
    best = [math.inf, math.inf, -math.inf, -math.inf, -math.inf, math.inf, math.inf, -math.inf, -math.inf, 0.0]
    at_row: dict[str, tuple] = {}
    rows = []
    energy_j, termination, crash = 0.0, "timeout", (math.nan, math.nan, math.nan)
    best_miss = (math.inf, math.nan)
    step, contact = 0, False
    x = y = vx = vy = 0.0
    vs_local = st.stall_speed_sl_mps
    while True:
        t = step * dt
        control = step % n_ctl == 0
        if control:
            lat, lon, h = fdm[P.LAT_GEOD_DEG], fdm[P.LON_DEG], get_h() * ft
            vn, ve, vd = fdm[P.V_NORTH_FPS] * ft, fdm[P.V_EAST_FPS] * ft, fdm[P.V_DOWN_FPS] * ft
            x, y = frame.to_map(lat, lon)
            if step % n_axes == 0:      # local axes turn by V / R ~ 4e-6 rad/s: refresh at 1 Hz
                (m00, m01, m02), (m10, m11, m12) = frame.velocity_matrix(lat, lon)
            vx, vy = m00 * vn + m01 * ve + m02 * vd, m10 * vn + m11 * ve + m12 * vd
            rho = P.slugft3_to_kgm3(fdm[P.RHO_SLUGFT3])
            vs_local = st.stall_speed_sl_mps * math.sqrt(P.SEA_LEVEL_RHO_KGM3 / rho)
            cmds = autopilot.step(n_ctl * dt, x, y, h, vx, vy, -vd, get_vt() * ft, get_phi(), get_theta(),
                                  fdm[P.P_RAD_S], fdm[P.Q_RAD_S], fdm[P.R_RAD_S], fdm[P.ALPHA_RAD],
                                  fdm[P.BETA_RAD])
            fdm[P.AILERON_CMD], fdm[P.ELEVATOR_CMD], fdm[P.RUDDER_CMD], fdm[P.THROTTLE_CMD] = cmds
            energy_j += P.hp_to_w(fdm[P.ENGINE_POWER_HP]) * n_ctl * dt
        # -- every step: the judged quantities and their extrema ---------------------------------
        h, agl, vt, nz, phi = get_h() * ft, get_agl() * ft, get_vt() * ft, get_nz(), get_phi()
        xtrack, vertical, along = ref.errors(x, y, h)
        enroute = agl if ((x - sx) ** 2 + (y - sy) ** 2 > r_end2 and (x - gx) ** 2 + (y - gy) ** 2 > r_end2) \
            else math.inf
        values = (agl, enroute, h, abs(phi), nz, vt, vt / (vs_local * math.sqrt(nz if nz > 1.0 else 1.0)),
                  abs(xtrack), abs(vertical), max(x0m - x, x - x1m, y0m - y, y - y1m, 0.0))
        moved = [i for i in _MIN if values[i] < best[i]] + [i for i in _MAX if values[i] > best[i]]
        row = None
        if moved:
            row = (t, x, y, h, agl, vt, math.degrees(phi), math.degrees(get_theta()),
                   math.degrees(get_psi()) % 360.0, get_thr(), nz, vs_local, xtrack, vertical, along)
            for i in moved:
                best[i] = values[i]
                at_row[EXTREMA[i]] = row
        ended = None
        if agl <= 0.0 or contact:
            ended, crash = "crash", (x, y, h)
        elif control:
            ended, best_miss = _control_end(st, autopilot, t, x, y, h, vt, phi, gx, gy, gz, tfx, tfy,
                                            final_from, best_miss)
        if step % n_out == 0 or ended:          # the final state is always recorded
            rows.append(row or (t, x, y, h, agl, vt, math.degrees(phi), math.degrees(get_theta()),
                                math.degrees(get_psi()) % 360.0, get_thr(), nz, vs_local, xtrack, vertical,
                                along))
        if ended:
            termination = ended
            break
        if control:
            contact = fdm[P.GEAR_FZ_LBS] != 0.0 or fdm[P.GEAR_FX_LBS] != 0.0 or fdm[P.GEAR_FY_LBS] != 0.0
        else:
            x += vx * dt
            y += vy * dt
        set_terrain(ground(x, y) / ft)
        fdm.run()
        step += 1
    return LoopResult(_merge(rows, at_row), dict(zip(EXTREMA, best)), termination, best_miss, crash, energy_j)


def _control_end(st, ap, t, x, y, h, vt, phi, gx, gy, gz, tfx, tfy, final_from, best_miss):
    """(termination or None, closest approach so far) at an autopilot step."""
    if not all(math.isfinite(v) for v in (x, y, h, vt, phi)) or abs(ap.line_xtrack) > st.divergence_xtrack_m \
            or not 0.3 * st.cruise_speed_mps < vt < 3.0 * st.cruise_speed_mps:
        return "diverged", best_miss
    if ap.along >= final_from:                      # on the final approach
        dist, dz = math.hypot(x - gx, y - gy), h - gz
        if dist < best_miss[0]:
            best_miss = (dist, dz)
        if dist <= st.capture_radius_m and abs(dz) <= st.capture_height_m:
            return "goal", (dist, dz)
        if (x - gx) * tfx + (y - gy) * tfy > 0.0:   # beyond the goal: ends at the closest approach
            return "missed_goal", best_miss
    return ("timeout" if t > st.t_max_s else None), best_miss


def _final_tangent(track) -> tuple[float, float]:
    d = track.xyz[-1, :2] - track.xyz[-2, :2]
    n = math.hypot(*d)
    return float(d[0] / n), float(d[1] / n)


def _merge(rows, at_row) -> list:
    """Regular rows plus the extremal rows, by time, each with its `sampled` flag and `event`."""
    events: dict[float, list[str]] = {}
    for name in EXTREMA:
        if name in at_row:
            events.setdefault(at_row[name][0], []).append(name)
    regular = {r[0]: r for r in rows}
    extra = {r[0]: r for r in at_row.values()}
    return [(*(regular.get(t) or extra[t]), 1.0 if t in regular else 0.0, ";".join(events.get(t, ())))
            for t in sorted(set(regular) | set(extra))]
