"""Linearization (eqs. 2.34, 6.1): F, G, J against the nonlinear model, the dimensional derivatives against
closed forms of the Table 3.1 fits, and the report's gust-alleviation gains (Section 6.2, Table 5.1)."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from tifs_vss.core.contract.units import DEG, FT, G0, KT
from tifs_vss.core.physics.aircraft import load_aircraft
from tifs_vss.core.physics.linearize import GUSTS, LATERAL, LONGITUDINAL, STATES, _reduced_derivative, linearize
from tifs_vss.core.physics.trim import FlightCondition, load_condition, trim

BASE = FlightCondition(altitude=0.0, airspeed=190 * KT, airspeed_kind="eas")


@pytest.fixture(scope="module")
def bomber_lin():
    b = load_aircraft("models/bomber_table_3_1.yaml")
    return linearize(trim(b, BASE))


@pytest.fixture(scope="module")
def tifs_island():
    t = load_aircraft("tifs.yaml")
    return linearize(trim(t, load_condition("conditions/landing_approach_island.yaml")))


def test_shapes_and_names(bomber_lin):
    lm = bomber_lin
    assert lm.F.shape == (10, 10) and lm.G.shape == (10, 5) and lm.J.shape == (10, 6)
    assert lm.states == STATES and lm.gusts == GUSTS and lm.controls[-1] == "thrust"
    assert lm.longitudinal().states == LONGITUDINAL and lm.lateral().states == LATERAL
    assert lm.longitudinal().controls == ("elevator", "throttle", "thrust")


def test_F_G_against_finite_differences_of_the_nonlinear_model(tifs_island):
    """f(x0 + dx, u0 + du) - f(x0, u0) = F dx + G du to second order, in random directions."""
    lm = tifs_island
    tr = lm.trim
    rng = np.random.default_rng(11)
    scale = np.array([1.0, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 10.0])
    f0 = _reduced_derivative(tr.dynamics, lm.x0, tr.controls, None, None)
    for eps in (1e-3, 5e-4):
        dx = rng.normal(size=10) * scale * eps
        du = rng.normal(size=len(tr.controls)) * 0.01 * eps
        s = {k: lm.x0[k] + dx[i] for i, k in enumerate(STATES)}
        u = {k: tr.controls[k] + du[i] for i, k in enumerate(tr.controls)}
        df = _reduced_derivative(tr.dynamics, s, u, None, None) - f0
        lin = lm.F @ dx + lm.G[:, :-1] @ du
        assert np.allclose(df, lin, rtol=2e-3, atol=1e-6 * eps / 1e-3)


def test_linear_response_matches_the_nonlinear_one(bomber_lin):
    """A 0.5 deg elevator step, 3 s: the linear model (matrix exponential) against RK4 on the full equations."""
    lm = bomber_lin
    tr = lm.trim
    dyn = tr.dynamics
    ctl = dict(tr.controls)
    ctl["elevator"] += 0.5 * DEG
    x = tr.x.copy()
    for _ in range(300):
        x = dyn.step(x, 0.01, ctl)
    out = dyn.outputs(x, ctl)
    n = len(STATES)
    a = np.zeros((n + 1, n + 1))
    a[:n, :n] = lm.F
    a[:n, n] = lm.G[:, lm.controls.index("elevator")] * 0.5 * DEG
    dx = (expm(a * 3.0) @ np.r_[np.zeros(n), 1.0])[:n]
    for k in ("alpha", "q", "theta", "V"):
        i = STATES.index(k)
        nonlinear = out[{"V": "airspeed"}.get(k, k)] - lm.x0[k]
        assert dx[i] == pytest.approx(nonlinear, rel=0.03, abs=1e-5), k


def test_dimensional_derivatives_closed_forms_table_3_1(bomber_lin):
    """Z_delta_e = q S C_z,de / (m V) (nomenclature) and the other Table 3.1 terms, per rad and per rad/s."""
    d = bomber_lin.derivatives
    b = bomber_lin.trim.aircraft
    qbar, v = d["trim_qbar"], d["trim_V"]
    qs = qbar * b.wing_area
    m = b.mass
    ixx, iyy = b.inertia[0, 0], b.inertia[1, 1]
    per_deg = 1 / DEG
    v_fps = v / FT
    assert d["Z_delta_e"] == pytest.approx(-qs * 0.015 * per_deg / (m * v), rel=1e-6)
    assert d["M_delta_e"] == pytest.approx(qs * b.chord * -0.05 * per_deg / iyy, rel=1e-6)
    assert d["M_alpha"] == pytest.approx(qs * b.chord * -0.013 * per_deg / iyy, rel=1e-6)
    # rate terms: C_m = -3.90 q/V with q in deg/s and V in ft/s
    assert d["M_q"] == pytest.approx(qs * b.chord * -3.90 * per_deg / v_fps / iyy, rel=1e-6)
    assert d["M_alpha_dot"] == pytest.approx(qs * b.chord * -1.44 * per_deg / v_fps / iyy, rel=1e-6)
    assert d["L_delta_a"] == pytest.approx(qs * b.span * -0.0013 * per_deg / ixx, rel=1e-6)
    assert d["L_p"] == pytest.approx(qs * b.span * -0.74 * per_deg / v_fps / ixx, rel=1e-6)
    assert d["Y_delta_r"] == pytest.approx(qs * 0.0026 * per_deg / (m * v), rel=1e-6)
    # thrust along x: D_T = -cos(alpha)/m, Z_T = -sin(alpha)/(m V)
    a0 = d["trim_alpha"]
    assert d["D_T"] == pytest.approx(-math.cos(a0) / m, rel=1e-6)
    assert d["Z_T"] == pytest.approx(-math.sin(a0) / (m * v), rel=1e-5)
    # D_alpha is the report's (D*_alpha + T_0 alpha_t / m) of eq. (5.2): drag slope plus the thrust term
    c_l = 1.377 + 0.1261 * a0 / DEG  # the trim C_L; its slope at fixed elevator is .13 per deg
    d_drag = qs * 2 * 0.0384 * c_l * 0.13 * per_deg / m
    assert d["D_alpha"] == pytest.approx(d_drag + d["trim_thrust"] * math.sin(a0) / m, rel=1e-5)
    # the product of inertia of Table 3.1 couples L' and N'
    assert d["Lp_delta_r"] != d["L_delta_r"]


def test_gust_columns_equal_the_aerodynamic_part_of_F(bomber_lin):
    """Gusts act only through the total angles and rates (Section 2.1): J = the aerodynamic part of F."""
    lm = bomber_lin
    col = {n: i for i, n in enumerate(lm.states)}
    g = {n: i for i, n in enumerate(lm.gusts)}
    # moment equations have no kinematic terms of their own; they see the kinematic part of alpha-dot only
    # through C_m,alpha-dot: F[row, s] - J[row, s_g] = (d row / d alpha-dot) (F[alpha, s] - J[alpha, s_g])
    m_ad = lm.derivatives["M_alpha_dot"]
    for row, k in (("p", 0.0), ("q", m_ad), ("r", 0.0)):
        for s, sg in (("alpha", "alpha_g"), ("beta", "beta_g"), ("q", "q_g"), ("p", "p_g"), ("r", "r_g")):
            kin = lm.F[col["alpha"], col[s]] - lm.J[col["alpha"], g[sg]]
            expected = lm.F[col[row], col[s]] - k * kin
            assert lm.J[col[row], g[sg]] == pytest.approx(expected, rel=1e-5, abs=1e-9), (row, s)
    # the alpha equation (1 - Z_alpha-dot) alpha-dot = q + Z_alpha alpha + Z_q q ...: q_g has no kinematic 1
    z_ad = lm.derivatives["Z_alpha_dot"]
    assert z_ad < 0  # C_L,alpha-dot = .17 of Table 3.1
    assert lm.J[col["alpha"], g["q_g"]] == pytest.approx(lm.F[col["alpha"], col["q"]] - 1.0 / (1.0 - z_ad), rel=1e-5)
    assert lm.J[col["alpha"], g["alpha_g"]] == pytest.approx(lm.derivatives["Z_alpha"], rel=0.02)


def test_phugoid_and_short_period_are_plausible(bomber_lin):
    ev = np.linalg.eigvals(bomber_lin.longitudinal().F)
    ev = sorted(ev, key=lambda z: abs(z))
    phugoid = ev[0]
    v = bomber_lin.x0["V"]
    # Lanchester's phugoid omega = sqrt(2) g / V ignores drag; the landing configuration has L/D = 7: 25 %
    assert abs(phugoid.imag) == pytest.approx(math.sqrt(2) * G0 / v, rel=0.25)
    assert -0.2 < phugoid.real / abs(phugoid) < 0.2
    assert all(z.real < 0 for z in ev[2:])


def test_lateral_gust_alleviation_gains_table_5_1(tifs_island):
    """(6.5) solved with the fits of (3.22), (4.16), (4.17) at the landing-approach island against Table 5.1:
    (delta_a/beta_g) = -.6478, (delta_r/beta_g) = 1.439, (delta_y/beta_g) = 2.218. The table's gains came from the
    1970 wind-tunnel estimates of Reference 4 ("the best estimates obtainable", Section 6.2), not from these 1971
    fits, so only the signs and the magnitudes to 25 % are expected to agree (docs/physics.md)."""
    d = tifs_island.derivatives
    a = np.array(
        [
            [d["L_delta_a"], d["L_delta_r"], d["L_delta_y"]],
            [d["N_delta_a"], d["N_delta_r"], d["N_delta_y"]],
            [0.0, d["Y_delta_r"], d["Y_delta_y"]],
        ]
    )
    gains = -np.linalg.solve(a, [d["L_beta"], d["N_beta"], d["Y_beta"]])
    assert gains == pytest.approx([-0.6478, 1.439, 2.218], rel=0.25)
    # the same through the general solution (6.3) on the lateral G and J of the linear model
    lat = tifs_island.lateral()
    g = lat.G[:3]  # the beta, p and r rows (phi has no gust input)
    j = lat.J[:3, [0]]
    u = -np.linalg.solve(g.T @ g, g.T @ j)[:, 0]
    assert u == pytest.approx(gains, rel=0.02)


def test_subsystem_selection_errors(bomber_lin):
    with pytest.raises(KeyError, match="not among the states"):
        bomber_lin.subsystem(("V", "x"))
    sub = bomber_lin.subsystem(("q", "alpha"), ("elevator",), ("alpha_g",))
    assert sub.F.shape == (2, 2) and sub.G.shape == (2, 1) and sub.J.shape == (2, 1)
    assert sub.F[0, 1] == bomber_lin.F[STATES.index("q"), STATES.index("alpha")]
