"""Mean wind and MIL-spec turbulence for one flight: `WindCondition` and its injection into a
trimmed JSBSim model.

JSBSim (1.3.3, checked by its effect on a flight):

* `atmosphere/wind-{north,east,down}-fps` is the air mass velocity (towards which it blows).
* `run_ic()` copies the initial-condition wind into the atmosphere, and trimming calls it
  many times, so the wind is set after the last `run_ic` of the trim.  Writing only the
  atmosphere's wind makes the airspeed jump by the along-track wind; instead the initial
  condition gets the wind (`ic/vw-mag-fps`, `ic/vw-dir-deg`) and a ground velocity equal to
  the trimmed air velocity plus the wind (`ic/v{n,e,d}-fps`), and `run_ic` runs once more:
  airspeed, alpha and beta stay at their trimmed values.  `ic/vw-*` together with
  `ic/vt-fps` uses the opposite sign convention, so the airspeed is never written here.
* Turbulence: `atmosphere/turb-type` 3 is the MIL-spec Dryden model (4 Tustin; 5 silently
  does nothing), scaled by the wind speed at 20 ft and a severity row (probability of
  exceedance).  `atmosphere/randomseed` gives it its own generator, so one seed reproduces a
  flight bit for bit; seed 0 equals seed 1, hence seeds start at 1.  JSBSim keys the
  turbulence to the altitude above sea level, not above the terrain: over a DEM above ~600 m
  it flies the spec's high-altitude form 50 m above the ground.  So by default (``model`` =
  "agl") the turbulence is :mod:`flightcheck.turbulence`, the spec keyed to the height above the
  terrain under the aircraft, injected by the flight loop as ``atmosphere/gust-*-fps`` with
  JSBSim's turbulence off; ``model`` = "jsbsim" keeps JSBSim's own, for comparison.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from flightcheck import properties as P
from flightcheck.errors import FlightCheckError
from flightcheck.turbulence import w20_mps

#: Dryden turbulence model number in JSBSim.
MILSPEC_DRYDEN = 3
#: level -> JSBSim's MIL-F-8785C severity row: probabilities of exceedance 1e-2, 1e-3 and 1e-5
#: for light, moderate and severe (rows 3, 4 and 6 of its table).  The wind at 20 ft, 15, 30 and
#: 45 kt, is flightcheck.turbulence's (W20_KT, w20_mps), the same for both models.
TURBULENCE = {"none": 0, "light": 3, "moderate": 4, "severe": 6}
#: level -> the bank guard (deg): how far inside the bank limit the autopilot's bank commands
#: stop (FlightConfig.bank_guard_deg), so that a gust rolling the aircraft past its command
#: stays inside the limit; the planner's turn radius is derived for the bank left
#: (plan_then_fly.pipeline.with_derived_limits).  Measured with benchmarks/bench_dispersion.py
#: (--runs 12, 60 flights a cell, 6 deg guard = 34 deg command cap at a 40 deg limit): the
#: largest bank flown was 36.5 deg in light, 36.0 in moderate, 37.6 in severe turbulence (400 m
#: ASL; severe at 1000 m loses the path, 56 deg), and 38.8 deg over the 340 light runs of the
#: default run: 2-5 deg past the cap, so 6 deg holds for every level.  With the default
#: turbulence keyed to the height above the terrain (flightcheck.turbulence, without JSBSim's
#: turbulence roll rates; --runs 8, 50-600 m above the ground) the largest bank was 37.1 deg in
#: light, 37.8 in moderate and 37.7 in severe turbulence (severe at 600 m loses the path, 40.6).
#: With the L1 period 13 s (was 15; --runs 6 --heights 50 300): 38.7 light, 38.9 moderate.
#: With the curvature feed-forward averaged over 1.5 s and dive_factor 4 (--runs 8, 50-600 m):
#: 38.5 light, 39.3 moderate, 39.0 severe at 50 m (41.8 at 600 m, where it loses the path).
#: Re-measure when the autopilot changes; a level that needs more gets it here.
BANK_GUARD_DEG = {"none": 6.0, "light": 6.0, "moderate": 6.0, "severe": 6.0}
#: "agl": flightcheck.turbulence (height above the terrain); "jsbsim": JSBSim's (above sea level)
TURBULENCE_MODELS = ("agl", "jsbsim")
MAX_SEED = 2**31 - 1          # JSBSim's seed is a C int
MAX_WIND_MPS = 60.0           # beyond any small UAV's cruise speed; a typo rather than weather


@dataclass(frozen=True)
class WindCondition:
    """The weather of one flight.

    speed_mps: mean horizontal wind; from_deg: meteorological direction it blows *from*,
    degrees true (270 = a westerly, blowing towards the east); turbulence: a key of
    `TURBULENCE`; seed: the turbulence generator's seed, 1..2**31-1; model: a key of
    `TURBULENCE_MODELS`.
    """

    speed_mps: float = 0.0
    from_deg: float = 0.0
    turbulence: str = "none"
    seed: int = 1
    model: str = "agl"

    def __post_init__(self):
        if not (isinstance(self.speed_mps, (int, float)) and 0.0 <= self.speed_mps <= MAX_WIND_MPS):
            raise FlightCheckError(f"WindCondition.speed_mps must be in [0, {MAX_WIND_MPS:g}], got {self.speed_mps!r}")
        if not (isinstance(self.from_deg, (int, float)) and math.isfinite(self.from_deg)):
            raise FlightCheckError(f"WindCondition.from_deg must be a finite number, got {self.from_deg!r}")
        if self.turbulence not in TURBULENCE:
            raise FlightCheckError(f"WindCondition.turbulence must be one of {', '.join(TURBULENCE)}, "
                                   f"got {self.turbulence!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 1 <= self.seed <= MAX_SEED:
            raise FlightCheckError(f"WindCondition.seed must be an integer in [1, {MAX_SEED}], got {self.seed!r}")
        if self.model not in TURBULENCE_MODELS:
            raise FlightCheckError(f"WindCondition.model must be one of {', '.join(TURBULENCE_MODELS)}, "
                                   f"got {self.model!r}")

    @property
    def north_east_mps(self) -> tuple[float, float]:
        """The air mass velocity (north, east) in m/s: towards from_deg + 180."""
        towards = math.radians(self.from_deg) + math.pi
        return self.speed_mps * math.cos(towards), self.speed_mps * math.sin(towards)

    @property
    def turbulent(self) -> bool:
        return self.turbulence != "none"


def inject_wind(fdm, wind: WindCondition) -> None:
    """Give a trimmed FDM the mean wind and, for ``model`` "jsbsim", JSBSim's turbulence of
    `wind`, keeping its air-relative state (airspeed, alpha, beta, attitude, body rates) as
    trimmed.  Call after the last `run_ic` (trim, control derivatives); see the module
    docstring.  The "agl" turbulence is the flight loop's (flightcheck.turbulence.gusts_for)."""
    wn, we = wind.north_east_mps
    # Air velocity = ground velocity - the wind already there (zero after a calm trim).
    air = [fdm[v] - fdm[w] for v, w in ((P.V_NORTH_FPS, P.WIND_NORTH_FPS), (P.V_EAST_FPS, P.WIND_EAST_FPS),
                                         (P.V_DOWN_FPS, P.WIND_DOWN_FPS))]
    fdm[P.IC_WIND_MAG_FPS] = P.m_to_ft(wind.speed_mps)
    fdm[P.IC_WIND_DIR_DEG] = (wind.from_deg + 180.0) % 360.0
    fdm[P.IC_VN_FPS] = air[0] + P.m_to_ft(wn)
    fdm[P.IC_VE_FPS] = air[1] + P.m_to_ft(we)
    fdm[P.IC_VD_FPS] = air[2]
    fdm.run_ic()
    fdm[P.TURB_TYPE] = 0
    if wind.turbulent and wind.model == "jsbsim":
        fdm[P.TURB_RANDOM_SEED] = wind.seed
        fdm[P.TURB_TYPE] = MILSPEC_DRYDEN
        fdm[P.TURB_WINDSPEED_20FT_FPS] = P.m_to_ft(w20_mps(wind.turbulence))
        fdm[P.TURB_SEVERITY] = TURBULENCE[wind.turbulence]


def limits_in_wind(limits: dict, airspeed_mps: float, wind_mps: float) -> dict:
    """Calm-air planner limits (`FlightEnvelope.planner_limits`) made to hold in a mean wind of
    up to `wind_mps` from any direction.

    * Turn radius: a turn over the ground at ground speed V + w needs the bank of radius
      (V + w)^2 / (g tan phi), so the calm radius grows by ((V + w) / V)^2.
    * Climb and descent: the air-relative path angle gamma is what the engine limits; over the
      ground it is atan(V sin gamma / (V cos gamma + w)) with a tailwind w, the worst case for
      both (a headwind steepens the ground angle the aircraft can fly).
    """
    ratio = wind_mps / airspeed_mps
    out = dict(limits)
    out["min_turn_radius_m"] = limits["min_turn_radius_m"] * (1.0 + ratio) ** 2
    for name in ("max_climb_angle_deg", "max_descent_angle_deg"):
        gamma = math.radians(limits[name])
        out[name] = math.degrees(math.atan2(math.sin(gamma), math.cos(gamma) + ratio))
    return out


#: The climb and descent rate a plan leaves for the vertical gusts of its declared turbulence,
#: in sigma_w (the spec's vertical gust sigma, flightcheck.turbulence.scales, at the scenario's
#: largest height above the terrain).  A climb has only the throttle: in a downdraft at full
#: throttle the aircraft can trade no more than its few metres of kinetic energy, so a climb
#: planned at 80 % of the full-throttle rate (1 m/s left at 25 m/s) sank 66 m below the path
#: in a 20 s downdraft of ~3 m/s (Jacksboro, 500 m above the ground, sigma_w 2.2 m/s).  A
#: descent can also dive, gaining speed (AutopilotGains.dive_factor), so it keeps half as much.
#: Measured on Jacksboro's light-turbulence runs (10 candidates x 20, dive_factor 4, the 40.1 m
#: allowance of then): per-run vertical RMS above 3 m on 10 of the 24 worst runs with no reserve,
#: on 2 of 200 with the climb reserve alone, on none with both (largest 2.3 m, median 0.51 m);
#: with the averaged curvature and the allowance re-measured (21.5 m): none, largest 1.75 m.
GUST_CLIMB_RESERVE_SIGMA = 1.0
GUST_DESCENT_RESERVE_SIGMA = 0.5
#: the smallest planned climb or descent angle a reserve may leave (rad): a plan must still climb
MIN_RESERVED_ANGLE_RAD = math.radians(1.0)


def limits_in_turbulence(limits: dict, airspeed_mps: float, max_climb_rad: float, max_descent_rad: float,
                         sigma_w_mps: float) -> dict:
    """Calm-air planner limits (`FlightEnvelope.planner_limits`, air-relative) that leave the
    vertical gusts a reserve of climb and descent rate: the planned climb rate V sin(gamma) at most
    the full-throttle climb rate V sin(`max_climb_rad`) minus GUST_CLIMB_RESERVE_SIGMA x
    `sigma_w_mps`, the descent rate at most the idle descent rate (`max_descent_rad` < 0) minus
    GUST_DESCENT_RESERVE_SIGMA x sigma_w (never below MIN_RESERVED_ANGLE_RAD); no tighter
    than needed: a limit that already leaves the reserve stays.  Before `limits_in_wind`."""
    out = dict(limits)
    v = airspeed_mps
    for name, full_rad, k in (("max_climb_angle_deg", max_climb_rad, GUST_CLIMB_RESERVE_SIGMA),
                              ("max_descent_angle_deg", abs(max_descent_rad), GUST_DESCENT_RESERVE_SIGMA)):
        rate = v * math.sin(full_rad) - k * sigma_w_mps
        reserved = max(math.asin(max(min(rate / v, 1.0), -1.0)), MIN_RESERVED_ANGLE_RAD)
        out[name] = min(limits[name], math.degrees(reserved))
    return out


def bank_guard_deg(turbulence: str, bank_limit_deg: float) -> float:
    """The bank guard for ``turbulence`` (:data:`BANK_GUARD_DEG`), at most half the bank limit
    (the autopilot must still be able to turn)."""
    return min(BANK_GUARD_DEG[turbulence], 0.5 * bank_limit_deg)


def commanded_turn_radius_m(airspeed_mps: float, bank_deg: float, keep_fraction: float) -> float:
    """Calm-air radius of a coordinated turn at airspeed V that needs only ``keep_fraction`` of
    tan(``bank_deg``), the bank the autopilot commands at most (limit - guard): V^2 / (g k tan phi).
    The rest of the commanded bank is left for the guidance's corrections; ``limits_in_wind``
    then scales it to the worst-case ground speed."""
    return airspeed_mps ** 2 / (P.G0_MPS2 * keep_fraction * math.tan(math.radians(bank_deg)))
