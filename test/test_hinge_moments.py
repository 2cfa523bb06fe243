"""Hinge-moment deflection limits of Table 4.1 against the table's expressions and the worked example of
Section 4.4.1 (AFFDL-TR-72-39): V_e = 190 kt at sea level, q-bar = 122.2 psf, alpha_trim = 0.68 deg."""

import math

import numpy as np
import pytest

from tifs_vss.core.contract.units import DEG, FT_LB, KT, PSF
from tifs_vss.core.physics import atmosphere, hinge_moments

Q_190KT = float(atmosphere.dynamic_pressure(190.0 * KT, 0.0))  # [Pa]
ALPHA_TRIM = 0.68 * DEG  # Section 4.4.1 (SFS paragraph)

# Table 3.2 (TIFS), for the abrupt accelerations of Section 4.4.1
S, B, C = 920.0, 105.3, 9.52  # ft^2, ft, ft
I_XX, I_YY, I_ZZ = 239000.0, 532000.0, 764000.0  # slug ft^2


def _deg(lo_hi):
    return tuple(float(np.asarray(x) / DEG) for x in lo_hi)


def test_190_kt_sea_level_is_122_psf():
    """Section 4.4.1 divides by q-bar at 190 kt; V_fps = 29.0 q-bar^1/2 (Section 4.4.2) gives 122.2 psf."""
    assert Q_190KT / PSF == pytest.approx(122.2, abs=0.05)
    assert (190.0 * KT / 0.3048 / 29.0) ** 2 == pytest.approx(122.2, rel=0.01)


@pytest.mark.parametrize("surface", hinge_moments.SURFACES)
@pytest.mark.parametrize("qbar_psf", [20.0, 61.7, 122.2, 195.3, 300.0])
@pytest.mark.parametrize("alpha_deg", [-3.0, 0.0, 0.68, 5.0, 10.0])
def test_si_model_reproduces_the_table_expressions(surface, qbar_psf, alpha_deg):
    """The linear hinge-moment model in SI gives exactly Table 4.1's q-bar expressions at the current limit."""
    lo, hi = _deg(hinge_moments.deflection_limits(surface, qbar_psf * PSF, alpha_deg * DEG))
    t_lo, t_hi = hinge_moments.table_4_1_limits_deg(surface, qbar_psf, alpha_deg)
    assert lo == pytest.approx(float(t_lo), rel=1e-12)
    assert hi == pytest.approx(float(t_hi), rel=1e-12)


def test_section_4_4_1_deflection_limits_at_190_kt():
    """Section 4.4.1: delta_a limit +-17.4 deg, Delta delta_e = +-5.2 deg from trim, SFS 3200/q = 26.2 deg,
    full DLF deflection available; rudder 1980/q-bar."""
    q, a = Q_190KT, ALPHA_TRIM
    assert _deg(hinge_moments.deflection_limits("aileron", q, a))[1] == pytest.approx(17.4, abs=0.07)
    trim = -3.0 * DEG  # the elevator limit is about the trim (tab) position
    lo, hi = _deg(hinge_moments.deflection_limits("elevator", q, a, reference=trim))
    assert hi - (-3.0) == pytest.approx(5.2, abs=0.05) and (-3.0) - lo == pytest.approx(5.2, abs=0.05)
    assert _deg(hinge_moments.deflection_limits("side_force_surface", q, a))[1] == pytest.approx(26.2, abs=0.05)
    assert _deg(hinge_moments.deflection_limits("rudder", q, a))[1] == pytest.approx(1980.0 / 122.2, rel=1e-3)
    lo, hi = _deg(hinge_moments.deflection_limits("direct_lift_flap", q, a))
    assert hi > 40.0 and lo < -40.0  # beyond the +-40 deg stops: "full surface deflection is available"


def test_section_4_4_1_abrupt_accelerations_follow_from_the_limits():
    """The limits reproduce the published angular accelerations with the report's own derivatives:
    p-dot = +-75 deg/s^2 (eq. 4.16 aileron term), q-dot = +-20.8 (C_m_de = -.035), r-dot = +-27.4 (C_n_dr = -.0019)."""
    q_psf = Q_190KT / PSF
    da = _deg(hinge_moments.deflection_limits("aileron", Q_190KT, ALPHA_TRIM))[1]
    dcl = (-0.0017 + 0.00001 * da) * da
    assert math.degrees(abs(dcl) * q_psf * S * B / I_XX) == pytest.approx(75.0, abs=0.6)
    trim = -3.0 * DEG  # the elevator limit is about the trim (tab) position; any trim gives the same travel
    lo, hi = _deg(hinge_moments.deflection_limits("elevator", Q_190KT, ALPHA_TRIM, reference=trim))
    de = min(hi - trim / DEG, trim / DEG - lo)
    assert math.degrees(0.035 * de * q_psf * S * C / I_YY) == pytest.approx(20.8, abs=0.15)
    dr = _deg(hinge_moments.deflection_limits("rudder", Q_190KT, ALPHA_TRIM))[1]
    assert math.degrees(0.0019 * dr * q_psf * S * B / I_ZZ) == pytest.approx(27.4, abs=0.15)


@pytest.mark.parametrize(
    "surface, limit_ftlb",
    [
        ("elevator", 207.0),
        ("aileron", 148.0),
        ("rudder", 1205.0),
        ("side_force_surface", 1310.0),
        ("direct_lift_flap", 8000.0),
    ],
)
def test_hinge_moment_at_the_limit_is_the_table_current_limit(surface, limit_ftlb):
    """Table 4.1 'Current Hinge Moment Limit': the moment at the deflection limit; restoring sign."""
    m = hinge_moments.model(surface)
    q, a = 150.0 * PSF, 2.0 * DEG
    lo, hi = m.deflection_limits(q, a)
    assert m.hinge_moment(hi, q, a) / FT_LB == pytest.approx(-limit_ftlb, rel=1e-12)
    assert m.hinge_moment(lo, q, a) / FT_LB == pytest.approx(limit_ftlb, rel=1e-12)
    assert m.hinge_moment(m.zero_moment_position(a), q, a) == pytest.approx(0.0, abs=1e-9)


def test_dlf_reconstruction_floats_trailing_edge_up_and_stays_beyond_the_stops_at_240_kt():
    """Reconstructed DLF row: zero-moment position -4.7 (1 + .29 alpha) deg; at V_e = 240 kt the hinge moment
    still allows more than the +-40 deg stops (Section 4.3.1: the DLF moment 'will probably be reduced later')."""
    m = hinge_moments.model("direct_lift_flap")
    assert m.zero_moment_position(0.0) / DEG == pytest.approx(-4.7)
    assert m.zero_moment_position(5.0 * DEG) / DEG == pytest.approx(-4.7 * (1 + 0.29 * 5.0))
    q240 = float(atmosphere.dynamic_pressure(240.0 * KT, 0.0))
    lo, hi = _deg(m.deflection_limits(q240, 0.0))
    assert hi > 40.0 and lo < -40.0
    # the OCR's literal "-47" would leave only 31 deg trailing edge down at 190 kt, against the text
    assert 10700.0 / 122.2 - 47.0 * (1 + 0.29 * 0.68) < 35.0


def test_higher_relief_valve_setting_moves_the_limit_proportionally():
    """Section 4.3.2: raising the SFS relief valves to the 3750 ft-lb design level scales the limit."""
    q = Q_190KT
    lo, hi = hinge_moments.deflection_limits("side_force_surface", q, 0.0, hinge_moment_limit=3750.0 * FT_LB)
    assert hi / DEG == pytest.approx(26.2 * 3750.0 / 1310.0, rel=2e-3)


def test_no_air_load_means_no_hinge_moment_limit():
    lo, hi = hinge_moments.deflection_limits("rudder", 0.0, 0.0)
    assert lo == -np.inf and hi == np.inf
    assert hinge_moments.hinge_moment("rudder", 0.3, 0.0, 0.0) == 0.0


def test_aileron_alpha_factor_is_floored_outside_the_fit():
    k_low = hinge_moments.model("aileron").stiffness(100.0 * PSF, -30.0 * DEG)
    k_0 = hinge_moments.model("aileron").stiffness(100.0 * PSF, 0.0)
    assert k_low == pytest.approx(hinge_moments.ALPHA_FACTOR_FLOOR * k_0)


def test_broadcasting_and_stacked_bank_match_single_models():
    q = np.array([[50.0], [150.0]]) * PSF
    a = np.array([0.0, 3.0, 8.0]) * DEG
    bank = hinge_moments.stack([hinge_moments.model(s) for s in hinge_moments.SURFACES])
    lo_b, hi_b = bank.deflection_limits(q[..., None], a[..., None], bank.table_limit * FT_LB)
    assert lo_b.shape == (2, 3, 5)
    for i, s in enumerate(hinge_moments.SURFACES):
        lo, hi = hinge_moments.deflection_limits(s, q, a)
        np.testing.assert_allclose(hi_b[..., i], hi, rtol=1e-14)
        np.testing.assert_allclose(lo_b[..., i], lo, rtol=1e-14)


def test_unknown_surface_is_a_clear_error():
    with pytest.raises(KeyError, match="no hinge-moment model for 'flaperon'"):
        hinge_moments.model("flaperon")
