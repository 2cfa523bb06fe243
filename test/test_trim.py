"""Trim of the Table 3.1 bomber and the TIFS against AFFDL-TR-72-39 Sections 3.3, 4.3.1 and 4.4.3; residuals,
ill-posed problems and the condition files."""

import glob
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from tifs_vss.core.contract.config import ConfigError
from tifs_vss.core.contract.units import DEG, FT, G0, KT, PSF
from tifs_vss.core.physics import limits, transforms
from tifs_vss.core.physics.aircraft import load_aircraft
from tifs_vss.core.physics.trim import FlightCondition, TrimError, load_condition, plan, trim

ROOT = Path(__file__).resolve().parents[1]
BASE = FlightCondition(altitude=0.0, airspeed=190 * KT, airspeed_kind="eas", name="190 kt sea level")
GLIDE = BASE.replace(gamma=-3 * DEG, configuration={"gear": 1.0})  # Section 3.3.2: gear down, 3 deg glide slope


@pytest.fixture(scope="module")
def bomber():
    return load_aircraft("models/bomber_table_3_1.yaml")


@pytest.fixture(scope="module")
def tifs():
    return load_aircraft("tifs.yaml")


def test_table_3_1_pitch_trim_3_3_1(bomber):
    """delta_e,m,trim = -6.2 - .26 alpha and C_L,m,trim = 1.38 + .126 alpha, at any trim speed."""
    for v in (160, 190, 230):
        r = trim(bomber, BASE.replace(airspeed=v * KT))
        assert r.converged and r.residual_norm < 1e-10
        a = r.outputs["alpha"] / DEG
        assert r.controls["elevator"] / DEG == pytest.approx(-6.2 - 0.26 * a, abs=1e-9)
        assert r.coefficients["C_L"] == pytest.approx(1.377 + 0.1261 * a, abs=1e-9)  # exact; rounded in the text
        assert r.coefficients["C_L"] == pytest.approx(1.38 + 0.126 * a, abs=0.005)


def test_tifs_lift_line_3_3_1(bomber, tifs):
    """W/S 56.5 against 179.0: C_L,TIFS,trim = (56.5/179) C_L,m,trim = .435 + .0398 alpha."""
    ws = tifs.weight / tifs.wing_area / PSF
    wsm = bomber.weight / bomber.wing_area / PSF
    assert ws == pytest.approx(56.5, abs=0.05) and wsm == pytest.approx(179.0, rel=0.005)
    ratio = ws / wsm
    assert 1.377 * ratio == pytest.approx(0.435, rel=0.005) and 0.1261 * ratio == pytest.approx(0.0398, rel=0.005)
    # and the TIFS trimmed at the model's alpha lies on that line
    for v in (170, 190, 210):
        m = trim(bomber, BASE.replace(airspeed=v * KT))
        t = trim(tifs, BASE.replace(airspeed=v * KT, alpha=m.outputs["alpha"], fixed={"side_force_surface": 0.0}))
        assert t.converged
        assert t.coefficients["C_L"] == pytest.approx(ratio * m.coefficients["C_L"], rel=0.01)


def test_glide_slope_thrust_coefficients_3_3_2(bomber, tifs):
    """3 deg glide at 190 kt: T/qS = C_L tan(gamma) + C_D = (.458)(-.0523) + .0654 = .0414 for the TIFS
    (gear down, delta_F = 0, alpha matched) and T_m/q_m S_m = (1.45)(-.0523) + .201 = .125 for the model.
    The report's C_D = .0654 is the TIFS drag at delta_z = 9 deg (the 4.4.1 trim, C_D = .0656 from 3.13); matching
    alpha exactly needs delta_z = 5.2 deg and C_D = .0636, hence T/qS = .0396: 5 % tolerance."""
    m = trim(bomber, GLIDE)
    qs_m = m.outputs["dynamic_pressure"] * bomber.wing_area
    assert m.thrust / qs_m == pytest.approx(0.125, rel=0.01)
    assert m.coefficients["C_D"] == pytest.approx(0.201, rel=0.01)
    t = trim(tifs, GLIDE.replace(alpha=m.outputs["alpha"], fixed={"side_force_surface": 0.0}))
    qs = t.outputs["dynamic_pressure"] * tifs.wing_area
    assert t.coefficients["C_L"] == pytest.approx(0.458, rel=0.01)
    assert t.thrust / qs == pytest.approx(0.0414, rel=0.05)
    assert t.coefficients["C_D"] == pytest.approx(0.0654, rel=0.03)
    t9 = trim(tifs, GLIDE.replace(fixed={"side_force_surface": 0.0, "direct_lift_flap": 9 * DEG}))
    assert t9.coefficients["C_D"] == pytest.approx(0.0654, rel=0.005)


def test_table_3_1_sideslip_trim_3_3_3(bomber):
    """Section 3.3.3: delta_r,m,trim = 2.6 beta, delta_a,m,trim = -.149 beta, C_Y,m,trim = -.0053 beta.

    Table 3.1 as printed gives delta_r = 2.470 beta and delta_a = +.1493 beta exactly: the report's values do not
    satisfy its own C_n equation (.0025 - .0010(2.6) - .0002(-.149) = -7e-5 per deg, not 0) and the sign of
    delta_a is opposite to what C_l,delta_a = -.0013 requires. The magnitude of delta_a matches to 0.2 %; the
    rudder ratio is 5 % below the text's 2.6 and C_Y 4 % below -.0053 (see docs/physics.md)."""
    beta = 2 * DEG
    r = trim(bomber, GLIDE.replace(beta=beta))
    assert r.converged
    k_r = r.controls["rudder"] / beta
    k_a = r.controls["aileron"] / beta
    k_y = r.coefficients["C_Y"] / (beta / DEG)
    assert k_r == pytest.approx(2.4701, abs=1e-4) and k_r == pytest.approx(2.6, rel=0.06)
    assert abs(k_a) == pytest.approx(0.149, rel=0.005)
    assert k_y == pytest.approx(-0.0053, rel=0.05)
    # the model's bank for a wings-down steady sideslip: "mu_m = .304 beta_m" (wind-axis bank, Section 3.3.4)
    o = r.outputs
    mu, _, _ = transforms.wind_euler_angles(o["phi"], o["theta"], o["psi"], o["alpha"], o["beta"])
    assert mu / beta == pytest.approx(0.304, rel=0.02)
    # eq. (3.25)/(3.27): the TIFS side force matching it is .316 C_Y,m = -.0017 beta
    assert 0.316 * k_y == pytest.approx(-0.0017, rel=0.05)


def _matched_tifs_trim(bomber, tifs, beta):
    m = trim(bomber, GLIDE.replace(beta=beta))
    c = GLIDE.replace(beta=beta, bank=m.outputs["phi"], alpha=m.outputs["alpha"])
    t = trim(tifs, c)
    assert m.converged and t.converged
    return t


def test_tifs_matched_sideslip_and_vertical_tail_limit_3_3_3(bomber, tifs):
    """Section 3.3.3: with beta, bank and alpha matched to the model, the TIFS side force is -.0017 beta, and the
    vertical-tail structure (4.19) limits the trim sideslip to +-7.40 deg. The fit's propeller yaw term
    (-.027 T 10^-3/q-bar in 4.17) makes the two sides differ; their mean is the report's 7.40 deg."""
    t = _matched_tifs_trim(bomber, tifs, 4 * DEG)
    assert t.coefficients["C_Y"] / 4 == pytest.approx(-0.0017, rel=0.15)

    def tail(beta_deg):
        r = _matched_tifs_trim(bomber, tifs, beta_deg * DEG)
        o = r.outputs
        return (
            limits.vertical_tail_load_ratio(
                o["beta"], r.controls["rudder"], o["p"], o["r"], o["airspeed"], o["dynamic_pressure"]
            )
            - 1.0
        )

    plus = brentq(tail, 3.0, 10.0, xtol=1e-4)
    minus = brentq(tail, -10.0, -3.0, xtol=1e-4)
    assert (plus - minus) / 2 == pytest.approx(7.40, rel=0.01)
    assert plus == pytest.approx(7.40, rel=0.04) and -minus == pytest.approx(7.40, rel=0.04)


def test_trim_sideslip_rudder_ratio_and_4_20(tifs):
    """(4.20): at delta_y = 0, delta_r,trim = .87 beta_trim (alpha = 5 deg) and beta_trim = 1010/q-bar (deg, psf)."""
    cond = BASE.replace(alpha=5 * DEG, fixed={"side_force_surface": 0.0})
    rp = trim(tifs, cond.replace(beta=3 * DEG))
    rm = trim(tifs, cond.replace(beta=-3 * DEG))
    assert rp.converged and rm.converged and "phi" in rp.solved and "airspeed" not in rp.solved
    k = (rp.controls["rudder"] - rm.controls["rudder"]) / (6 * DEG)  # slope: the propeller yaw offset cancels
    assert k == pytest.approx(0.87, rel=0.02)
    q = rp.outputs["dynamic_pressure"]
    b_lim = limits.vertical_tail_trim_sideslip_limit(q, rudder_per_sideslip=k)
    assert b_lim / DEG == pytest.approx(1010 / (q / PSF), rel=0.01)


def test_pull_up_lift_line_4_4_3(bomber):
    """Eliminating delta_e with C_m: C_L,m = 1.38 + .126 alpha + 1.22 q/V, which with Dn_z = -(V/g)(q/57.3) =
    -Delta C_L/C_L,trim gives, at 190 kt, C_L,m = 1.38 + .128 alpha."""
    pts = []
    for n in (0.8, 1.0, 1.2, 1.4):
        r = trim(bomber, BASE.replace(load_factor=n))
        assert r.converged
        pts.append((r.outputs["alpha"] / DEG, r.coefficients["C_L"]))
        qv = r.outputs["q"] / DEG / (r.outputs["airspeed"] / FT)
        a = r.outputs["alpha"] / DEG
        assert r.coefficients["C_L"] == pytest.approx(1.377 + 0.1261 * a + 1.22 * qv, abs=1e-9)
    slope, intercept = np.polyfit(*np.array(pts).T, 1)
    assert slope == pytest.approx(0.128, abs=0.001) and intercept == pytest.approx(1.38, abs=0.005)


def test_coordinated_turn(bomber):
    phi = 30 * DEG
    r = trim(bomber, BASE.replace(bank=phi, coordinated_turn=True))
    assert r.converged and "turn_rate" in r.solved
    o = r.outputs
    turn = (o["q"] * math.sin(o["phi"]) + o["r"] * math.cos(o["phi"])) / math.cos(o["theta"])
    mu, gamma, _ = transforms.wind_euler_angles(o["phi"], o["theta"], o["psi"], o["alpha"], o["beta"])
    assert gamma == pytest.approx(0.0, abs=1e-12) and o["beta"] == 0.0
    n_w = transforms.apply(transforms.body_to_wind(o["alpha"], o["beta"]), [o["n_x"], o["n_y"], o["n_z"]])
    # (3.4) with gamma = 0: m V chi-dot = (T_yW + q S C_Y) cos(mu) - (T_zW - q S C_L) sin(mu), and (3.5) = 0
    assert turn == pytest.approx(G0 * (n_w[1] * math.cos(mu) - n_w[2] * math.sin(mu)) / o["airspeed"], rel=1e-8)
    assert n_w[1] * math.sin(mu) + n_w[2] * math.cos(mu) == pytest.approx(-1.0, rel=1e-8)
    # and with the small side force of a coordinated turn neglected, the textbook V chi-dot = g tan(mu)
    assert turn == pytest.approx(G0 * math.tan(mu) / o["airspeed"], rel=0.01)
    assert mu == pytest.approx(phi, abs=0.5 * DEG)


def test_small_angle_trim_agrees_with_full(bomber):
    f = trim(bomber, BASE)
    s = trim(bomber, BASE, equations="small_angle")
    assert s.converged
    assert s.outputs["alpha"] == pytest.approx(f.outputs["alpha"], abs=0.02 * DEG)
    assert s.controls["throttle"] == pytest.approx(f.controls["throttle"], abs=0.05 * DEG)


def test_ill_posed_trims_say_what_to_fix(tifs, bomber):
    with pytest.raises(TrimError, match="fix direct_lift_flap or give alpha; fix side_force_surface"):
        trim(tifs, BASE)
    with pytest.raises(TrimError, match="too few"):
        trim(bomber, BASE.replace(alpha=1 * DEG, fixed={"elevator": 0.0, "aileron": 0.0, "rudder": 0.0}))
    with pytest.raises(TrimError, match="coordinated turn needs"):
        trim(bomber, BASE.replace(coordinated_turn=True))
    with pytest.raises(TrimError, match="not a control"):
        plan(bomber, BASE.replace(fixed={"direct_lift_flap": 0.0}))
    r = trim(bomber, BASE.replace(fixed={"direct_lift_flap": 0.0}))  # a condition file's TIFS entries: noted
    assert any("direct_lift_flap ignored" in w for w in r.warnings)


def test_unreachable_trim_is_reported_not_hidden(bomber):
    r = trim(bomber, BASE.replace(airspeed=90 * KT, gamma=10 * DEG))  # far beyond the thrust available
    assert not r.converged or r.warnings
    assert any("outside its travel" in w or "did not converge" in w for w in r.warnings)


@pytest.mark.parametrize("path", sorted(glob.glob(str(ROOT / "config/conditions/*.yaml"))))
def test_condition_files_trim_both_aircraft(path, tifs, bomber):
    cond = load_condition(path)
    r = trim(tifs, cond)
    assert r.converged and r.residual_norm < 1e-10, (path, r.warnings)
    assert not [w for w in r.warnings if "outside" in w]


def test_section_5_3_condition(tifs):
    """V_ind = 135 kt, h_p = 10,000 ft, delta_F = 30 deg, delta_z = 17 deg, gamma = 0 (the condition file's
    inputs): 156.7 KTAS (ISA), within the Fowler-flap placard (3.19) and between buffet and stall at the flap's 17
    deg. The report gives no trim at this condition; the solved alpha, elevator and throttle are pinned to the
    tolerance of the trim itself (residual 1e-10), so a change in the fits or the trim shows here."""
    r = trim(tifs, load_condition("conditions/section_5_3.yaml"))
    o = r.outputs
    assert o["airspeed"] / KT == pytest.approx(156.73, abs=0.005)
    assert limits.fowler_flap_max_deflection(o["equivalent_airspeed"]) >= 30 * DEG
    assert {"direct_lift_flap", "fowler_flap"}.isdisjoint(r.solved)
    assert limits.buffet_angle_of_attack(17 * DEG) < o["alpha"] < limits.stall_angle_of_attack(17 * DEG)
    assert o["alpha"] / DEG == pytest.approx(1.7960, abs=1e-3)
    assert r.controls["elevator"] / DEG == pytest.approx(6.3705, abs=1e-3)
    assert r.controls["throttle"] / DEG == pytest.approx(68.096, abs=1e-3)


def test_condition_file_errors(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("altitude: {value: 0, unit: ft}\nairspeed: {value: 190, unit: kt}\nspeed: 3\n")
    with pytest.raises(ConfigError, match="speed: got 3, expected no such key"):
        load_condition(p)
    p.write_text("altitude: {value: 0, unit: ft}\nairspeed: {value: 190, unit: deg}\n")
    with pytest.raises(ConfigError, match="a speed unit"):
        load_condition(p)
    p.write_text("altitude: {value: 0, unit: ft}\nairspeed: {value: 190, unit: kt}\nfixed: {direct_lift_flap: 9}\n")
    with pytest.raises(ConfigError, match="fixed.direct_lift_flap"):
        load_condition(p)
    p.write_text("altitude: {value: 200000, unit: ft}\nairspeed: {value: 190, unit: kt}\n")
    with pytest.raises(ConfigError, match="altitude"):
        load_condition(p)
