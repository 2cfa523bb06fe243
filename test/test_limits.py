"""Envelope limits (AFFDL-TR-72-39 Section 3.2, eqs. 3.14 to 3.19; Section 4.3.1, eqs. 4.19 and 4.20)."""

import math

import numpy as np
import pytest

from tifs_vss.core.contract.units import DEG, FT, KT, PSF
from tifs_vss.core.physics import limits
from tifs_vss.core.physics.atmosphere import RHO0


def test_dlf_operational_limit_3_14():
    lo, hi = limits.direct_lift_flap_limits()
    assert lo == pytest.approx(-35 * DEG) and hi == pytest.approx(35 * DEG)
    assert limits.DLF_PHYSICAL_STOP == pytest.approx(40 * DEG)  # "physical stops ... at +-40 deg"


def test_dlf_shape_function():
    """f = z (.3 + z^2)/(.1 + z^2), z = (delta_z + 3.5)/30: zero at -3.5 deg, slope 3 per unit z there."""
    assert limits.dlf_shape(-3.5 * DEG) == pytest.approx(0.0, abs=1e-15)
    z = 0.4166666666666667  # delta_z = 9 deg, the Section 4.4.1 trim
    assert limits.dlf_shape(9 * DEG) == pytest.approx(z * (0.3 + z**2) / (0.1 + z**2))
    h = 1e-6
    slope = (limits.dlf_shape((-3.5 + 30 * h) * DEG) - limits.dlf_shape((-3.5 - 30 * h) * DEG)) / (2 * h)
    assert slope == pytest.approx(3.0, rel=1e-6)


def test_stall_3_15_and_buffet_3_16_at_reference_points():
    # at delta_z = -3.5 deg the shape function vanishes: the constants of (3.15) and (3.16) remain
    assert limits.stall_angle_of_attack(-3.5 * DEG) / DEG == pytest.approx(10.4)
    assert limits.buffet_angle_of_attack(-3.5 * DEG) / DEG == pytest.approx(-1.52)
    # the Section 4.4.1 trim (alpha = .68 deg at delta_z = 9 deg, 190 kt sea level) is a flown point: inside both
    assert limits.buffet_angle_of_attack(9 * DEG) < 0.68 * DEG < limits.stall_angle_of_attack(9 * DEG)
    # buffet bounds negative flap deflections (Section 4.3.1: "the buffet boundary for negative delta_z")
    assert limits.buffet_angle_of_attack(-25 * DEG) / DEG > 5.0


def test_aft_fuselage_3_17_vectorized():
    dz = np.array([-3.5, 9.0, 35.0]) * DEG
    cl = limits.aft_fuselage_min_lift_coefficient(dz)
    assert cl.shape == (3,)
    assert cl[0] == pytest.approx(0.16)
    assert np.all(np.diff(cl) > 0)


def test_max_speed_3_18_is_the_one_g_lift_coefficient_019():
    """(3.18): V_e <= 295 KEAS "or equivalently C_L,min in 1 g flight" = .19 at W/S = 56.5 psf (Table 3.2)."""
    q = 0.5 * RHO0 * limits.max_equivalent_airspeed() ** 2 / PSF
    assert 56.5 / q == pytest.approx(limits.MIN_LIFT_COEFFICIENT_1G, rel=0.01)


@pytest.mark.parametrize("ve_kt, df_deg", [(100, 40), (140, 40), (173, 20), (206, 0), (250, 0)])
def test_fowler_flap_3_19(ve_kt, df_deg):
    assert limits.fowler_flap_max_deflection(ve_kt * KT) / DEG == pytest.approx(df_deg, abs=1e-9)


def test_vertical_tail_sideslip_rate_terms_4_19():
    v = 300 * FT
    beta_vt = limits.vertical_tail_sideslip(0.0, 0.0, 1.0 * DEG, v)
    assert beta_vt / DEG == pytest.approx(-36.6 / 300)  # r in deg/s, V in fps, as fitted
    assert limits.vertical_tail_sideslip(0.0, 1.0 * DEG, 0.0, v) / DEG == pytest.approx(11.4 / 300)


def test_vertical_tail_ellipse_4_19_boundary_and_scaling():
    q = 122.2 * PSF
    beta = 1010 / 122.2 * DEG
    assert limits.vertical_tail_load_ratio(beta, 0.0, 0.0, 0.0, 100.0, q) == pytest.approx(1.0)
    assert limits.vertical_tail_load_ratio(beta / 2, 0.0, 0.0, 0.0, 100.0, q) == pytest.approx(0.5)
    # a point on the ellipse with rudder: (b^2 - .521 b d + .586 d^2) (q/1010)^2 = 1
    d = 5.0
    b = (0.521 * d + math.sqrt((0.521 * d) ** 2 - 4 * (0.586 * d**2 - (1010 / 122.2) ** 2))) / 2
    assert limits.vertical_tail_load_ratio(b * DEG, d * DEG, 0.0, 0.0, 100.0, q) == pytest.approx(1.0)
    ratio = limits.vertical_tail_load_ratio(np.array([0.0, beta]), 0.0, 0.0, 0.0, 100.0, np.array([q, 2 * q]))
    assert ratio == pytest.approx([0.0, 2.0])


def test_trim_sideslip_limit_4_20():
    """(4.20): beta_trim = 1010/q-bar at delta_y = 0; exactly 1/sqrt(.990) more with delta_r = .87 beta."""
    q = 122.2 * PSF  # 190 KEAS
    assert limits.vertical_tail_trim_sideslip_limit(q) / DEG == pytest.approx(1010 / 122.2)
    k = 0.87
    exact = limits.vertical_tail_trim_sideslip_limit(q, rudder_per_sideslip=k)
    assert exact / DEG == pytest.approx(1010 / 122.2 / math.sqrt(1 - 0.521 * k + 0.586 * k**2))
    # consistency with the ellipse itself
    assert limits.vertical_tail_load_ratio(exact, k * exact, 0.0, 0.0, 100.0, q) == pytest.approx(1.0)


def test_envelope_margins_signs():
    m = limits.envelope_margins(
        alpha=0.68 * DEG,
        delta_z=9 * DEG,
        lift_coefficient=0.4625,
        equivalent_airspeed=190 * KT,
        tas=190 * KT,
        dynamic_pressure=122.2 * PSF,
        beta=2 * DEG,
    )
    assert set(m) == {"dlf_operational", "stall", "buffet", "aft_fuselage", "max_speed", "fowler_flap", "vertical_tail"}
    assert all(v > 0 for v in m.values())
    m = limits.envelope_margins(alpha=12 * DEG, delta_z=40 * DEG, lift_coefficient=0.1, equivalent_airspeed=300 * KT)
    assert m["stall"] < 0 and m["dlf_operational"] < 0 and m["max_speed"] < 0 and m["aft_fuselage"] < 0
    assert "vertical_tail" not in m
