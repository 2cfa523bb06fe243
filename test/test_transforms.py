"""Axis transformations (AFFDL-TR-72-39 nomenclature matrices, eqs. 3.31 to 3.36, 4.5, 4.8, 4.10 to 4.15)."""

import math

import numpy as np
import pytest

from tifs_vss.core.contract.signals import AircraftState
from tifs_vss.core.contract.units import G0
from tifs_vss.core.physics import transforms as tr

RNG = np.random.default_rng(7)


def test_nomenclature_matrices():
    a = 0.3
    assert np.allclose(tr.alpha_matrix(a), [[math.cos(a), 0, -math.sin(a)], [0, 1, 0], [math.sin(a), 0, math.cos(a)]])
    assert np.allclose(tr.beta_matrix(a), [[math.cos(a), math.sin(a), 0], [-math.sin(a), math.cos(a), 0], [0, 0, 1]])
    assert np.allclose(tr.mu_matrix(a), [[1, 0, 0], [0, math.cos(a), math.sin(a)], [0, -math.sin(a), math.cos(a)]])


def test_earth_to_body_is_phi_theta_psi_product_and_orthogonal():
    phi, theta, psi = RNG.uniform(-1, 1, (3, 20))
    c = tr.earth_to_body(phi, theta, psi)
    ref = tr.rot_x(phi) @ tr.rot_y(theta) @ tr.rot_z(psi)
    assert np.allclose(c, ref)
    assert np.allclose(c @ tr.transpose(c), np.eye(3))
    roll, pitch, yaw = tr.euler_321_from_matrix(c)
    assert np.allclose([roll, pitch, yaw], [phi, theta, psi])


def test_wind_to_body_4_8_maps_the_relative_wind_onto_the_velocity():
    alpha, beta = 0.2, -0.1
    v = tr.velocity_from_angles(80.0, alpha, beta)
    assert np.allclose(tr.apply(tr.wind_to_body(alpha, beta), [80.0, 0, 0]), v)
    speed, a, b = tr.angles_from_velocity(v)
    assert (speed, a, b) == pytest.approx((80.0, alpha, beta))


def test_wind_euler_angles_3_31_3_36():
    phi, theta, psi, alpha, beta = 0.0, 0.25, 0.6, 0.07, 0.05
    mu, gamma, chi = tr.wind_euler_angles(phi, theta, psi, alpha, beta)
    assert math.sin(gamma) == pytest.approx(math.sin(theta - alpha) * math.cos(beta))  # (3.35)
    s_chi = (math.cos(beta) * math.sin(psi) * math.cos(theta - alpha) + math.sin(beta) * math.cos(psi)) / math.cos(
        gamma
    )
    assert math.sin(chi) == pytest.approx(s_chi)  # (3.36)
    # general case: (3.33) and the two products (3.31) = (3.32)
    phi, theta, psi, alpha, beta = 0.4, 0.2, -0.7, 0.1, 0.08
    mu, gamma, chi = tr.wind_euler_angles(phi, theta, psi, alpha, beta)
    assert gamma == pytest.approx(tr.flight_path_angle(phi, theta, alpha, beta))
    assert np.allclose(
        tr.earth_to_wind(mu, gamma, chi), tr.body_to_wind(alpha, beta) @ tr.earth_to_body(phi, theta, psi)
    )
    # sin(mu) cos(gamma) of Section 4.5.1 (the equation above 4.44)
    rhs = (
        math.cos(alpha) * math.sin(beta) * math.sin(theta)
        + math.cos(beta) * math.sin(phi) * math.cos(theta)
        - math.sin(alpha) * math.sin(beta) * math.cos(phi) * math.cos(theta)
    )
    assert math.sin(mu) * math.cos(gamma) == pytest.approx(rhs)


def test_small_angle_forms_3_1_and_4_40():
    phi, theta, psi, alpha, beta = 0.5, 0.02, 0.3, 0.01, 0.015
    mu, gamma, chi = tr.wind_euler_angles(phi, theta, psi, alpha, beta)
    g40, c41 = tr.banked_flight_path(phi, theta, psi, alpha, beta)
    assert g40 == pytest.approx(gamma, abs=5e-4) and c41 == pytest.approx(chi, abs=5e-4)
    g1, c2 = tr.small_angle_flight_path(theta, alpha, psi, beta)
    assert g1 == theta - alpha and c2 == psi + beta


def test_small_angle_matrices_4_11_4_12():
    a, b, am, bm = 0.01, -0.02, 0.015, 0.01
    exact = tr.body_to_wind(a, b) @ tr.wind_to_body(am, bm)
    assert np.allclose(tr.small_angle_wind_product(a, b, am, bm), exact, atol=5e-4)
    assert np.allclose(tr.small_angle_body_to_wind(a, b), tr.body_to_wind(a, b), atol=5e-4)
    assert np.allclose(tr.small_angle_wind_product(a, b, a, b), np.eye(3))


def test_point_acceleration_4_5_closed_forms():
    r = np.array([15.0, 0.0, -3.0])
    # pure pitch acceleration: a point ahead moves up (n_z more negative), a point above moves forward
    n = tr.specific_force_at_point([0.0, 0.0, -1.0], [0.0, 0.0, 0.0], [0.0, 0.2, 0.0], r)
    assert n == pytest.approx([0.2 * (-3.0) / G0, 0.0, -1.0 - 0.2 * 15.0 / G0])
    # pure steady pitch rate: centripetal acceleration toward the c.g.
    n = tr.specific_force_at_point([0.0, 0.0, -1.0], [0.0, 0.3, 0.0], [0.0, 0.0, 0.0], r)
    assert n == pytest.approx([-(0.3**2) * 15.0 / G0, 0.0, -1.0 + 0.3**2 * 3.0 / G0])


def test_angle_rate_conversions_are_inverse():
    s, a, b, sd, ad, bd = 90.0, 0.1, -0.05, 1.2, 0.03, -0.02
    vdot = tr.velocity_rate_from_angle_rates(s, a, b, sd, ad, bd)
    assert tr.angle_rates_from_velocity(tr.velocity_from_angles(s, a, b), vdot) == pytest.approx((sd, ad, bd))


def _model_record(**kw):
    base = dict(
        north=0.0, east=0.0, down=-500.0, altitude=500.0, u=0.0, v=0.0, w=0.0, p=0.0, q=0.0, r=0.0,
        phi=0.0, theta=0.05, psi=0.0, p_dot=0.0, q_dot=0.0, r_dot=0.0, airspeed=100.0, alpha=0.05, beta=0.0,
        airspeed_dot=0.0, alpha_dot=0.0, beta_dot=0.0, inertial_speed=100.0, alpha_inertial=0.05,
        beta_inertial=0.0, n_x=0.0, n_y=0.0, n_z=-1.0,
    )  # fmt: skip
    base.update(kw)
    v = tr.velocity_from_angles(base["inertial_speed"], base["alpha_inertial"], base["beta_inertial"])
    base.update(u=v[0], v=v[1], w=v[2])
    return AircraftState(reference=0, **base)


def test_model_to_tifs_cg_4_10_to_4_15():
    r_bar = np.array([50.0, 0.0, -10.0])  # the Section 4.4.1 misalignment, in metres here
    m = _model_record(q=0.05, r=0.02, p=0.01, q_dot=0.01)
    t = tr.model_to_tifs_cg(m, r_bar)
    assert t.reference == AircraftState.REFERENCE_MODEL_AT_TIFS_CG
    v_m = np.array([m.u, m.v, m.w])
    assert np.allclose([t.u, t.v, t.w], v_m + np.cross([m.p, m.q, m.r], r_bar))  # (4.10)
    a_small, b_small = tr.small_angle_angles_at_point(100.0, 0.05, 0.0, 0.01, 0.05, 0.02, r_bar)
    assert a_small == pytest.approx((100 * 0.05 - 0.05 * 50) / (100 + 0.05 * -10))  # (4.13)-(4.15)
    assert b_small == pytest.approx((0.02 * 50 - 0.01 * -10) / (100 + 0.05 * -10))
    assert t.alpha == pytest.approx(a_small, abs=2e-3) and t.beta == pytest.approx(b_small, abs=2e-3)
    ts = tr.model_to_tifs_cg(m, r_bar, exact=False)
    assert ts.alpha == pytest.approx(a_small) and ts.beta_inertial == pytest.approx(b_small)
    # rotation quantities unchanged; TIFS c.g. 10 m above the model's: altitude higher by about 10 m
    assert (t.p, t.q, t.r, t.theta, t.q_dot) == (m.p, m.q, m.r, m.theta, m.q_dot)
    assert t.altitude - m.altitude == pytest.approx(10 * math.cos(0.05) + 50 * math.sin(0.05))
    # accelerometers: (4.5)
    n = tr.specific_force_at_point([0, 0, -1.0], [m.p, m.q, m.r], [0, 0.01, 0], r_bar)
    assert [t.n_x, t.n_y, t.n_z] == pytest.approx(list(n))
    assert math.isfinite(t.dynamic_pressure) and t.dynamic_pressure > 0


def test_model_to_tifs_cg_with_coincident_cgs_is_identity():
    m = _model_record(q=0.05, r=0.02)
    t = tr.model_to_tifs_cg(m, [0.0, 0.0, 0.0])
    for k in ("u", "v", "w", "alpha", "beta", "airspeed", "n_z", "altitude"):
        assert getattr(t, k) == pytest.approx(getattr(m, k)), k


def test_one_airplane_fast_paths_equal_the_ensemble_paths():
    """A single vector or float argument takes plain-float code (no numpy broadcasting); the same inputs as a
    one-member ensemble take the numpy code. Same numbers (the math module and numpy's ufuncs may differ in the
    last bit of atan2 and asin, hence 1e-15), same return types."""
    import dataclasses

    def same(a, b, rel=1e-15):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        both_nan = np.isnan(a) & np.isnan(b)
        assert np.all(both_nan | (np.abs(a - b) <= rel * np.maximum(np.abs(b), 1.0))), (a, b)

    for _ in range(50):
        a, b, m = RNG.normal(size=3), RNG.normal(size=3), RNG.normal(size=(3, 3))
        x, y, z = (float(v) for v in RNG.normal(size=3))
        same(tr.cross(a, b), tr.cross(a[None], b[None])[0])
        same(tr.apply(m, a), tr.apply(m[None], a[None])[0])
        same(tr.vec3(x, y, z), tr.vec3(np.array([x]), y, z)[0])
        for f in (tr.rot_x, tr.rot_y, tr.rot_z):
            same(f(x), f(np.array([x]))[0])
        same(tr.earth_to_body(x, y, z), tr.earth_to_body(np.array([x]), y, z)[0])
        same(tr.body_to_wind(x, y), tr.body_to_wind(np.array([x]), y)[0])
        speed = 50.0 + abs(x)
        same(tr.velocity_from_angles(speed, y, z), tr.velocity_from_angles(np.array([speed]), y, z)[0])
        same(tr.angles_from_velocity(a), [v[0] for v in tr.angles_from_velocity(a[None])])
        same(tr.angle_rates_from_velocity(a, b), [v[0] for v in tr.angle_rates_from_velocity(a[None], b[None])])
        same(
            tr.velocity_rate_from_angle_rates(speed, x, y, z, x, y),
            tr.velocity_rate_from_angle_rates(np.array([speed]), x, y, z, x, y)[0],
        )
    assert all(isinstance(v, np.floating) for v in tr.angles_from_velocity(a))
    assert all(math.isnan(v) or v == 0.0 for v in tr.angles_from_velocity(np.zeros(3)))  # numpy's NaN, no error
    m = _model_record(q=0.05, r=0.02, p=0.01, q_dot=0.01, alpha_dot=0.01, airspeed_dot=0.3)
    one = tr.model_to_tifs_cg(m, [15.0, 0.5, -3.0])
    arrays = dataclasses.replace(m, **{f: np.array([getattr(m, f)]) for f in tr._POINT_FIELDS})
    ens = tr.model_to_tifs_cg(arrays, [15.0, 0.5, -3.0])
    for f in dataclasses.fields(one):
        v = getattr(one, f.name)
        if isinstance(v, float):
            assert type(v) is float
            same(v, getattr(ens, f.name)[0] if np.ndim(getattr(ens, f.name)) else getattr(ens, f.name))
