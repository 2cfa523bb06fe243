"""ISA atmosphere and airspeed conversions against standard tables (ICAO Doc 7488 / US Standard Atmosphere 1976)
and the report's own air-data relations (AFFDL-TR-72-39, nomenclature and Section 4.4.2)."""

import math

import numpy as np
import pytest

from tifs_vss.core.contract.units import FT, KT, PSF
from tifs_vss.core.physics import atmosphere as atm

# (h [m], T [K], p [Pa], rho [kg/m^3], a [m/s]) -- US Standard Atmosphere 1976, Table I (= ICAO ISA below 32 km)
STANDARD_TABLE = [
    (-610.0, 292.115, 108870.0, 1.2984, 342.63),
    (0.0, 288.15, 101325.0, 1.2250, 340.29),
    (1524.0, 278.244, 84307.0, 1.0555, 334.39),  # 5,000 ft: the landing-approach island (Section 6.2)
    (3048.0, 268.338, 69682.0, 0.90464, 328.39),  # 10,000 ft: the Section 5.3 condition
    (5000.0, 255.65, 54020.0, 0.73612, 320.53),
    (11000.0, 216.65, 22632.0, 0.36392, 295.07),
    (15000.0, 216.65, 12045.0, 0.19367, 295.07),
    (20000.0, 216.65, 5474.9, 0.088035, 295.07),
    (32000.0, 228.65, 868.02, 0.013225, 303.13),
]


@pytest.mark.parametrize("h, t, p, rho, a", STANDARD_TABLE)
def test_isa_matches_standard_table(h, t, p, rho, a):
    s = atm.isa(h)
    assert s.temperature == pytest.approx(t, abs=0.002)
    assert s.pressure == pytest.approx(p, rel=1e-4)
    assert s.density == pytest.approx(rho, rel=2e-4)
    assert s.speed_of_sound == pytest.approx(a, abs=0.01)


def test_isa_vectorized_and_nan_outside_range():
    h = np.array([[0.0, 3048.0], [40000.0, -1000.0]])
    s = atm.isa(h)
    assert s.pressure.shape == (2, 2)
    assert np.isfinite(s.pressure[0]).all()
    assert np.isnan(s.pressure[1]).all() and np.isnan(s.density[1]).all()
    with pytest.raises(ValueError, match="outside the ISA range"):
        atm.isa(h, strict=True)


def test_pressure_altitude_inverts_isa():
    h = np.linspace(-600.0, 31999.0, 257)
    assert np.allclose(atm.pressure_altitude(atm.isa(h).pressure), h, atol=1e-6)


def test_isa_is_continuous_at_layer_boundaries():
    for hb in (11000.0, 20000.0):
        lo, hi = atm.isa(hb - 1e-6), atm.isa(hb + 1e-6)
        assert lo.pressure == pytest.approx(hi.pressure, rel=1e-9)
        assert lo.temperature == pytest.approx(hi.temperature, abs=1e-6)


def test_equivalent_airspeed_definition():
    """Nomenclature: V_e = sqrt(rho/rho_SL) V."""
    h = 3048.0
    v = 80.0
    assert atm.eas_from_tas(v, h) == pytest.approx(v * math.sqrt(0.90464 / 1.225), rel=2e-4)
    assert atm.tas_from_eas(atm.eas_from_tas(v, h), h) == pytest.approx(v, rel=1e-12)


def test_report_sea_level_relation_v_equals_29_sqrt_qbar():
    """Section 4.4.2: "At sea level, V_FPS = V_e,FPS = 29. q-bar^1/2" (q-bar in psf)."""
    v = 190.0 * KT
    q_psf = atm.dynamic_pressure(v, 0.0) / PSF
    assert (v / FT) / math.sqrt(q_psf) == pytest.approx(29.0, abs=0.01)
    assert q_psf == pytest.approx(122.2, abs=0.1)  # the q-bar of the 190-kt sea-level example


def test_cas_equals_tas_and_eas_at_sea_level():
    v = np.array([50.0, 100.0, 200.0, 300.0, 400.0, 600.0])  # through Mach 1 (Rayleigh pitot above)
    assert np.allclose(atm.cas_from_tas(v, 0.0), v, rtol=1e-12)
    assert np.allclose(atm.tas_from_cas(v, 0.0), v, rtol=1e-12)
    assert np.allclose(atm.eas_from_tas(v, 0.0), v, rtol=1e-8)


def test_impact_pressure_low_speed_limit_and_mach_one():
    """q_c = q (1 + M^2/4 + M^4/40 + ...) at low Mach; the isentropic and Rayleigh branches meet at Mach 1."""
    h = 3048.0
    v = 60.0
    m = atm.mach_from_tas(v, h)
    q = atm.dynamic_pressure(v, h)
    assert atm.impact_pressure(v, h) == pytest.approx(q * (1 + m**2 / 4 + m**4 / 40), rel=1e-6)
    below, above = atm.impact_pressure_ratio(1.0 - 1e-9), atm.impact_pressure_ratio(1.0 + 1e-9)
    assert below == pytest.approx(above, rel=1e-7)
    r = np.array([0.1, 0.5, 0.8929, 1.5, 4.0, 11.0])
    assert np.allclose(atm.impact_pressure_ratio(atm.mach_from_impact_pressure_ratio(r)), r, rtol=1e-12)


def test_section_5_3_condition_135_kias_at_10000_ft():
    """Section 5.3: V_ind = 135 kt, h_p = 10,000 ft. The standard flight-computer answer is about 157 KTAS
    (CAS -> TAS: sigma^-1/2 = 1.1637 with a compressibility correction of -0.3 kt)."""
    h = 10000 * FT
    tas = atm.tas_from_cas(135 * KT, h)
    assert tas / KT == pytest.approx(156.73, abs=0.05)
    assert atm.cas_from_tas(tas, h) / KT == pytest.approx(135.0, abs=1e-9)
    eas = atm.eas_from_cas(135 * KT, h)
    assert 134.5 < eas / KT < 135.0  # EAS is below CAS at altitude by the compressibility correction
    assert atm.cas_from_eas(eas, h) / KT == pytest.approx(135.0, abs=1e-9)


def test_tas_from_by_kind_and_bad_kind():
    h = 1524.0
    assert atm.tas_from(83.2, "tas", h) == 83.2
    assert atm.tas_from(83.2, "EAS", h) == pytest.approx(atm.tas_from_eas(83.2, h))
    assert atm.tas_from(83.2, "ias", h) == pytest.approx(atm.tas_from_cas(83.2, h))
    with pytest.raises(ValueError, match="airspeed kind"):
        atm.tas_from(83.2, "knots", h)


def test_air_data_record_fields_are_consistent():
    d = atm.air_data(np.array([83.2, 120.0]), np.array([1524.0, 3048.0]))
    assert np.allclose(d["total_pressure"] - d["static_pressure"], d["impact_pressure"])
    assert np.allclose(d["indicated_airspeed"], d["calibrated_airspeed"])
    assert np.allclose(atm.tas_from_cas(d["calibrated_airspeed"], d["pressure_altitude"]), d["true_airspeed"])
