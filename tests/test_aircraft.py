"""The Aerosonde model trims over its speed range and in a banked turn; c172p loads by name;
the envelope matches steady-flight physics; bad names raise a clear error."""
import math

import numpy as np
import pytest

from flightcheck import FlightCheckError
from flightcheck import properties as P
from flightcheck.model import load_fdm, prepare, trim
from flightcheck.envelope import flight_envelope


@pytest.fixture(scope="module")
def aerosonde():
    return prepare("aerosonde", 120.0, 45.0, 7.0, 500.0, 0.0)


@pytest.mark.parametrize("speed", [20.0, 25.0, 30.0, 35.0])
def test_level_trim_over_speed_range(aerosonde, speed):
    tp = trim(aerosonde, speed)
    assert tp.success
    assert 0.0 < tp.throttle < 1.0
    # Lift = weight at trim: CL = 2 W / (rho V^2 S); alpha follows the lift curve CL0 + 5.61 alpha
    # (elevator lift 0.13 de is small), to about 0.3 deg.
    rho = P.slugft3_to_kgm3(aerosonde[P.RHO_SLUGFT3])
    cl = 2 * 11.0 * P.G0_MPS2 / (rho * speed**2 * 0.55)
    alpha_expected = (cl - 0.23 - 0.13 * tp.elevator * 0.4363) / 5.61
    assert tp.alpha_rad == pytest.approx(alpha_expected, abs=math.radians(0.4))


# aircraft/aerosonde/README.md's trim table (500 m ISA): (V m/s, throttle, alpha deg, elevator deg).
README_TRIM = [(20.0, 0.203, 6.56, -17.36), (25.0, 0.326, 3.30, -8.36), (30.0, 0.516, 1.53, -3.46),
               (35.0, 0.786, 0.46, -0.49)]


@pytest.mark.parametrize("speed, throttle, alpha_deg, elevator_deg", README_TRIM)
def test_trim_reproduces_the_readme_table(aerosonde, speed, throttle, alpha_deg, elevator_deg):
    # Guards edits of the model files (e.g. dropping the engine's ignored location/orient):
    # the documented trim must come out to its printed digits.
    tp = trim(aerosonde, speed)
    assert tp.success
    assert tp.throttle == pytest.approx(throttle, abs=0.0006)
    assert math.degrees(tp.alpha_rad) == pytest.approx(alpha_deg, abs=0.006)
    assert 25.0 * tp.elevator == pytest.approx(elevator_deg, abs=0.006)     # +-1 is +-25 deg


def test_models_load_and_trim_silently(capfd):
    # JSBSim wrote its banner, two "Engine location/orientation ignored" notices per Aerosonde
    # load and, in the c172p's turn trim (FGTrim), "load factor, turn rate" on fd 1 or 2.
    fdm = prepare("aerosonde", 120.0, 45.0, 7.0, 500.0, 0.0)
    trim(fdm, 25.0, bank_rad=math.radians(30.0))
    c172 = prepare("c172p", 120.0, 45.0, 7.0, 1000.0, 0.0)
    assert trim(c172, 45.0, bank_rad=math.radians(30.0)).success
    out, err = capfd.readouterr()
    assert (out, err) == ("", "")


def test_trim_holds_for_ten_seconds(aerosonde):
    tp = trim(aerosonde, 25.0)
    h0 = aerosonde[P.H_SL_FT]
    for _ in range(1200):
        aerosonde.run()
    assert P.ft_to_m(aerosonde[P.VT_FPS]) == pytest.approx(25.0, abs=0.3)
    assert P.ft_to_m(aerosonde[P.H_SL_FT] - h0) == pytest.approx(0.0, abs=3.0)
    assert tp.success


def test_steep_climb_start_trims_at_700_m():
    # The Jacksboro start: 700 m ASL, a 9.2 deg climb (the planner's limit is 80 % of 11.66 deg).
    # Trimmed, it must climb steadily at V sin(gamma) = 4.00 m/s on part throttle.
    fdm = prepare("aerosonde", 120.0, 36.59, -84.25, 700.0, 625.0)
    tp = trim(fdm, 25.0, math.radians(9.2), heading_rad=math.radians(130.0))
    assert tp.success and tp.max_residual < 1e-6
    assert 0.80 < tp.throttle < 0.9
    h0 = P.ft_to_m(fdm[P.H_SL_FT])
    for _ in range(600):                  # 5 s
        fdm.run()
    assert P.ft_to_m(fdm[P.H_SL_FT]) - h0 == pytest.approx(5.0 * 25.0 * math.sin(math.radians(9.2)), abs=0.5)
    assert P.ft_to_m(fdm[P.VT_FPS]) == pytest.approx(25.0, abs=0.2)


def test_banked_turn_trim_has_steady_turn_rate(aerosonde):
    # Measured, not recomputed: after the trim the free-flying model turns for 5 s; its heading
    # change over time must be the coordinated-turn rate g tan(30 deg) / 25 m/s = 0.2265 rad/s.
    tp = trim(aerosonde, 25.0, bank_rad=math.radians(30.0))
    assert tp.success
    psi0, t0 = aerosonde[P.PSI_RAD], aerosonde[P.SIM_TIME_S]
    psi = [psi0]
    for _ in range(600):
        aerosonde.run()
        psi.append(aerosonde[P.PSI_RAD])
    turned = np.unwrap(psi)[-1] - psi0
    rate = turned / (aerosonde[P.SIM_TIME_S] - t0)
    assert rate == pytest.approx(P.G0_MPS2 * math.tan(math.radians(30.0)) / 25.0, rel=0.01)
    assert math.degrees(aerosonde[P.PHI_RAD]) == pytest.approx(30.0, abs=1.0)
    level = trim(aerosonde, 25.0)
    assert tp.alpha_rad > level.alpha_rad          # n = 1.155 needs more lift
    assert tp.throttle > level.throttle            # and more power for the induced drag


def test_envelope_is_physical():
    env = flight_envelope("aerosonde", 25.0, 40.0)
    # Radius of a coordinated turn V^2 / (g tan(bank)), 75.9 m at 40 deg if the bank trims.
    assert env.min_turn_radius_m == pytest.approx(25.0**2 / (P.G0_MPS2 * math.tan(math.radians(env.max_bank_trimmed_deg))))
    assert env.min_turn_radius_m >= 75.9 - 0.1
    # Full-throttle climb: (power * efficiency - drag * V) / (W V); 1 kW and an 0.6-0.8 efficient
    # propeller against ~10 N of drag give 8-14 deg.
    assert 8.0 < env.max_climb_angle_deg < 14.0
    # Idle descent at cruise speed: about -D/W plus windmilling drag, 5-9 deg.
    assert -9.0 < env.max_descent_angle_deg < -5.0
    assert env.climb.throttle == 1.0 and env.descent.throttle == 0.0
    # Beard & McLain's blended lift curve peaks at CL ~ 2.4 near alpha = 0.41 rad.
    assert env.cl_max == pytest.approx(2.42, abs=0.05)


def test_c172p_loads_and_trims_by_name():
    fdm = prepare("c172p", 120.0, 45.0, 7.0, 1000.0, 0.0)
    tp = trim(fdm, 45.0)
    assert tp.success
    assert 0.2 < tp.throttle < 1.0


def test_unknown_aircraft_is_a_clear_error():
    with pytest.raises(FlightCheckError, match="unknown aircraft 'nosuchplane'.*aerosonde"):
        load_fdm("nosuchplane", 120.0)


@pytest.mark.filterwarnings("ignore:the matrix subclass:PendingDeprecationWarning")   # jsbsim returns np.matrix
def test_aerosonde_inertia_matrix_holds_the_published_product_of_inertia(aerosonde):
    # Beard & McLain table E.2: Jx, Jy, Jz = 0.8244, 1.135, 1.759, Jxz = +0.1204 kg m^2 (Jxz the
    # product integral(x z dm)); the inertia tensor holds -Jxz off the diagonal.  The model used
    # to give +0.1204 there (ixz written with the wrong sign for negated_crossproduct_inertia).
    J = np.asarray(aerosonde.get_mass_balance().get_J()) * P.SLUG_KG * P.FT_M ** 2
    expected = np.array([[0.8244, 0.0, -0.1204], [0.0, 1.135, 0.0], [-0.1204, 0.0, 1.759]])
    assert J == pytest.approx(expected, abs=2e-4)


def test_product_of_inertia_gives_the_gyroscopic_pitch_acceleration(aerosonde):
    # Euler's equation about y: Jy q_dot = (Jz - Jx) p r + Jxz (r^2 - p^2) + M.  With r = q = 0
    # a roll rate p adds -Jxz p^2 / Jy to q_dot whatever its sign, while aerodynamic moments
    # linear in p cancel between +p and -p: measured on the frozen airframe, that is -0.106 rad/s^2
    # at p = 1 rad/s (with the old sign it was +0.106).
    from flightcheck.model import _residual, freeze, set_condition, set_controls

    tp = trim(aerosonde, 25.0)
    saved = freeze(aerosonde, True)

    def q_dot(p):
        set_condition(aerosonde, 25.0, 0.0, 0.0, tp.alpha_rad, 0.0)
        aerosonde[P.IC_P_RAD_S], aerosonde[P.IC_Q_RAD_S], aerosonde[P.IC_R_RAD_S] = p, 0.0, 0.0
        aerosonde.run_ic()
        set_controls(aerosonde, tp.throttle, tp.elevator, tp.aileron, tp.rudder)
        return _residual(aerosonde, 1)[4]

    try:
        quadratic = 0.5 * (q_dot(1.0) + q_dot(-1.0)) - q_dot(0.0)
    finally:
        freeze(aerosonde, False, saved)
        trim(aerosonde, 25.0)
    assert quadratic == pytest.approx(-0.1204 / 1.135, rel=0.01)


def test_c172p_envelope_is_finite_and_physical():
    # The piston engine settles too slowly for the fixed-throttle trim; the envelope then bisects
    # on the steepest path angle that still trims (residual checked).  Published C172P figures at
    # about 97 kt (50 m/s): full-throttle climb some 500-700 ft/min = 3-4 m/s, i.e. 3.5-9 deg
    # (with a margin for the model), glide ratio about 9 (6.3 deg) at best glide.
    env = flight_envelope("c172p", 50.0, 40.0)
    assert env.climb.success and env.descent.success
    assert 3.0 < env.max_climb_angle_deg < 11.0
    assert -11.0 < env.max_descent_angle_deg < -4.0
    assert 0.001 < env.descent.throttle < env.level.throttle < env.climb.throttle <= 1.0
    inputs = env.inputs()
    assert inputs.max_bank_trimmed_deg == env.max_bank_trimmed_deg
    assert np.isfinite(inputs.max_climb_angle_deg) and np.isfinite(inputs.max_descent_angle_deg)
    assert env.min_turn_radius_m == pytest.approx(50.0 ** 2 / (P.G0_MPS2 * math.tan(math.radians(40.0))), rel=1e-3)


@pytest.mark.parametrize("heading_rad", [1.8219796980414362, 1.7])
def test_level_trims_where_the_first_search_stopped_short_converge(heading_rad):
    # two start conditions of a whole Jacksboro mission whose first least-squares search stopped at
    # a residual of 0.002 (aileron 0.0144 instead of 0.0155): trimmed, as every other heading
    fdm = prepare("aerosonde", 120.0, 36.679621642877834, -84.38008607714652, 727.7955944027708, 624.73225088857)
    tp = trim(fdm, 25.0, 0.0, 0.0, heading_rad=heading_rad)
    assert tp.success and tp.max_residual < 1e-8
    assert tp.aileron == pytest.approx(0.01552, abs=1e-4)
