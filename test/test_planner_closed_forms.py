"""The planner's pieces against closed forms (AFFDL-TR-72-39 Sections 3.3 to 4.4: trims (3.12), the edge search,
the c.g. offset terms (4.22), Rice's quadrature) and its inputs, report and errors."""

from __future__ import annotations

import json
import math

import numpy as np
import planner_case
import pytest
from planner_case import CONDITION, MODEL

from tifs_vss.core import planner
from tifs_vss.core.contract.config import ConfigError, config_dir
from tifs_vss.core.contract.units import DEG, FT, KT, LBF
from tifs_vss.core.physics import limits, trim

# the shared plan's fixtures, found by pytest under these names
inputs, report = planner_case.inputs, planner_case.report


def test_model_pitch_trim_closed_form(inputs):
    """Table 3.1: C_m = 0 gives delta_e = (-.31 - .013 alpha)/.05 and C_L = 1.47 + .13 alpha + .015 delta_e."""
    for a in (-2.0, 0.7, 6.0):
        cl, de = planner.pitch_trim(inputs.model, a * DEG, tas=inputs.true_airspeed, altitude=0.0)
        de_exact = (-0.31 - 0.013 * a) / 0.05
        assert de / DEG == pytest.approx(de_exact, abs=1e-9)
        assert cl == pytest.approx(1.47 + 0.13 * a + 0.015 * de_exact, abs=1e-12)


def test_model_sideslip_closed_form(inputs):
    """3.3.3: C_l,m = C_n,m = 0 (Table 3.1) in closed form: delta_a = .0002/.00134 beta = .1493 beta and
    delta_r = 2.5 beta - .2 delta_a = 2.470 beta (the report prints -.149 and 2.6)."""
    r = planner.lateral_trim(
        inputs.model,
        2 * DEG,
        alpha=0.7 * DEG,
        tas=inputs.true_airspeed,
        altitude=0.0,
        controls={"elevator": -6.4 * DEG},
    )
    da = 0.0002 / 0.00134 * 2
    dr = 2.5 * 2 - 0.2 * da
    assert r["aileron"] / DEG == pytest.approx(da, rel=1e-9)
    assert r["rudder"] / DEG == pytest.approx(dr, rel=1e-9)
    assert r["C_Y"] == pytest.approx(-0.012 * 2 + 0.0026 * dr + 0.00046 * da, abs=1e-12)
    # vectorized: the same per element
    b = np.array([1.0, -3.0]) * DEG
    rv = planner.lateral_trim(inputs.model, b, alpha=0.7 * DEG, tas=inputs.true_airspeed, altitude=0.0)
    np.testing.assert_allclose(rv["rudder"] / b, dr / 2, rtol=1e-9)


def test_dlf_for_lift_inverts_3_12(inputs):
    """(3.12) with delta_e = delta_F = 0: C_L = .15 + .105 alpha + .34 f(delta_z); the solver returns f's inverse."""
    for dz in (-30.0, 0.0, 9.0, 35.0):
        z = (dz + 3.5) / 30
        cl = 0.15 + 0.105 * 2.0 + 0.34 * z * (0.3 + z**2) / (0.1 + z**2)
        got = planner.dlf_for_lift(inputs.tifs, cl, alpha=2 * DEG, tas=inputs.true_airspeed, altitude=0.0)
        assert got / DEG == pytest.approx(dz, abs=1e-8)
    assert math.isnan(planner.dlf_for_lift(inputs.tifs, 5.0, alpha=0.0, tas=inputs.true_airspeed, altitude=0.0))


def test_speed_from_lift_3_3_1(inputs):
    """3.3.1: V_e,kt = (295 (W/S)/C_L)^1/2 (295 = 1/(rho_0/2 x 1.6878^2) psf per kt^2)."""
    cl = 0.6
    ve = planner.eas_from_lift(inputs.tifs, cl) / KT
    ws = inputs.tifs.weight / LBF / (inputs.tifs.wing_area / FT**2)
    assert ve == pytest.approx(math.sqrt(295.37 * ws / cl), rel=2e-4)


def test_find_edges_on_known_margins():
    """Edges of a synthetic envelope: a at 2, b at -1, c never; the nearest crossing governs, each is refined."""

    def margins(s):
        return {"a": 2.0 - s, "b": s + 1.0, "c": 5.0, "d": 3.5 - s}

    res = planner.find_edges(margins, 0.0, -4.0, 4.0, 10, xtol=1e-12)
    assert res["upper"] == planner.Edge(pytest.approx(2.0), "a")
    assert res["lower"] == planner.Edge(pytest.approx(-1.0), "b")
    assert res["upper_crossings"]["d"] == pytest.approx(3.5)
    out = planner.find_edges(lambda s: {"x": -1.0}, 0.0, -1.0, 1.0, 4, xtol=1e-9)
    assert not out["lower"].inside and out["lower"].limit == "x"
    none = planner.find_edges(margins, 0.0, -0.5, 0.5, 4, xtol=1e-9)
    assert none["upper"].limit == "search_end" and none["upper"].value == 0.5


def test_find_edges_stops_at_a_failing_trim():
    """A point that cannot be computed ends the walk: the limit crossed before it still counts, else no_trim."""

    def margins(s):
        if s > 1.5:
            raise trim.TrimError("no trim")
        return {"a": 1.2 - s}

    res = planner.find_edges(margins, 0.0, -1.0, 3.0, 4, xtol=1e-10)
    assert res["upper"].limit == "a" and res["upper"].value == pytest.approx(1.2)
    res = planner.find_edges(lambda s: margins(s) if s <= 1.5 else margins(9), 0.0, -1.0, 3.0, 4, xtol=1e-10)
    assert res["upper"].limit == "a"
    res = planner.find_edges(lambda s: {"a": 10.0} if s <= 1.5 else margins(9), 0.0, -1.0, 3.0, 4, xtol=1e-10)
    assert res["upper"].limit == "no_trim" and res["upper"].value == pytest.approx(1.5, abs=0.02)


def test_cg_offset_terms_4_22(report, inputs):
    """(4.22): the c.g. offset adds q-dot_m (alpha_m z-bar - x-bar) to the lift equation and q-dot_m (z-bar -
    alpha_m x-bar) to the drag equation; with x-bar = 50 ft, z-bar = -10 ft (Section 4.4.1's example)."""
    cg = report["cg_offset"]
    assert cg["offset_x"].shown == pytest.approx(50.0) and cg["offset_z"].shown == pytest.approx(-10.0)
    qd = cg["model_q_dot_per_deg"].value  # rad/s^2 per deg
    am = report["speed_and_alpha"]["alpha_trim_6dof"].value
    assert cg["lift_term"].value == pytest.approx(qd * (am * -10 * FT - 50 * FT), rel=1e-9)
    assert cg["drag_term"].value == pytest.approx(qd * (-10 * FT - am * 50 * FT), rel=1e-9)
    # the model's q-dot per degree of elevator: C_m,delta_e q-bar S c / I_yy (Table 3.1)
    m = inputs.model
    expected = -0.05 * inputs.dynamic_pressure * m.wing_area * m.chord / m.inertia[1, 1]  # one degree
    assert qd == pytest.approx(expected, rel=1e-6)  # I_xz couples nothing into pitch
    # the offset makes the DLF work: without it the model's elevator lift alone needs a small DLF motion
    assert abs(cg["direct_lift_flap_per_model_elevator"].value) > 20 * abs(
        cg["direct_lift_flap_per_model_elevator_coincident"].value
    )


def test_rice_quadrature_matches_lyapunov(report):
    """(4.29), (4.30) by quadrature of the spectra equal the exact Lyapunov solution for every case."""
    for tag in ("dlf", "sfs", "reference"):
        assert report["rice"][f"quadrature_vs_lyapunov[{tag}]"].value == pytest.approx(1.0, abs=1e-5)


def test_report_is_json_and_complete(report):
    assert set(report.sections) == set(planner.SECTIONS)
    assert not report.errors
    doc = report.to_dict()
    text = json.dumps(doc, allow_nan=False)
    back = json.loads(text)
    it = back["sections"]["speed_and_alpha"]["items"]["alpha_min"]
    assert it["value"] == pytest.approx(report["speed_and_alpha"]["alpha_min"].shown)
    assert it["value_si"] == pytest.approx(report["speed_and_alpha"]["alpha_min"].value)


def test_quick_plan_of_another_condition():
    """The planner is not tied to the example: the landing-approach island (5000 ft, 273 ft/s TAS) plans too,
    report method only, and every edge it states lies inside the TIFS's own limits."""
    inp = planner.PlanInputs.load(MODEL, "conditions/landing_approach_island.yaml")
    rep = planner.plan(inp, sections=["speed_and_alpha", "abrupt", "steady_roll"], with_trims=False)
    assert not rep.errors
    sa = rep["speed_and_alpha"]
    assert sa["ve_min"].value < inp.equivalent_airspeed < sa["ve_max"].value
    assert sa["ve_max"].value <= limits.MAX_EQUIVALENT_AIRSPEED


def test_bad_inputs_are_config_errors(tmp_path):
    bad = tmp_path / "planner.yaml"
    text = (config_dir() / "planner.yaml").read_text()
    bad.write_text(text.replace("sweep_points: {value: 39", "sweep_points: {value: 2"))
    with pytest.raises(ConfigError, match="sweep_points"):
        planner.load_settings(bad)
    bad.write_text(text + "\nsurprise: 1\n")
    with pytest.raises(ConfigError, match="surprise"):
        planner.load_settings(bad)
    with pytest.raises(ConfigError):
        planner.PlanInputs.load(tmp_path / "missing.yaml", CONDITION)
    # a model the planner cannot pitch-trim (no elevator) is refused at load, not deep inside a section
    model = (config_dir() / "models" / "bomber_table_3_1.yaml").read_text()
    no_elevator = tmp_path / "canard.yaml"
    no_elevator.write_text(model.replace("  elevator: {symbol", "  canard: {symbol").replace("model:\n", "notes: x\n"))
    no_elevator.write_text(no_elevator.read_text().split("notes: x")[0])
    with pytest.raises(ConfigError, match="elevator"):
        planner.PlanInputs.load(no_elevator, CONDITION)
    with pytest.raises(ValueError, match="unknown plan sections"):
        planner.plan(planner.PlanInputs.load(MODEL, CONDITION), sections=["nonsense"])
