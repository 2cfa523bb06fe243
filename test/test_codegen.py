"""The generated hot path (tifs_vss/core/physics/codegen.py) against the reference it was generated from.

The reference is the expression language evaluated by ``eval`` of each compiled expression
(AircraftModel._aero_reference, AircraftModel.evaluate) and the numpy equations of motion of rigid_body
(FlightDynamics(..., fast=False)). The generated numpy code must agree to the last bit where it runs the same ufuncs
in the same order, and the plain-float code to rounding: the math module and numpy's ufuncs may differ in the last
bit of tan, atan, atan2, asin, exp and log, so 1e-13 relative (a few ulp after a few dozen operations). No timing
here (bench/ measures speed)."""

import copy
import math
import textwrap

import numpy as np
import pytest

from tifs_vss.core.contract.units import DEG
from tifs_vss.core.physics import atmosphere, codegen, codegen_expr
from tifs_vss.core.physics.aircraft import load_aircraft
from tifs_vss.core.physics.expressions import Table
from tifs_vss.core.physics.rigid_body import FlightDynamics, Gust, air_flow

REL = 1e-13

EVERY_FUNCTION = """
name: every_function
mass: {weight: {value: 20000, unit: lb}, I_xx: {value: 20000, unit: slug ft^2}, I_yy: {value: 30000, unit: slug ft^2},
       I_zz: {value: 45000, unit: slug ft^2}, I_xz: {value: 1000, unit: slug ft^2}}
geometry: {wing_area: {value: 300, unit: ft^2}, chord: {value: 7, unit: ft}, span: {value: 45, unit: ft}}
points:
  cg: {x: {value: 0.5, unit: ft}, z: {value: 0.2, unit: ft}}
  pilot_station: {x: {value: 12, unit: ft}, z: {value: -1, unit: ft}}
variables: {alpha: deg, beta: deg, alpha_dot: deg/s, beta_dot: deg/s, p: deg/s, q: deg/s, r: deg/s, V: ft/s,
            V_e: kt, mach: "1", qbar: psf, h_p: ft, T: lb}
controls:
  elevator: {symbol: delta_e, unit: deg, travel: {value: [-20, 20], unit: deg}}
  aileron: {symbol: delta_a, unit: deg, travel: {value: [-20, 20], unit: deg}}
  rudder: {symbol: delta_r, unit: deg, travel: {value: [-20, 20], unit: deg}}
  throttle: {symbol: delta_T, unit: "1", travel: {value: [0, 1], unit: "1"}}
thrust:
  expression: "2000*delta_T*(1 - mach/2) - 0.01*h_p/1000"
  unit: lb
  point: {x: {value: -1, unit: ft}, z: {value: 0.5, unit: ft}}
  incidence: {value: 2, unit: deg}
tables:
  cl_tab: {breakpoints: [[-10, 0, 10, 20]], values: [-0.6, 0.2, 1.0, 1.3]}
  cm_tab: {breakpoints: [[-10, 20], [0, 300]], values: [[0.05, 0.04], [-0.1, -0.12]], extrapolation: linear}
definitions:
  a_pos: "max(alpha, 0.5, -3)"
  stall: "where(alpha > 15, 1, 0)"
  s1: "sqrt(abs(alpha) + 1) + exp(-abs(beta)/10) + log(V/100)"
  trig: "sin(alpha/57.3) + cos(beta/57.3) + tan(alpha/100) + sind(alpha) + cosd(beta) + tand(alpha/2)"
  inv: "atan(beta/10) + atan2(q, V) + sign(delta_a) + clip(delta_e, -5, 5)"
  cmp: "(alpha >= 2) + (alpha < -1) + (beta <= 0) + (beta > 1)"
  ctl_only: "(delta_e/20)**2 + min(delta_a, delta_r)"
aerodynamics:
  force_axes: wind
  C_L: "cl_tab(alpha) + .01*delta_e + .1*stall + 2*q/V + .2*alpha_dot/V + 0.001*trig"
  C_D: ".03 + .05*C_L**2 + .001*s1 + 0.0001*V_e + min(0.01*abs(beta), 0.02) + .01*ctl_only"
  C_Y: "-.01*beta + .002*delta_r + .03*beta_dot/V + 0.001*inv"
  C_l: "-.001*beta - .002*delta_a - .4*p/V + .1*r/V + 0.0001*cmp + .002*beta_dot/V"
  C_m: "cm_tab(alpha, qbar) - .03*delta_e - 3*q/V - 1.2*alpha_dot/V + 0.00001*T*1e-3"
  C_n: ".001*beta - .001*delta_r - .1*r/V + 0.0001*a_pos - .004*beta_dot/V"
"""

BODY_AXES = """
name: body_axes
mass: {weight: {value: 5000, unit: lb}, I_xx: {value: 3000, unit: slug ft^2}, I_yy: {value: 5000, unit: slug ft^2},
       I_zz: {value: 7000, unit: slug ft^2}}
geometry: {wing_area: {value: 200, unit: ft^2}, chord: {value: 5, unit: ft}, span: {value: 40, unit: ft}}
variables: {alpha: deg, beta: deg, q: deg/s, V: ft/s}
controls:
  elevator: {symbol: delta_e, unit: deg, travel: {value: [-20, 20], unit: deg}}
thrust: {expression: "300", unit: lb}
aerodynamics:
  force_axes: body
  C_X: "-.03 + .004*alpha"
  C_Y: "-.01*beta"
  C_Z: "-.3 - .08*alpha - .005*delta_e"
  C_l: "-.001*beta"
  C_m: "-.01*alpha - .02*delta_e - 4*q/V"
  C_n: ".001*beta"
"""


@pytest.fixture(scope="module")
def every(tmp_path_factory):
    p = tmp_path_factory.mktemp("codegen") / "every.yaml"
    p.write_text(textwrap.dedent(EVERY_FUNCTION))
    return load_aircraft(p)


@pytest.fixture(scope="module")
def body_axes(tmp_path_factory):
    p = tmp_path_factory.mktemp("codegen") / "body.yaml"
    p.write_text(textwrap.dedent(BODY_AXES))
    return load_aircraft(p)


def _aircraft(name, every, body_axes):
    return {"every": every, "body": body_axes}.get(name) or load_aircraft(name)


AIRCRAFT = ["tifs.yaml", "models/bomber_table_3_1.yaml", "models/bomber_table_3_1_clean.yaml", "every", "body"]


def _flows(n, rng):
    return air_flow(
        rng.uniform(60.0, 140.0, n),
        rng.uniform(0.0, 6000.0, n),
        rng.uniform(-12.0, 22.0, n) * DEG,
        rng.uniform(-8.0, 8.0, n) * DEG,
        *(rng.uniform(-0.3, 0.3, n) for _ in range(5)),
    )


def _controls(ac, n, rng):
    return {k: rng.uniform(*c.travel, n) for k, c in ac.controls.items()}


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300))) if a.size else 0.0


# -- the aircraft: coefficients, forces, moments, thrust ------------------------------------------------------
@pytest.mark.parametrize("name", AIRCRAFT)
def test_generated_aerodynamics_equal_the_expression_language(name, every, body_axes):
    """Arrays: the same numpy ufuncs in the same order, so the same bits. Floats: the math module, to rounding."""
    ac = _aircraft(name, every, body_axes)
    rng = np.random.default_rng(7)
    flow, ctl = _flows(64, rng), _controls(ac, 64, rng)
    for thrust in (None, rng.uniform(0.0, 30000.0, 64)):
        with np.errstate(all="ignore"):
            gen, ref = ac.aero(flow, ctl, thrust), ac._aero_reference(flow, ctl, thrust)
        np.testing.assert_array_equal(gen.force_body, ref.force_body)
        np.testing.assert_array_equal(gen.moment_body, ref.moment_body)
        for k in ref.coefficients:
            np.testing.assert_array_equal(gen.coefficients[k], ref.coefficients[k], err_msg=k)
        for i in range(0, 64, 7):
            f1 = {k: float(np.asarray(v)[i]) for k, v in flow.items()}
            c1 = {k: float(v[i]) for k, v in ctl.items()}
            t1 = None if thrust is None else float(thrust[i])
            with np.errstate(all="ignore"):
                g1, r1 = ac.aero(f1, c1, t1), ac._aero_reference(f1, c1, t1)
            assert isinstance(g1.coefficients["C_m"], float)  # the plain-float path ran
            assert _rel(g1.force_body, r1.force_body) < REL and _rel(g1.moment_body, r1.moment_body) < REL
            assert max(_rel(g1.coefficients[k], r1.coefficients[k]) for k in r1.coefficients) < REL


@pytest.mark.parametrize("name", AIRCRAFT)
def test_generated_thrust_equals_the_fit(name, every, body_axes):
    """AircraftModel.thrust takes V and h_p only; a fit of more (every_function's uses Mach) is the reference's
    NameError, as before."""
    ac = _aircraft(name, every, body_axes)
    ctl = ac.default_controls()
    if name == "every":
        with pytest.raises(NameError, match="mach"):
            ac.thrust(ctl, 100.0, 0.0)
        return
    for tas, h in ((50.0, 0.0), (120.0, 3000.0), (np.array([60.0, 90.0, 130.0]), np.array([0.0, 1e3, 5e3]))):
        assert _rel(ac.thrust(ctl, tas, h), ac._thrust_reference(ctl, tas, h)) < REL


def test_cg_and_mass_copies_get_their_own_code():
    """with_cg moves the c.g. (the moment transfer r x F is a constant of the generated source)."""
    ac = load_aircraft("tifs.yaml")
    moved = ac.with_cg([0.4, 0.0, -0.2])
    flow = {k: float(v) for k, v in air_flow(90.0, 2000.0, 0.05, 0.01, 0.01, 0.02, 0.0).items()}
    ctl = ac.default_controls()
    a, b = ac.aero(flow, ctl), moved.aero(flow, ctl)
    np.testing.assert_array_equal(a.force_body, b.force_body)
    expected = a.moment_body + np.cross(-moved.cg, a.force_body)
    assert _rel(b.moment_body, expected) < REL
    assert _rel(b.moment_body, moved._aero_reference(flow, ctl).moment_body) < REL


def test_tables_plain_float_twin_interpolates_and_extrapolates_as_the_table():
    bp = (np.array([-1.0, 0.0, 2.0, 5.0]),)
    for extrap in ("clamp", "linear"):
        t1 = Table("t", bp, np.array([3.0, 1.0, -2.0, 4.0]), extrap)
        t2 = Table("u", (bp[0], np.array([0.0, 10.0])), np.arange(8.0).reshape(4, 2) ** 1.5, extrap)
        s1, s2 = codegen_expr.scalar_table(t1), codegen_expr.scalar_table(t2)
        for x in (-3.0, -1.0, -0.5, 0.0, 1.0, 2.0, 4.9, 5.0, 7.5):
            assert s1(x) == float(t1(x)), (extrap, x)
            for y in (-2.0, 0.0, 3.0, 10.0, 12.0):
                assert s2(x, y) == float(t2(x, y)), (extrap, x, y)
        assert math.isnan(s1(math.nan)) and math.isnan(float(t1(np.nan)))


def test_plain_float_helpers_propagate_nan_as_numpy_does():
    nan = math.nan
    for a, b in ((1.0, 2.0), (2.0, 1.0), (nan, 1.0), (1.0, nan), (-0.0, 0.0)):
        for mine, ref in ((codegen_expr._smax2, np.maximum), (codegen_expr._smin2, np.minimum)):
            m, r = mine(a, b), float(ref(a, b))
            assert (math.isnan(m) and math.isnan(r)) or m == r
    assert codegen_expr._smax(1.0, 3.0, 2.0) == 3.0 and math.isnan(codegen_expr._smin(1.0, nan, 0.0))
    for x in (-2.0, 0.5, 7.0, nan):
        r = float(np.clip(x, -1.0, 1.0))
        for m in (codegen_expr._sclip(x, -1.0, 1.0), codegen_expr.clip1_scalar(x)):
            assert (math.isnan(m) and math.isnan(r)) or m == r
        s = codegen_expr._ssign(x)
        assert (math.isnan(s) and math.isnan(np.sign(x))) or s == np.sign(x)
    assert codegen_expr._swhere(nan, 1.0, 2.0) == float(np.where(np.asarray(nan) != 0, 1.0, 2.0))
    assert math.isnan(codegen_expr._spow(-8.0, 0.5)) and codegen_expr._spow(4.0, 0.5) == 2.0  # numpy: NaN, not complex


def test_isa_of_one_altitude_equals_the_atmosphere_module():
    for h in (-610.0, -100.0, 0.0, 1000.0, 10999.0, 11000.0, 11000.5, 15000.0, 20000.0, 25000.0, 32000.0):
        rho, a = codegen_expr.isa_scalar(h)
        atm = atmosphere.isa(h)
        assert _rel(rho, atm.density) < 1e-15 and _rel(a, atm.speed_of_sound) < 1e-15, h
    for h in (-611.0, 32001.0, math.nan):
        assert all(math.isnan(v) for v in codegen_expr.isa_scalar(h))
    # arrays: one layer without masks, bit for bit; several layers or out of range through atmosphere.isa
    for h in (np.linspace(-610.0, 11000.0, 9), np.linspace(11000.5, 20000.0, 5), np.linspace(20001.0, 32000.0, 5),
              np.array([100.0, 15000.0, 25000.0, 40000.0, np.nan])):  # fmt: skip
        rho, a = codegen_expr.isa_vector(h)
        atm = atmosphere.isa(h)
        np.testing.assert_array_equal(rho, atm.density)
        np.testing.assert_array_equal(a, atm.speed_of_sound)


# -- the equations of motion -----------------------------------------------------------------------------------
GUSTS = [
    None,
    Gust(u_g=1.5, v_g=-2.0, w_g=3.0, q_g=0.01),
    Gust(alpha_g=0.02, beta_g=-0.01, airspeed_g=1.0, p_g=0.01, r_g=-0.02),
]


def _state(seed, dyn):
    rng = np.random.default_rng(seed)
    x = np.array([10.0, -5.0, -30.0, 85.0, 3.0, 6.0, 0.05, -0.04, 0.03, 0.1, 0.06, 0.4])
    return dyn.from_full(x + 0.01 * rng.standard_normal(12) * np.abs(x))


@pytest.mark.parametrize("equations", ["full", "small_angle"])
@pytest.mark.parametrize("name", ["tifs.yaml", "models/bomber_table_3_1.yaml", "every", "body"])
def test_generated_dynamics_equal_the_numpy_equations(name, equations, every, body_axes):
    """derivatives, RK4 step, evaluation and every AircraftState output, one airplane and an ensemble, with
    the alpha-dot (and, for 'every', beta-dot) solve, both gust forms, thrust given or from the fit."""
    ac = _aircraft(name, every, body_axes)
    fast = FlightDynamics(ac, equations, altitude_origin=1500.0)
    ref = FlightDynamics(ac, equations, altitude_origin=1500.0, fast=False)
    if name == "body" and equations == "small_angle":
        assert fast._compiled is None  # not generated: the reference runs
    else:
        assert fast._compiled is not None
    x = _state(1, ref)
    rng = np.random.default_rng(2)
    ctl = {k: float(v) for k, v in _controls(ac, 1, rng).items() for v in v}
    xs = np.stack([_state(s, ref) for s in range(5)])
    for gust in GUSTS:
        for thrust in (None, 9000.0):
            assert _rel(fast.derivatives(x, ctl, gust, thrust), ref.derivatives(x, ctl, gust, thrust)) < 1e-12
            assert _rel(fast.step(x, 0.01, ctl, gust, thrust), ref.step(x, 0.01, ctl, gust, thrust)) < 1e-13
            ef, er = fast.evaluate(x, ctl, gust, thrust), ref.evaluate(x, ctl, gust, thrust)
            of, orf = fast.outputs(x, ctl, gust, thrust, ev=ef), ref.outputs(x, ctl, gust, thrust, ev=er)
            assert of.keys() == orf.keys()
            for k in orf:
                assert abs(of[k] - orf[k]) <= 1e-12 * max(abs(orf[k]), 1e-3), k
            assert _rel(ef.aero.force_body, er.aero.force_body) < 1e-12
            for k in ("alpha_dot", "beta_dot", "V", "qbar"):
                assert abs(ef.flow[k] - er.flow[k]) <= 1e-12 * max(abs(er.flow[k]), 1e-6), k
            # an ensemble (and one member of it as the single airplane)
            sf, sr = fast.step(xs, 0.01, ctl, gust, thrust), ref.step(xs, 0.01, ctl, gust, thrust)
            assert sf.shape == xs.shape and _rel(sf, sr) < 1e-13
            assert _rel(sf[0], fast.step(xs[0], 0.01, ctl, gust, thrust)) < 1e-13
            ov = fast.outputs(xs, ctl, gust, thrust)
            assert (
                ov["alpha"].shape == (5,)
                and _rel(ov["n_z_pilot"], ref.outputs(xs, ctl, gust, thrust)["n_z_pilot"]) < 1e-12
            )


def test_scalar_kernel_falls_back_to_numpy_for_what_python_floats_refuse():
    """A zero airspeed divides by zero: the plain-float kernel raises, the call falls back to the reference,
    which gives numpy's non-finite numbers (the airframe then flags its state diverged)."""
    ac = load_aircraft("tifs.yaml")
    fast = FlightDynamics(ac, "full", 1000.0)
    ref = FlightDynamics(ac, "full", 1000.0, fast=False)
    x = np.zeros(12)
    ctl = ac.default_controls()
    with np.errstate(all="ignore"):
        try:
            expected = ref.derivatives(x, ctl)
        except ZeroDivisionError:
            with pytest.raises(ZeroDivisionError):
                fast.derivatives(x, ctl)
        else:
            np.testing.assert_array_equal(fast.derivatives(x, ctl), expected)
    with np.errstate(all="ignore"):
        out = fast.step(np.tile(x, (2, 1)), 0.01, ctl)  # numpy semantics in the vector kernel
    assert out.shape == (2, 12) and not np.all(np.isfinite(out))


def test_copies_share_the_generated_code_and_give_the_same_numbers():
    ac = load_aircraft("models/bomber_table_3_1.yaml")
    dyn = FlightDynamics(ac, "full", 500.0)
    ctl = ac.default_controls()
    x = _state(3, dyn)
    again = copy.deepcopy(dyn)
    assert again._compiled is not None
    np.testing.assert_array_equal(again.step(x, 0.01, ctl), dyn.step(x, 0.01, ctl))


def test_controls_alone_are_computed_once_per_step(every):
    """prep() holds what depends on the controls only (their conversion, 'ctl_only', sub-expressions such as
    .01*delta_e); the stage derivative deriv_p takes it, and deriv() = deriv_p(prep())."""
    src = codegen.DynamicsSource(every, "full", ("alpha_dot", "beta_dot"), np.linalg.inv(every.inertia), 9.80665)
    text = src.source()
    prep = text.split("def deriv_p(")[0]
    assert "_v_ctl_only =" in prep and "((0.01) * _v_delta_e)" in prep
    stage = text.split("def deriv_p(")[1].split("def deriv(")[0]
    assert "c0" not in stage.split("\n", 1)[1]  # the stage body never reads a raw control
    assert text.count("prep(") == 3  # defined once, called by deriv and rk4 (evaluate inlines it)
