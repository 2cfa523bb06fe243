"""The gust estimator (tifs_vss/core/blocks/gust_estimator.py), report Section 6.1 and Fig. 6.1.

The requirement, "the estimator recovers a known injected gust from synthetic vane and inertial signals", is
done with real kinematics: a rigid body flies with rates through a known gust field; the vanes and the pitot
at their boom positions read the local flow of that field (core/blocks/sensors.py, eq. 1, with the field evaluated at
each probe's position in space); the estimator sees only the AirData and the inertial state.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml
from scipy import linalg

from tifs_vss.core.blocks import gust_estimator as ge
from tifs_vss.core.blocks import sensors as sn
from tifs_vss.core.blocks import turbulence as tb
from tifs_vss.core.contract import signals, units
from tifs_vss.core.contract.config import ConfigError, load_yaml
from tifs_vss.core.physics import turbulence_model

FT, DEG = units.FT, units.DEG
DT = 0.01
H0 = 1500.0  # [m] pressure altitude at the start


def _skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


@dataclasses.dataclass
class Flight:
    """A rigid body with prescribed inertial body velocity and rates, flying through a gust field W_ned(pos, t)."""

    velocity: callable  # t -> (u, v, w) inertial, body axes [m/s]
    rates: callable  # t -> (p, q, r) [rad/s]
    field: callable  # (pos_ned (3,), t) -> air-mass velocity NED [m/s]
    euler0: tuple = (0.05, 0.06, 0.3)  # phi, theta, psi [rad]

    def __post_init__(self):
        phi, th, psi = self.euler0
        cz, sz, cy, sy, cx, sx = math.cos(psi), math.sin(psi), math.cos(th), math.sin(th), math.cos(phi), math.sin(phi)
        Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        self.R = Rz @ Ry @ Rx  # body to NED
        self.pos = np.zeros(3)
        self.t = 0.0
        self.k = 0

    def wind_body(self, r) -> np.ndarray:
        """Air-mass velocity at body position r [m], body axes: the field at that point in space."""
        return self.R.T @ np.asarray(self.field(self.pos + self.R @ np.asarray(r, float), self.t))

    def state(self):
        vi = np.array(self.velocity(self.t))
        p, q, r = self.rates(self.t)
        speed, alpha, beta = turbulence_model.air_angles(*(vi - self.wind_body((0, 0, 0))))
        return signals.AircraftState(
            frame=self.k, stamp=self.t, u=vi[0], v=vi[1], w=vi[2], p=p, q=q, r=r,
            airspeed=speed, alpha=alpha, beta=beta, altitude=H0 - self.pos[2],
        )  # fmt: skip

    def advance(self, dt):
        tm = self.t + 0.5 * dt
        w = np.array(self.rates(tm))
        v_ned = self.R @ np.array(self.velocity(tm))
        self.pos = self.pos + v_ned * dt
        self.R = self.R @ linalg.expm(_skew(w) * dt)
        self.t += dt
        self.k += 1


def _maneuvering(field):
    return Flight(
        velocity=lambda t: (120 + 2 * math.sin(0.5 * t), 3 * math.sin(0.7 * t), 8 + 3 * math.sin(0.9 * t)),
        rates=lambda t: (0.3 * math.sin(1.1 * t), 0.15 * math.sin(1.3 * t + 0.5), 0.1 * math.sin(0.8 * t)),
        field=field,
    )


def _estimator(sensor_settings, **kw):
    kw.setdefault("filter_hz", None)
    return ge.GustEstimator(ge.GustEstimatorSettings.from_sensors(sensor_settings, **kw))


def _fly(flight, sensors, estimator, n, *, wind_at=True, gust=None):
    rows = []
    for _ in range(n):
        st = flight.state()
        air = sensors.step(DT, st, gust=gust, wind_at=flight.wind_body if wind_at else None)
        est = estimator.step(DT, st, air)
        rows.append((st, air, est, flight.t))
        flight.advance(DT)
    return rows


OFF_AXIS = sn.SensorSettings(
    alpha_vane=sn.Vane((13.7, 0.5, -0.8)), beta_vane=sn.Vane((13.4, -0.6, 0.9)), pitot_position=(14.0, 0.4, 0.7)
)


def _uniform_gust(pos, t):
    return (2 * math.sin(0.3 * t) + 1.0, -3 * math.cos(0.2 * t), 4 * math.sin(0.5 * t) + 1.5)


def test_recovers_a_uniform_gust_exactly_through_maneuvering_flight():
    """A gust uniform in space (varying in time): every probe sees the same air, so vane minus inertial,
    compensated for the vane positions and the body rates, returns it exactly: alpha_g, beta_g, V_g and the
    air-mass velocity to rounding, with 0.3 rad/s of roll, sideslip and vanes off every axis."""
    flight = _maneuvering(_uniform_gust)
    rows = _fly(flight, sn.AirDataSensors(OFF_AXIS), _estimator(OFF_AXIS), 600)
    worst = 0.0
    for st, _air, est, _t in rows:
        vi = (st.u, st.v, st.w)
        vt = turbulence_model.body_velocity(st.airspeed, st.alpha, st.beta)
        wind = np.array(vi) - np.array(vt)
        a_g, b_g, v_g = turbulence_model.gust_angles(vi, vt)
        err = max(
            abs(est.alpha_g - a_g), abs(est.beta_g - b_g), abs(est.airspeed_g - v_g) / 100,
            *(abs(getattr(est, f"{c}_g") - wind[i]) / 100 for i, c in enumerate("uvw")),
        )  # fmt: skip
        worst = max(worst, err)
    assert worst < 1e-11, worst
    assert max(abs(r[2].alpha_g) for r in rows) > 0.02  # a real gust, not a zero


def test_rate_compensation_is_what_makes_it_exact():
    """The same flight with an estimator that believes the vanes are at the c.g.: the error is the rate-
    induced flow at the boom, q x/V ~ 0.15 x 13.7 / 120 = 0.017 rad, which the compensation removes."""
    flight = _maneuvering(_uniform_gust)
    at_cg = sn.SensorSettings(alpha_vane=sn.Vane((0, 0, 0)), beta_vane=sn.Vane((0, 0, 0)), pitot_position=(0, 0, 0))
    rows = _fly(flight, sn.AirDataSensors(OFF_AXIS), _estimator(at_cg), 600)
    err = []
    for st, _air, est, _t in rows:
        vt = turbulence_model.body_velocity(st.airspeed, st.alpha, st.beta)
        a_g, _, _ = turbulence_model.gust_angles((st.u, st.v, st.w), vt)
        predicted = -st.q * 13.7 / st.airspeed + st.p * 0.5 / st.airspeed  # first-order vane kinematics
        err.append((est.alpha_g - a_g, predicted))
    err = np.array(err)
    assert np.max(np.abs(err[:, 0])) > 0.01
    np.testing.assert_allclose(err[:, 0], err[:, 1], atol=2e-3)


def test_recovers_a_frozen_field_at_the_boom_and_leads_the_cg():
    """A gust field frozen in space (vertical and lateral gusts varying along the track, plus shear): the
    estimate is the air at the probe station on the boom, exactly, and in straight flight that is the gust
    the c.g. meets x/V later (a preview the alleviation can use)."""
    k = 2 * math.pi / 150.0

    def field(pos, t):
        n, e, d = pos
        return (1.5 * math.sin(0.7 * k * e), 3.0 * math.sin(k * n + 0.3), 4.0 * math.sin(1.3 * k * n) + 0.02 * d)

    station = (13.7, 0.3, -0.4)
    probes = sn.SensorSettings(alpha_vane=sn.Vane(station), beta_vane=sn.Vane(station), pitot_position=station)
    flight = _maneuvering(field)
    rows = _fly(flight, sn.AirDataSensors(probes), _estimator(probes), 600)
    flight = _maneuvering(field)
    worst = 0.0
    for _st, _air, est, _t in rows:
        w_probe = flight.wind_body(station)
        worst = max(worst, *(abs(getattr(est, f"{c}_g") - w_probe[i]) for i, c in enumerate("uvw")))
        flight.advance(DT)
    assert worst < 1e-9, worst

    # straight and level along north at 120 m/s: the boom sees the c.g.'s gust 13.7/120 s early
    level = Flight(velocity=lambda t: (120.0, 0.0, 0.0), rates=lambda t: (0, 0, 0), field=field, euler0=(0, 0, 0))
    rows = _fly(level, sn.AirDataSensors(probes), _estimator(probes), 400)
    lead = round(13.7 / 120.0 / DT)  # 11 frames
    cg_w = np.array([r[0].w - turbulence_model.body_velocity(r[0].airspeed, r[0].alpha, r[0].beta)[2] for r in rows])
    est_w = np.array([r[2].w_g for r in rows])
    same_time = np.max(np.abs(est_w - cg_w))
    previewed = np.max(np.abs(est_w[:-lead] - cg_w[lead:]))
    assert same_time > 1.0 and previewed < 0.1 * same_time, (same_time, previewed)


def test_natural_turbulence_end_to_end():
    """The airframe's natural atmosphere (Dryden, MIL-F-8785C moderate at 1500 m) seen by the sensors through
    its linear field (gust record with p_g, q_g, r_g): with the probes at one boom station the estimate is
    W(r) = W_cg - omega_g x r there, exactly."""
    station = (13.7, 0.0, 0.0)
    probes = sn.SensorSettings(alpha_vane=sn.Vane(station), beta_vane=sn.Vane(station), pitot_position=station)
    natural = tb.TurbulenceSource.from_config(
        "natural", overrides={"natural": {"enabled": True}}, seed=[5, tb.BLOCK_ID_NATURAL_TURBULENCE]
    )
    sensors, est = sn.AirDataSensors(probes), _estimator(probes)
    worst, biggest = 0.0, 0.0
    for k in range(300):
        t = k * DT
        vi = (118.0, 2.0 * math.sin(t), 6.0)
        gust = natural.sample(DT, 118.0, H0)
        vt = tuple(a - b for a, b in zip(vi, (gust.u_g, gust.v_g, gust.w_g), strict=True))
        speed, alpha, beta = turbulence_model.air_angles(*vt)
        st = signals.AircraftState(
            frame=k, stamp=t, u=vi[0], v=vi[1], w=vi[2], p=0.05, q=0.1 * math.sin(2 * t), r=-0.02,
            airspeed=speed, alpha=alpha, beta=beta, altitude=H0,
        )  # fmt: skip
        out = est.step(DT, st, sensors.step(DT, st, gust=gust))
        truth = turbulence_model.wind_at(gust, station)
        worst = max(worst, *(abs(getattr(out, f"{c}_g") - truth[i]) for i, c in enumerate("uvw")))
        biggest = max(biggest, abs(gust.w_g))
    assert worst < 1e-9 and biggest > 0.5, (worst, biggest)


def test_filter_is_first_order_at_6_4_hz():
    """The default output filter (Section 6.3): a sinusoidal gust at the 6.4 Hz corner comes out at 1/sqrt(2)
    and -45 deg (closed form of 1/(tau s + 1)) times the attenuation of the linear interpolation between
    frames the discretization assumes, sinc^2(omega dt/2) = 0.987 at 100 frames/s; and exactly as the
    discrete filter's own closed form (b0 + b1/z)/(1 - a/z), z = exp(i omega dt)."""
    est_settings = ge.load_gust_estimator_settings()
    assert est_settings.filter_hz == pytest.approx(6.4)
    f, amp = 6.4, 2.0

    def gust(pos, t):
        return (0.0, 0.0, amp * math.sin(2 * math.pi * f * t))

    level = Flight(velocity=lambda t: (120.0, 0.0, 0.0), rates=lambda t: (0, 0, 0), field=gust, euler0=(0, 0, 0))
    probes = sn.SensorSettings(alpha_vane=sn.Vane((0, 0, 0)), beta_vane=sn.Vane((0, 0, 0)), pitot_position=(0, 0, 0))
    rows = _fly(level, sn.AirDataSensors(probes), ge.GustEstimator(est_settings), 400)
    t = np.array([r[3] for r in rows])[200:]
    w = np.array([r[2].w_g for r in rows])[200:]
    basis = np.column_stack([np.sin(2 * math.pi * f * t), np.cos(2 * math.pi * f * t)])
    (s, c), *_ = np.linalg.lstsq(basis, w, rcond=None)
    gain, phase = math.hypot(s, c) / amp, math.atan2(c, s)
    x = math.pi * f * DT
    assert gain == pytest.approx((math.sin(x) / x) ** 2 / math.sqrt(2), rel=1e-3)
    assert phase == pytest.approx(-math.pi / 4, abs=2e-3)
    tau = 1 / (2 * math.pi * f)
    a = math.exp(-DT / tau)
    b0 = 1 - tau * (1 - a) / DT
    z = np.exp(2j * math.pi * f * DT)
    h = (b0 + (1 - a - b0) / z) / (1 - a / z)
    assert gain == pytest.approx(abs(h), rel=1e-6) and phase == pytest.approx(np.angle(h), abs=1e-6)


def test_filtered_estimate_is_the_filtered_truth():
    """With the filter on, the estimate is exactly the truth passed through the same first-order filter."""
    flight = _maneuvering(_uniform_gust)
    rows = _fly(flight, sn.AirDataSensors(OFF_AXIS), _estimator(OFF_AXIS, filter_hz=1.6), 300)
    lag = tb.FirstOrderLag(corner_hz=1.6)
    for st, _air, est, _t in rows:
        vt = turbulence_model.body_velocity(st.airspeed, st.alpha, st.beta)
        a_g, _, _ = turbulence_model.gust_angles((st.u, st.v, st.w), vt)
        assert est.alpha_g == pytest.approx(lag.step(DT, a_g), abs=1e-12)


def test_frozen_field_pitch_rate_gust():
    """q_g = dw_g/dx by the frozen-field method: for w_g = A sin(kappa x) the gradient A kappa cos(kappa x)
    comes out through MIL-F-8785C's spanwise lag 1/(1 + 4b s/(pi V)): amplitude 1/sqrt(1 + (kappa V tau)^2)
    and phase -atan(kappa V tau), closed form (tolerance 1e-3: the frame-rate discretization)."""
    V, A, lam = 120.0, 3.0, 200.0
    kappa = 2 * math.pi / lam

    def field(pos, t):
        return (0.0, 0.0, A * math.sin(kappa * pos[0]))

    probes = sn.SensorSettings(alpha_vane=sn.Vane((0, 0, 0)), beta_vane=sn.Vane((0, 0, 0)), pitot_position=(0, 0, 0))
    est = _estimator(probes, rate_gusts="frozen_field")
    level = Flight(velocity=lambda t: (V, 0.0, 0.0), rates=lambda t: (0, 0, 0), field=field, euler0=(0, 0, 0))
    rows = _fly(level, sn.AirDataSensors(probes), est, 600)
    x = V * np.array([r[3] for r in rows])[300:]
    q = np.array([r[2].q_g for r in rows])[300:]
    basis = np.column_stack([np.cos(kappa * x), np.sin(kappa * x)])
    (c, s), *_ = np.linalg.lstsq(basis, q, rcond=None)
    tau = 4 * est.settings.wingspan / (math.pi * V)
    wt = kappa * V * tau
    assert math.hypot(c, s) / (A * kappa) == pytest.approx(1 / math.sqrt(1 + wt**2), abs=1e-3)
    assert math.atan2(s, c) == pytest.approx(math.atan(wt), abs=1e-3)  # cos(kx - phi) = c cos + s sin
    assert all(math.isnan(r[2].p_g) for r in rows)  # p_g: no spanwise vanes, not observable
    unobs = _estimator(probes, rate_gusts="unobservable")
    assert math.isnan(unobs.step(DT, rows[0][0], rows[0][1]).q_g)
    assert unobs.observable == frozenset({"alpha_g", "beta_g", "airspeed_g", "u_g", "v_g", "w_g"})


def test_vane_calibration_is_removed():
    """Section 6.1's 'position error': the local-flow calibration (upwash gain, bias) is removed exactly."""
    cal = dataclasses.replace(
        OFF_AXIS,
        alpha_vane=sn.Vane(OFF_AXIS.alpha_vane.position, gain=1.08, bias=0.4 * DEG),
        beta_vane=sn.Vane(OFF_AXIS.beta_vane.position, gain=0.95, bias=-0.2 * DEG),
    )
    flight = _maneuvering(_uniform_gust)
    rows = _fly(flight, sn.AirDataSensors(cal), _estimator(cal), 100)
    for st, _air, est, _t in rows:
        vt = turbulence_model.body_velocity(st.airspeed, st.alpha, st.beta)
        assert est.alpha_g == pytest.approx(turbulence_model.gust_angles((st.u, st.v, st.w), vt)[0], abs=1e-12)


def test_a_failed_vane_is_nan_and_the_estimator_recovers():
    flight = _maneuvering(_uniform_gust)
    sensors, est = sn.AirDataSensors(OFF_AXIS), ge.GustEstimator.from_config()
    st = flight.state()
    good = est.step(DT, st, sensors.step(DT, st))
    assert est.valid
    bad_air = dataclasses.replace(sensors.step(DT, st), alpha_vane=math.nan)
    bad = est.step(DT, st, bad_air)
    assert not est.valid and math.isnan(bad.alpha_g) and math.isnan(bad.w_g)
    again = est.step(DT, st, sensors.step(DT, st))
    assert est.valid and again.alpha_g == pytest.approx(good.alpha_g, abs=1e-12)  # the filter was not poisoned


def test_ensemble():
    n = 6
    va = turbulence_model.body_velocity(np.linspace(90, 140, n), np.linspace(0, 0.1, n), np.linspace(-0.05, 0.05, n))
    wind = (np.full(n, 1.0), np.linspace(-2, 2, n), np.full(n, 3.0))
    vi = tuple(a + w for a, w in zip(va, wind, strict=True))
    speed, alpha, beta = turbulence_model.air_angles(*va)
    st = signals.AircraftState(
        u=vi[0], v=vi[1], w=vi[2], p=np.full(n, 0.1), q=np.full(n, -0.1), r=np.zeros(n),
        airspeed=speed, alpha=alpha, beta=beta, altitude=np.full(n, H0),
    )  # fmt: skip
    out = _estimator(OFF_AXIS).step(DT, st, sn.AirDataSensors(OFF_AXIS, ensemble=n).step(DT, st))
    np.testing.assert_allclose(out.w_g, 3.0, atol=1e-10)
    np.testing.assert_allclose(out.v_g, wind[1], atol=1e-10)


# -- modes and the model's gust input ------------------------------------------------------------------------


def _record(**kw):
    base = dict.fromkeys(ge.GUST_FIELDS, 0.01)
    base.update(kw)
    return signals.GustEstimate(frame=4, stamp=0.04, source=signals.GustEstimate.SOURCE_MEASURED, **base)


@pytest.mark.parametrize(
    "mode, alleviates, model_source",
    [
        ("alleviate_only", True, "none"),
        ("alleviate_measured_to_model", True, "measured"),
        ("alleviate_canned_to_model", True, "canned"),
        ("smooth_air", False, "none"),
    ],
)
def test_modes_route_the_gust(mode, alleviates, model_source):
    """Section 2.5: alleviate; feed the model the measured gust, the canned one or nothing; smooth air."""
    measured = _record(p_g=math.nan)
    canned = dataclasses.replace(_record(), source=signals.GustEstimate.SOURCE_CANNED, w_g=5.0)
    obs = frozenset(f for f in ge.GUST_FIELDS if f != "p_g")
    out = ge.select_gust_inputs(mode, measured, canned, observable=obs)
    assert (out.alleviation.source == signals.GustEstimate.SOURCE_MEASURED) is alleviates
    assert out.alleviation.alpha_g == (0.01 if alleviates else 0.0)
    assert out.alleviation.p_g == 0.0  # unobservable: contributes nothing, not NaN
    expected = {"none": signals.GustEstimate.SOURCE_NONE, "measured": 1, "canned": 2}[model_source]
    assert out.model.source == expected
    assert ge.model_gust_input(mode, measured, canned, observable=obs).source == expected
    assert ge.MODEL_GUST_SOURCE[mode] == model_source
    assert ge.mode_for(model_source, alleviate=alleviates) == mode
    assert (out.model.frame, out.model.stamp) == (4, 0.04)


def test_a_nan_in_an_observable_component_is_not_hidden():
    measured = _record(alpha_g=math.nan, p_g=math.nan)
    out = ge.select_gust_inputs("alleviate_measured_to_model", measured, observable=frozenset({"alpha_g"}))
    assert math.isnan(out.alleviation.alpha_g) and math.isnan(out.model.alpha_g)  # reaches the safety trip
    with pytest.raises(ValueError, match="canned"):
        ge.select_gust_inputs("alleviate_canned_to_model", measured)
    with pytest.raises(ValueError, match="mode"):
        ge.select_gust_inputs("gust_lock", measured)


def test_model_gust_sources_are_the_patch_panel_s():
    panel = load_yaml("patch_panel.yaml")
    assert set(ge.MODEL_GUST_SOURCE.values()) <= set(panel["patches"]["model_gust_source"]["options"])


def test_configured_estimator_and_bad_config(tmp_path):
    est = ge.GustEstimator.from_config()
    assert est.mode == "alleviate_only" and est.settings.rate_gusts == "frozen_field"
    assert est.settings.alpha_vane == sn.load_sensor_settings().alpha_vane  # one source of truth
    assert est.settings.wingspan == pytest.approx(105.3 * FT)  # Table 3.2
    for change, expected in [
        ({"mode": {"value": "gust_lock"}}, "mode"),
        ({"filter": {"enabled": True, "corner": {"value": 0.0, "unit": "Hz", "min": 0.5, "max": 50}}}, "filter.corner"),
        ({"rate_gusts": {"method": "guess", "wingspan": {"value": 105.3, "unit": "ft"}}}, "rate_gusts.method"),
    ]:
        data = load_yaml("gust_estimator.yaml")
        data.update(change)
        f = tmp_path / "gust_estimator.yaml"
        f.write_text(yaml.safe_dump(data))
        with pytest.raises(ConfigError) as e:
            ge.load_gust_estimator_settings(str(f))
        assert expected in str(e.value) and "\n" not in str(e.value)
