"""One typed set of limits, derived once from the scenario, the aircraft and the declared sky.

:class:`Limits` has three tiers, each a frozen dataclass checked once, in its ``__post_init__``:

- ``planned`` (:class:`PlannedLimits`): what the planner's constraints hold every curve to
  (terrain + margin + allowance, ceiling - allowance, turn radius, climb and descent angles,
  segment angle, the corridor the flyable area is inset by);
- ``waypoint`` (:class:`WaypointLimits`): what a candidate's straight legs are re-checked
  against (:mod:`planner.path.waypoints`);
- ``flight`` (:class:`FlightTier`): what the flight check takes from the scenario: the limits
  its verdict judges the flown (true) state against and how far inside the bank limit the
  autopilot's bank commands stop.

:func:`derive_limits` is the only place they are worked out.  Its inputs are the scenario's
tables (limits given in the file stay as given: None = derived), the aircraft's measured
envelope (:class:`EnvelopeInputs`, plain numbers: ``flightcheck.envelope`` trims the JSBSim
model for them; None before it has, when the envelope limits are off) and what the declared
sky does at the scenario's heights (:class:`SkyInputs`, plain numbers from
``flightcheck.turbulence`` and the navigation preset).  The planner never imports flightcheck:
the numbers come in through these two.  The terms each derived limit is made of are worked out
in :mod:`planner.limit_terms`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from planner import allowance
from planner.limit_terms import (CAPTURE_HEIGHT_M, CAPTURE_RADIUS_M, Term, allowances, bank_guard_deg,
                                  capture_limits, energy_limit, envelope_limits)


@dataclass(frozen=True)
class EnvelopeInputs:
    """The aircraft-measured inputs (``flightcheck.envelope.FlightEnvelope.inputs``): the largest
    bank a level coordinated turn trims at (deg, at most the bank limit), the full-throttle climb
    and the idle descent path angles at cruise (deg, air-relative; the descent negative; NaN where
    the trim failed)."""

    max_bank_trimmed_deg: float
    max_climb_angle_deg: float
    max_descent_angle_deg: float

    def __post_init__(self):
        _positive("EnvelopeInputs", "max_bank_trimmed_deg", self.max_bank_trimmed_deg, zero=True)


@dataclass(frozen=True)
class SkyInputs:
    """What the declared sky does at the scenario's heights, as plain numbers: the vertical gust
    sigma (m/s) at the highest height a plan may fly and the horizontal one at the lowest
    (:func:`gust_heights_m`; ``flightcheck.turbulence.scales``), and the navigation error's p95
    horizontally and vertically (m; 0 for an ideal navigation; ``flightcheck.sensors``) over a
    flight of ``nav_duration_s`` (:func:`planner.limit_terms.navigation_duration_s`)."""

    gust_sigma_w_mps: float = 0.0
    nav_horizontal_p95_m: float = 0.0
    nav_vertical_p95_m: float = 0.0
    gust_sigma_u_mps: float = 0.0
    nav_duration_s: float = 0.0     # the flight duration the navigation p95s are read at (0: none)

    def __post_init__(self):
        for name in ("gust_sigma_w_mps", "nav_horizontal_p95_m", "nav_vertical_p95_m", "gust_sigma_u_mps",
                     "nav_duration_s"):
            _positive("SkyInputs", name, getattr(self, name), zero=True)


@dataclass(frozen=True)
class BatteryInputs:
    """What the aircraft's battery may give a mission, as plain numbers (Wh): ``usable_wh`` (the
    capacity x its usable fraction) and ``reserve_wh`` (the capacity x the reserve fraction that
    must be left at the end), from the flight check's energy store (``flightcheck.energy``)."""

    usable_wh: float
    reserve_wh: float

    def __post_init__(self):
        _positive("BatteryInputs", "usable_wh", self.usable_wh)
        _positive("BatteryInputs", "reserve_wh", self.reserve_wh, zero=True)
        if not self.reserve_wh < self.usable_wh:
            raise ValueError(f"BatteryInputs.reserve_wh must be below usable_wh, got {self.reserve_wh!r}")


def _positive(cls: str, name: str, v, zero: bool = False) -> None:
    ok = isinstance(v, (int, float)) and math.isfinite(v) and (v >= 0 if zero else v > 0)
    if not ok:
        raise ValueError(f"{cls}.{name} must be a {'non-negative' if zero else 'positive'} number, got {v!r}")


@dataclass(frozen=True)
class PlannedLimits:
    """What the planner holds every curve to (m, deg; 0 turns an envelope limit off).

    ``tracking_allowance_m`` is kept below the ceiling and ``clearance_allowance_m`` above
    terrain + margin, so that a flight tracking the plan within them still meets the limits
    themselves; ``corridor_half_width_m`` is the flight check's limit on the horizontal
    distance from the path, and the planner keeps its paths that far inside the flyable area.
    """

    clearance_margin_m: float
    ceiling_m: float
    tracking_allowance_m: float
    clearance_allowance_m: float
    corridor_half_width_m: float
    min_segment_angle_deg: float
    min_turn_radius_m: float = 0.0
    max_climb_angle_deg: float = 0.0
    max_descent_angle_deg: float = 0.0
    #: the limit on a path's predicted energy (Wh; 0: none): ``[constraints] max_energy_wh`` (on
    #: the mean over the declared wind), or derived from the battery (on the worst steady case of
    #: the declared wind, :func:`planner.limit_terms.energy_limit`)
    max_energy_wh: float = 0.0

    def __post_init__(self):
        for name in ("clearance_margin_m", "tracking_allowance_m", "clearance_allowance_m", "min_turn_radius_m",
                     "max_climb_angle_deg", "max_descent_angle_deg", "max_energy_wh"):
            _positive("PlannedLimits", name, getattr(self, name), zero=True)
        _positive("PlannedLimits", "corridor_half_width_m", self.corridor_half_width_m)
        for name in ("max_climb_angle_deg", "max_descent_angle_deg"):
            if not getattr(self, name) < 90.0:
                raise ValueError(f"PlannedLimits.{name} must be below 90 deg, got {getattr(self, name)!r}")

    # The names the planner's constraints read.
    allowance_m = property(lambda self: self.tracking_allowance_m)
    ground_allowance_m = property(lambda self: self.clearance_allowance_m)
    corridor_m = property(lambda self: self.corridor_half_width_m)

    @property
    def planned_clearance_m(self) -> float:
        """The clearance the planner demands: margin plus the allowance above terrain + margin."""
        return self.clearance_margin_m + self.ground_allowance_m

    @property
    def planned_ceiling_m(self) -> float:
        """The highest altitude the planner allows: ceiling minus the allowance below it."""
        return self.ceiling_m - self.allowance_m


@dataclass(frozen=True)
class WaypointLimits:
    """What a candidate's legs are re-checked against (0 turns a limit off); m and deg."""

    tolerance_m: float
    clearance_margin_m: float
    ceiling_m: float
    min_turn_radius_m: float = 0.0
    max_climb_angle_deg: float = 0.0
    max_descent_angle_deg: float = 0.0

    def __post_init__(self):
        if not (math.isfinite(self.tolerance_m) and self.tolerance_m > 0):
            raise ValueError(f"waypoint tolerance must be > 0 m, got {self.tolerance_m}")


@dataclass(frozen=True)
class FlightTier:
    """What the flight check takes from the scenario (``flightcheck.flight.FlightConfig.from_limits``;
    the verdict's other limits, load factor, stall margin, capture, energy, are the flight check's):
    the limits it judges the true state against (``clearance_margin_m``, ``ceiling_m``,
    ``corridor_half_width_m``, ``bank_limit_deg``, ``flyable_extent_m`` (x_min, x_max, y_min, y_max),
    ``flyable_polygon_m`` (vertices, empty: the extent is the area)) and how the autopilot flies:
    ``bank_guard_deg`` (its bank commands stop that far inside the limit, :data:`BANK_GUARD_DEG`)
    and ``waypoint_turn_radius_m`` (the turns joining a mission's legs; 0: none); the goal capture
    cylinder (``capture_radius_m``, ``capture_height_m``: :data:`CAPTURE_RADIUS_M`,
    :data:`CAPTURE_HEIGHT_M` + the navigation error, :func:`planner.limit_terms.capture_limits`)."""

    clearance_margin_m: float
    ceiling_m: float
    corridor_half_width_m: float
    bank_limit_deg: float
    bank_guard_deg: float
    waypoint_turn_radius_m: float
    flyable_extent_m: tuple[float, float, float, float]
    flyable_polygon_m: tuple = ()
    capture_radius_m: float = CAPTURE_RADIUS_M
    capture_height_m: float = CAPTURE_HEIGHT_M

    def __post_init__(self):
        for name in ("corridor_half_width_m", "capture_radius_m", "capture_height_m"):
            _positive("FlightTier", name, getattr(self, name))
        _positive("FlightTier", "waypoint_turn_radius_m", self.waypoint_turn_radius_m, zero=True)
        if not 0.0 <= self.bank_guard_deg < self.bank_limit_deg - 1.0:
            raise ValueError(f"FlightTier.bank_guard_deg must be >= 0 and < bank_limit_deg - 1, got "
                             f"{self.bank_guard_deg!r}")
        x0, x1, y0, y1 = self.flyable_extent_m
        if not (x0 < x1 and y0 < y1):
            raise ValueError(f"FlightTier.flyable_extent_m must be (x_min, x_max, y_min, y_max), got "
                             f"{self.flyable_extent_m}")


#: the planner's constraint -> the derived limit that holds a path to it
CONSTRAINT_LIMITS = {"clearance": "clearance_allowance_m", "ceiling": "tracking_allowance_m",
                     "extent": "corridor_half_width_m", "turn_radius": "min_turn_radius_m",
                     "climb_angle": "max_climb_angle_deg", "descent_angle": "max_descent_angle_deg",
                     "energy": "max_energy_wh"}


#: a flight verdict's reason -> the derived limits that plan (or judge) against it: a flight that
#: overbanks flew a turn the radius (and the bank guard) did not leave room for, one below the
#: margin had less clearance allowance than it needed, one outside the goal's cylinder missed it by
#: more than the capture terms allow.  Reasons with no derived limit (energy, trim) have none.
REASON_LIMITS = {"bank_limit_exceeded": ("min_turn_radius_m", "bank_guard_deg"),
                 "load_factor_exceeded": ("min_turn_radius_m",),
                 "clearance_below_margin": ("clearance_allowance_m",), "crash": ("clearance_allowance_m",),
                 "ceiling_exceeded": ("tracking_allowance_m",),
                 "corridor_exceeded": ("corridor_half_width_m",), "left_map": ("corridor_half_width_m",),
                 "airspace_entered": ("corridor_half_width_m", "tracking_allowance_m"),
                 "goal_not_reached": ("capture_radius_m", "capture_height_m"),
                 "airspeed_below_stall_margin": ("max_climb_angle_deg",), "overspeed": ("max_descent_angle_deg",),
                 "energy_reserve_below_margin": ("max_energy_wh",)}


@dataclass(frozen=True)
class Limits:
    """The three tiers of one scenario's limits (see the module docstring) and the terms each
    derived limit was worked out from (``terms``; none for a limit the file gives)."""

    planned: PlannedLimits
    waypoint: WaypointLimits
    flight: FlightTier
    terms: tuple[Term, ...] = ()

    def explain(self, limit: str) -> str:
        """``limit``'s value and its terms in words, e.g. for a diagnosis: "min_turn_radius_m
        305.2 m: calm radius at the commanded bank 118.1 m, ..." (empty: not derived)."""
        terms = [t for t in self.terms if t.limit == limit]
        if not terms:
            return ""
        value = getattr(self.planned if hasattr(self.planned, limit) else self.flight, limit)
        return f"{limit} {value:.4g}: " + ", ".join(f"{t.name} {t.value:.4g} {t.unit}" for t in terms)

    def diagnosis(self, constraints) -> str:
        """What the derived limits behind the planner's ``constraints`` (names, e.g. "clearance",
        "turn_radius") were worked out from: "; derived limits: ..." (empty: none derived), so a
        plan that cannot meet them says which term made it impossible."""
        parts = [self.explain(CONSTRAINT_LIMITS[n]) for n in dict.fromkeys(constraints) if n in CONSTRAINT_LIMITS]
        parts = [p for p in parts if p]
        return f"; derived limits: {'; '.join(parts)}" if parts else ""

    def flown_diagnosis(self, reasons) -> str:
        """What the derived limits behind the verdict ``reasons`` (names, most frequent first)
        were worked out from: "; derived limits: ..." (empty: none derived), so a scenario whose
        flights all fail says which term did not hold."""
        names = [n for r in reasons for n in REASON_LIMITS.get(r, ())]
        parts = [p for p in (self.explain(n) for n in dict.fromkeys(names)) if p]
        return f"; derived limits: {'; '.join(parts)}" if parts else ""


def planned_limits(c, aircraft, wind, terrain, envelope: EnvelopeInputs | None = None,
                   sky: SkyInputs = SkyInputs(), battery: BatteryInputs | None = None) -> PlannedLimits:
    """The planned tier from the ``[constraints]`` ``c``, ``[aircraft]``, ``[wind]``, the terrain and
    the measured inputs (envelope None: the envelope limits the file leaves out are off; battery
    None: no energy limit unless the file gives one)."""
    return _planned(c, aircraft, wind, terrain, envelope, sky, battery)[0]


def _planned(c, aircraft, wind, terrain, envelope, sky, battery=None) -> tuple[PlannedLimits, list]:
    a, ground, corridor, terms = allowances(c, wind, terrain, sky)
    derived, more = envelope_limits(c, aircraft, wind, envelope, sky) if envelope is not None else ({}, [])

    def envelope_limit(name):
        given = getattr(c, name)
        return float(given) if given is not None else float(derived.get(name, 0.0))

    terms += [t for t in more if getattr(c, t.limit) is None]
    energy = c.max_energy_wh
    if energy is None and battery is not None:
        energy, energy_terms = energy_limit(battery, wind)
        terms += energy_terms
    return PlannedLimits(c.clearance_margin_m, c.ceiling_m, a, ground, corridor, c.min_segment_angle_deg,
                         envelope_limit("min_turn_radius_m"), envelope_limit("max_climb_angle_deg"),
                         envelope_limit("max_descent_angle_deg"), float(energy or 0.0)), terms


def waypoint_limits(planned: PlannedLimits, export) -> WaypointLimits:
    """The legs' tier: ``[export] waypoint_tolerance_m`` and the planned limits.  The legs keep the
    autopilot's share of each allowance above terrain + margin and below the ceiling (the curve kept
    all of it): half of it, and all beyond :data:`planner.allowance.WAYPOINT_SHARE_M` of it (the
    allowance a turbulence needs is the autopilot's); legs that used the whole allowance left none
    (paper-p2 A flew 3.6 m below the margin)."""
    def keep(a):
        return max(0.5 * a, a - allowance.WAYPOINT_SHARE_M)

    p = planned
    tolerance = export.tolerance_m(min(p.allowance_m, p.ground_allowance_m))
    return WaypointLimits(tolerance, p.clearance_margin_m + keep(p.ground_allowance_m), p.ceiling_m - keep(p.allowance_m),
                          p.min_turn_radius_m, p.max_climb_angle_deg, p.max_descent_angle_deg)


def derive_limits(c, aircraft, wind, export, terrain, flyable_extent_m, flyable_polygon_m=None,
                  envelope: EnvelopeInputs | None = None, sky: SkyInputs = SkyInputs(),
                  battery: BatteryInputs | None = None) -> Limits:
    """Every limit of a scenario, from its tables (``[constraints]`` ``c``, ``[aircraft]``,
    ``[wind]``, ``[export]``), its terrain and flyable area, and the measured inputs (``battery``:
    what the aircraft's battery may give, with a power model to predict against; None: no derived
    energy limit)."""
    planned, terms = _planned(c, aircraft, wind, terrain, envelope, sky, battery)
    guard = bank_guard_deg(wind.turbulence, aircraft.bank_limit_deg)
    capture_radius, capture_height = capture_limits(sky, terms)
    flight = FlightTier(c.clearance_margin_m, c.ceiling_m, planned.corridor_half_width_m, aircraft.bank_limit_deg,
                        guard, planned.min_turn_radius_m, tuple(float(v) for v in flyable_extent_m),
                        tuple(flyable_polygon_m or ()), capture_radius, capture_height)
    terms.append(Term("bank_guard_deg", f"bank guard for {wind.turbulence} turbulence (at most half the limit)",
                      guard, "deg"))
    return Limits(planned, waypoint_limits(planned, export), flight, tuple(terms))


def gust_heights_m(c, planned: PlannedLimits, terrain_min_m: float, terrain_max_m: float,
                   model: str = "agl") -> tuple[float, float]:
    """(lowest, highest) height a plan may fly at, for the gusts' sigmas: above the terrain the
    clearance height (margin + allowance) and the ceiling over the lowest terrain; for JSBSim's
    turbulence model (keyed to sea level) the highest terrain + that clearance and the ceiling."""
    low = planned.clearance_margin_m + planned.clearance_allowance_m
    if model == "agl":
        return min(low, c.ceiling_m - terrain_min_m), c.ceiling_m - terrain_min_m
    return min(terrain_max_m + low, c.ceiling_m), c.ceiling_m
