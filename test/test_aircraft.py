"""Model aircraft as data (core/physics/aircraft.py): the restricted expression language, the YAML schema and its
errors, and the shipped files (Table 3.1 bomber, Table 3.2 TIFS, the TIFS identity model)."""

import math
import textwrap

import numpy as np
import pytest

from tifs_vss.core.contract.config import ConfigError
from tifs_vss.core.contract.units import DEG, FT, KT, LBF, PSF, SLUG_FT2
from tifs_vss.core.physics.aircraft import load_aircraft
from tifs_vss.core.physics.expressions import ExpressionError, compile_expression

# -- expression language ---------------------------------------------------------------------------------


def test_expression_arithmetic_and_precedence():
    e = compile_expression("1.47 + .13*alpha + .015*delta_e + 2.39*q/V")
    assert e.names == {"alpha", "delta_e", "q", "V"}
    assert e({"alpha": 2.0, "delta_e": -6.0, "q": 1.0, "V": 300.0}) == pytest.approx(1.47 + 0.26 - 0.09 + 2.39 / 300)
    assert compile_expression("-2**2")({}) == -4.0  # Python precedence, as written in the report's fits
    assert compile_expression("3")({}) == 3.0 and compile_expression(0.5)({}) == 0.5


def test_expression_comparisons_are_numbers_and_vectorize():
    e = compile_expression("(alpha > 10) + (alpha > 5)")
    out = e({"alpha": np.array([0.0, 7.0, 12.0])})
    assert out.dtype == float and out.tolist() == [0.0, 1.0, 2.0]  # counted, not logically OR-ed
    assert compile_expression("where(G, 1, 2)")({"G": np.array([0.0, 1.0])}).tolist() == [2.0, 1.0]
    assert compile_expression("min(a, b, 3) + max(a, b) + abs(-a)")({"a": 1.0, "b": 2.0}) == 1 + 2 + 1
    assert compile_expression("sind(30) + cosd(60)")({}) == pytest.approx(1.0)


@pytest.mark.parametrize(
    "text, reason",
    [
        ("__import__('os')", "unknown function"),
        ("alpha.real", "Attribute"),
        ("x[0]", "Subscript"),
        ("lambda: 1", "Lambda"),
        ("max(a, key=b)", "keyword"),
        ("1 < a < 2", "chained"),
        ("'text'", "not a number"),
        ("True", "not a number"),
        ("a if b else c", "IfExp"),
        ("1 +", "syntax error"),
        ("", "non-empty"),
    ],
)
def test_expression_rejects_everything_else(text, reason):
    with pytest.raises(ExpressionError, match=reason):
        compile_expression(text)


# -- schema errors ---------------------------------------------------------------------------------------

MINIMAL = """
name: test_aircraft
mass: {weight: {value: 1000, unit: lb}, I_xx: {value: 100, unit: slug ft^2}, I_yy: {value: 100, unit: slug ft^2},
       I_zz: {value: 150, unit: slug ft^2}}
geometry: {wing_area: {value: 100, unit: ft^2}, chord: {value: 5, unit: ft}, span: {value: 20, unit: ft}}
variables: {alpha: deg, V: ft/s, q: deg/s}
controls:
  elevator: {symbol: delta_e, unit: deg, travel: {value: [-20, 20], unit: deg}}
  throttle: {symbol: delta_T, unit: "1", travel: {value: [0, 1], unit: "1"}}
thrust: {expression: "100*delta_T", unit: lb}
tables:
  cl_table: {breakpoints: [[0, 10, 20]], values: [0.1, 1.1, 1.5]}
aerodynamics:
  C_L: "cl_table(alpha) + .01*delta_e"
  C_D: ".02 + .05*C_L**2"
  C_Y: "0"
  C_l: "0"
  C_m: "-.01*alpha - .02*delta_e - 2*q/V"
  C_n: "0"
"""


def _write(tmp_path, text, name="ac.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def test_minimal_file_loads_and_evaluates_tables(tmp_path):
    ac = load_aircraft(_write(tmp_path, MINIMAL))
    assert ac.mass == pytest.approx(1000 * LBF / 9.80665)
    flow = {"alpha": np.array([5.0, 15.0, 30.0]) * DEG, "V": 100.0, "q": 0.0}
    env = ac.evaluate(flow, {"elevator": 0.0, "throttle": 0.5})
    assert env["C_L"] == pytest.approx([0.6, 1.3, 1.5])  # linear between breakpoints, clamped above
    assert env["T"] == pytest.approx(50.0)
    assert ac.thrust({"elevator": 0.0, "throttle": 0.5}, 100.0, 0.0) == pytest.approx(50 * LBF)


@pytest.mark.parametrize(
    "change, key, fragment",
    [
        (('C_m: "-.01*alpha', 'C_m: "-.01*alfa'), "aerodynamics.C_m", "declared names"),
        (('C_m: "-.01*alpha', 'C_m: "-.01*beta'), "aerodynamics.C_m", "declare the unit of ['beta']"),
        (("V: ft/s", "V: ft"), "variables.V", "a speed unit, not length"),
        (("unit: lb}\ntables", "unit: lb, extra: 1}\ntables"), "thrust.extra", "no such key"),
        (("I_zz: {value: 150", "I_zz: {value: 250"), "mass.I_zz", "triangle"),
        (("values: [0.1, 1.1, 1.5]", "values: [0.1, 1.1]"), "tables.cl_table.values", "shape"),
        (("[[0, 10, 20]]", "[[0, 20, 10]]"), "tables.cl_table.breakpoints[0]", "increasing"),
        (('C_Y: "0"', "C_Y: \"open('x')\""), "aerodynamics.C_Y", "unknown function"),
        (("travel: {value: [-20, 20]", "travel: {value: [20, -20]"), "controls.elevator.travel", "lower < upper"),
        (("symbol: delta_T", "symbol: delta_e"), "controls.throttle.symbol", "unique"),
    ],
)
def test_schema_errors_name_file_key_and_expectation(tmp_path, change, key, fragment):
    text = MINIMAL.replace(*change)
    assert text != MINIMAL
    p = _write(tmp_path, text)
    with pytest.raises(ConfigError) as exc:
        load_aircraft(p)
    msg = str(exc.value)
    assert str(p) in msg and key in msg and fragment in msg
    assert "\n" not in msg


def test_circular_definitions_are_an_error(tmp_path):
    text = MINIMAL.replace("tables:", 'definitions:\n  a: "b + 1"\n  b: "a * 2"\ntables:')
    text = text.replace('C_Y: "0"', 'C_Y: "a"')
    with pytest.raises(ConfigError, match="circular"):
        load_aircraft(_write(tmp_path, text))


def test_missing_file_and_bad_aircraft_file_reference(tmp_path):
    with pytest.raises(ConfigError, match="existing YAML file"):
        load_aircraft(tmp_path / "nope.yaml")
    p = _write(tmp_path, "name: x\naircraft_file: missing.yaml\n")
    with pytest.raises(ConfigError, match="aircraft_file"):
        load_aircraft(p)


# -- the shipped files -----------------------------------------------------------------------------------


def test_table_3_1_bomber_data():
    b = load_aircraft("models/bomber_table_3_1.yaml")
    assert b.weight == pytest.approx(350000 * LBF)
    assert b.wing_area == pytest.approx(1950 * FT**2)
    assert b.chord == pytest.approx(15.3 * FT) and b.span == pytest.approx(136.7 * FT)
    assert b.inertia[0, 0] == pytest.approx(2.35e6 * SLUG_FT2)
    assert b.inertia[0, 2] == pytest.approx(90000 * SLUG_FT2)  # -I_xz in the tensor; Table 3.1 I_xz = -90,000
    assert b.model.inputs == {"elevator": "elevator", "aileron": "aileron", "rudder": "rudder", "throttle": "throttle"}
    # W/S = 179.5 psf (the report rounds to 179.0, Section 3.3.1)
    assert b.weight / b.wing_area / PSF == pytest.approx(179.5, abs=0.05)
    env = b.evaluate(
        {"alpha": 0.0, "beta": 0.0, "p": 0.0, "q": 0.0, "r": 0.0, "alpha_dot": 0.0, "V": 300 * FT},
        {"elevator": 0.0, "aileron": 0.0, "rudder": 0.0, "throttle": 40 * DEG},
    )
    assert env["C_L"] == pytest.approx(1.47) and env["C_m"] == pytest.approx(-0.31)
    assert env["T"] == pytest.approx(10000.0)  # (delta_T - 30) * 1000 lb


def test_table_3_2_tifs_data_and_identity_model_is_the_same_data():
    t = load_aircraft("tifs.yaml")
    assert t.weight == pytest.approx(52000 * LBF)
    assert t.weight / t.wing_area / PSF == pytest.approx(56.5, abs=0.05)  # Section 3.3.1
    assert t.inertia[1, 1] == pytest.approx(532000 * SLUG_FT2) and t.inertia[0, 2] == 0.0
    assert set(t.vss_controls) == {
        "elevator",
        "aileron",
        "rudder",
        "throttle",
        "side_force_surface",
        "direct_lift_flap",
    }
    assert set(t.configuration_controls) == {"fowler_flap", "gear"}
    ident = load_aircraft("models/tifs_identity.yaml")
    assert ident.name == "tifs_identity" and ident.file == t.file
    assert {k: e.text for k, e in ident.expressions.items()} == {k: e.text for k, e in t.expressions.items()}
    assert ident.mass == t.mass and np.array_equal(ident.inertia, t.inertia)
    assert ident.model.held == {
        "side_force_surface": "trim",
        "direct_lift_flap": "trim",
        "fowler_flap": "trim",
        "gear": "trim",
    }
    for k, e in t.expressions.items():
        if k.startswith("C_"):
            assert e.source, f"{k} keeps its report equation number"


def test_cg_transfer_is_the_report_term_of_4_18():
    """(4.18) transfers C_m from 26.6 % MAC with (x_CG/9.52 - .266) C_L; the model does r x F exactly."""
    t = load_aircraft("tifs.yaml")
    dx = 0.05 * 9.52 * FT  # c.g. 5 % MAC aft
    aft = t.with_cg([-dx, 0.0, 0.0])
    ctl = t.default_controls()
    ctl.update(direct_lift_flap=9 * DEG, throttle=66.3 * DEG)
    flow = {
        "alpha": 2 * DEG,
        "beta": 0.0,
        "p": 0.0,
        "q": 0.0,
        "r": 0.0,
        "alpha_dot": 0.0,
        "V": 190 * KT,
        "qbar": 122.2 * PSF,
        "h_p": 0.0,
    }
    r0, r1 = t.aero(flow, ctl), aft.aero(flow, ctl)
    qsc = 122.2 * PSF * t.wing_area * t.chord
    dcm = (r1.moment_body[1] - r0.moment_body[1]) / qsc
    c_l, c_d = r0.coefficients["C_L"], r0.coefficients["C_D"]
    # exact: the body normal-force coefficient; the report's small-angle form is 0.05 C_L
    assert dcm == pytest.approx(0.05 * (c_l * math.cos(2 * DEG) + c_d * math.sin(2 * DEG)), rel=1e-9)
    assert dcm == pytest.approx(0.05 * c_l, rel=0.01)
    assert r1.moment_body[0] == pytest.approx(r0.moment_body[0]) and r1.moment_body[2] == pytest.approx(
        r0.moment_body[2], abs=1e-6
    )


def test_evaluation_broadcasts_over_an_ensemble():
    t = load_aircraft("tifs.yaml")
    n = 7
    alpha = np.linspace(-2, 8, n) * DEG
    ctl = t.default_controls()
    ctl["direct_lift_flap"] = np.linspace(-10, 10, n) * DEG
    flow = {
        "alpha": alpha,
        "beta": 0.0,
        "p": 0.0,
        "q": 0.0,
        "r": 0.0,
        "alpha_dot": 0.0,
        "V": 100.0,
        "qbar": 6000.0,
        "h_p": 0.0,
    }
    res = t.aero(flow, ctl)
    assert res.force_body.shape == (n, 3) and res.moment_body.shape == (n, 3)
    for i in (0, 3, 6):
        one = t.aero({**flow, "alpha": alpha[i]}, {**ctl, "direct_lift_flap": ctl["direct_lift_flap"][i]})
        assert np.allclose(one.force_body, res.force_body[i])
