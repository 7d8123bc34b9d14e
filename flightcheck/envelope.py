"""Flight envelope measured from the model by trimming, for the planner's constraints.

- min_turn_radius_m: V^2 / (g tan(bank)) at cruise for the largest bank <= the limit at
  which a level coordinated turn trims with throttle and surfaces inside their ranges.
- max_climb_angle_deg: path angle of the trim at cruise speed with full throttle.
- max_descent_angle_deg: path angle of the trim at cruise speed with idle (negative).
  Either is NaN when that trim does not converge (so far: the c172p's piston engine).
- stall_speed_mps: 1 g stall at sea level, sqrt(2 W / (rho S CL_max)), with CL_max
  from an alpha sweep of the model's aerodynamics.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from flightcheck import properties as P
from flightcheck.model import SEA_LEVEL_RHO, TrimPoint, max_lift_coefficient, prepare, trim

ENVELOPE_ALTITUDE_M = 500.0


@dataclass(frozen=True)
class FlightEnvelope:
    aircraft: str
    cruise_speed_mps: float
    bank_limit_deg: float
    min_turn_radius_m: float
    max_bank_trimmed_deg: float
    max_climb_angle_deg: float
    max_descent_angle_deg: float
    stall_speed_mps: float
    cl_max: float
    level: TrimPoint
    turn: TrimPoint
    climb: TrimPoint
    descent: TrimPoint

    @property
    def max_climb_rad(self) -> float:
        return math.radians(self.max_climb_angle_deg)

    @property
    def max_descent_rad(self) -> float:
        return math.radians(self.max_descent_angle_deg)

    def planner_limits(self, margin: float = 0.8) -> dict:
        """Scenario fields for the planner, keeping `margin` of the climb/descent angles and
        of the bank (radius at atan(margin tan(bank))) for the autopilot to correct errors."""
        return {"min_turn_radius_m": self.min_turn_radius_m / margin,
                "max_climb_angle_deg": margin * self.max_climb_angle_deg,
                "max_descent_angle_deg": margin * abs(self.max_descent_angle_deg)}


def _inside(tp: TrimPoint) -> bool:
    return tp.success and 0.0 <= tp.throttle < 0.999 and max(abs(tp.elevator), abs(tp.aileron), abs(tp.rudder)) < 0.95


def flight_envelope(aircraft: str, cruise_speed_mps: float, bank_limit_deg: float,
                    rate_hz: float = 120.0) -> FlightEnvelope:
    """Measure the envelope of `aircraft` at `cruise_speed_mps` (takes about a second)."""
    fdm = prepare(aircraft, rate_hz, 45.0, 0.0, ENVELOPE_ALTITUDE_M, 0.0)
    level = trim(fdm, cruise_speed_mps)
    climb = trim(fdm, cruise_speed_mps, throttle=1.0)
    descent = trim(fdm, cruise_speed_mps, throttle=0.0)
    bank = math.radians(bank_limit_deg)
    turn = trim(fdm, cruise_speed_mps, bank_rad=bank)
    lo, hi = 0.0, bank
    if not _inside(turn):                       # bisect on the bank angle that still trims
        for _ in range(8):
            mid = 0.5 * (lo + hi)
            tp = trim(fdm, cruise_speed_mps, bank_rad=mid)
            lo, hi, turn = (mid, hi, tp) if _inside(tp) else (lo, mid, turn)
        bank = lo
    radius = cruise_speed_mps ** 2 / (P.G0_MPS2 * math.tan(bank)) if bank > 0 else math.inf
    cl_max, _alpha = max_lift_coefficient(fdm, cruise_speed_mps)
    weight_n = P.slug_to_kg(fdm[P.MASS_SLUGS]) * P.G0_MPS2
    area_m2 = fdm[P.WING_AREA_SQFT] * P.FT_M ** 2
    vs = math.sqrt(2.0 * weight_n / (SEA_LEVEL_RHO * area_m2 * cl_max))
    return FlightEnvelope(aircraft, cruise_speed_mps, bank_limit_deg, radius, math.degrees(bank),
                          math.degrees(climb.gamma_rad) if climb.success else math.nan,
                          math.degrees(descent.gamma_rad) if descent.success else math.nan, vs, cl_max,
                          level, turn, climb, descent)
