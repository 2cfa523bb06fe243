"""Rigid-body equations (AFFDL-TR-72-39 Section 2.1 and eq. 4.1): conservation laws with aerodynamics and gravity
off, free fall, RK4 order, trims that stay trimmed, the small-angle set, gusts through the total angles."""

import math

import numpy as np
import pytest

from tifs_vss.core.contract.units import DEG, G0, KT
from tifs_vss.core.physics import transforms as tr
from tifs_vss.core.physics.aircraft import load_aircraft
from tifs_vss.core.physics.rigid_body import FlightDynamics, Gust, rigid_body_derivatives, rk4_step
from tifs_vss.core.physics.trim import FlightCondition, trim


@pytest.fixture(scope="module")
def bomber():
    return load_aircraft("models/bomber_table_3_1.yaml")


@pytest.fixture(scope="module")
def tifs():
    return load_aircraft("tifs.yaml")


def _spinning_state():
    # a tumbling body with all three rates: inertia coupling (I_xz of Table 3.1) fully exercised
    return np.array([0, 0, 0, 50.0, 3.0, -2.0, 0.6, -0.4, 0.9, 0.1, 0.2, 0.3])


def test_torque_free_body_conserves_angular_momentum_and_energy(bomber):
    """Aerodynamics and gravity off: H (earth axes) and T_rot = omega.I.omega/2 are invariants (Euler's equations
    with the product of inertia of Table 3.1)."""
    dyn = FlightDynamics(bomber, aero=False, gravity=False)
    inertia = bomber.inertia
    x = _spinning_state()
    ctl = bomber.default_controls()

    def invariants(s):
        w = s[6:9]
        h_body = inertia @ w
        h_earth = tr.apply(tr.body_to_earth(s[9], s[10], s[11]), h_body)
        v_earth = tr.apply(tr.body_to_earth(s[9], s[10], s[11]), s[3:6])
        return h_earth, 0.5 * w @ inertia @ w, v_earth

    h0, e0, v0 = invariants(x)
    dt = 0.01
    for _ in range(1000):  # 10 s
        x = dyn.step(x, dt, ctl)
    h1, e1, v1 = invariants(x)
    assert np.allclose(h1, h0, rtol=1e-7, atol=1e-7 * np.linalg.norm(h0))
    assert e1 == pytest.approx(e0, rel=1e-7)
    assert np.allclose(v1, v0, rtol=1e-6)  # linear momentum: constant velocity in earth axes
    assert np.allclose(x[0:3], 10.0 * v0, rtol=1e-6)  # straight-line path


def test_rk4_is_fourth_order(bomber):
    dyn = FlightDynamics(bomber, aero=False, gravity=False)
    ctl = bomber.default_controls()

    def run(dt):
        x = _spinning_state()
        for _ in range(round(2.0 / dt)):
            x = dyn.step(x, dt, ctl)
        return x

    ref = run(0.0025)
    e1 = np.linalg.norm(run(0.04)[6:12] - ref[6:12])
    e2 = np.linalg.norm(run(0.02)[6:12] - ref[6:12])
    assert 12.0 < e1 / e2 < 20.0  # 2^4 = 16


def test_free_fall_and_energy_with_gravity_only(bomber):
    dyn = FlightDynamics(bomber, altitude_origin=3000.0, aero=False)
    x = np.array([0, 0, 0, 60.0, 0, 0, 0, 0, 0, 0, 0, 0.4])
    ctl = bomber.default_controls()
    for _ in range(300):
        x = dyn.step(x, 0.01, ctl)
    assert x[2] == pytest.approx(0.5 * G0 * 9.0, rel=1e-9)  # down = g t^2 / 2
    assert math.hypot(x[0], x[1]) == pytest.approx(180.0, rel=1e-9)
    v2 = np.sum(x[3:6] ** 2)
    assert 0.5 * v2 - G0 * x[2] == pytest.approx(0.5 * 60.0**2, rel=1e-10)
    out = dyn.outputs(x, ctl)
    assert out["n_z"] == pytest.approx(0.0) and out["altitude"] == pytest.approx(3000.0 - x[2])


def test_body_equations_match_4_1_written_out(bomber):
    """The vector form I w' + w x I w = M against the scalar equations (2.12), (2.20), (2.21), (4.1)."""
    ixx, iyy, izz = bomber.inertia[0, 0], bomber.inertia[1, 1], bomber.inertia[2, 2]
    ixz = -bomber.inertia[0, 2]
    x = _spinning_state()
    p, q, r = x[6:9]
    moment = np.array([2.0e6, -1.0e6, 5.0e5])
    xd = rigid_body_derivatives(x, np.zeros(3), moment, bomber.mass, bomber.inertia)
    pd, qd, rd = xd[6:9]
    assert ixx * pd - ixz * rd + (izz - iyy) * q * r - ixz * p * q == pytest.approx(moment[0], rel=1e-9)
    assert iyy * qd + (ixx - izz) * p * r + ixz * (p**2 - r**2) == pytest.approx(moment[1], rel=1e-9)
    assert izz * rd - ixz * pd + (iyy - ixx) * p * q + ixz * q * r == pytest.approx(moment[2], rel=1e-9)


@pytest.mark.parametrize("equations", ["full", "small_angle"])
def test_trim_stays_trimmed(bomber, equations):
    res = trim(bomber, FlightCondition(altitude=0.0, airspeed=190 * KT, airspeed_kind="eas"), equations=equations)
    dyn = res.dynamics
    x = dyn.from_full(res.x)
    for _ in range(500):  # 5 s at 100 Hz
        x = dyn.step(x, 0.01, res.controls)
    out = dyn.outputs(x, res.controls)
    assert out["alpha"] == pytest.approx(res.outputs["alpha"], abs=1e-9)
    assert out["airspeed"] == pytest.approx(res.outputs["airspeed"], abs=1e-7)
    assert out["q"] == pytest.approx(0.0, abs=1e-10)


def test_small_angle_set_agrees_with_full_for_small_motions(bomber):
    res = trim(bomber, FlightCondition(altitude=0.0, airspeed=190 * KT, airspeed_kind="eas"))
    ctl = dict(res.controls)
    ctl["elevator"] -= 1.0 * DEG
    ctl["aileron"] += 1.0 * DEG
    full = FlightDynamics(bomber, "full")
    small = FlightDynamics(bomber, "small_angle")
    xf, xs = res.x.copy(), small.from_full(res.x)
    for _ in range(200):
        xf = full.step(xf, 0.01, ctl)
        xs = small.step(xs, 0.01, ctl)
    of, os_ = full.outputs(xf, ctl), small.outputs(xs, ctl)
    for k, tol in (("q", 0.03), ("theta", 0.03), ("p", 0.03), ("phi", 0.03), ("n_z", 0.01)):
        assert os_[k] == pytest.approx(of[k], rel=tol, abs=1e-4), k


def test_alpha_dot_terms_are_solved_consistently(tifs, bomber):
    """The C_L,alpha-dot and C_m,alpha-dot fits use the alpha-dot the equations produce."""
    for ac in (bomber, tifs):
        dyn = FlightDynamics(ac)
        ctl = ac.default_controls()
        x = np.array([0, 0, 0, 90.0, 0.0, 9.0, 0.0, 0.08, 0.0, 0.0, 0.1, 0.0])
        ev = dyn.evaluate(x, ctl)
        assert ev.flow["alpha_dot"] == pytest.approx(ev.total_rates["alpha_dot"], rel=1e-9, abs=1e-12)


def test_gust_enters_only_through_the_total_angles(tifs):
    dyn = FlightDynamics(tifs, altitude_origin=1000.0)
    ctl = tifs.default_controls()
    v = 90.0
    x = np.array([0, 0, 0, v, 0, 0, 0, 0, 0, 0, 0, 0])
    w_g = -3.0  # air moving up (NED z negative): an up-gust raises alpha, alpha_g ~ -w_g/V (eq. 4.32)
    ev = dyn.evaluate(x, ctl, Gust(w_g=w_g))
    assert ev.flow["alpha"] == pytest.approx(math.atan2(3.0, v))
    assert ev.inertial["alpha"] == 0.0
    out = dyn.outputs(x, ctl, Gust(w_g=w_g))
    assert out["alpha"] == pytest.approx(math.atan2(3.0, v)) and out["alpha_inertial"] == 0.0
    ea = dyn.evaluate(x, ctl, Gust(alpha_g=math.atan2(3.0, v), airspeed_g=math.hypot(v, 3.0) - v))
    # angle form = velocity form (they differ only in how the held gust enters alpha_T-dot: 0.1 % of q-dot here)
    assert np.allclose(ea.xdot, ev.xdot, rtol=2e-3, atol=1e-12)
    assert np.allclose(ea.xdot[:7], ev.xdot[:7], rtol=1e-9, atol=1e-12)
    er = dyn.evaluate(x, ctl, Gust(q_g=0.02))
    assert er.flow["q"] == pytest.approx(0.02) and er.inertial["omega"][1] == 0.0
    assert er.xdot[7] != dyn.evaluate(x, ctl).xdot[7]  # pitch damping acts on q_T


def test_ensemble_broadcasting(tifs):
    dyn = FlightDynamics(tifs)
    rng = np.random.default_rng(3)
    x = np.tile(np.array([0, 0, 0, 90.0, 0, 5.0, 0, 0, 0, 0, 0.05, 0]), (6, 1))
    x[:, 3:9] += rng.normal(0, [1, 1, 1, 0.02, 0.02, 0.02], (6, 6))
    ctl = tifs.default_controls()
    ctl["elevator"] = rng.normal(0, 0.02, 6)
    xd = dyn.derivatives(x, ctl)
    assert xd.shape == (6, 12)
    for i in (0, 5):
        one = dyn.derivatives(x[i], {**ctl, "elevator": ctl["elevator"][i]})
        assert np.allclose(one, xd[i], rtol=1e-12, atol=1e-12)
    stepped = dyn.step(x, 0.01, ctl)
    assert stepped.shape == (6, 12) and np.all(np.isfinite(stepped))


def test_pull_up_load_factor_at_cg_and_pilot(bomber):
    res = trim(bomber, FlightCondition(altitude=0.0, airspeed=190 * KT, airspeed_kind="eas", load_factor=1.3))
    o = res.outputs
    n_wind = tr.apply(tr.body_to_wind(o["alpha"], o["beta"]), [o["n_x"], o["n_y"], o["n_z"]])
    assert -n_wind[2] == pytest.approx(1.3, rel=1e-9)  # normal load factor, perpendicular to the flight path
    # steady pitch rate only: the pilot 85 ft ahead, 12 ft above sees the centripetal terms of (4.5)
    r = bomber.pilot_from_cg
    q = o["q"]
    assert o["n_x_pilot"] == pytest.approx(o["n_x"] + (-(q**2) * r[0]) / G0, abs=1e-9)
    assert o["n_z_pilot"] == pytest.approx(o["n_z"] + (-(q**2) * r[2]) / G0, abs=1e-9)


def test_rk4_step_on_a_linear_system():
    a = np.array([[0.0, 1.0], [-4.0, -0.4]])
    x = np.array([1.0, 0.0])
    for _ in range(100):
        x = rk4_step(lambda s: a @ s, x, 0.01)
    from scipy.linalg import expm

    assert np.allclose(x, expm(a * 1.0) @ [1.0, 0.0], atol=1e-9)


def test_state_record_round_trip(tifs):
    dyn = FlightDynamics(tifs, altitude_origin=1524.0)
    x = np.array([10.0, -5.0, 20.0, 85.0, 1.0, 4.0, 0.01, 0.02, -0.01, 0.05, 0.04, 1.0])
    rec = dyn.state_record(x, tifs.default_controls(), frame=7, stamp=0.07)
    assert rec.frame == 7 and rec.reference == 2 and rec.altitude == pytest.approx(1504.0)
    assert np.allclose(dyn.state_from_record(rec), x)
