"""The terms each derived limit of :mod:`planner.limits` is made of, with their records.

The bank guard, the turn radius at the worst ground speed, the climb and descent angles with
their gust reserve, and the allowances and corridor with the navigation error, each returned
with its :class:`Term` records.  Pure maths over plain numbers; the measured inputs are
``planner.limits.EnvelopeInputs`` / ``SkyInputs``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from planner import allowance

if TYPE_CHECKING:
    from planner.limits import EnvelopeInputs, SkyInputs

#: standard gravity (m/s^2), the value flightcheck.properties gives JSBSim's conversions
G0_MPS2 = 9.80665
#: level -> the bank guard (deg): how far inside the bank limit the autopilot's bank commands
#: stop, so that a gust rolling the aircraft past its command stays inside the limit; the
#: planned turn radius is worked out for the bank left.  Measured with
#: benchmarks/bench_dispersion.py (--runs 8, 50-600 m above the ground, the curvature
#: feed-forward averaged over 1.5 s, dive_factor 4): the largest bank flown was 38.5 deg in
#: light, 39.3 in moderate, 39.0 in severe turbulence at 50 m (41.8 at 600 m, where it loses
#: the path), against a 34 deg command cap (40 deg limit - 6): 6 deg holds for every level.
#: Re-measure when the autopilot changes; a level that needs more gets it here.
BANK_GUARD_DEG = {"none": 6.0, "light": 6.0, "moderate": 6.0, "severe": 6.0}
#: The climb and descent rate a plan leaves for the vertical gusts of its declared turbulence,
#: in sigma_w (the spec's vertical gust sigma at the scenario's largest height above the
#: terrain, :func:`gust_heights_m`).  A climb has only the throttle: in a downdraft at full
#: throttle the aircraft can trade no more than its few metres of kinetic energy, so a climb
#: planned at 80 % of the full-throttle rate (1 m/s left at 25 m/s) sank 66 m below the path
#: in a 20 s downdraft of ~3 m/s (Jacksboro, 500 m above the ground, sigma_w 2.2 m/s).  A
#: descent can also dive, gaining speed (the autopilot's dive_factor), so it keeps half as much.
#: Measured on Jacksboro's light-turbulence runs (10 candidates x 20): per-run vertical RMS
#: above 3 m on 10 of the 24 worst runs with no reserve, on 2 of 200 with the climb reserve
#: alone, on none with both (largest 1.75 m with the allowance of 21.5 m).
GUST_CLIMB_RESERVE_SIGMA = 1.0
GUST_DESCENT_RESERVE_SIGMA = 0.5
#: the smallest planned climb or descent angle a reserve may leave (rad): a plan must still climb
MIN_RESERVED_ANGLE_RAD = math.radians(1.0)
#: The horizontal gust a planned turn is sized for, in sigma_u (the spec's horizontal gust sigma at
#: the lowest height a plan flies, :func:`gust_heights_m`), on top of the strongest mean wind: a gust
#: along the track adds to the ground speed at once (the autopilot holds the airspeed), and the
#: bank a turn over the ground needs grows with its square.  2 sigma: ~95 % of the gust's values.
GUST_GROUND_SPEED_SIGMA = 2.0
#: turbulence level -> the energy a flight draws beyond the planner's prediction in its own steady
#: wind, as a fraction of that prediction (the p95 over flights): the planner flies the mean wind
#: only, and the gusts cost power (the autopilot holds the airspeed and the path against them with
#: the throttle, which cannot give back what a sink costs it).  Measured on Jacksboro-airspace's
#: whole missions (31-72 km, 900 m above the lowest terrain; gnss navigation; 5 candidates x 20
#: runs each; per run flown / predicted in that run's own wind, the whole mission predicted):
#: light at 5 m/s: median +6.7 %, p95 +16.7 %, largest +24 %; moderate at 10 m/s: +12 %, +24.6 %,
#: +37 %.  No built-in plans in severe turbulence: severe is the 8 km track of
#: benchmarks/bench_energy_excess.py 900 m above the ground in 10 m/s (6 of 10 runs reached the goal:
#: median +25 %, p95 +61 %, largest +68 %; moderate there: +1.2 %, +31 %, +37 %).  No turbulence:
#: the same track in a steady 10 m/s at 300 m, -0.4 %, +4.5 %, +4.6 % (the whole missions' calm
#: flights -1.2 to -0.6 %).  Re-measure when the autopilot or the power model changes.
ENERGY_EXCESS = {"none": 0.05, "light": 0.17, "moderate": 0.25, "severe": 0.6}
#: The goal capture cylinder a flight is judged against with ideal navigation (m): within this
#: radius horizontally and half-height vertically of the goal (flightcheck.flight.FlightConfig's
#: defaults, held equal by tests/test_limits.py).  With a navigation model the autopilot arrives
#: on its estimate, off the true goal by the estimate's error: :func:`capture_limits`.
CAPTURE_RADIUS_M, CAPTURE_HEIGHT_M = 30.0, 15.0


@dataclass(frozen=True)
class Term:
    """One term of a derived limit: ``limit`` the field it enters (of :class:`PlannedLimits`, or
    ``bank_guard_deg``), what it is, its value and unit."""

    limit: str
    name: str
    value: float
    unit: str


def bank_guard_deg(turbulence: str, bank_limit_deg: float) -> float:
    """The bank guard for ``turbulence`` (:data:`BANK_GUARD_DEG`), at most half the bank limit
    (the autopilot must still be able to turn)."""
    return min(BANK_GUARD_DEG[turbulence], 0.5 * bank_limit_deg)


def allowances(c, wind, terrain, sky: SkyInputs) -> tuple[float, float, float, list]:
    """(below the ceiling, above terrain + margin, corridor half-width) in m and their terms: the
    file's values, or those of the declared turbulence (:mod:`planner.allowance`) and navigation
    where it leaves them out.  The navigation error is judged on the true state but flown on the
    estimate: its vertical p95 adds to both allowances, its horizontal p95 to the corridor and,
    over the steepest terrain slope, to the clearance allowance (the ground under the true
    position is higher by slope x the horizontal error)."""
    t, model, lo, hi = wind.turbulence, wind.turbulence_model, terrain.z_min_m, terrain.z_max_m
    a, ground, corridor = c.tracking_allowance_m, c.clearance_allowance_m, c.corridor_half_width_m
    nav_h, nav_v, terms = sky.nav_horizontal_p95_m, sky.nav_vertical_p95_m, []
    if corridor is None:
        corridor = allowance.corridor_half_width_m(t, a)
        terms.append(Term("corridor_half_width_m", "5 x the horizontal need (at least 10 m)", corridor, "m"))
        if nav_h > 0:
            corridor += nav_h
            terms.append(Term("corridor_half_width_m", f"navigation error, horizontal p95{_over(sky)}", nav_h, "m"))
    if a is None:
        a = allowance.ceiling_allowance_m(t, c.ceiling_m, lo, model)
        terms.append(Term("tracking_allowance_m", _source(t, "at the ceiling"), a, "m"))
        if ground is None:
            ground = allowance.clearance_allowance_m(t, c.ceiling_m, c.clearance_margin_m, lo, hi, model)
            terms.append(Term("clearance_allowance_m", _source(t, "at the clearance height"), ground, "m"))
            ground = nav_clearance(ground, terrain, sky, terms)
        if nav_v > 0:
            a += nav_v
            terms.append(Term("tracking_allowance_m", f"navigation error, vertical p95{_over(sky)}", nav_v, "m"))
    return a, a if ground is None else ground, corridor, terms


def _source(turbulence: str, where: str) -> str:
    """What an allowance from :mod:`planner.allowance` stands for, in words."""
    if turbulence == "none":
        return "calm-air allowance (legs' share + autopilot)"
    return f"{turbulence} turbulence's measured dispersion {where} + legs' share"


def nav_clearance(ground: float, terrain, sky: SkyInputs, terms: list) -> float:
    """The clearance allowance with the navigation's terms (see :func:`allowances`)."""
    if sky.nav_vertical_p95_m > 0:
        ground += sky.nav_vertical_p95_m
        terms.append(Term("clearance_allowance_m", f"navigation error, vertical p95{_over(sky)}",
                          sky.nav_vertical_p95_m, "m"))
    if sky.nav_horizontal_p95_m > 0:
        from planner.evaluate.clearance import cell_bounds

        slope = float(cell_bounds(terrain.x_m, terrain.y_m, terrain.z_m)[1].max())
        ground += slope * sky.nav_horizontal_p95_m
        terms.append(Term("clearance_allowance_m", f"navigation error, horizontal p95{_over(sky)} x the steepest slope "
                          f"{slope:.3g}", slope * sky.nav_horizontal_p95_m, "m"))
    return ground


def navigation_duration_s(straight_m: float, cruise_mps: float, wind_mps: float, timeout_factor: float = 2.0,
                          min_ground_speed_fraction: float = 0.25) -> float:
    """The flight duration the navigation errors are read at (s): ``timeout_factor`` x the straight
    start-goal distance at the slowest ground speed (cruise - the strongest mean wind, at least
    ``min_ground_speed_fraction`` x cruise), the flight check's own timeout for a path twice that
    long.  The baro's error grows with time until the GNSS correction holds it (docs/navigation.md):
    a 31 km flight sees 3x the vertical error of a 4 km one."""
    slowest = max(cruise_mps - wind_mps, min_ground_speed_fraction * cruise_mps)
    return timeout_factor * straight_m / slowest


def capture_limits(sky: SkyInputs, terms: list) -> tuple[float, float]:
    """The goal capture cylinder (radius, half-height; m) judged on the true state: the autopilot
    captures the goal on its estimate, so the cylinder of ideal navigation (:data:`CAPTURE_RADIUS_M`,
    :data:`CAPTURE_HEIGHT_M`) grows by the navigation error's p95 over the flight (horizontal,
    vertical); ``terms`` gets their records."""
    out = []
    for name, base, nav, what in (("capture_radius_m", CAPTURE_RADIUS_M, sky.nav_horizontal_p95_m, "horizontal"),
                                  ("capture_height_m", CAPTURE_HEIGHT_M, sky.nav_vertical_p95_m, "vertical")):
        terms.append(Term(name, "goal capture cylinder with ideal navigation", base, "m"))
        if nav > 0:
            terms.append(Term(name, f"navigation error, {what} p95{_over(sky)}", nav, "m"))
        out.append(base + nav)
    return out[0], out[1]


def _over(sky: SkyInputs) -> str:
    """" over a N s flight" for a navigation term read at a flight duration (empty: none given)."""
    return f" over a {sky.nav_duration_s:.0f} s flight" if sky.nav_duration_s > 0 else ""


def energy_limit(battery, wind) -> tuple[float, list]:
    """The limit on a path's predicted energy in the worst steady case of the declared ``wind``
    (Wh) and its terms: what the battery may give down to the verdict's reserve (usable - reserve),
    less the turbulence's measured excess over the prediction (:data:`ENERGY_EXCESS`):
    (usable - reserve) / (1 + excess), so that a prediction within it, flown with that excess,
    still ends above the reserve."""
    excess = ENERGY_EXCESS[wind.turbulence]
    name = "max_energy_wh"
    terms = [Term(name, "usable energy (capacity x usable fraction)", battery.usable_wh, "Wh"),
             Term(name, "reserve left at the end (capacity x reserve fraction)", battery.reserve_wh, "Wh"),
             Term(name, f"{wind.turbulence} turbulence's energy beyond the prediction (p95 flown / predicted - 1)",
                  excess, ""),
             Term(name, "held against the worst case in the strongest mean wind", wind.speed_range_mps[1], "m/s")]
    return (battery.usable_wh - battery.reserve_wh) / (1.0 + excess), terms


def commanded_turn_radius_m(airspeed_mps: float, bank_deg: float, keep_fraction: float) -> float:
    """Calm-air radius of a coordinated turn at airspeed V that needs only ``keep_fraction`` of
    tan(``bank_deg``), the bank the autopilot commands at most (limit - guard): V^2 / (g k tan phi).
    The rest of the commanded bank is left for the guidance's corrections."""
    return airspeed_mps ** 2 / (G0_MPS2 * keep_fraction * math.tan(math.radians(bank_deg)))


def reserved_angle_deg(limit_deg: float, airspeed_mps: float, full_rad: float, reserve_mps: float) -> float:
    """A climb (or descent) angle limit that leaves ``reserve_mps`` of the full-throttle climb (idle
    descent) rate V sin(``full_rad``) to the vertical gusts: at most asin((V sin(full) - reserve) / V),
    never below :data:`MIN_RESERVED_ANGLE_RAD`; a limit that already leaves it stays."""
    v = airspeed_mps
    rate = v * math.sin(full_rad) - reserve_mps
    reserved = max(math.asin(max(min(rate / v, 1.0), -1.0)), MIN_RESERVED_ANGLE_RAD)
    return min(limit_deg, math.degrees(reserved))


def ground_angle_deg(air_angle_deg: float, wind_ratio: float) -> float:
    """The path angle over the ground of an air-relative ``air_angle_deg`` in a tailwind of
    ``wind_ratio`` x the airspeed: atan(V sin(gamma) / (V cos(gamma) + w)), the worst case for
    climbs and descents alike (a headwind steepens the ground angle the aircraft can fly)."""
    gamma = math.radians(air_angle_deg)
    return math.degrees(math.atan2(math.sin(gamma), math.cos(gamma) + wind_ratio))


def envelope_limits(c, aircraft, wind, envelope: EnvelopeInputs, sky: SkyInputs) -> tuple[dict, list]:
    """The turn radius, climb and descent angles the aircraft's envelope allows, keeping
    ``constraints.envelope_keep_fraction`` for the autopilot, in the declared ``[wind]``, and
    their terms.

    * Turn radius: for the bank the autopilot commands at most (the trimmed bank, at most the
      limit minus the bank guard), so that a planned turn leaves the guard to the gusts (a radius
      for the full limit had 5 of 340 light-turbulence runs overbank at fillets); over the ground
      at the worst ground speed V + w + :data:`GUST_GROUND_SPEED_SIGMA` sigma_u (the strongest
      mean wind, any direction, and the along-track gust) the calm radius grows by its square
      over V^2.
    * Climb and descent: ``keep`` x the full-throttle climb and idle descent angles, leaving the
      vertical gusts a reserve of climb and descent rate (:data:`GUST_CLIMB_RESERVE_SIGMA`,
      :data:`GUST_DESCENT_RESERVE_SIGMA`), then over the ground in the strongest mean tailwind
      (:func:`ground_angle_deg`).
    """
    keep, v = c.envelope_keep_fraction, aircraft.cruise_speed_mps
    bank = min(envelope.max_bank_trimmed_deg,
               aircraft.bank_limit_deg - bank_guard_deg(wind.turbulence, aircraft.bank_limit_deg))
    w = wind.speed_range_mps[1]
    gust = GUST_GROUND_SPEED_SIGMA * sky.gust_sigma_u_mps
    calm = commanded_turn_radius_m(v, bank, keep)
    ratio = w / v
    climb = reserved_angle_deg(keep * envelope.max_climb_angle_deg, v, math.radians(envelope.max_climb_angle_deg),
                               GUST_CLIMB_RESERVE_SIGMA * sky.gust_sigma_w_mps)
    descent = reserved_angle_deg(keep * abs(envelope.max_descent_angle_deg), v,
                                 abs(math.radians(envelope.max_descent_angle_deg)),
                                 GUST_DESCENT_RESERVE_SIGMA * sky.gust_sigma_w_mps)
    r = "min_turn_radius_m"
    terms = [Term(r, "commanded bank (trimmed, at most limit - guard)", bank, "deg"),
             Term(r, f"calm radius at {keep:g} of its tangent", calm, "m"),
             Term(r, "cruise airspeed", v, "m/s"), Term(r, "strongest mean wind", w, "m/s"),
             Term(r, f"{GUST_GROUND_SPEED_SIGMA:g} sigma_u horizontal gust", gust, "m/s")]
    for name, kept, k, sigma, out in (("max_climb_angle_deg", keep * envelope.max_climb_angle_deg,
                                       GUST_CLIMB_RESERVE_SIGMA, sky.gust_sigma_w_mps, climb),
                                      ("max_descent_angle_deg", keep * abs(envelope.max_descent_angle_deg),
                                       GUST_DESCENT_RESERVE_SIGMA, sky.gust_sigma_w_mps, descent)):
        terms += [Term(name, f"{keep:g} of the aircraft's", kept, "deg"),
                  Term(name, f"gust reserve {k:g} sigma_w", k * sigma, "m/s"),
                  Term(name, "air-relative, after the reserve", out, "deg"),
                  Term(name, "strongest mean tailwind", w, "m/s")]
    return {r: calm * (1.0 + (w + gust) / v) ** 2, "max_climb_angle_deg": ground_angle_deg(climb, ratio),
            "max_descent_angle_deg": ground_angle_deg(descent, ratio)}, terms
