"""Load a JSBSim model by name, spin its rotor up with the airframe frozen, and trim it.

Models are looked up first in the project's `aircraft/` folder (our Aerosonde), then in
the jsbsim package (its shipped `c172p`, ...); engines and systems not found beside the
model come from the jsbsim package.  JSBSim writes no files here: output is disabled and
no script or output directive is loaded.
"""
from __future__ import annotations

import io
import math
from contextlib import redirect_stdout
from dataclasses import dataclass
from functools import lru_cache
from importlib.resources import files
from pathlib import Path

import jsbsim
import numpy as np
from scipy.optimize import least_squares

from flightcheck import properties as P
from flightcheck.errors import FlightCheckError

# The repo's aircraft/ folder, installed as package data (pyproject.toml); JSBSim needs a real
# folder, which a regular (not zipped) install is.
PROJECT_AIRCRAFT_DIR = Path(files("flightcheck.aircraft"))
# JSBSim's own data (aircraft/, engine/, systems/) is the jsbsim package's folder.
# jsbsim.get_default_root_dir() finds that folder only among site.getsitepackages(), so it fails
# where jsbsim is imported from elsewhere (PYTHONPATH, a venv's packages seen through a .pth file).
JSBSIM_ROOT_DIR = Path(jsbsim.__file__).parent
SPIN_UP_S = 2.0          # frozen-airframe rotor spin-up before trimming, s
SETTLE_S = 2.0           # frozen steps per trim evaluation: servo lag (50 ms) and rotor settle


def available_aircraft() -> list[str]:
    """Names accepted by `load_fdm`: the project's models, then the jsbsim package's."""
    ours = sorted(p.name for p in PROJECT_AIRCRAFT_DIR.iterdir() if (p / f"{p.name}.xml").is_file())
    theirs_dir = JSBSIM_ROOT_DIR / "aircraft"
    theirs = sorted(p.name for p in theirs_dir.iterdir() if (p / f"{p.name}.xml").is_file())
    return ours + [n for n in theirs if n not in ours]


def _aircraft_dir(name: str) -> Path:
    for base in (PROJECT_AIRCRAFT_DIR, JSBSIM_ROOT_DIR / "aircraft"):
        if (base / name / f"{name}.xml").is_file():
            return base
    raise FlightCheckError(f"unknown aircraft {name!r}; available: {', '.join(available_aircraft())}")


#: JSBSim's length units in an aircraft file, in m (its default is inches).
_LENGTH_M = {"M": 1.0, "CM": 0.01, "MM": 0.001, "IN": 0.0254, "FT": P.FT_M}


def structure_points_m(name: str) -> tuple[tuple[float, float, float], ...]:
    """The airframe points flightcheck itself checks for ground contact: the ``<contact>``
    locations of the aircraft file's ``<flightcheck_structure>`` element (JSBSim ignores it; our
    Aerosonde lists its belly, nose, tail and wing tips there), as offsets from the CG in body
    axes (x forward, y right, z down), m.  Contact points in ``<ground_reactions>`` stay
    JSBSim's, judged by their forces.  None listed: ()."""
    import xml.etree.ElementTree as ET

    path = _aircraft_dir(name) / name / f"{name}.xml"
    root = ET.parse(path).getroot()

    def metres(location) -> np.ndarray:
        unit = _LENGTH_M.get(location.get("unit", "IN").upper())
        if unit is None:
            raise FlightCheckError(f"{path}: unknown length unit {location.get('unit')!r}")
        return unit * np.array([float(location.findtext(axis, "0")) for axis in ("x", "y", "z")])

    cg = root.find("mass_balance/location[@name='CG']")
    cg_m = metres(cg) if cg is not None else np.zeros(3)
    points = []
    for location in root.findall("flightcheck_structure/contact/location"):
        sx, sy, sz = metres(location) - cg_m     # JSBSim's structural frame: x aft, y right, z up
        points.append((float(-sx), float(sy), float(-sz)))
    return tuple(points)


#: Published never-exceed speeds (kt calibrated) of JSBSim's shipped models, whose files carry
#: none: Cessna 172P, Pilot's Operating Handbook section 2, airspeed limitations: Vne 160 KIAS =
#: 158 KCAS (as the 172N's 160 KIAS; the 163 KIAS / 160 KCAS often quoted is the 172R/S's).
PUBLISHED_VNE_KCAS = {"c172p": 158.0}


@lru_cache(maxsize=None)
def never_exceed_speed_mps(name: str) -> float:
    """The never-exceed calibrated airspeed of model ``name`` (m/s): the ``never_exceed_cas_mps``
    attribute of the aircraft file's ``<flightcheck_limits>`` element (JSBSim ignores it; the
    Aerosonde's value and its source are in its README), else :data:`PUBLISHED_VNE_KCAS`, else
    inf (none known: not judged)."""
    import xml.etree.ElementTree as ET

    path = _aircraft_dir(name) / name / f"{name}.xml"
    element = ET.parse(path).getroot().find("flightcheck_limits")
    text = element.get("never_exceed_cas_mps") if element is not None else None
    if text is None:
        kcas = PUBLISHED_VNE_KCAS.get(name)
        return P.kt_to_mps(kcas) if kcas is not None else math.inf
    try:
        value = float(text)
    except ValueError:
        raise FlightCheckError(f"{path}: <flightcheck_limits never_exceed_cas_mps={text!r}> is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise FlightCheckError(f"{path}: <flightcheck_limits never_exceed_cas_mps={text!r}> must be > 0")
    return value


def load_fdm(name: str, rate_hz: float) -> jsbsim.FGFDMExec:
    """A fresh FGFDMExec with aircraft `name` loaded, output off, all used properties checked."""
    if not isinstance(name, str) or not name or "/" in name or name.startswith("."):
        raise FlightCheckError(f"aircraft must be a model name such as 'aerosonde', got {name!r}")
    if not 20.0 <= rate_hz <= 1000.0:
        raise FlightCheckError(f"rate_hz must be within 20..1000, got {rate_hz}")
    root = JSBSIM_ROOT_DIR
    # JSBSim prints its start-up banner when the first FGFDMExec of a process is made
    # unless the (process-wide, static) debug level is 0 beforehand; set_debug_level is too late.
    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(root_dir=str(root), pm=None)
    fdm.set_debug_level(0)
    fdm.disable_output()
    fdm.set_aircraft_path(str(_aircraft_dir(name)))
    fdm.set_engine_path(str(root / "engine"))
    fdm.set_systems_path(str(root / "systems"))
    if not fdm.load_model(name):
        raise FlightCheckError(f"JSBSim could not load aircraft {name!r} from {_aircraft_dir(name) / name}")
    fdm.disable_output()
    fdm.set_dt(1.0 / rate_hz)
    P.check_properties(fdm)
    return fdm


@dataclass(frozen=True)
class TrimPoint:
    """A trimmed steady flight condition; angles in rad, controls normalised."""

    airspeed_mps: float
    gamma_rad: float
    bank_rad: float
    turn_rate_rad_s: float
    alpha_rad: float
    beta_rad: float
    theta_rad: float
    throttle: float
    elevator: float
    aileron: float
    rudder: float
    max_residual: float      # largest |acceleration| left, in g or rad/s^2
    success: bool


def freeze(fdm, frozen: bool, saved: tuple | None = None) -> tuple:
    """Hold (frozen=True) or restore the airframe's integrators; returns what to restore."""
    if frozen:
        saved = tuple(fdm[n] for n in P.INTEGRATORS)
        for n in P.INTEGRATORS:
            fdm[n] = 0
        return saved
    for n, v in zip(P.INTEGRATORS, saved):
        fdm[n] = v
    return saved


def set_condition(fdm, airspeed_mps, gamma_rad, bank_rad, alpha_rad, beta_rad, heading_rad=None):
    """Write an initial condition (speed, angles, steady-turn body rates) and run_ic."""
    fdm[P.IC_VT_FPS] = P.m_to_ft(airspeed_mps)
    fdm[P.IC_GAMMA_RAD] = gamma_rad
    fdm[P.IC_PHI_RAD] = bank_rad
    fdm[P.IC_ALPHA_RAD] = alpha_rad
    fdm[P.IC_BETA_RAD] = beta_rad
    if heading_rad is not None:
        fdm[P.IC_PSI_RAD] = heading_rad
    psidot = P.G0_MPS2 * math.tan(bank_rad) / (airspeed_mps * math.cos(gamma_rad))
    for _ in range(2):      # theta depends on the angles; the rates depend on theta
        fdm[P.IC_P_RAD_S], fdm[P.IC_Q_RAD_S], fdm[P.IC_R_RAD_S] = _turn_rates(fdm, psidot, bank_rad)
        fdm.run_ic()
    return psidot


def _turn_rates(fdm, psidot, bank_rad):
    theta = fdm[P.THETA_RAD]
    return (-psidot * math.sin(theta), psidot * math.sin(bank_rad) * math.cos(theta),
            psidot * math.cos(bank_rad) * math.cos(theta))


def set_controls(fdm, throttle, elevator, aileron, rudder):
    fdm[P.THROTTLE_CMD] = throttle
    fdm[P.ELEVATOR_CMD] = elevator
    fdm[P.AILERON_CMD] = aileron
    fdm[P.RUDDER_CMD] = rudder
    for n in (P.PITCH_TRIM_CMD, P.ROLL_TRIM_CMD, P.YAW_TRIM_CMD):
        fdm[n] = 0.0


def start_engines(fdm, throttle: float = 0.5) -> None:
    """Start every engine and spin the rotor up for SPIN_UP_S with the airframe frozen.

    A small electric propeller at 0 rpm makes JSBSim compute torque = power / omega, a
    reaction torque of thousands of rad/s^2 on the first powered step; frozen, the rotor
    reaches its equilibrium speed without the airframe feeling it.
    """
    fdm[P.MIXTURE_CMD] = 1.0
    fdm[P.SET_RUNNING] = -1
    fdm[P.THROTTLE_CMD] = throttle
    saved = freeze(fdm, True)
    for _ in range(int(SPIN_UP_S / fdm.get_delta_t())):
        fdm.run()
    freeze(fdm, False, saved)


def _residual(fdm, settle_steps):
    for _ in range(settle_steps):
        fdm.run()
    g_fps2 = P.m_to_ft(P.G0_MPS2)
    return np.array([fdm[P.UDOT_FPS2] / g_fps2, fdm[P.VDOT_FPS2] / g_fps2, fdm[P.WDOT_FPS2] / g_fps2,
                     fdm[P.PDOT_RAD_S2], fdm[P.QDOT_RAD_S2], fdm[P.RDOT_RAD_S2]])


#: A first trim search that ends within this factor of the tolerance is started again from where it stopped.
RESTART_BELOW = 10.0


def trim(fdm, airspeed_mps: float, gamma_rad: float = 0.0, bank_rad: float = 0.0,
         throttle: float | None = None, heading_rad: float | None = None, tol: float = 2e-3) -> TrimPoint:
    """Trim for steady flight at `airspeed_mps`, path angle `gamma_rad`, bank `bank_rad`.

    Unknowns alpha, beta, elevator, aileron, rudder and throttle; with `throttle` given,
    gamma_rad is the sixth unknown instead (used for the steepest climb and descent).
    Residuals are the six body accelerations, evaluated with the airframe frozen after the
    rotor and servos settle.  The FDM is left in the trimmed state with integrators on.
    """
    settle = max(1, int(SETTLE_S / fdm.get_delta_t()))
    free_gamma = throttle is not None
    saved = freeze(fdm, True)

    def unpack(z):
        a, b, de, da, dr, last = z
        return (a, b, de, da, dr, throttle, last) if free_gamma else (a, b, de, da, dr, last, gamma_rad)

    def fun(z):
        a, b, de, da, dr, thr, gam = unpack(z)
        set_condition(fdm, airspeed_mps, gam, bank_rad, a, b, heading_rad)
        set_controls(fdm, thr, de, da, dr)
        return _residual(fdm, settle)

    z0 = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0 if free_gamma else 0.5])
    lo = [-0.2, -0.2, -1.0, -1.0, -1.0, -0.6 if free_gamma else 0.0]
    hi = [0.4, 0.2, 1.0, 1.0, 1.0, 0.6 if free_gamma else 1.0]
    sol = least_squares(fun, z0, bounds=(lo, hi), diff_step=1e-3, xtol=1e-10, ftol=1e-12, max_nfev=200)
    if tol <= np.max(np.abs(sol.fun)) < RESTART_BELOW * tol:
        # the search can stop short (level Aerosonde trims at 728 m over Jacksboro, two headings of five:
        # residual 0.002, aileron and rudder off); started again from there it converges in a few steps.
        # A condition that cannot trim (too steep: residuals 0.08-0.09) is not searched twice.
        sol = least_squares(fun, sol.x, bounds=(lo, hi), diff_step=1e-3, xtol=1e-10, ftol=1e-12, max_nfev=200)
    a, b, de, da, dr, thr, gam = unpack(sol.x)
    psidot = set_condition(fdm, airspeed_mps, gam, bank_rad, a, b, heading_rad)
    set_controls(fdm, thr, de, da, dr)
    res = np.max(np.abs(_residual(fdm, settle)))
    # Frozen steps hold the inertial position while the Earth turns (317 m/s at 47 deg):
    # re-run the initial condition so the flight starts where it was asked to.
    set_condition(fdm, airspeed_mps, gam, bank_rad, a, b, heading_rad)
    freeze(fdm, False, saved)
    ok = bool(res < tol and np.isfinite(res))
    if not ok and not free_gamma:
        fallback = _jsbsim_trim(fdm, airspeed_mps, gamma_rad, bank_rad, heading_rad, tol)
        if fallback is not None and fallback.success:
            return fallback
        set_condition(fdm, airspeed_mps, gam, bank_rad, a, b, heading_rad)
        set_controls(fdm, thr, de, da, dr)
    return TrimPoint(airspeed_mps, gam, bank_rad, psidot, float(a), float(b), fdm[P.THETA_RAD], float(thr),
                     float(de), float(da), float(dr), float(res), ok)


def _jsbsim_trim(fdm, airspeed_mps, gamma_rad, bank_rad, heading_rad, tol) -> TrimPoint | None:
    """JSBSim's own trim (FGTrim full / turn), for models whose engines settle too slowly for
    the frozen evaluation above (the c172p's piston engine).  Pitch/roll/yaw trim commands
    are folded into the main commands so that the autopilot owns every control."""
    set_condition(fdm, airspeed_mps, gamma_rad, bank_rad, 0.05, 0.0, heading_rad)
    try:
        # FGTrim's turn set-up prints "load factor, turn rate" whatever the debug level; the
        # jsbsim module sends std::cout to Python's sys.stdout.
        with redirect_stdout(io.StringIO()):
            fdm[P.DO_TRIM] = 5 if bank_rad else 1
    except RuntimeError:
        return None
    g_fps2 = P.m_to_ft(P.G0_MPS2)
    res = max(abs(fdm[P.UDOT_FPS2]) / g_fps2, abs(fdm[P.WDOT_FPS2]) / g_fps2, abs(fdm[P.PDOT_RAD_S2]),
              abs(fdm[P.QDOT_RAD_S2]), abs(fdm[P.RDOT_RAD_S2]))
    de = fdm[P.ELEVATOR_CMD] + fdm[P.PITCH_TRIM_CMD]
    da = fdm[P.AILERON_CMD] + fdm[P.ROLL_TRIM_CMD]
    dr = fdm[P.RUDDER_CMD] + fdm[P.YAW_TRIM_CMD]
    thr = fdm[P.THROTTLE_CMD]
    set_controls(fdm, thr, de, da, dr)
    psidot = P.G0_MPS2 * math.tan(bank_rad) / (airspeed_mps * math.cos(gamma_rad))
    return TrimPoint(airspeed_mps, fdm[P.GAMMA_RAD], fdm[P.PHI_RAD], psidot, fdm[P.ALPHA_RAD],
                     fdm[P.BETA_RAD], fdm[P.THETA_RAD], thr, de, da, dr, float(res), bool(res < tol))


def prepare(name: str, rate_hz: float, lat_deg: float, lon_deg: float, h_sl_m: float,
            terrain_m: float) -> jsbsim.FGFDMExec:
    """Load `name`, place it at a geodetic position over the given terrain, start engines."""
    fdm = load_fdm(name, rate_hz)
    fdm[P.IC_LAT_GEOD_DEG] = lat_deg
    fdm[P.IC_LON_DEG] = lon_deg
    fdm[P.IC_H_SL_FT] = P.m_to_ft(h_sl_m)
    fdm[P.IC_TERRAIN_FT] = P.m_to_ft(terrain_m)
    fdm[P.IC_VT_FPS] = P.m_to_ft(25.0)
    fdm.run_ic()
    fdm[P.TERRAIN_ASL_FT] = P.m_to_ft(terrain_m)
    start_engines(fdm)
    return fdm


def max_lift_coefficient(fdm, airspeed_mps: float) -> tuple[float, float]:
    """(CL_max, alpha at CL_max) of the loaded model, by sweeping alpha frozen at zero controls."""
    saved = freeze(fdm, True)
    best = (-np.inf, 0.0)
    for alpha in np.radians(np.arange(0.0, 30.01, 0.5)):
        set_condition(fdm, airspeed_mps, 0.0, 0.0, alpha, 0.0)
        set_controls(fdm, fdm[P.THROTTLE_CMD], 0.0, 0.0, 0.0)
        fdm.run()
        cl = fdm[P.LIFT_LBS] / (fdm[P.QBAR_PSF] * fdm[P.WING_AREA_SQFT])
        best = max(best, (cl, float(alpha)))
    freeze(fdm, False, saved)
    return best


def _accel(fdm, tp: TrimPoint, settle: int, dctl=(0.0, 0.0, 0.0, 0.0), dpqr=(0.0, 0.0, 0.0),
           dalpha: float = 0.0, dbeta: float = 0.0) -> np.ndarray:
    set_condition(fdm, tp.airspeed_mps, tp.gamma_rad, tp.bank_rad, tp.alpha_rad + dalpha, tp.beta_rad + dbeta)
    if any(dpqr):
        for name, dv in zip((P.IC_P_RAD_S, P.IC_Q_RAD_S, P.IC_R_RAD_S), dpqr):
            fdm[name] = fdm[name] + dv
        fdm.run_ic()
    set_controls(fdm, tp.throttle + dctl[0], tp.elevator + dctl[1], tp.aileron + dctl[2], tp.rudder + dctl[3])
    return _residual(fdm, settle)


def control_derivatives(fdm, tp: TrimPoint):
    """Control effectiveness and damping about trim point `tp`, by frozen central differences.

    The FDM is left back in the trimmed state.  Returns autopilot.ControlDerivatives.
    """
    from flightcheck.autopilot import ControlDerivatives

    settle = max(1, int(SETTLE_S / fdm.get_delta_t()))
    saved = freeze(fdm, True)

    def diff(**kw):
        plus = _accel(fdm, tp, settle, **{k: tuple(v) if isinstance(v, tuple) else v for k, v in kw.items()})
        minus = _accel(fdm, tp, settle, **{k: tuple(-x for x in v) if isinstance(v, tuple) else -v
                                          for k, v in kw.items()})
        return (plus - minus) / 2.0

    h, w = 0.05, 0.05
    d_thr = diff(dctl=(h, 0.0, 0.0, 0.0)) / h
    d_de = diff(dctl=(0.0, h, 0.0, 0.0)) / h
    d_da = diff(dctl=(0.0, 0.0, h, 0.0)) / h
    d_dr = diff(dctl=(0.0, 0.0, 0.0, h)) / h
    d_p = diff(dpqr=(w, 0.0, 0.0)) / w
    d_q = diff(dpqr=(0.0, w, 0.0)) / w
    d_r = diff(dpqr=(0.0, 0.0, w)) / w
    d_a = diff(dalpha=0.01) / 0.01
    d_b = diff(dbeta=0.01) / 0.01
    _accel(fdm, tp, settle)
    set_condition(fdm, tp.airspeed_mps, tp.gamma_rad, tp.bank_rad, tp.alpha_rad, tp.beta_rad)
    freeze(fdm, False, saved)
    return ControlDerivatives(b_aileron=float(d_da[3]), l_p=float(d_p[3]), b_elevator=float(d_de[4]),
                              m_q=float(d_q[4]), m_alpha=float(d_a[4]), b_rudder=float(d_dr[5]),
                              n_r=float(d_r[5]), n_beta=float(d_b[5]),
                              b_throttle=float(d_thr[0] * P.G0_MPS2))
