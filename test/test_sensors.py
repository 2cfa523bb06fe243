"""The TIFS air-data sensors (tifs_vss/core/blocks/sensors.py): vane kinematics, pitot-static system, air-data computer.

Report Sections 5.3 and 6.1; the standard atmosphere is core/physics/atmosphere.py's. Each check is a closed form.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from tifs_vss.core.blocks import sensors as sn
from tifs_vss.core.contract import signals, units
from tifs_vss.core.contract.config import ConfigError, load_yaml
from tifs_vss.core.physics import atmosphere, turbulence_model

FT, KT, DEG = units.FT, units.KT, units.DEG
BOOM = (13.7, 0.4, -0.6)  # a vane off every axis, so every cross-product term shows


def _settings(**kw) -> sn.SensorSettings:
    base = dict(alpha_vane=sn.Vane(BOOM), beta_vane=sn.Vane((13.4, -0.3, 0.5)), pitot_position=(14.0, 0.2, 0.3))
    base.update(kw)
    return sn.SensorSettings(**base)


def _state(V=120.0, alpha=5 * DEG, beta=3 * DEG, p=0.0, q=0.0, r=0.0, h=3000.0, wind=(0.0, 0.0, 0.0)):
    """A TIFS state with air-relative V, alpha, beta and the given wind (inertial = air + wind)."""
    va = turbulence_model.body_velocity(V, alpha, beta)
    vi = tuple(a + w for a, w in zip(va, wind, strict=True))
    return signals.AircraftState(
        frame=5, stamp=0.05, u=vi[0], v=vi[1], w=vi[2], p=p, q=q, r=r, airspeed=V, alpha=alpha, beta=beta, altitude=h
    )


def test_vanes_read_alpha_and_the_flank_angle_without_rates():
    """No rates: alpha_vane = alpha_T and beta_vane = atan(tan(beta)/cos(alpha)) (the flank angle, eq. 3)."""
    sens = sn.AirDataSensors(_settings())
    a, b = 8 * DEG, 6 * DEG
    air = sens.step(0.01, _state(alpha=a, beta=b))
    assert air.alpha_vane == pytest.approx(a, abs=1e-14)
    assert air.beta_vane == pytest.approx(math.atan(math.tan(b) / math.cos(a)), abs=1e-14)
    assert (air.frame, air.stamp) == (5, 0.05)


def test_rate_induced_flow_at_the_vanes_exact_and_first_order():
    """Eq. (2) against numpy's cross product, and the first-order forms alpha ~ alpha_T - q x/V + p y/V,
    beta ~ beta_T + r x/V - p z/V (the task's small-angle kinematics), to second order in the rates."""
    V, a, b = 110.0, 4 * DEG, -2 * DEG
    p, q, r = 0.2, -0.15, 0.1
    sens = sn.AirDataSensors(_settings())
    air = sens.step(0.01, _state(V, a, b, p, q, r))
    s = sens.settings
    v_air = np.array(turbulence_model.body_velocity(V, a, b))
    la = v_air + np.cross([p, q, r], s.alpha_vane.position)
    lb = v_air + np.cross([p, q, r], s.beta_vane.position)
    assert air.alpha_vane == pytest.approx(math.atan2(la[2], la[0]), abs=1e-14)
    assert air.beta_vane == pytest.approx(math.atan2(lb[1], lb[0]), abs=1e-14)
    # first order, with tiny rates (the second-order remainder is then negligible)
    eps = 1e-4
    air = sens.step(0.01, _state(V, 0.0, 0.0, eps * p, eps * q, eps * r))
    x, y, _ = s.alpha_vane.position
    assert air.alpha_vane == pytest.approx(-eps * q * x / V + eps * p * y / V, rel=1e-6)
    xb, _, zb = s.beta_vane.position
    assert air.beta_vane == pytest.approx(eps * r * xb / V - eps * p * zb / V, rel=1e-6)


def test_rate_gusts_act_like_body_rates_and_agree_with_the_field():
    """A gust pitch rate q_g is seen like q (q_T = q_I + q_g); the linear-field form (gust record) and the
    explicit field W(r) = W_cg - omega_g x r (wind_at) give the same vane angles."""
    wind = (1.0, -2.0, 3.0)
    gust = turbulence_model.GustSample(*wind, 0.03, 0.05, -0.04)
    st = _state(120.0, 4 * DEG, 1 * DEG, 0.1, 0.02, -0.05, wind=(0, 0, 0))
    # air-relative angles at the c.g. follow from inertial minus wind
    vi = (st.u, st.v, st.w)
    vt = tuple(a - w for a, w in zip(vi, wind, strict=True))
    V, a, b = turbulence_model.air_angles(*vt)
    st_gust = _state(V, a, b, 0.1, 0.02, -0.05, wind=wind)
    sens = sn.AirDataSensors(_settings())
    by_record = sens.step(0.01, st_gust, gust=gust)
    by_field = sens.step(0.01, st_gust, wind_at=lambda r: turbulence_model.wind_at(gust, r))
    assert by_record.alpha_vane == pytest.approx(by_field.alpha_vane, abs=1e-13)
    assert by_record.beta_vane == pytest.approx(by_field.beta_vane, abs=1e-13)
    assert by_record.true_airspeed == pytest.approx(by_field.true_airspeed, rel=1e-12)
    no_gust_rates = sens.step(0.01, st_gust, gust=turbulence_model.GustSample(*wind, 0.0, 0.0, 0.0))
    assert abs(no_gust_rates.alpha_vane - by_record.alpha_vane) > 1e-3  # q_g x / V: the rate gust matters ...
    as_body_rates = sens.step(0.01, _state(V, a, b, 0.1 + 0.03, 0.02 + 0.05, -0.05 - 0.04, wind=wind))
    assert as_body_rates.alpha_vane == pytest.approx(by_record.alpha_vane, abs=1e-14)  # ... exactly like q
    assert as_body_rates.beta_vane == pytest.approx(by_record.beta_vane, abs=1e-14)


@pytest.mark.parametrize("h_ft, v_kt", [(0.0, 100.0), (5000.0, 161.7), (10000.0, 232.7), (25000.0, 300.0)])
def test_pitot_static_air_data_are_the_atmosphere_s(h_ft, v_kt):
    """Perfect probes at the c.g. line and no rates: the air-data computer returns the atmosphere's air data."""
    sens = sn.AirDataSensors(_settings(pitot_position=(14.0, 0.0, 0.0)))
    V, h = v_kt * KT, h_ft * FT
    air = sens.step(0.01, _state(V, 3 * DEG, 0.0, h=h))
    ref = atmosphere.air_data(V, h)
    for key in (
        "static_pressure",
        "total_pressure",
        "impact_pressure",
        "static_temperature",
        "pressure_altitude",
        "indicated_airspeed",
        "calibrated_airspeed",
        "equivalent_airspeed",
        "true_airspeed",
        "mach",
    ):
        assert getattr(air, key) == pytest.approx(ref[key], rel=1e-10, abs=1e-9), key


def test_memo_130_condition_200_keas_at_10000_ft():
    """Section 4.4.4's condition: V_e = 200 kt at 10,000 ft is 232.7 kt true (ISA density ratio 0.7385)."""
    V = atmosphere.tas_from_eas(200 * KT, 10000 * FT)
    air = sn.AirDataSensors(_settings(pitot_position=(14.0, 0.0, 0.0))).step(0.01, _state(V, 0.0, 0.0, h=10000 * FT))
    assert air.equivalent_airspeed / KT == pytest.approx(200.0, rel=1e-10)
    assert air.true_airspeed / KT == pytest.approx(232.7, abs=0.05)


def test_static_position_error_and_its_correction():
    """p_s,measured = p + k q_c. The computer corrects: CAS and h_p true; IAS, from the raw q_c = (1 - k) q_c,
    reads low by the closed-form amount."""
    k = 0.02
    V, h = 120.0, 1500.0
    st = _state(V, 0.0, 0.0, h=h)
    corrected = sn.AirDataSensors(_settings(pitot_position=(14.0, 0, 0), static_position_error=k)).step(0.01, st)
    truth = atmosphere.air_data(V, h)
    assert corrected.calibrated_airspeed == pytest.approx(truth["calibrated_airspeed"], rel=1e-10)
    assert corrected.pressure_altitude == pytest.approx(h, abs=1e-6)
    assert corrected.true_airspeed == pytest.approx(V, rel=1e-10)
    assert corrected.indicated_airspeed == pytest.approx(
        atmosphere.cas_from_impact_pressure((1 - k) * truth["impact_pressure"]), rel=1e-10
    )
    raw = sn.AirDataSensors(
        _settings(pitot_position=(14.0, 0, 0), static_position_error=k, position_error_correction=False)
    ).step(0.01, st)
    assert raw.pressure_altitude < h - 10.0  # an uncorrected static source reads a lower altitude


def test_noise_is_seeded_and_has_its_rms():
    sigma = 0.1 * DEG
    s = _settings(alpha_vane=sn.Vane(BOOM, noise=sigma), static_pressure_noise=20.0)
    a = sn.AirDataSensors(s, seed=[9, sn.BLOCK_ID_AIR_DATA], ensemble=4000)
    b = sn.AirDataSensors(s, seed=[9, sn.BLOCK_ID_AIR_DATA], ensemble=4000)
    st = _state(V=np.full(4000, 120.0), alpha=np.zeros(4000), beta=np.zeros(4000))
    ra, rb = a.step(0.01, st), b.step(0.01, st)
    assert np.array_equal(ra.alpha_vane, rb.alpha_vane)
    assert np.std(ra.alpha_vane) == pytest.approx(sigma, rel=0.05)  # 4000 samples: 1.1 % rms error
    assert np.std(ra.static_pressure) == pytest.approx(20.0, rel=0.05)
    assert np.all(ra.beta_vane == 0.0)  # noise is off unless configured


def test_vane_dynamics_step_response():
    """Second-order vane, exact for the held input: y(t) = 1 - exp(-z w t)(cos w_d t + z/sqrt(1-z^2) sin w_d t)."""
    wn, z, dt = 2 * math.pi * 12.0, 0.3, 0.01
    sens = sn.AirDataSensors(_settings(vane_dynamics=True, vane_natural_frequency=wn, vane_damping=z))
    sens.step(dt, _state(alpha=0.0, beta=0.0))
    a0 = 2 * DEG
    y = np.array([sens.step(dt, _state(alpha=a0, beta=0.0)).alpha_vane for _ in range(30)])
    t = np.arange(30) * dt
    wd = wn * math.sqrt(1 - z * z)
    closed = a0 * (1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t)))
    np.testing.assert_allclose(y, closed, atol=1e-12)


def test_stuck_vane_holds_its_last_reading():
    sens = sn.AirDataSensors(_settings())
    first = sens.step(0.01, _state(alpha=2 * DEG)).alpha_vane
    sens.fail_stuck("alpha_vane")
    assert sens.step(0.01, _state(alpha=7 * DEG)).alpha_vane == first
    sens.fail_stuck("alpha_vane", False)
    assert sens.step(0.01, _state(alpha=7 * DEG)).alpha_vane == pytest.approx(7 * DEG)
    with pytest.raises(ValueError, match="channel"):
        sens.fail_stuck("nose_vane")


def test_bad_state_gives_nan_never_an_exception():
    sens = sn.AirDataSensors(_settings())
    air = sens.step(0.01, _state(V=math.nan))
    assert math.isnan(air.alpha_vane) and math.isnan(air.true_airspeed)
    air = sens.step(0.01, _state(h=50000.0))  # above the ISA layers implemented
    assert math.isnan(air.static_pressure) and math.isnan(air.calibrated_airspeed)
    assert sens.step(0.01, _state()).true_airspeed == pytest.approx(120.0, rel=1e-6)  # and it recovers


def test_ensemble_in_ensemble_out():
    n = 5
    st = _state(V=np.linspace(80, 140, n), alpha=np.linspace(0, 0.1, n), beta=np.zeros(n), q=np.full(n, 0.05))
    air = sn.AirDataSensors(_settings(), ensemble=n).step(0.01, st)
    assert np.shape(air.alpha_vane) == (n,) and np.shape(air.mach) == (n,)
    one = sn.AirDataSensors(_settings()).step(0.01, _state(V=140.0, alpha=0.1, beta=0.0, q=0.05))
    assert air.alpha_vane[-1] == pytest.approx(one.alpha_vane) and air.mach[-1] == pytest.approx(one.mach)


def test_configured_sensors_load():
    s = sn.load_sensor_settings()
    assert s.alpha_vane.position[0] == pytest.approx(45 * FT) and not s.vane_dynamics
    assert s.alpha_vane.noise == 0.0 and s.static_position_error == 0.0


@pytest.mark.parametrize(
    "path, value, expected",
    [
        (("alpha_vane", "position", "x"), {"value": 200.0, "unit": "ft", "min": -100, "max": 100}, "[-100, 100] ft"),
        (("alpha_vane", "gain"), {"value": 0.0, "unit": "1"}, "alpha_vane.gain"),
        (("vane_dynamics", "damping"), {"value": 0.3, "unit": "deg"}, "dimensionless unit"),
        (("pitot_static", "typo"), 1, "pitot_static.typo"),
    ],
)
def test_bad_sensor_config_is_a_one_line_error(tmp_path, path, value, expected):
    data = copy.deepcopy(load_yaml("sensors.yaml"))
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    f = tmp_path / "sensors.yaml"
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as e:
        sn.load_sensor_settings(str(f))
    assert expected in str(e.value) and "sensors.yaml" in str(e.value) and "\n" not in str(e.value)
