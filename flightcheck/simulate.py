"""The JSBSim loop: terrain under the aircraft, the autopilot, running extrema at every step.

JSBSim steps at ``rate_hz``; the autopilot runs every ``rate_hz / control_hz`` steps.  At *every*
step the judged quantities are read and their running extrema kept (clearance, altitude, bank,
load factor, stall ratio, airspeed, cross-track and vertical deviation from the reference path,
distance outside the flyable extent or polygon, en-route clearance), together with the whole recorded row
of the step where each occurred.  Rows are recorded every ``rate_hz / output_hz`` steps
(``sampled`` = 1), at the final state (also sampled), and at every extremal step (``event`` names
the extrema; ``sampled`` = 0 unless it is also a regular sample), so every metric of the flight is
recomputable from its rows.

JSBSim's latitude and longitude are put on the map at the autopilot rate by the map's first-order
expansion about a point refreshed at 1 Hz (`MapFrame.linearised`: within 1.1e-4 m of the exact
map 40 m away; a few multiplications instead of a pyproj call).  Between autopilot updates the
horizontal position is dead-reckoned from the last measured ground velocity (at most 50 ms, about
1 cm at 8 m/s^2 of lateral acceleration); the terrain under that position is written to JSBSim
before every step, so JSBSim's AGL is our clearance.  Ground contact of the airframe is judged
at every step too: the points `model.structure_points_m` lists (:func:`lowest_point_m`, JSBSim
computes no contact forces for them), and for models with JSBSim ground reactions any contact
force, read at the autopilot rate.  The autopilot flies on the true state or, given a navigator
(:mod:`flightcheck.estimator`), on its estimates; its commands reach JSBSim at once or through a
servo model (:mod:`flightcheck.servo`: loop delay, slew rate), advanced before every step.  What
is judged is always the true state.  The air density for the stall speed is read at the autopilot
rate (it changes by < 1e-4 in 50 ms).  The energy drawn is integrated at every step (electric:
JSBSim's shaft power over the step just run, divided by the motor + controller efficiency; fuel:
the tanks' contents at the start minus now, at its heating value) and recorded, cumulative, in
every row (``energy_drawn_wh``: from the start to the row).
"""
from __future__ import annotations

import gc
import math
from dataclasses import dataclass

from flightcheck import properties as P
from flightcheck.servo import Servos
from flightcheck.track import TRACK_ROWS
from planner.path.area import point_signed_distance_m as polygon_sd

#: Recorded columns of one flight, in order (``event`` is text, the rest numbers).
SERIES = ("t_s", "x_m", "y_m", "z_m", "agl_m", "airspeed_mps", "roll_deg", "pitch_deg", "heading_deg",
          "throttle", "load_factor", "stall_speed_mps", "xtrack_m", "vertical_err_m", "along_track_m",
          "energy_drawn_wh", "sampled", "event")
#: The running extrema kept at every step (bank, cross-track and vertical as absolute values;
#: stall ratio = airspeed / (local 1 g stall speed x sqrt(max(n, 1))); outside = horizontal
#: distance outside the flyable extent; min_agl_enroute = the lowest dip of the AGL, a step where
#: it stopped falling, beyond capture_radius_m of start and goal: none on a steady climb-out;
#: max_eas = the equivalent airspeed TAS sqrt(rho / rho_0), which is Vs_sl / Vs_local x TAS: the
#: recorded airspeed and stall speed give it back; max_airspace = the greatest penetration of an
#: airspace volume, flightcheck.airspace.AirspaceProbe, 0 when never inside one).
EXTREMA = ("min_agl", "min_agl_enroute", "max_altitude", "max_bank", "max_load_factor",
           "min_airspeed", "min_stall_ratio", "max_xtrack", "max_vertical", "max_outside", "max_eas",
           "max_airspace")
#: For every bit mask of moved extrema (bit i: EXTREMA[i]), the indices of its set bits.
_BITS = tuple(tuple(i for i in range(len(EXTREMA)) if mask >> i & 1) for mask in range(1 << len(EXTREMA)))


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
    flyable_polygon_m: tuple = ()   # vertices ((x, y), ...): judged instead of the extent when given
    structure_points_m: tuple = ()  # airframe points checked for contact ((x, y, z) body axes from the CG)
    # energy drawn: "electric" integrates shaft power / efficiency at every step, "fuel" reads the
    # tanks (fuel burned x fuel_lhv_jpkg); flightcheck.energy
    energy_kind: str = "electric"
    efficiency: float = 1.0
    fuel_lhv_jpkg: float = 0.0
    airspace: object = None  # a flightcheck.airspace.AirspaceProbe of the volumes judged; None: none


@dataclass(frozen=True)
class LoopResult:
    """Recorded rows (tuples in :data:`SERIES` order, by time), the extrema's values, how the
    flight ended, the goal miss (horizontal, vertical; at the capture or the closest approach),
    the crash point, the energy drawn (J: battery energy, or the burned fuel's heating value) and
    the fuel burned (kg, 0 for electric engines)."""

    rows: list
    extrema: dict
    termination: str
    goal_miss_m: tuple[float, float]
    crash_xyz_m: tuple[float, float, float]
    energy_used_j: float
    fuel_used_kg: float = 0.0


class _Reference:
    """Distance to the reference path at every step, cheaply: the foot point is found by
    `PathTrack.project` whenever it leaves the current segment, and within a segment the signed
    cross-track and the planned height are linear in the position (the same numbers
    `project` / `offset` / `at` would give there)."""

    def __init__(self, track):
        rows = [TRACK_ROWS.index(name) for name in ("x", "y", "tx", "ty", "seg", "s", "z", "slope")]
        self.track, self.n = track, track.n_seg
        # per segment (x0, y0, tx, ty, length, s0, z0, slope): the track's own rows
        self.geometry = list(zip(*track.rows[rows, :-1].tolist()))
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


def run_loop(fdm, frame, ground, guide, reference, autopilot, st: LoopSettings, gusts=None, navigator=None,
             servo=None) -> LoopResult:
    """Fly until the goal is captured or passed, a crash, divergence or the timeout.  ``gusts``:
    a :class:`flightcheck.turbulence.DrydenGusts` stepped at the autopilot rate (at the height
    above the terrain under the aircraft and the airspeed), or None.  ``navigator``: a
    :class:`flightcheck.estimator.Navigator` whose estimates the autopilot flies on (None: the
    true state); ``servo``: a :class:`flightcheck.servo.ServoModel` between the commands and the
    surfaces (None: commands written at once).  The extrema are always the true state's."""
    # The loop makes a few small tuples per step, which die at once or live on in the rows: no
    # reference cycles, yet the cyclic collector, triggered by their count, scanned the growing
    # rows again and again (3-7 % of a flight).  Off for the loop; reference counting frees all.
    enabled = gc.isenabled()
    gc.disable()
    try:
        return _run_loop(fdm, frame, ground, guide, reference, autopilot, st, gusts, navigator, servo)
    finally:
        if enabled:
            gc.enable()


def _run_loop(fdm, frame, ground, guide, reference, autopilot, st: LoopSettings, gusts, navigator,
              servo) -> LoopResult:
    # Property nodes read and written directly: a by-name access costs twice a node call, and
    # this loop is the flight check's cost (120 Hz x every flight).
    pm = fdm.get_property_manager()

    def node(name):
        return pm.get_node(name)

    get_agl, get_h, get_phi, get_theta, get_psi, get_nz, get_vt, get_thr = (
        node(n).get_double_value for n in (P.H_AGL_FT, P.H_SL_FT, P.PHI_RAD, P.THETA_RAD, P.PSI_RAD, P.NZ,
                                           P.VT_FPS, P.THROTTLE_POS))
    get_lat, get_lon, get_vn, get_ve, get_vd, get_rho, get_power, get_fuel = (
        node(n).get_double_value for n in (P.LAT_GEOD_DEG, P.LON_DEG, P.V_NORTH_FPS, P.V_EAST_FPS, P.V_DOWN_FPS,
                                           P.RHO_SLUGFT3, P.ENGINE_POWER_HP, P.TOTAL_FUEL_LBS))
    get_p, get_q, get_r, get_alpha, get_beta, get_fx, get_fy, get_fz = (
        node(n).get_double_value for n in (P.P_RAD_S, P.Q_RAD_S, P.R_RAD_S, P.ALPHA_RAD, P.BETA_RAD,
                                           P.GEAR_FX_LBS, P.GEAR_FY_LBS, P.GEAR_FZ_LBS))
    set_aileron, set_elevator, set_rudder, set_throttle, set_terrain = (
        node(n).set_double_value for n in (P.AILERON_CMD, P.ELEVATOR_CMD, P.RUDDER_CMD, P.THROTTLE_CMD,
                                           P.TERRAIN_ASL_FT))
    set_gn, set_ge, set_gd = (node(n).set_double_value for n in (P.GUST_NORTH_FPS, P.GUST_EAST_FPS, P.GUST_DOWN_FPS))
    gust_step = gusts.step if gusts is not None else None
    nav_step = navigator.step if navigator is not None else None
    servos = None if servo is None else Servos(servo, st.rate_hz, (set_aileron, set_elevator, set_rudder, set_throttle),
                                               [node(n).get_double_value() for n in (P.AILERON_CMD, P.ELEVATOR_CMD,
                                                                                     P.RUDDER_CMD)])
    run, local_map, ap_step, sqrt, inf = fdm.run, frame.local_map, autopilot.step, math.sqrt, math.inf
    ft, dt = P.FT_M, 1.0 / st.rate_hz
    n_ctl = round(st.rate_hz / st.control_hz)
    dt_ctl = n_ctl * dt
    # unit conversions of properties.py written out (the same operations, without a call each)
    slug_kg, ft3, vs_sl, rho_sl = P.SLUG_KG, P.FT_M ** 3, st.stall_speed_sl_mps, P.SEA_LEVEL_RHO_KGM3
    # energy: J per hp of shaft power per step (electric), J per lb of fuel burned (fuel)
    per_hp_step = P.HP_W * dt / st.efficiency if st.energy_kind == "electric" else 0.0
    per_lb = P.LB_KG * st.fuel_lhv_jpkg if st.energy_kind == "fuel" else 0.0
    fuel0 = get_fuel()
    n_out = round(st.rate_hz / st.output_hz)
    n_axes = n_ctl * max(1, round(st.control_hz))
    x0m, x1m, y0m, y1m = st.flyable_extent_m
    sx, sy = (float(v) for v in reference.xyz[0, :2])
    gx, gy, gz = (float(v) for v in reference.xyz[-1])
    tfx, tfy = _final_tangent(reference)
    # the autopilot's along-track runs on its own track (the legs' fillets cut every corner: a
    # mission of many circles is tens of metres shorter than its reference)
    final_from = guide.length_m - 2.0 * st.capture_radius_m
    r_end2 = st.capture_radius_m ** 2
    ref = _Reference(reference)
    rx0, ry0, rtx, rty, rseg, rs0, rz0, rslope = ref.geometry[ref.k]
    # Running extrema (see EXTREMA) as scalars, the raw row where each occurred, the regular rows.
    lo_agl = lo_enroute = lo_vt = lo_stall = prev_agl = inf
    hi_eas = -inf
    dip = None                          # the raw row of the last step if the AGL fell into it en route
    hi_h = hi_bank = hi_nz = hi_xtrack = hi_vertical = -inf
    hi_outside = 0.0
    # A polygon's signed distance is computed only when the aircraft leaves the safe square: the
    # square inscribed (x 0.7071 < 1/sqrt 2) in the disc of radius hi_outside - sd around the last
    # exact point, where sd (1-Lipschitz) cannot exceed hi_outside.  Far inside: once in ~0.5 s.
    polygon = tuple(st.flyable_polygon_m) or None
    qx0 = qx1 = qy0 = qy1 = math.nan
    # The airspace volumes likewise, outside the square the last probe showed clear (the distance to
    # the nearest footprint); over or under a footprint, at every step.
    probe, hi_airspace = st.airspace, 0.0
    ax0 = ax1 = ay0 = ay1 = math.nan
    at_row = [None] * len(EXTREMA)
    rows = []
    energy_j, termination, crash = 0.0, "timeout", (math.nan, math.nan, math.nan)
    best_miss = (inf, math.nan)
    step, contact = 0, False
    x = y = vx = vy = 0.0
    tx0 = tx1 = ty0 = ty1 = ta = tb = tc = td = math.nan        # the terrain patch under (x, y)
    vs_local = st.stall_speed_sl_mps
    eas_per_tas = 1.0                   # sqrt(rho / rho_0), read with the density
    # Above `reach` (the farthest airframe point from the CG) no point can touch: the contact
    # geometry is worked out only below it, i.e. practically never in a flight that passes.
    points = tuple(st.structure_points_m)
    reach = max((math.sqrt(px * px + py * py + pz * pz) for px, py, pz in points), default=-inf)
    while True:
        control = step % n_ctl == 0
        if control:
            lat, lon, h = get_lat(), get_lon(), get_h() * ft
            vn, ve, vd = get_vn() * ft, get_ve() * ft, get_vd() * ft
            if step % n_axes == 0:      # local axes turn by V / R ~ 4e-6 rad/s: refresh at 1 Hz
                # the velocity matrix and the map's expansion about this point, one set of differences
                ((m00, m01, m02), (m10, m11, m12)), (x_ref, y_ref, xa, xo, ya, yo) = local_map(lat, lon)
                lat_ref, lon_ref = lat, lon
            x = x_ref + xa * (lat - lat_ref) + xo * (lon - lon_ref)
            y = y_ref + ya * (lat - lat_ref) + yo * (lon - lon_ref)
            vx, vy = m00 * vn + m01 * ve + m02 * vd, m10 * vn + m11 * ve + m12 * vd
            rho = get_rho() * slug_kg / ft3
            vs_local = vs_sl * sqrt(rho_sl / rho)
            eas_per_tas = sqrt(rho / rho_sl)
            if nav_step is None:
                aileron, elevator, rudder, throttle = ap_step(dt_ctl, x, y, h, vx, vy, -vd, get_vt() * ft, get_phi(),
                                                              get_theta(), get_p(), get_q(), get_r(), get_alpha(),
                                                              get_beta())
            else:                           # the estimates (flightcheck.estimator) the autopilot flies on
                ex, ey, eh, evx, evy, evz, evt, ephi, etheta = nav_step(step * dt, x, y, h, vx, vy, -vd, get_vt() * ft,
                                                                        get_phi(), get_theta(), get_psi())
                aileron, elevator, rudder, throttle = ap_step(dt_ctl, ex, ey, eh, evx, evy, evz, evt, ephi, etheta,
                                                              get_p(), get_q(), get_r(), get_alpha(), get_beta())
            if servos is None:
                set_aileron(aileron)
                set_elevator(elevator)
                set_rudder(rudder)
                set_throttle(throttle)
            else:
                servos.command(step, aileron, elevator, rudder, throttle)
            if gust_step is not None:       # held for the n_ctl steps to the next update
                gn, ge, gd = gust_step(get_agl() * ft, get_vt() * ft)
                set_gn(gn / ft)
                set_ge(ge / ft)
                set_gd(gd / ft)
        # -- every step: the judged quantities and their extrema ---------------------------------
        h, agl, vt, nz, phi = get_h() * ft, get_agl() * ft, get_vt() * ft, get_nz(), get_phi()
        dx, dy = x - rx0, y - ry0           # _Reference.errors, its within-segment case inline
        u = dx * rtx + dy * rty
        if 0.0 <= u <= rseg:
            xtrack, vertical, along = dx * rty - dy * rtx, h - (rz0 + rslope * u), rs0 + u
        else:
            xtrack, vertical, along = ref.errors(x, y, h)
            rx0, ry0, rtx, rty, rseg, rs0, rz0, rslope = ref.geometry[ref.k]
        moved = 0                           # bit i: EXTREMA[i] moved at this step
        if agl < lo_agl:
            lo_agl, moved = agl, 1
        # en route: a dip, not a running minimum, which on a climb-out from a low start would be
        # the first step beyond the capture radius (the report's closest approach at the start)
        if dip is not None and agl >= dip[4]:
            lo_enroute, at_row[1] = dip[4], dip
        dip_here = agl < prev_agl and agl < lo_enroute and (x - sx) ** 2 + (y - sy) ** 2 > r_end2 \
            and (x - gx) ** 2 + (y - gy) ** 2 > r_end2
        prev_agl = agl
        if h > hi_h:
            hi_h, moved = h, moved | 4
        # |v| > m tested as v > m or -v > m (the same truth value, NaN and -0.0 included), abs() and
        # sqrt() called only when an extremum moves: these tests run at every step
        if phi > hi_bank or -phi > hi_bank:
            hi_bank, moved = abs(phi), moved | 8
        if nz > hi_nz:
            hi_nz, moved = nz, moved | 16
        if vt < lo_vt:
            lo_vt, moved = vt, moved | 32
        stall = vt / (vs_local * sqrt(nz)) if nz > 1.0 else vt / vs_local     # sqrt(1) * v = v exactly
        if stall < lo_stall:
            lo_stall, moved = stall, moved | 64
        if xtrack > hi_xtrack or -xtrack > hi_xtrack:
            hi_xtrack, moved = abs(xtrack), moved | 128
        if vertical > hi_vertical or -vertical > hi_vertical:
            hi_vertical, moved = abs(vertical), moved | 256
        if vt * eas_per_tas > hi_eas:
            hi_eas, moved = vt * eas_per_tas, moved | 1024
        if polygon is None:     # inside the extent (x0m - x > 0 exactly when x < x0m) nothing moves
            if not (x0m <= x <= x1m and y0m <= y <= y1m) and (
                    x0m - x > hi_outside or x - x1m > hi_outside or y0m - y > hi_outside or y - y1m > hi_outside):
                hi_outside, moved = max(x0m - x, x - x1m, y0m - y, y - y1m), moved | 512  # > hi_outside >= 0
        elif not (qx0 <= x <= qx1 and qy0 <= y <= qy1):
            d = polygon_sd(x, y, polygon)
            if d > hi_outside:
                hi_outside, moved = d, moved | 512
            r = 0.7071 * (hi_outside - d)
            qx0, qx1, qy0, qy1 = x - r, x + r, y - r, y + r
        if probe is not None and not (ax0 <= x <= ax1 and ay0 <= y <= ay1):
            pen, safe = probe(x, y, h)
            if pen > hi_airspace:
                hi_airspace, moved = pen, moved | 2048
            r = 0.7071 * safe
            ax0, ax1, ay0, ay1 = x - r, x + r, y - r, y + r
        row = None
        if moved or dip_here:               # raw (angles in rad), converted once at the end
            row = (step * dt, x, y, h, agl, vt, phi, get_theta(), get_psi(), get_thr(), nz, vs_local, xtrack, vertical,
                   along, energy_j + (fuel0 - get_fuel()) * per_lb)
            for i in _BITS[moved]:
                at_row[i] = row
        dip = row if dip_here else None
        ended = None
        if agl <= 0.0 or contact or (agl <= reach and lowest_point_m(points, phi, get_theta()) >= agl):
            ended, crash = "crash", (x, y, h)
        elif control:
            ended, best_miss = _control_end(st, autopilot, step * dt, x, y, h, vt, phi, gx, gy, gz, tfx, tfy,
                                            final_from, best_miss)
        if step % n_out == 0 or ended:          # the final state is always recorded
            rows.append(row or (step * dt, x, y, h, agl, vt, phi, get_theta(), get_psi(), get_thr(), nz, vs_local,
                                xtrack, vertical, along, energy_j + (fuel0 - get_fuel()) * per_lb))
        if ended:
            termination = ended
            break
        if control:
            contact = get_fz() != 0.0 or get_fx() != 0.0 or get_fy() != 0.0
        else:
            x += vx * dt
            y += vy * dt
        if not (tx0 <= x <= tx1 and ty0 <= y <= ty1):     # ground(x, y), its patch kept here
            tx0, tx1, ty0, ty1, ta, tb, tc, td = ground.patch(x, y)
        set_terrain((ta + tb * x + tc * y + td * x * y) / ft)
        if servos is not None:
            servos.advance(step)
        run()
        energy_j += get_power() * per_hp_step       # the power JSBSim drew over the step just run
        step += 1
    if dip is not None:                 # the flight ended while the AGL fell, en route
        lo_enroute, at_row[1] = dip[4], dip
    extrema = (lo_agl, lo_enroute, hi_h, hi_bank, hi_nz, lo_vt, lo_stall, hi_xtrack, hi_vertical, hi_outside, hi_eas,
               hi_airspace)
    found = {name: r for name, r in zip(EXTREMA, at_row) if r is not None}
    burned_lb = fuel0 - get_fuel()
    return LoopResult(_merge(rows, found), dict(zip(EXTREMA, extrema)), termination, best_miss, crash,
                      energy_j + burned_lb * per_lb, burned_lb * P.LB_KG)


def lowest_point_m(points, phi: float, theta: float) -> float:
    """How far the lowest of the airframe ``points`` (body axes from the CG: x forward, y right,
    z down, m) is below the CG at roll ``phi`` and pitch ``theta`` (rad): the largest down
    component -sin(theta) x + sin(phi) cos(theta) y + cos(phi) cos(theta) z.  A point touches
    the terrain under the aircraft when this reaches the AGL (JSBSim's own contact test put each
    point at the terrain elevation under the CG, as here)."""
    st, ct, sp, cp = math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)
    return max(-st * x + sp * ct * y + cp * ct * z for x, y, z in points)


def _control_end(st, ap, t, x, y, h, vt, phi, gx, gy, gz, tfx, tfy, final_from, best_miss):
    """(termination or None, closest approach so far) at an autopilot step."""
    finite = math.isfinite
    if not (finite(x) and finite(y) and finite(h) and finite(vt) and finite(phi)) \
            or abs(ap.line_xtrack) > st.divergence_xtrack_m or not 0.3 * st.cruise_speed_mps < vt < 3.0 * st.cruise_speed_mps:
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
    return [(*_in_degrees(regular.get(t) or extra[t]), 1.0 if t in regular else 0.0, ";".join(events.get(t, ())))
            for t in sorted(set(regular) | set(extra))]


def _in_degrees(raw: tuple) -> tuple:
    """A row as recorded (:data:`SERIES`): roll, pitch and heading from rad to degrees, the
    energy from J to Wh."""
    t, x, y, h, agl, vt, phi, theta, psi, thr, nz, vs, xtrack, vertical, along, energy_j = raw
    return (t, x, y, h, agl, vt, math.degrees(phi), math.degrees(theta), math.degrees(psi) % 360.0, thr, nz, vs,
            xtrack, vertical, along, energy_j / 3600.0)
