"""Gain synthesis (tifs_vss/core/design/gain_synthesis.py) against AFFDL-TR-72-39 Sections II.3, II.4, V and VI.

The published gains (Tables 5.1 and 5.3, "Landing Approach Island" columns) were computed by Reference 4 from
"the best estimates obtainable from wind tunnel data and engineering computation" (Section 6.2); ours come from
the report's own 1972 fits (3.12)-(3.22), (4.16)-(4.18) at our trim of the same condition. The tolerances below
are stated and justified gain by gain (see the docstring of each test and docs/model_following.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tifs_vss.core.blocks import gain_set
from tifs_vss.core.contract.config import ConfigError, config_dir
from tifs_vss.core.contract.units import DEG, FT, G0
from tifs_vss.core.design import feedback, feedforward
from tifs_vss.core.design import gain_synthesis as gs
from tifs_vss.core.physics import atmosphere
from tifs_vss.core.physics.aircraft import load_aircraft
from tifs_vss.core.physics.linearize import GUSTS, STATES, LinearModel, linearize
from tifs_vss.core.physics.trim import load_condition, trim

LA = "conditions/landing_approach_island.yaml"


@pytest.fixture(scope="module")
def la():
    """The synthesis at the landing-approach island: h 5,000 ft, V_t 273 ft/s, alpha_t 4.16 deg (Section 6.2),
    every control with a gust gain (Table 5.3's island column has the throttle's)."""
    return gs.synthesize(load_condition(LA), gust_controls=gain_set.CONTROLS)


@pytest.fixture(scope="module")
def published():
    return gain_set.load_gain_set("gains/landing_approach_island.yaml")


# -- units and gain files ------------------------------------------------------------------------------------


def test_ratio_units():
    f, n, d = gain_set.ratio_unit("deg/(deg/s^2)")
    assert f == pytest.approx(1.0) and n == ("angle",) and d == ("angular_acceleration",)
    assert gain_set.ratio_unit("deg/g")[0] == pytest.approx(DEG)
    assert gain_set.ratio_unit("deg/(ft/s^2)")[0] == pytest.approx(DEG / FT)
    f, _, d = gain_set.ratio_unit("deg/(deg*s)")
    assert f == pytest.approx(1.0) and d == ("angle", "time")
    assert gain_set.dimensions_match(d, "angle*time") and gain_set.dimensions_match(("speed", "time"), "length")
    assert gain_set.ratio_unit("(rad/s^2)/(m/s)")[0] == 1.0
    for bad in ("deg", "deg/deg/s", "deg/(furlong)", "deg/(deg/s"):
        with pytest.raises(ValueError):
            gain_set.ratio_unit(bad)


def test_published_gain_files_convert_to_si(published):
    """Report units (deg, deg/s, deg/s^2, ft/s, ft/s^2, g) as inferred in the file header, SI on load."""
    ff = published.feedforward
    assert ff["aileron"]["p_dot"].value == pytest.approx(-0.535)  # deg/(deg/s^2) = rad/(rad/s^2)
    assert ff["side_force_surface"]["n_y"].value == pytest.approx(104.0 * DEG)  # deg/g
    assert ff["throttle"]["V_dot"].value == pytest.approx(8.311 * DEG / FT)  # deg/(ft/s^2)
    assert published.feedback["rudder"]["int_beta"].value == pytest.approx(2.224)
    assert published.feedback["throttle"]["int_airspeed"].value == pytest.approx(4.0 * DEG / FT)
    assert published.design.airspeed == pytest.approx(273 * FT)
    for name in ("phase_i", "phase_ii", "up_and_away_island"):
        g = gain_set.load_gain_set(f"gains/{name}.yaml")
        assert g.feedforward["rudder"]["r"].source == "Table 5.1"
    p2 = gain_set.load_gain_set("gains/phase_ii.yaml")
    # Section 5.1: the lateral gains of Refs. 8 and 9 are Ref. 4's landing-approach island gains, taken by `from:`
    assert p2.feedforward["rudder"] == published.feedforward["rudder"]
    assert p2.gust["side_force_surface"] == published.gust["side_force_surface"]
    assert p2.feedback == gain_set.load_gain_set("gains/phase_i.yaml").feedback
    assert p2.open_loops == ("side_force_surface",)  # Section 6.3
    # Table 5.3: delta_T/Delta sin(gamma) = g x delta_T/V-dot, in ft/s^2
    for name in ("phase_i", "phase_ii"):
        t = gain_set.load_gain_set(f"gains/{name}.yaml").feedforward["throttle"]
        assert t["sin_gamma"].raw == pytest.approx(32.2 * t["V_dot"].raw, rel=1e-4)


def test_the_control_symbols_are_those_of_the_tifs_file():
    tifs = load_aircraft("tifs.yaml")
    assert {c: tifs.symbol(c) for c in gain_set.CONTROLS} == gain_set.CONTROL_SYMBOLS


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("aileron:\n        p_dot: {value: -0.5, unit: deg/(deg/s)}", "aileron.p_dot"),
        ("aileron:\n        p_dotty: {value: -0.5, unit: deg/(deg/s^2)}", "p_dotty"),
        ("spoiler:\n        p: {value: -0.5, unit: deg/(deg/s)}", "spoiler"),
        ("aileron:\n        p: {value: .nan, unit: deg/(deg/s)}", "aileron.p"),
        ("aileron:\n        p: -0.5", "aileron.p"),
    ],
)
def test_bad_gain_files_stop_with_one_line(tmp_path, text, key):
    f = tmp_path / "bad.yaml"
    f.write_text(f"name: bad\nfeedforward:\n  lateral:\n    form: lumped\n    gains:\n      {text}\n")
    with pytest.raises(ConfigError) as exc:
        gain_set.load_gain_set(f)
    msg = str(exc.value)
    assert "\n" not in msg and str(f) in msg and key in msg


def test_circular_from_is_an_error(tmp_path):
    (tmp_path / "a.yaml").write_text("name: a\nfeedback: {from: b.yaml}\n")
    (tmp_path / "b.yaml").write_text("name: b\nfeedback: {from: a.yaml}\n")
    with pytest.raises(ConfigError, match="circular"):
        gain_set.load_gain_set(tmp_path / "a.yaml")


def test_written_gain_file_reads_back_the_same_si_values(la, tmp_path):
    p = gain_set.write_gain_set(la.gains, tmp_path / "s.yaml", header="test")
    back = gain_set.load_gain_set(p)
    for part in ("feedforward", "gust", "feedback"):
        a, b = la.gains.values(part), back.values(part)
        assert a.keys() == b.keys()
        for c in a:
            for s, v in a[c].items():
                assert b[c][s] == pytest.approx(v, rel=1e-6, abs=1e-12), (part, c, s)
    assert back.design.dynamic_pressure == pytest.approx(la.gains.design.dynamic_pressure, rel=1e-5)


# -- the landing-approach island against Tables 5.1 and 5.3 --------------------------------------------------

# Tables 5.1 and 5.3 ("Landing Approach Island", Reference 4) beside our synthesis at the island, gain by gain.
AGREE = 1.3  # the gains that agree do so within a factor 1.3 (our ratios 0.79 to 1.18)
KNOWN_TOLERANCE = 0.02  # a known discrepancy's ratio is pinned to 2 % (module doc of the test below)
KNOWN = {  # (control, signal): (our ratio to the published gain, the test that explains it)
    ("aileron", "p_dot"): (0.606, "test_the_aileron_roll_acceleration_gain_is_1_over_L_delta_a"),
    ("rudder", "p"): (0.498, "test_the_rudder_side_force_rows_are_the_side_force_surface_yawing_moment"),
    ("rudder", "phi"): (0.643, "test_the_rudder_side_force_rows_are_the_side_force_surface_yawing_moment"),
    ("rudder", "r"): (0.595, "test_the_rudder_side_force_rows_are_the_side_force_surface_yawing_moment"),
    ("rudder", "beta_dot"): (0.645, "test_the_rudder_side_force_rows_are_the_side_force_surface_yawing_moment"),
    ("elevator", "V_dot"): (1.569, "test_the_elevator_v_dot_gain_is_the_thrust_pitching_moment"),
    ("direct_lift_flap", "alpha_dot"): (0.511, "test_the_flap_gains_are_those_of_flaps_trimmed_near_5_deg"),
    ("direct_lift_flap", "alpha"): (0.542, "test_the_flap_gains_are_those_of_flaps_trimmed_near_5_deg"),
    ("direct_lift_flap", "q"): (0.517, "test_the_flap_gains_are_those_of_flaps_trimmed_near_5_deg"),
    ("direct_lift_flap", "alpha_g"): (0.512, "test_the_flap_gains_are_those_of_flaps_trimmed_near_5_deg"),
    ("throttle", "alpha_g"): (-2.248, "test_throttle_gust_gain_with_the_reports_simplifications"),
}


def test_landing_approach_island_gains_against_tables_5_1_and_5_3(la, published):
    """Every published gain of the island beside the synthesized one (23; published zeros are terms Reference
    4's law left out: printed, not compared).

    Twelve agree, within a factor 1.3 and in sign. The eleven others are known discrepancies, each pinned at
    our ratio to the published value (to 2 %: the synthesis itself is portable to 1e-9, the band lets a
    revision of another fit, such as the drag of Section 4.4.1, move a gain a little without hiding a real
    change) and each explained by its own test, which reproduces the published value from the one modelling
    difference it names: the flaps' effectiveness at the trim (four gains, the trim Reference 4 assumed), the
    side-force surface's yawing moment of (4.17) (four rudder gains), the aileron effectiveness of (4.16), the
    thrust pitching moment of (4.18), and the X-force of the gust in the exact equations (throttle/alpha_g,
    the only sign that differs)."""
    rows = [r for r in gs.compare(published, la.gains) if r.published != 0.0]
    print("\nLanding-approach island: published (Tables 5.1, 5.3) vs synthesized")
    print(gs.format_comparison(gs.compare(published, la.gains)))
    assert len(rows) == 23
    agree = []
    for r in rows:
        key = (r.control, r.signal)
        if key in KNOWN:
            ratio, _ = KNOWN[key]
            assert r.ratio == pytest.approx(ratio, rel=KNOWN_TOLERANCE), f"{key}: ratio {r.ratio:.3f}, known {ratio}"
        else:
            assert r.sign_agrees and 1.0 / AGREE <= r.ratio <= AGREE, f"{key}: ratio {r.ratio:.3f}"
            agree.append(key)
    assert len(agree) == 12 and set(KNOWN) == {(r.control, r.signal) for r in rows} - set(agree)
    assert sum(r.sign_agrees for r in rows) == 22  # all but throttle/alpha_g
    for name in {t for _, t in KNOWN.values()}:
        assert name in globals(), name  # every known discrepancy has its explanation test


def _synthesis_with(tmp_path, replace: tuple[str, str], condition=None):
    """The island synthesis with one term of config/tifs.yaml replaced (a modelling difference, tested)."""
    text = (config_dir() / "tifs.yaml").read_text()
    assert text.count(replace[0]) == 1, replace[0]
    f = tmp_path / "tifs_variant.yaml"
    f.write_text(text.replace(*replace))
    return gs.synthesize(
        condition or load_condition(LA), aircraft=str(f), feedback="lqr", gust_controls=gain_set.CONTROLS
    )


def test_the_flap_gains_are_those_of_flaps_trimmed_near_5_deg(la, published):
    """The four flap gains of Table 5.3's island column (delta_z/alpha-dot, /alpha, /q, /alpha_g, each 1/Z_delta_z
    times something) are 0.51-0.54 of ours because they carry half our flap effectiveness. delta_z/alpha-dot =
    1/Z_delta_z gives Reference 4's C_L,delta_z = 0.0125/deg; (3.12) has that slope, .34/30 f'(z), at delta_z =
    5.15 deg (f' = 1.10), while our trim of the island as the report states it (alpha_t 4.16 deg, Table 3.2's
    52,000 lb, Fowler flap up) puts the flaps at 0.6 deg, where f' = 2.15. With the flaps trimmed at 5.15 deg the
    same synthesis gives all four within 5 % (0.97 to 1.03). The report's island cannot be trimmed there: at
    alpha_t 4.16 deg the flaps reach 5.15 deg only at about 57,600 lb, above the 54,600-lb maximum take-off
    weight of Section 9.4; at 52,000 lb they trim there at alpha 3.4 deg. Reference 4's slope is also the mean
    slope of (3.12) over the +-35 deg travel (0.0129/deg) within 3 %: a linear flap of 1970, before the 1971 fit
    found the shape."""
    pf = published.values("feedforward")["direct_lift_flap"]
    lin = la.linear
    v, q_s = lin.x0["V"], la.plant_trim.outputs["dynamic_pressure"] * load_aircraft("tifs.yaml").wing_area
    mass = load_aircraft("tifs.yaml").mass
    c_l_dz_ref4 = (mass * v / q_s) / abs(pf["alpha_dot"]) * DEG  # per deg, from delta_z/alpha-dot = 1/Z_delta_z
    assert c_l_dz_ref4 == pytest.approx(0.0125, rel=0.01)
    z = (5.15 + 3.5) / 30.0
    assert 0.34 / 30.0 * (1.0 + 0.2 * (0.1 - z * z) / (0.1 + z * z) ** 2) == pytest.approx(c_l_dz_ref4, rel=0.01)
    f = lambda dz: ((dz + 3.5) / 30.0) * (0.3 + ((dz + 3.5) / 30.0) ** 2) / (0.1 + ((dz + 3.5) / 30.0) ** 2)  # noqa: E731
    assert 0.34 * (f(35.0) - f(-35.0)) / 70.0 == pytest.approx(c_l_dz_ref4, rel=0.035)
    assert la.plant_trim.controls["direct_lift_flap"] == pytest.approx(0.6 * DEG, abs=0.05 * DEG)
    cond = load_condition(LA)
    at_5 = cond.replace(alpha=None, fixed={**cond.fixed, "direct_lift_flap": 5.15 * DEG})
    syn = gs.synthesize(at_5, feedback="lqr", gust_controls=gain_set.CONTROLS)
    assert syn.plant_trim.outputs["alpha"] == pytest.approx(3.38 * DEG, abs=0.05 * DEG)
    ff, g = syn.gains.values("feedforward")["direct_lift_flap"], syn.gains.values("gust")["direct_lift_flap"]
    for s in ("alpha_dot", "alpha", "q"):
        assert ff[s] == pytest.approx(pf[s], rel=0.05), s
    assert g["alpha_g"] == pytest.approx(published.values("gust")["direct_lift_flap"]["alpha_g"], rel=0.05)
    heavy = load_aircraft("tifs.yaml").with_mass(57600 * 0.45359237)
    assert trim(heavy, cond).controls["direct_lift_flap"] == pytest.approx(5.15 * DEG, abs=0.1 * DEG)


def test_the_rudder_side_force_rows_are_the_side_force_surface_yawing_moment(la, published, tmp_path):
    """delta_r/p, /phi, /r and /beta-dot of Table 5.1 are the rudder's share of a side force, the beta-dot
    equation's p sin(alpha_t), (g/V) phi and -r and beta-dot itself: Table 5.1's own delta_r/p and delta_r/phi
    are -sin(alpha_t) and -g/V_t times its delta_r/beta-dot (within 5 % and 1 %). That share is N_delta_y /
    (Y_delta_r N_delta_y - Y_delta_y N_delta_r), set by the side-force surface's yawing moment C_n,delta_y of
    (4.17), +.00017/deg (the other derivatives agree: delta_y/n_y = g/(V Y_delta_y) within 2 %, delta_r/r-dot
    within 4 %). With C_n,delta_y = .00028/deg, Reference 4's value by this reckoning, delta_r/beta-dot, /phi
    and /r come within 2 % and delta_r/p within 15 %."""
    pr = published.values("feedforward")["rudder"]
    alpha_t = 4.16 * DEG
    assert pr["p"] == pytest.approx(-math.sin(alpha_t) * pr["beta_dot"], rel=0.05)
    assert pr["phi"] == pytest.approx(-G0 / (273 * FT) * pr["beta_dot"], rel=0.01)
    syn = _synthesis_with(tmp_path, ("+ .00017*delta_y - .127*r/V", "+ .00028*delta_y - .127*r/V"))
    r = syn.gains.values("feedforward")["rudder"]
    for s in ("beta_dot", "phi", "r"):
        assert r[s] == pytest.approx(pr[s], rel=0.02), s
    assert r["p"] == pytest.approx(pr["p"], rel=0.15)


def test_the_aileron_roll_acceleration_gain_is_1_over_L_delta_a(la, published):
    """delta_a/p-dot is 1/L'_delta_a within 3 % (the rudder that takes out the aileron's yaw rolls the airplane a
    little): Table 5.1's -0.535 against our -0.324 is Reference 4's aileron effectiveness against (4.16)'s
    C_l,delta_a = -.0017 + .00001 |delta_a| per deg; Reference 4 had about -0.00103/deg. delta_a/p
    (-L'_p/L'_delta_a) is 0.84 of the published: its roll damping was 0.72 of (4.16)'s -.48 p/V too."""
    d = la.linear.derivatives
    ours = la.gains.values("feedforward")["aileron"]["p_dot"]
    assert ours * d["Lp_delta_a"] == pytest.approx(1.0, rel=0.03)
    implied = -0.0017 * ours / published.values("feedforward")["aileron"]["p_dot"]
    assert implied == pytest.approx(-0.00103, rel=0.01)


def test_the_elevator_v_dot_gain_is_the_thrust_pitching_moment(la, published, tmp_path):
    """delta_e/V-dot (Table 5.3: .296) is the elevator that holds the pitch trim against the thrust a V-dot
    takes: without the .74 T 10^-3/q-bar term of (4.18) it falls to under 3 % of the published value, and
    delta_e/q-dot (1/M_delta_e) does not change. Ours, 0.465, is 1.57 times the published, of which 1.18 is
    Reference 4's larger M_delta_e (its delta_e/q-dot) and 1.33 its smaller thrust moment per pound."""
    pe = published.values("feedforward")["elevator"]
    syn = _synthesis_with(tmp_path, ("+ .74*thrust_term - .035*delta_e", "- .035*delta_e"))
    e = syn.gains.values("feedforward")["elevator"]
    assert abs(e["V_dot"]) < 0.03 * pe["V_dot"]
    assert e["q_dot"] == pytest.approx(la.gains.values("feedforward")["elevator"]["q_dot"], rel=1e-3)
    ours = la.gains.values("feedforward")["elevator"]
    moment = (ours["V_dot"] / ours["q_dot"]) / (pe["V_dot"] / pe["q_dot"])
    assert moment == pytest.approx(1.33, rel=0.02)


def test_published_gain_ratios_follow_the_equations(la, published):
    """Ratios of gains in which the control effectiveness cancels: they test the readings and the synthesis.

    delta_z/alpha : delta_z/alpha-dot = -Z_alpha ((2.39): 0.896 published, 1/s); delta_z/q : delta_z/alpha-dot
    = -1 (the kinematic q of the alpha-dot equation); delta_r/phi : delta_r/beta-dot = -g cos(theta)/V
    (the gravity term of the beta-dot equation); delta_a/beta = delta_a/beta_g (same aerodynamics, (6.5)).
    Tolerances: Z_alpha within 10 % (C_L,alpha 0.105/deg of (3.12) against Ref. 4's), the kinematic ratios
    within 2 %."""
    p, s = published.values("feedforward"), la.gains.values("feedforward")
    dz_p, dz_s = p["direct_lift_flap"], s["direct_lift_flap"]
    assert dz_s["alpha"] / dz_s["alpha_dot"] == pytest.approx(dz_p["alpha"] / dz_p["alpha_dot"], rel=0.10)
    assert dz_s["q"] / dz_s["alpha_dot"] == pytest.approx(dz_p["q"] / dz_p["alpha_dot"], rel=0.02)
    v = la.gains.design.airspeed
    g_over_v = G0 * math.cos(la.gains.design.theta) / v
    assert s["rudder"]["phi"] / s["rudder"]["beta_dot"] == pytest.approx(-g_over_v, rel=0.01)
    assert p["rudder"]["phi"] / p["rudder"]["beta_dot"] == pytest.approx(-G0 / (273 * FT), rel=0.01)
    assert published.gust["aileron"]["beta_g"].value == pytest.approx(p["aileron"]["beta"])
    assert la.gains.gust["aileron"]["beta_g"].value == pytest.approx(s["aileron"]["beta"], rel=0.01)
    # delta_y/n_y = g / (V Y_delta_y): our (3.22) side-force-surface fit gives the published value within 5 %
    assert s["side_force_surface"]["n_y"] == pytest.approx(p["side_force_surface"]["n_y"], rel=0.05)


def test_throttle_gust_gain_with_the_reports_simplifications():
    """Table 5.3 delta_T/alpha_g = +2.037 against our -4.58: the exact equations tilt the lift forward by alpha_g
    (a forward force L alpha_g in an up-gust, which less thrust must cancel) and the flaps' induced drag couples
    in. The report's X equation (2.2) has drag only, and its (6.4) row for the throttle carries no flap drag:
    with the small-angle equations (2.1)-(2.23) and D_delta_z neglected our derivatives give +1.99, the
    published value within 5 %."""
    tr = trim(load_aircraft("tifs.yaml"), load_condition(LA), equations="small_angle")
    lin = linearize(tr)
    lin.G[STATES.index("V"), lin.controls.index("direct_lift_flap")] = 0.0
    k = feedforward.gust_compensation(lin, gain_set.CONTROLS, ("alpha_g",))
    assert k["throttle"]["alpha_g"] == pytest.approx(2.037, rel=0.05)
    assert k["direct_lift_flap"]["alpha_g"] < 0  # the flaps still cancel the gust lift


def test_density_and_velocity_feedforwards_5_6_and_5_7(la):
    """The flap must hold the lift when q-bar changes: Delta delta_z = -(Delta q-bar / q-bar) C_L / C_L,delta_z,
    with Delta q-bar / q-bar = 2 Delta V / V (5.6) and Delta rho / rho (5.7), rho from the standard atmosphere.
    Within 10 % (the synthesized gains also carry the elevator's and the thrust's lift)."""
    tr = la.plant_trim
    ac = tr.aircraft
    flow = {k: v for k, v in tr.dynamics.evaluate(tr.dynamics.from_full(tr.x), tr.controls).flow.items()}
    h = 1e-5
    up, dn = dict(tr.controls), dict(tr.controls)
    up["direct_lift_flap"] += h
    dn["direct_lift_flap"] -= h
    c_l_dz = (ac.evaluate(flow, up)["C_L"] - ac.evaluate(flow, dn)["C_L"]) / (2 * h)
    c_l = tr.coefficients["C_L"]
    alt = tr.outputs["altitude"]
    rho = float(atmosphere.isa(alt).density)
    drho_dh = float(atmosphere.isa(alt + 1.0).density - atmosphere.isa(alt - 1.0).density) / 2.0
    dz = la.gains.values("feedforward")["direct_lift_flap"]
    assert dz["h"] == pytest.approx(-(drho_dh / rho) * c_l / c_l_dz, rel=0.10)
    assert dz["V"] == pytest.approx(-2.0 / tr.outputs["airspeed"] * c_l / c_l_dz, rel=0.10)
    without = gs.synthesize(load_condition(LA), density_feedforward=False, feedback=la.gains)
    assert not any("h" in d for d in without.gains.values("feedforward").values())


# -- the feedforward identity (2.32) and the lumped form ------------------------------------------------------


def _model_like(lin: LinearModel, rng) -> tuple[np.ndarray, np.ndarray]:
    """A random model: the plant's kinematic rows (rigid-body kinematics are the same for any airplane) and
    random force and moment rows and control matrix (4 model controls)."""
    Fm = lin.F.copy()
    ri = lin.index(gain_set.DYNAMIC_ROWS)
    Fm[ri, :] = lin.F[ri, :] * (1.0 + 0.5 * rng.standard_normal((len(ri), lin.F.shape[1])))
    Fm[ri, :] += 0.05 * rng.standard_normal((len(ri), lin.F.shape[1])) * (np.abs(lin.F[ri, :]) > 0)
    Gm = np.zeros((len(STATES), 4))
    Gm[ri, :] = rng.standard_normal((len(ri), 4)) * 0.2
    return Fm, Gm


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_feedforward_only_the_plant_follows_any_model_exactly(la, seed):
    """Eq. (2.32)/(2.34): with a perfect plant model the feedforward alone makes e = x_m - x_p obey e-dot = F e,
    so e(0) = 0 gives e = 0 for any model and any model input. Random stable-or-not models, random multi-sine
    inputs; the lumped gains in the published signal basis (n_y for the side-force surface, sin(gamma) for
    theta) are used, not P itself. Integrated together to 1e-11 relative; the error stays below 1e-7 of the
    motion."""
    lin = la.linear
    rng = np.random.default_rng(seed)
    Fm, Gm = _model_like(lin, rng)
    sol = la.feedforward
    smap = feedforward.signal_map(lin)
    K = feedforward.lumped_gains(sol.P, sol.controls, smap)
    rows = np.array([[K[c].get(s, 0.0) for s in gain_set.SIGNALS] for c in sol.controls])
    S = np.array([smap[s] for s in gain_set.SIGNALS])
    Gp = lin.G[:, lin.index(sol.controls, "controls")]
    ri = lin.index(gain_set.DYNAMIC_ROWS)
    freqs = rng.uniform(0.2, 3.0, (4, 3))
    amps = rng.uniform(0.2, 1.0, (4, 3)) * DEG

    def u_m(t):
        return (amps * np.sin(freqs * t)).sum(axis=1)

    def f(t, y):
        xm, xp = y[:10], y[10:]
        xm_dot = Fm @ xm + Gm @ u_m(t)
        z = np.concatenate([xm_dot[ri], xm])
        up = rows @ (S @ z)
        return np.concatenate([xm_dot, lin.F @ xp + Gp @ up])

    res = solve_ivp(f, (0.0, 10.0), np.zeros(20), rtol=1e-11, atol=1e-14, dense_output=False, max_step=0.05)
    xm, xp = res.y[:10], res.y[10:]
    scale = np.max(np.abs(xm), axis=1)
    keep = scale > 1e-9
    err = np.max(np.abs(xm - xp), axis=1)[keep] / scale[keep]
    assert np.max(err) < 1e-7, dict(zip(np.array(STATES)[keep], err, strict=True))


def test_lumped_gains_reproduce_the_solution_in_any_basis(la):
    """K_c S_B = P_c exactly, whatever signals replace the motion variables (Tables 5.1 and 5.3 use n_y,
    sin(gamma); the n_z form replaces alpha-dot)."""
    sol, smap = la.feedforward, feedforward.signal_map(la.linear)
    rng = np.random.default_rng(7)
    z = rng.standard_normal((20, len(gain_set.MOTION))) * 0.01
    for subs in (
        gain_set.DEFAULT_SUBSTITUTIONS,
        {},
        {c: {"alpha_dot": "n_z", "theta": "sin_gamma"} for c in gain_set.CONTROLS},
    ):
        K = feedforward.lumped_gains(sol.P, sol.controls, smap, subs, tol=0.0)
        for i, c in enumerate(sol.controls):
            u = sum(k * (z @ smap[s]) for s, k in K[c].items())
            np.testing.assert_allclose(u, z @ sol.P[i], rtol=1e-9, atol=1e-12)
    with pytest.raises(gain_set.SynthesisError, match="independent"):
        feedforward.lumped_gains(
            sol.P, sol.controls, smap, {"aileron": {"alpha_dot": "n_z", "V_dot": "n_x_wind", "V": "n_x"}}
        )


def test_least_squares_where_the_control_matrix_is_not_square(la):
    """(2.34) with the side-force surfaces removed: 6 rows, 5 controls; the weighted least-squares solution
    minimizes the weighted residual, and the unmatched part is what the missing control would have produced."""
    lin = la.linear
    controls = tuple(c for c in gain_set.CONTROLS if c != "side_force_surface")
    sol = feedforward.feedforward_solution(lin, controls)
    assert sol.rank == 5 and sol.P.shape == (5, len(gain_set.MOTION))
    rng = np.random.default_rng(3)
    z = rng.standard_normal(len(gain_set.MOTION))
    ri = lin.index(gain_set.DYNAMIC_ROWS)
    rhs = z[:6] - lin.F[ri, :] @ z[6:]
    w = sol.weights
    u_ref = np.linalg.lstsq(w[:, None] * sol.G, w * rhs, rcond=None)[0]
    np.testing.assert_allclose(sol.command(z), u_ref, rtol=1e-9, atol=1e-12)
    assert np.linalg.norm(sol.unmatched @ z) > 1e-6  # side force cannot be matched without the surfaces
    assert np.allclose(la.feedforward.unmatched, 0.0, atol=1e-9)  # with all six controls it can


def test_equations_of_motion_form_equals_the_state_form(la):
    """The equations-of-motion form (5.2)-(5.4) and its lateral analog, solved simultaneously, give the same
    commands as (2.34) for a kinematically consistent model motion ("simultaneous solution of these equations
    will also yield lumped parameter feedforward gains", Section 5.2). At a wings-level trim the only terms
    the form leaves out (omega x I omega) vanish; agreement to 1e-5 of the command (finite differences)."""
    lin = la.linear
    eom = feedforward.equations_of_motion(lin)
    K = eom.lumped()
    smap = feedforward.signal_map(lin)
    rng = np.random.default_rng(11)
    z = rng.standard_normal((30, len(gain_set.MOTION))) * np.array([0.1] * 6 + [1.0] * 10) * 0.01
    u_state = la.feedforward.command(z)
    for i, c in enumerate(gain_set.CONTROLS):
        u_eom = sum(k * (z @ smap[s]) for s, k in K[c].items())
        scale = np.max(np.abs(u_state[:, i]))
        np.testing.assert_allclose(u_eom, u_state[:, i], atol=1e-5 * scale)


def test_equations_of_motion_gain_file_round_trip(tmp_path):
    """A longitudinal equations-of-motion channel written with its derivatives is compiled on load to the same
    lumped gains; the Phase I/II layout appears (elevator on q-dot, q, alpha-dot, alpha, V and n_z)."""
    syn = gs.synthesize(load_condition(LA), forms={"longitudinal": "equations_of_motion"}, feedback="lqr")
    back = gain_set.load_gain_set(gain_set.write_gain_set(syn.gains, tmp_path / "eom.yaml"))
    assert back.forms["longitudinal"] == "equations_of_motion"
    assert back.equations_of_motion["longitudinal"].derivatives.keys() == (
        syn.gains.equations_of_motion["longitudinal"].derivatives.keys()
    )
    a, b = syn.gains.values("feedforward")["elevator"], back.values("feedforward")["elevator"]
    assert {"q_dot", "q", "alpha_dot", "alpha", "V", "n_z_wind", "V_dot", "sin_gamma"} <= set(a)
    for s, v in a.items():
        assert b[s] == pytest.approx(v, rel=1e-5)
    # (5.3): delta_z / Delta n_z = g / (V Z_delta_z) with the cross terms it solves alongside
    d = syn.linear.derivatives
    v0 = syn.gains.design.airspeed
    assert a is not None and back.values("feedforward")["direct_lift_flap"]["n_z_wind"] == pytest.approx(
        G0 / (v0 * d["Z_delta_z"]), rel=0.25
    )


# -- gust compensation (6.3) ---------------------------------------------------------------------------------


def test_gust_compensation_nulls_the_low_frequency_gust_response(la):
    """(6.2)-(6.3) cancel the gust excitation J v with G u; through servos (a first-order lag tau, Section 6.1:
    "the frequency response of the servos limits the spectrum which can be alleviated") the residual
    excitation is J v (1 - 1/(1 + j w tau)). The state response to alpha_g and beta_g is therefore nulled at
    low frequency -- below w tau at every frequency, 1e-3 of the open-loop response at 0.02 rad/s -- and not
    above the servo bandwidth."""
    lin = la.linear
    controls, gusts = gain_set.CONTROLS, ("alpha_g", "beta_g")
    K = feedforward.gust_compensation(lin, controls, gusts)
    Kg = np.array([[K[c][g] for g in gusts] for c in controls])
    states = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta")
    si = lin.index(states)
    F = lin.F[np.ix_(si, si)]
    G = lin.G[np.ix_(si, lin.index(controls, "controls"))]
    J = lin.J[np.ix_(si, lin.index(gusts, "gusts"))]
    np.testing.assert_allclose(G @ Kg + J, 0.0, atol=1e-9)  # exact with ideal servos
    tau = 0.05  # [s]
    ratios = {}
    for w in (0.02, 0.1, 0.5, 2.0, 200.0):
        s = 1j * w
        inv = np.linalg.inv(s * np.eye(len(states)) - F)
        open_loop = inv @ J
        compensated = inv @ (G @ Kg / (1.0 + s * tau) + J)
        ratio = np.linalg.norm(compensated) / np.linalg.norm(open_loop)
        expected = w * tau / math.hypot(1.0, w * tau)
        assert ratio == pytest.approx(expected, rel=1e-6), w
        ratios[w] = ratio
    assert ratios[0.02] <= 1e-3 and ratios[200.0] > 0.99


def test_gust_gains_are_those_of_the_aerodynamic_derivatives(la):
    """delta/beta_g = delta/beta_m (Table 5.1: -.6478 both, 1.438/1.439, 2.218 both): the gust enters the forces
    through the same derivatives as the model's sideslip the feedforward cancels."""
    ff, gust = la.gains.values("feedforward"), la.gains.values("gust")
    for c in ("aileron", "rudder"):
        assert gust[c]["beta_g"] == pytest.approx(ff[c]["beta"], rel=0.01)


# -- velocity mismatch, pseudo state (2.40)-(2.54) ------------------------------------------------------------


def _alpha_only_plant(z_alpha: float, z_dz: float, v_p: float) -> LinearModel:
    """A plant whose only non-trivial row is alpha-dot = Z_alpha alpha + q + Z_delta_z delta_z (Section 2.4,
    Z_delta_e neglected); theta-dot = q; every other force/moment row is its control alone."""
    n = len(STATES)
    F = np.zeros((n, n))
    ia, iq, it = STATES.index("alpha"), STATES.index("q"), STATES.index("theta")
    F[ia, ia], F[ia, iq], F[it, iq] = z_alpha, 1.0, 1.0
    G = np.zeros((n, len(gain_set.CONTROLS)))
    pairs = {"V": "throttle", "alpha": "direct_lift_flap", "q": "elevator", "beta": "side_force_surface"}
    pairs.update({"p": "aileron", "r": "rudder"})
    for row, c in pairs.items():
        G[STATES.index(row), gain_set.CONTROLS.index(c)] = 1.0
    G[ia, gain_set.CONTROLS.index("direct_lift_flap")] = z_dz
    x0 = dict.fromkeys(STATES, 0.0)
    x0["V"] = v_p
    return LinearModel(F, G, np.zeros((n, len(GUSTS))), STATES, gain_set.CONTROLS, GUSTS, x0, {})


@pytest.mark.parametrize("v_m", [60.0, 83.0, 120.0])
def test_pseudo_state_flap_command_is_2_54(v_m):
    """(2.42)-(2.44) with the pseudo angle of attack (2.46)-(2.47) give the flap of the closed form (2.54) for a
    model pull-up: Delta n_z,m = (V_m/g) Z_alpha,m Delta alpha_m (2.52). This checks the reconstructed (2.54)
    (its docstring) against the general machinery; with V_m = V_p the pseudo state is the identity."""
    v_p, z_ap, z_am, z_dz, c_l = 83.0, -0.95, -0.62, -0.22, 0.74
    plant = _alpha_only_plant(z_ap, z_dz, v_p)
    sol = feedforward.feedforward_solution(plant, weights=np.ones(6))
    T = feedforward.pseudo_state_matrix(plant, v_m / v_p)
    if v_m == v_p:
        np.testing.assert_array_equal(T, np.eye(len(gain_set.MOTION)))
    for alpha_m, theta_m in ((1.0 * DEG, 0.0), (0.5 * DEG, 2.0 * DEG)):
        z = dict.fromkeys(gain_set.MOTION, 0.0)
        z.update(alpha=alpha_m, theta=theta_m, q=0.0)
        z["alpha_dot"] = z["q"] + z_am * alpha_m  # the model's alpha-dot - theta-dot = Z_alpha,m alpha_m
        zv = np.array([z[k] for k in gain_set.MOTION])
        dz = (sol.P @ T @ zv)[gain_set.CONTROLS.index("direct_lift_flap")]
        n_z = v_m / G0 * z_am * alpha_m
        c_z_dz = z_dz * c_l * v_p / G0
        closed = feedforward.pseudo_state_dlf(
            n_z, theta_m - alpha_m, C_L_trim=c_l, C_z_delta_z=c_z_dz, Z_alpha_p=z_ap, Z_alpha_m=z_am, V_p=v_p, V_m=v_m
        )
        assert dz == pytest.approx(float(closed), rel=1e-9, abs=1e-15)


def test_pseudo_state_trades_alpha_for_load_factor():
    """Section 2.4: with the pseudo state the plant's Delta n_z, (V_p/g)(alpha-dot - theta-dot), equals the
    model's (V_m/g)(alpha-dot_m - theta-dot_m) although the speeds differ; Delta alpha is what is given up."""
    v_p, v_m = 80.0, 120.0
    T = feedforward.pseudo_state_matrix(_alpha_only_plant(-1.0, -0.2, v_p), v_m / v_p)
    z = np.zeros(len(gain_set.MOTION))
    z[gain_set.MOTION.index("alpha_dot")], z[gain_set.MOTION.index("q")] = 0.03, 0.01
    zs = T @ z
    ad, q = gain_set.MOTION.index("alpha_dot"), gain_set.MOTION.index("q")
    assert v_p * (zs[ad] - zs[q]) == pytest.approx(v_m * (z[ad] - z[q]))


# -- feedback ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["landing_approach_island", "phase_i", "up_and_away_island"])
def test_published_feedback_gains_are_stable_on_our_plant(la, name):
    """Tables 5.2 and 5.4 (present and previous) close a stable error loop on our linear TIFS at the landing
    island: a check of the sign readings (the OCR drops minus signs), with test_flipped_readings_destabilize."""
    fb = gain_set.load_gain_set(f"gains/{name}.yaml").values("feedback")
    cl = feedback.closed_loop(la.linear, fb)
    print(f"\n{name}: closed-loop error modes")
    for m in cl.modes():
        print(f"  {m['real']: .4f} {m['imag']:+.4f}j  omega_n {m['omega_n']:.3f}  zeta {m['zeta']:.3f}")
    assert cl.stable, cl.eigenvalues


@pytest.mark.parametrize(
    ("control", "error"),
    [("elevator", "theta"), ("elevator", "q"), ("aileron", "p"), ("aileron", "phi"), ("rudder", "r"),
     ("rudder", "sin_psi"), ("throttle", "airspeed"), ("direct_lift_flap", "alpha"), ("direct_lift_flap", "int_alpha")],
)  # fmt: skip
def test_flipped_readings_destabilize(la, published, control, error):
    """Each gain of the previous (Ref. 4) set whose sign we restored or read, with the other sign, makes the
    error dynamics unstable at the landing island: the sign read is the only stable one."""
    fb = published.values("feedback")
    fb[control][error] = -fb[control][error]
    assert not feedback.closed_loop(la.linear, fb).stable


def test_structured_design_keeps_the_reports_loops_and_lowers_the_cost(la):
    """design_structured_feedback (the default of synthesize): only the loops of Tables 5.2 and 5.4 (the present
    ones and the previous flap and throttle integrals), LQ cost through the servo lags below that of the start,
    stable and damped (zeta >= 0.5) through the lags at the landing island."""
    lags = feedback.actuator_lags()
    start = feedback.default_feedback_structure(la.linear)
    loops = {(c, e) for c, d in start.items() for e, v in d.items() if v != 0.0}
    assert {("direct_lift_flap", "int_alpha"), ("throttle", "int_airspeed")} <= loops
    designed = la.gains.values("feedback")
    assert {(c, e) for c, d in designed.items() for e in d} == loops
    fb, rep = feedback.design_structured_feedback(la.linear)
    assert rep["cost"] < rep["initial_cost"]
    assert feedback.lq_cost(la.linear, fb, lags=lags) == pytest.approx(rep["cost"])
    assert feedback.lq_cost(la.linear, start, lags=lags) > rep["cost"]
    cl = feedback.closed_loop(la.linear, fb, lags=lags)
    assert cl.stable and min(m["zeta"] for m in cl.modes()) >= 0.5
    assert la.closed_loop.stable and la.closed_loop.A.shape == cl.A.shape
    print("\nstructured design at the landing island:", rep)
    for c, d in fb.items():
        print(f"  {c}: " + ", ".join(f"{e} {v:.4g}" for e, v in d.items()))


def test_structured_design_reaches_the_reports_signs_from_an_independent_start(la):
    """The sign check must not be the start's echo: from the full-state LQR gains restricted to the same loops
    (design_feedback, which knows nothing of Tables 5.2 and 5.4; a loop the LQR lacks starts at 1e-3 of the
    published sign, so its sign is the optimizer's to choose) the design reaches the same stationary point as
    from the published gains -- cost within 1e-9, every gain within 1e-6 -- and there every gain has the sign
    of its Table 5.2/5.4 counterpart."""
    lin = la.linear
    published = {
        c: {e: v for e, v in d.items() if v != 0.0} for c, d in feedback.default_feedback_structure(lin).items()
    }
    lqr = feedback.design_feedback(lin, integrators=("int_theta", "int_beta", "int_airspeed", "int_alpha"))
    start = {
        c: {e: lqr[c][e] if lqr[c].get(e, 0.0) != 0.0 else 1e-3 * np.sign(v) for e, v in d.items()}
        for c, d in published.items()
    }
    assert start != published
    fb_pub, rep_pub = feedback.design_structured_feedback(lin)
    fb_lqr, rep_lqr = feedback.design_structured_feedback(lin, structure=start)
    assert rep_lqr["cost"] == pytest.approx(rep_pub["cost"], rel=1e-9)
    for c, d in published.items():
        for e, v in d.items():
            assert fb_lqr[c][e] == pytest.approx(fb_pub[c][e], rel=1e-6, abs=1e-9), (c, e)
            assert np.sign(fb_lqr[c][e]) == np.sign(v), (c, e, fb_lqr[c][e])


def test_the_servo_lags_are_table_4_1(la):
    """The design's surface lags: 2 zeta / omega_n of Table 4.1's servos (elevator 2.0 Hz: 111 ms; DLF 4.1 Hz:
    54 ms) and the throttle's 1-s thrust lag (Section 5.3); without them the design's V-dot gain to the throttle
    is free to grow (the algebraic loop saturates its effect), with them it is bounded."""
    lags = feedback.actuator_lags()
    assert lags["elevator"] == pytest.approx(1.4 / (2 * math.pi * 2.0))
    assert lags["direct_lift_flap"] == pytest.approx(1.4 / (2 * math.pi * 4.1))
    assert lags["throttle"] == pytest.approx(1.0)
    assert set(lags) == set(gain_set.CONTROLS)
    fb = la.gains.values("feedback")
    vdot = fb["throttle"]["airspeed_dot"] * FT / DEG  # deg/(ft/s^2)
    assert 0.0 < vdot < 2 * 5.0  # Table 5.4's previous 5.0, present 2.45 deg/(ft/s^2)


def test_designed_feedback_is_lqr_and_stable(la):
    """design_feedback: LQR on the error dynamics, Bryson weights; closed_loop reproduces eig(A - B K) of the
    design exactly, all modes stable and damped (zeta >= 0.5)."""
    fb = feedback.design_feedback(la.linear)
    cl = feedback.closed_loop(la.linear, fb)
    assert cl.stable and min(m["zeta"] for m in cl.modes()) >= 0.5
    assert la.closed_loop.stable
    states = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta")
    lin = la.linear
    si = lin.index(states)
    n = len(states)
    A = np.zeros((n + 3, n + 3))
    A[:n, :n] = lin.F[np.ix_(si, si)]
    for j, s in enumerate(("theta", "beta", "V")):
        A[n + j, states.index(s)] = 1.0
    B = np.vstack([-lin.G[np.ix_(si, lin.index(gain_set.CONTROLS, "controls"))], np.zeros((3, 6))])
    names = ["airspeed", "alpha", "beta", "p", "q", "r", "phi", "theta", "int_theta", "int_beta", "int_airspeed"]
    K = -np.array([[fb[c][e] for e in names] for c in gain_set.CONTROLS])
    expected = np.sort_complex(np.linalg.eigvals(A - B @ K))
    np.testing.assert_allclose(np.sort_complex(cl.eigenvalues), expected, rtol=1e-8, atol=1e-10)


def test_synthesis_for_a_model_trims_the_tifs_as_the_airframe_does():
    """With a model and no alpha matching the TIFS trim is the condition's as written (the trim the airframe
    flies: the flaps fixed at 9 deg); the model's trim is recorded; the throttle gets no gust gain (Table 5.3,
    Phase I/II) and the X-force row is left out of (6.3)."""
    cond = load_condition("conditions/section_3_3_glide_slope.yaml")
    syn = gs.synthesize(cond, model="models/bomber_table_3_1.yaml", feedback="lqr")
    assert syn.plant_trim.controls["direct_lift_flap"] == pytest.approx(9.0 * DEG)
    assert syn.model_trim.aircraft.name == "bomber_table_3_1" and syn.gains.design.model == "bomber_table_3_1"
    assert "throttle" not in syn.gains.gust and set(syn.gains.gust) == set(gain_set.DEFAULT_GUST_CONTROLS)
    assert any("rows ['alpha', 'beta', 'p', 'q', 'r']" in n for n in syn.gains.notes)


def test_synthesis_for_a_model_matches_its_angle_of_attack():
    """match_alpha: the TIFS trims at the model's alpha (direct-lift flaps solved, Section 3.3.1); V_m/V_p
    is 1 at the same airspeed and the model's name is recorded."""
    cond = load_condition("conditions/section_3_3_glide_slope.yaml")
    syn = gs.synthesize(cond, model="models/bomber_table_3_1.yaml", match_alpha=True, feedback="lqr")
    assert syn.model_trim is not None
    assert syn.plant_trim.outputs["alpha"] == pytest.approx(syn.model_trim.outputs["alpha"], abs=1e-9)
    assert "direct_lift_flap" in syn.plant_trim.solved
    assert syn.gains.design.model == "bomber_table_3_1" and syn.gains.design.speed_ratio == pytest.approx(1.0)
    assert syn.closed_loop.stable
