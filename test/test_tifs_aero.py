"""TIFS aerodynamics and thrust (config/tifs.yaml via core/physics/tifs_aero.py) against the report's worked numbers.

Every case cites its section. Tolerances: 1 % where the report computes with the equations at printed precision;
wider (and said why) where the report reads a number from a figure.
"""

import numpy as np
import pytest
from scipy.optimize import brentq, fsolve

from tifs_vss.core.contract.units import DEG, KT, LBF
from tifs_vss.core.physics import atmosphere, limits, tifs_aero

V190 = 190 * KT  # the running example: 190 kt at sea level (Sections 3.3, 4.4)


@pytest.fixture(scope="module")
def ac():
    return tifs_aero.load_tifs()


@pytest.fixture(scope="module")
def qbar():
    return atmosphere.dynamic_pressure(V190, 0.0)


def _c(ctl=None, **flow):
    flow.setdefault("tas", V190)
    return tifs_aero.coefficients(ctl or {}, **flow)


def _cl(dz_deg, alpha_deg=0.68):
    return _c({"direct_lift_flap": dz_deg * DEG}, alpha=alpha_deg * DEG)["C_L"]


def test_lift_fit_3_12_at_the_section_4_4_1_trim(ac, qbar):
    """Section 4.4.1: alpha_trim = .68 deg with delta_z,trim = 9 deg at 190 kt: C_L = W/(q S) = .4625."""
    assert _cl(9.0) == pytest.approx(ac.weight / (qbar * ac.wing_area), rel=0.01)
    assert _cl(9.0) == pytest.approx(0.435 + 0.0398 * 0.68, rel=0.01)  # the matched line of Section 3.3.1


def test_abrupt_normal_acceleration_4_4_1(ac, qbar):
    """-.526 <= Dn_zW <= 1.44 g for the DLF moved abruptly from 9 deg to +-35 deg (eqs. 4.21, 3.12)."""
    k = qbar * ac.wing_area / ac.weight
    assert -(_cl(35.0) - _cl(9.0)) * k == pytest.approx(-0.526, rel=0.01)
    assert -(_cl(-35.0) - _cl(9.0)) * k == pytest.approx(1.44, rel=0.01)


def test_thrust_3_21_against_4_4_1(ac):
    """delta_T,trim = 66.3 deg: Delta T_max = 4800 lb, Delta T_min = -6600 lb, -.13 <= Dn_x <= .09 g."""

    def t(d):
        return tifs_aero.thrust(d * DEG, V190, 0.0)

    assert (t(90) - t(66.3)) / LBF == pytest.approx(4800, rel=0.01)
    assert (t(34) - t(66.3)) / LBF == pytest.approx(-6600, rel=0.01)
    assert t(34) == pytest.approx(0.0, abs=1e-9)  # zero thrust at the 34-deg stop
    assert (t(90) - t(66.3)) / ac.weight == pytest.approx(0.09, abs=0.005)
    assert (t(34) - t(66.3)) / ac.weight == pytest.approx(-0.13, abs=0.005)
    # lapse with altitude and speed: less thrust up high and fast (turboprop)
    assert tifs_aero.thrust(90 * DEG, V190, 3048.0) < t(90) and tifs_aero.thrust(90 * DEG, 0.0, 0.0) > t(90)


def test_side_force_surface_stall_and_lateral_acceleration_4_4_1(ac, qbar):
    """ "using the delta_y for SFS stall, at alpha_trim = .68 deg, Delta C_Y,max = .103 ... -.22 <= Dn_yW <= .22 g"."""
    stall = tifs_aero.side_force_surface_stall(0.68 * DEG)
    assert stall / DEG == pytest.approx(21.13, abs=0.01)  # peak of the cubic of (3.22): 10 sqrt(.075/(3 .0056))
    assert stall < 26.2 * DEG  # "the hinge moment limit allows 26.2 deg which is past the stall angle"
    dcy = _c({"side_force_surface": stall}, alpha=0.68 * DEG)["C_Y"] - _c(alpha=0.68 * DEG)["C_Y"]
    assert dcy == pytest.approx(0.103, rel=0.01)
    assert dcy * qbar * ac.wing_area / ac.weight == pytest.approx(0.22, rel=0.03)
    assert tifs_aero.side_force_surface_stall(0.68 * DEG, sign=-1) == pytest.approx(-stall, rel=1e-6)


def test_angular_accelerations_4_4_1(ac, qbar):
    """p-dot +-75 deg/s^2 (delta_a = 2230/(q(1 + 2 alpha/30)) = +-17.4 deg), q-dot +-20.8 deg/s^2 (C_m,de = -.035,
    +-5.2 deg), r-dot +-27.4 deg/s^2 (C_n,dr = -.0019, delta_r = 1980/q-bar)."""
    q_psf = qbar / 47.880258980335996
    da = 2230.0 / (q_psf * (1 + 2 * 0.68 / 30))
    assert da == pytest.approx(17.4, abs=0.1)
    qsb = qbar * ac.wing_area * ac.span
    pdot = _c({"aileron": da * DEG})["C_l"] * qsb / ac.inertia[0, 0]
    assert abs(pdot) / DEG == pytest.approx(75.0, rel=0.01)
    cm_de = _c({"elevator": 1 * DEG})["C_m"] - _c()["C_m"]
    assert cm_de == pytest.approx(-0.035, rel=1e-9)
    qdot = cm_de * 5.2 * qbar * ac.wing_area * ac.chord / ac.inertia[1, 1]
    assert abs(qdot) / DEG == pytest.approx(20.8, rel=0.015)  # the report's q-bar is ~1 % lower (q = V_e^2/295)
    dr = 1980.0 / q_psf
    rdot = (_c({"rudder": dr * DEG})["C_n"] - _c()["C_n"]) * qsb / ac.inertia[2, 2]
    assert abs(rdot) / DEG == pytest.approx(27.4, rel=0.01)


def test_steady_roll_4_4_2():
    """(4.23), (4.24): steady roll with the hinge-moment-limited aileron at 190 kt: 17.9 deg/s."""
    q_psf = atmosphere.dynamic_pressure(V190, 0.0) / 47.880258980335996
    da = 2230.0 / (q_psf * (1 + 2 * 0.68 / 30))
    p = brentq(lambda p: _c({"aileron": da * DEG}, alpha=0.68 * DEG, p=p)["C_l"], -2.0, 2.0)
    assert abs(p) / DEG == pytest.approx(17.9, rel=0.01)


def test_gust_and_structural_mode_simulation_4_4_4():
    """At 190 kt a .1 g peak needs Delta C_L = Delta C_Y = .0458: delta_z from 9 deg to 5 .. 14 deg and
    delta_y +-7 deg. The report reads delta_y from Figure 3.3, drawn at alpha = 5 deg; at alpha = 5 deg the fit
    gives 7.2 deg (6.4 deg at the trim alpha of .68 deg)."""
    up = brentq(lambda d: _cl(d) - _cl(9.0) - 0.0458, 9.0, 30.0)
    down = brentq(lambda d: _cl(d) - _cl(9.0) + 0.0458, -10.0, 9.0)
    assert up == pytest.approx(14.0, abs=0.5) and down == pytest.approx(5.0, abs=0.5)
    dy = brentq(
        lambda d: _c({"side_force_surface": d * DEG}, alpha=5 * DEG)["C_Y"] - _c(alpha=5 * DEG)["C_Y"] - 0.0458,
        0.0,
        20.0,
    )
    assert dy == pytest.approx(7.0, rel=0.05)
    # peak rates at 1 Hz: 2 pi amplitude, the report's 44 and 31 deg/s
    assert 2 * np.pi * dy == pytest.approx(44.0, rel=0.05)
    assert np.pi * (up - down) == pytest.approx(31.0, rel=0.05)


def test_section_3_4_alpha_range_at_1_g(ac, qbar):
    """Section 3.4, 190 kt, C_L = W/(q S): alpha_min = -1.8 deg at delta_z = 35 deg and alpha_max = 6.0 deg at the
    buffet boundary, both read from Figure 3.2 (tolerance 0.5 deg)."""
    cl = ac.weight / (qbar * ac.wing_area)

    def alpha_of(dz):
        return brentq(lambda a: _cl(dz, a) - cl, -20.0, 30.0)

    assert alpha_of(35.0) == pytest.approx(-1.8, abs=0.2)
    dz_b = brentq(lambda dz: alpha_of(dz) - limits.buffet_angle_of_attack(dz * DEG) / DEG, -40.0, 0.0)
    assert alpha_of(dz_b) == pytest.approx(6.0, abs=0.5)


def test_section_3_3_1_alpha_and_speed_range():
    """Along C_L = .435 + .0398 alpha: -2.4 <= alpha <= 9.4 deg and 145 <= V_e <= 222 kt, limited by the aft
    fuselage (3.17) at high speed and by 1.15 V_s at low speed; V_e,kt = (295 W/S / C_L)^1/2."""

    def line(a):
        return 0.435 + 0.0398 * a

    def dz_on_line(a):
        return brentq(lambda dz: _cl(dz, a) - line(a), -60.0, 60.0)

    aft = brentq(lambda a: line(a) - limits.aft_fuselage_min_lift_coefficient(dz_on_line(a) * DEG), -6.0, 3.0)
    slow = brentq(lambda a: line(a) - tifs_aero.min_speed_lift_coefficient(dz_on_line(a) * DEG), 3.0, 10.0)
    assert aft == pytest.approx(-2.4, abs=0.1)
    assert slow == pytest.approx(9.4, abs=0.15)
    assert np.sqrt(295 * 56.5 / line(aft)) == pytest.approx(222, rel=0.01)
    assert np.sqrt(295 * 56.5 / line(slow)) == pytest.approx(145, rel=0.01)
    # the stall limit itself (3.15) is not the binding one on this line
    assert limits.stall_angle_of_attack(dz_on_line(slow) * DEG) / DEG > slow + 1.0


def _trimmed_side_force(beta, dy, alpha=5 * DEG):
    """C_Y with rudder and aileron trimming C_l = C_n = 0 (Figure 3.3's construction, (3.22), (4.16), (4.17))."""

    def moments(z):
        c = tifs_aero.coefficients(
            {"side_force_surface": dy, "rudder": z[0], "aileron": z[1]}, alpha=alpha, beta=beta, tas=V190, thrust_n=0.0
        )
        return [c["C_l"] * 100, c["C_n"] * 100]

    z = fsolve(moments, [0.0, 0.0], xtol=1e-10)
    return tifs_aero.coefficients(
        {"side_force_surface": dy, "rudder": z[0], "aileron": z[1]}, alpha=alpha, beta=beta, tas=V190, thrust_n=0.0
    )["C_Y"]


def _stall_envelope(beta_deg):
    b = beta_deg * DEG
    return _trimmed_side_force(b, tifs_aero.side_force_surface_stall(5 * DEG, b))


def test_figure_3_3_side_force_surface_stall_limits(ac, qbar):
    """Figure 3.3 (alpha = 5 deg): the simulation line C_Y = -.0017 beta (3.27) meets SFS stall at |beta| = 9.4 deg
    (Section 3.3.3); C_Y = 0 at 8.2 deg (Sections 3.4, 4.5.3); at beta = 0 C_Y,max gives sin(mu)_max = .219
    (Section 3.3.4). Figure readings: 5 % tolerance."""
    assert brentq(lambda b: _stall_envelope(b) + 0.0017 * b, 3.0, 14.0) == pytest.approx(9.4, rel=0.05)
    assert brentq(_stall_envelope, 3.0, 14.0) == pytest.approx(8.2, rel=0.05)
    sin_mu = qbar * ac.wing_area / ac.weight * _stall_envelope(0.0)
    assert sin_mu == pytest.approx(0.219, rel=0.03)


def test_rudder_per_sideslip_for_4_20():
    """Section 4.3.1: "for trim sideslips at delta_y = 0, (4.16) and (4.17) solved simultaneously give
    delta_r,trim = .87 beta_trim for alpha_trim = 5 deg"."""
    beta = 4 * DEG

    def moments(z):
        c = tifs_aero.coefficients({"rudder": z[0], "aileron": z[1]}, alpha=5 * DEG, beta=beta, tas=V190, thrust_n=0.0)
        return [c["C_l"] * 100, c["C_n"] * 100]

    dr, _ = fsolve(moments, [0.0, 0.0], xtol=1e-13)
    assert dr / beta == pytest.approx(0.87, rel=0.01)


def test_envelope_of_the_4_4_1_trim_is_inside():
    state = {
        "alpha": 0.68 * DEG,
        "beta": 0.0,
        "airspeed": V190,
        "altitude": 0.0,
        "p": 0.0,
        "q": 0.0,
        "r": 0.0,
        "equivalent_airspeed": V190,
        "dynamic_pressure": atmosphere.dynamic_pressure(V190, 0.0),
    }
    m = tifs_aero.envelope(state, tifs_aero.controls(direct_lift_flap=9 * DEG, throttle=66.3 * DEG))
    assert all(v > 0 for v in m.values()), m
    with pytest.raises(KeyError, match="unknown TIFS controls"):
        tifs_aero.controls(flaps=1.0)
