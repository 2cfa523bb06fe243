"""The planner's known discrepancies from AFFDL-TR-72-39 Sections 3.3, 3.4 and 4.4: each computed value pinned at
the tolerance a reproduction has, the report's beside it, and the test that explains the difference from the
report's own numbers (``test_explained_*``, computed here)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import planner_case
import pytest
from scipy import optimize

from tifs_vss.core import planner
from tifs_vss.core.contract.units import DEG, LBF, PSF
from tifs_vss.core.physics import limits
from tifs_vss.core.planner import limit_label

# the shared plan's fixtures, found by pytest under these names
inputs, report, report_point = planner_case.inputs, planner_case.report, planner_case.report_point


def _known(report):
    """(quantity, report value, computed, expected computed, reproduction tolerance, unit, explanation test)."""
    v = lambda s, k: report[s][k].shown  # noqa: E731
    return [
        (
            "3.3.3 vertical-tail structural limit on the trim sideslip [deg]",
            7.40,
            v("trim_sideslip", "beta_max"),
            7.625,
            0.002,
            "deg",
            "test_explained_tail_limit_at_127_psf",
        ),
        (
            "3.3.3 largest crosswind, (3.20)'s sign, Figure 3.3's alpha [kt]",
            29.2,
            v("crosswind", "crosswind_max_figure_alpha"),
            25.29,
            0.01,
            "kt",
            "test_explained_crosswind_sign",
        ),
        (
            "3.4 TIFS delta_z,trim for theta 1.4 deg [deg] (OCR '-4')",
            4.0,
            v("mismatch_steady", "delta_z_trim"),
            2.518,
            0.002,
            "deg",
            "test_explained_dlf_trim_3_4",
        ),
        (
            "3.4 alpha_max (buffet) [deg]",
            6.0,
            v("mismatch_steady", "alpha_max"),
            6.482,
            0.002,
            "deg",
            "test_explained_buffet_alpha_3_4",
        ),
        (
            "3.4 Delta gamma_min (the report's form, -alpha_max) [deg]",
            -6.0,
            v("mismatch_steady", "gamma_m_min_report_form"),
            -6.482,
            0.002,
            "deg",
            "test_explained_buffet_alpha_3_4",
        ),
        (
            "4.4.1 level-flight throttle, report method [deg]",
            66.3,
            v("abrupt", "throttle_trim"),
            55.04,
            0.01,
            "deg",
            "test_explained_trim_throttle_66_3",
        ),
        (
            "4.4.1 Delta n_x,min at the planner's trim [g]",
            -0.13,
            v("abrupt", "n_x_lower"),
            -0.0822,
            0.0002,
            "g",
            "test_explained_trim_throttle_66_3",
        ),
        (
            "4.4.1 Delta n_x,max at the planner's trim [g]",
            0.09,
            v("abrupt", "n_x_upper"),
            0.1366,
            0.0002,
            "g",
            "test_explained_trim_throttle_66_3",
        ),
    ]


N_KNOWN = 8


def test_print_known_discrepancies(report):
    print("\nKnown discrepancies (computed pinned; the explanation test reproduces the report's value or its slip):")
    for name, pub, comp, _exp, _tol, _unit, why in _known(report):
        print(f"  {name:66s} {pub:9.4g} {comp:10.4g} {comp - pub:+9.3g}  {why}")


@pytest.mark.parametrize("i", range(N_KNOWN))
def test_known_discrepancy(report, i):
    """The computed value is the one the planner gives (to its reproduction tolerance), it differs from the report's
    by more than that tolerance, and the test named beside it explains the difference."""
    known = _known(report)
    assert len(known) == N_KNOWN
    name, published, computed, expected, tol, _unit, why = known[i]
    assert computed == pytest.approx(expected, abs=tol), f"{name}: computed {computed:.6g}, pinned {expected}"
    assert abs(computed - published) > 10 * tol, f"{name}: now agrees with the report; move it to the table"
    assert callable(globals().get(why)), f"{name}: no explanation test {why}"


def test_explained_go_around_needs_60000_lb(inputs):
    """3.3.2: "up to a speed of 204 kt even a full throttle go-around can be matched". Figure 3.4 was drawn with
    delta_T,m = 90 deg, which by Table 3.1's T = (delta_T - 30) 1000 lb is 60,000 lb, not the 50,000 lb the text
    says. The model file follows the figure (travel 30 to 90 deg) and gives 204 kt; the text's 50,000 lb (travel
    to 80 deg) would not."""
    m = inputs.model
    assert m.controls["throttle"].travel[1] == pytest.approx(90 * DEG)
    spec = dataclasses.replace(m.controls["throttle"], travel=(30 * DEG, 80 * DEG))
    m80 = m.with_mass(m.mass)
    m80.controls = {**m.controls, "throttle": spec}
    st = inputs.settings.replace(flight_path_options=inputs.settings.flight_path_options[:1], sweep_points=21)
    fp90 = planner.flight_path_range(dataclasses.replace(inputs, settings=st))
    fp80 = planner.flight_path_range(dataclasses.replace(inputs, model=m80, settings=st))
    key = "go_around_matched_up_to[gear down, delta_F = 0]"
    print(
        f"\n3.3.2 go-around matched up to: {fp90[key].shown:.1f} kt with 60,000 lb, {fp80[key].shown:.1f} with 50,000"
    )
    assert fp90[key].shown == pytest.approx(204.1, abs=0.05)
    assert fp80[key].shown == pytest.approx(211.5, abs=0.05)
    assert fp90[key].shown == pytest.approx(204.0, abs=0.5)  # the report: 204 kt
    # the same engines with the flaps up (Section 3.4's bomber): the same throttle travel and thrust
    clean = inputs.mismatch_model
    assert clean.controls["throttle"].travel == m.controls["throttle"].travel
    for d in (30.0, 60.0, 90.0):
        ctl = {**m.default_controls(), "throttle": d * DEG}
        assert float(clean.thrust(ctl, 100.0, 0.0)) == float(m.thrust(ctl, 100.0, 0.0))
    assert 0.3 < fp90["approach_throttle_fraction"].value < 0.7  # "the TIFS throttle will be trimmed at mid-range"


def _level_flight_drag(inputs, **controls):
    """C_D of the TIFS in 1-g level flight at the plan's speed, (3.12) and (3.13): alpha solved for
    C_L = W/(q-bar S) with the given controls (the rest at their defaults, delta_e = 0)."""
    t, v = inputs.tifs, inputs.true_airspeed
    cl = t.weight / (inputs.dynamic_pressure * t.wing_area)
    ctl = {"elevator": 0.0, **controls}

    def c(a):
        return planner.coefficients(t, ctl, tas=v, altitude=0.0, alpha=a)

    a = optimize.brentq(lambda a: c(a)["C_L"] - cl, -20 * DEG, 20 * DEG, xtol=1e-13)
    return float(c(a)["C_D"])


def test_explained_trim_throttle_66_3(inputs):
    """4.4.1's delta_T,trim = 66.3 deg is not the level-flight drag of (3.13) in any configuration allowed at the
    4.4.1 trim; the report's own 3.3.2 numbers fix (3.13), the gear term included.

    * The report used (3.21) as read: its Delta T = 4800 and -6600 lb give the trim throttle from their ratio,
      (90 x 6600 + 34 x 4800)/11400 = 66.4 deg, and a slope 11400/56 = 203.6 lb/deg, the 203.3 of (3.21) at 190 kt.
      So its level-flight thrust is (66.3 - 34) 203.3 = 6566 lb: C_D = .0584.
    * (3.13) reproduces 3.3.2's C_D = .0654 (gear down, delta_z 9 deg, C_L .458) to 1e-4.
    * At the 4.4.1 trim (delta_z 9 deg, C_L = W/(q-bar S)): gear up .0386 (55.3 deg), gear down .0656 (70.3 deg).
      Neither the DLF nor alpha can close the gap with the gear down: its drag is smallest, .0629 (68.8 deg), near
      delta_z 2 deg. With the gear up only a Fowler flap of 22 deg adds the .0198, and (3.19) allows 9.7 deg at
      190 KEAS. The SFS is at zero (4.4.1) and the weight is Table 3.2's (Delta n_y, Delta n_z use it).
    * So Delta n_x at the planner's trim (gear up, as the condition file) is -.082 .. +.137 g, gear down -.142 ..
      +.077 g; from the report's 66.3 deg, -.126 .. +.093 g (its -.13 .. .09)."""
    t, v = inputs.tifs, inputs.true_airspeed
    qs = inputs.dynamic_pressure * t.wing_area
    thrust = lambda x: float(planner.tifs_aero.thrust(x * DEG, v, 0.0, t)) / LBF  # noqa: E731
    slope = thrust(90) - thrust(89)
    assert slope == pytest.approx(203.3, abs=0.05)
    assert (90 * 6600 + 34 * 4800) / 11400 == pytest.approx(66.3, abs=0.15)
    assert 11400 / 56 == pytest.approx(slope, rel=0.002)
    cd_report = thrust(66.3) * LBF / qs
    assert cd_report == pytest.approx(0.0584, abs=0.0001)
    # (3.13) against 3.3.2's own number: gear down, delta_z 9 deg, at the report's C_L = .458
    cd0 = 0.028 + 0.023 * 0.3**2 + 0.027
    k = 0.037 + 0.034 * 0.3**2 - 0.011 * 0.3**3
    assert cd0 + k * 0.458**2 == pytest.approx(0.0654, abs=1e-4)
    up = _level_flight_drag(inputs, direct_lift_flap=9 * DEG, gear=0.0)
    down = _level_flight_drag(inputs, direct_lift_flap=9 * DEG, gear=1.0)
    assert up == pytest.approx(0.0386, abs=1e-4) and down == pytest.approx(0.0656, abs=1e-4)
    # no DLF position brings the gear-down drag down to the report's
    dz = np.linspace(-35, 35, 141) * DEG
    cd_down = np.array([_level_flight_drag(inputs, direct_lift_flap=z, gear=1.0) for z in dz])
    assert cd_down.min() == pytest.approx(0.0629, abs=1e-4) and cd_down.min() > cd_report + 0.004
    # gear up: the Fowler flap that would give it, against the (3.19) placard at 190 KEAS
    fowler = optimize.brentq(
        lambda f: _level_flight_drag(inputs, direct_lift_flap=9 * DEG, gear=0.0, fowler_flap=f) - cd_report,
        0.0,
        40 * DEG,
    )
    placard = limits.fowler_flap_max_deflection(inputs.equivalent_airspeed)
    assert fowler / DEG == pytest.approx(22.0, abs=0.1) and placard / DEG == pytest.approx(9.7, abs=0.05)
    throttle = {g: float(planner.throttle_for_thrust(t, c * qs, tas=v, altitude=0.0)) / DEG for g, c in
                (("up", up), ("down", down))}  # fmt: skip
    assert throttle["up"] == pytest.approx(55.3, abs=0.05) and throttle["down"] == pytest.approx(70.3, abs=0.05)
    w = t.weight / LBF
    nx = {g: ((thrust(34) - thrust(d)) / w, (thrust(90) - thrust(d)) / w) for g, d in throttle.items()}
    nx["report"] = ((thrust(34) - thrust(66.3)) / w, (thrust(90) - thrust(66.3)) / w)
    print(
        f"\n4.4.1 level-flight C_D: report (from 66.3 deg) {cd_report:.4f}; (3.13) gear up {up:.4f}, down {down:.4f},"
        f" down at best DLF {cd_down.min():.4f}; Fowler for the report's {fowler / DEG:.1f} deg (placard "
        f"{placard / DEG:.1f}); throttle up {throttle['up']:.1f}, down {throttle['down']:.1f}, report 66.3 deg; "
        + ", ".join(f"Delta n_x {g} {lo:+.3f} .. {hi:+.3f} g" for g, (lo, hi) in nx.items())
    )
    assert nx["report"] == pytest.approx((-0.126, 0.093), abs=0.001)
    assert nx["down"] == pytest.approx((-0.142, 0.077), abs=0.001)


def test_explained_buffet_alpha_3_4(inputs, report):
    """3.4's alpha_max = 6.0 deg "determined by the buffet boundary" is read from Figure 3.2, drawn from the
    original (3.16). The OCR's (3.16) shape "(-.5 + z^2)/(.1 + z^2)" puts the boundary above 4.4.1's flown trim
    (alpha .68 deg at delta_z 9 deg), so the shape is reconstructed as (3.12), (3.15) and (3.17) have it,
    (.3 + z^2)/(.1 + z^2): on 3.4's line (C_L = W/(q-bar S) at 190 KEAS) it meets the line at 6.48 deg. A
    crossing at 6.0 would need the constant .3 to be .37 (the OCR's .5 gives 4.7 deg): no number in the text
    fixes it further."""
    t, v = inputs.tifs, inputs.true_airspeed
    cl = report["mismatch_steady"]["tifs_lift_coefficient"].value

    def crossing(c):
        def gap(a):  # alpha minus the buffet bound at the DLF that holds C_L at alpha
            z = (planner.dlf_for_lift(t, cl, alpha=a, tas=v, altitude=0.0) / DEG + 3.5) / 30
            return a / DEG - (-1.52 - 7.39 * z * (c + z * z) / (0.1 + z * z))

        return optimize.brentq(gap, 2 * DEG, 8 * DEG, xtol=1e-12) / DEG

    z9 = (9 + 3.5) / 30
    assert -1.52 - 7.39 * z9 * (-0.5 + z9**2) / (0.1 + z9**2) > 0.68  # the OCR's form: the flown trim in buffet
    assert crossing(0.3) == pytest.approx(report["mismatch_steady"]["alpha_max"].shown, abs=1e-4)
    c6 = optimize.brentq(lambda c: crossing(c) - 6.0, 0.3, 0.6)
    print(f"\n3.4 alpha_max: (3.16) with .3 gives {crossing(0.3):.2f} deg; 6.0 deg needs {c6:.3f}")
    assert c6 == pytest.approx(0.37, abs=0.01) and crossing(0.5) == pytest.approx(4.73, abs=0.01)


def test_explained_tail_limit_at_127_psf(report):
    """3.3.3's 7.40 deg: (4.19) with the trimmed rudder ratio at q-bar = 127.3 psf lies between the planner's
    two rudder ratios (trim alpha and Figure 3.3's alpha); at 190 KEAS (122.2 psf) it is 7.6 to 8.0 deg."""
    ts = report["trim_sideslip"]
    k1, k2 = ts["rudder_per_beta_at_tail_limit"].value, ts["rudder_per_beta_at_tail_limit_figure_alpha"].value
    b1, b2 = (float(limits.vertical_tail_trim_sideslip_limit(127.3 * PSF, k)) / DEG for k in (k1, k2))
    print(f"\n3.3.3 fin limit at 127.3 psf: {b1:.2f} (k = {k1:.3f}) to {b2:.2f} deg (k = {k2:.3f}); report 7.40")
    assert min(b1, b2) < 7.40 < max(b1, b2)


def test_explained_crosswind_sign(report):
    """3.3.3's crosswind, 29.2 kt = 190 x 8.8/57.3, and the planner's 25.3 kt, from the report's own numbers.

    Wings level, (3.28) gives T_yW + q-bar S C_Y = 0, and (3.20) T_yW = -T sin beta: the side-force surfaces must
    give C_Y = +(T/q-bar S) sin beta = +.0414 beta/57.3 = +.000723 beta (the report's own equation). For beta > 0
    that is more side force than C_Y = 0, whose limit the report reads off Figure 3.3 at 8.2 deg (Section 3.4);
    its -.0017 beta line (3.27) ends at 9.4 deg. Between those two readings the SFS-stall curve is a line, and the
    required line crosses it at 7.8 deg with the equation's sign and at 8.7 deg with the sign reversed. The report's
    8.8 deg, beyond the 8.2 of C_Y = 0, can only be the reversed line. On the planner's own Figure 3.3 curve
    (alpha 5 deg) the reversed line gives 8.62 deg, and with the report's arithmetic 190 x 8.62/57.3 = 28.6 kt
    (29.2 within the figure reading, .25 deg = .83 kt); with (3.20)'s sign the limit is 7.68 deg (SFS stall),
    7.65 deg (the SFS hinge moment first): 25.3 kt; at the trim alpha of 190 KEAS the fin governs, 24.9 kt."""
    cw, ms = report["crosswind"], report["mismatch_steady"]
    tq = report["flight_path"]["thrust_coefficient"].value
    assert tq / 57.3 == pytest.approx(0.000723, rel=0.02)  # the report's .0414/57.3
    # the report's two readings of Figure 3.3, and the required line of either sign through them
    b0, b1, c1 = 8.2, 9.4, -0.0017 * 9.4
    slope = c1 / (b1 - b0)  # C_Y at SFS stall per deg beyond 8.2

    def crossing(s):
        return -slope * b0 / (s - slope)

    equation, reversed_ = crossing(+0.0414 / 57.3), crossing(-0.0414 / 57.3)
    assert equation == pytest.approx(7.78, abs=0.01) and reversed_ == pytest.approx(8.67, abs=0.01)
    assert equation < b0 < 8.8  # 8.8 lies beyond the C_Y = 0 limit: only the reversed line gets there
    # the planner's Figure 3.3 (alpha 5 deg): the same ordering, and the report's 8.8 on the reversed line
    right = cw["beta[sfs_stall]_figure_alpha"].shown
    zero = ms["beta[sfs_stall]_figure_alpha"].shown
    wrong = cw["beta_thrust_sign_reversed[sfs_stall]_figure_alpha"].shown
    assert right < zero < wrong
    assert wrong == pytest.approx(8.8, abs=0.25)
    crosswind_report_sign = 190 * wrong / 57.3  # the report's arithmetic
    crosswind_planner = cw["crosswind_max_figure_alpha"].shown
    print(
        f"\n3.3.3 crab sideslip at SFS stall (Fig. 3.3, alpha 5): C_Y = +T beta/qS {right:.2f}, C_Y = 0 {zero:.2f}, "
        f"reversed {wrong:.2f} deg; from the report's readings {equation:.2f} / {reversed_:.2f} deg; crosswind "
        f"with the report's sign {crosswind_report_sign:.1f} kt (report 29.2), with (3.20)'s "
        f"{crosswind_planner:.1f} kt ({cw['beta_max_figure_alpha'].shown:.2f} deg, "
        f"{limit_label(cw['beta_max_figure_alpha'].limit)}); at the trim alpha {cw['crosswind_max'].shown:.1f} kt"
    )
    assert crosswind_report_sign == pytest.approx(29.2, abs=0.83)
    assert 190 * 8.8 / 57.3 == pytest.approx(29.2, abs=0.05)
    assert crosswind_planner == pytest.approx(190 * math.sin(cw["beta_max_figure_alpha"].value), rel=1e-9)
    assert crosswind_report_sign - crosswind_planner > 3.0  # the sign is worth 3.3 kt: four figure readings
    # the planner's answer at the trim alpha: the fin, and the crosswind it allows
    assert cw["beta_max"].limit == "vertical_tail"
    assert cw["crosswind_max"].shown == pytest.approx(190 * math.sin(cw["beta_max"].value), rel=1e-9)


def test_explained_dlf_trim_3_4(inputs, report):
    """3.4: 'delta_z,TRIM = -4 deg' (the OCR's sign; 4.5.2 repeats it as 4 deg). At alpha = 1.4 deg (3.12) needs
    2.5 deg for C_L = W/(q-bar S) = .4625; -4 deg would give only C_L = .28, and 4 deg gives .484 (5 % more:
    Figure 3.2's DLF lines are 5 deg apart)."""
    t, v = inputs.tifs, inputs.true_airspeed

    def cl(dz):
        return planner.coefficients(t, {"direct_lift_flap": dz * DEG}, tas=v, altitude=0.0, alpha=1.4 * DEG)["C_L"]

    assert cl(-4) == pytest.approx(0.28, abs=0.01)
    assert cl(4) / report["mismatch_steady"]["tifs_lift_coefficient"].value == pytest.approx(1.046, abs=0.01)
    # the planner's value is (3.12) inverted in closed form
    z = np.roots([1, -(0.4625 - 0.15 - 0.105 * 1.4) / 0.34, 0.3, -0.1 * (0.4625 - 0.15 - 0.105 * 1.4) / 0.34])
    z = float(np.real(z[np.abs(np.imag(z)) < 1e-9][0]))
    assert report["mismatch_steady"]["delta_z_trim"].shown == pytest.approx(30 * z - 3.5, abs=0.02)


def test_explained_gamma_increments(report):
    """(3.44) Delta gamma_m,max = -(V_m/V - 1)^-1 Delta alpha_MAX with Delta alpha from the trim alpha (1.4 deg):
    the report used alpha_max and alpha_min themselves."""
    ms = report["mismatch_steady"]
    a0 = ms["tifs_alpha"].shown
    assert ms["gamma_m_min"].shown == pytest.approx(-(ms["alpha_max"].shown - a0), abs=1e-9)
    assert ms["gamma_m_max"].shown == pytest.approx(-(ms["alpha_min"].shown - a0), abs=1e-9)
    assert ms["gamma_m_min_report_form"].shown == pytest.approx(-ms["alpha_max"].shown)


def test_explained_dlf_range_4_4_4(inputs, report_point):
    """4.4.4 "with delta_z,TRIM = 0 deg ... [4] <= delta_z <= 14": 14 deg is reachable only from 4.4.1's trim of
    9 deg, from which the lower end is 4.7 deg; from 0 deg the range would be -1.6 to 2.2 deg."""
    dc = 0.1 * report_point.lift_coefficient
    r9 = planner.sinusoid_requirement(inputs, report_point, "direct_lift_flap", dc, 1.0)
    r0 = planner.sinusoid_requirement(
        inputs,
        dataclasses.replace(report_point, controls={**report_point.controls, "direct_lift_flap": 0.0}),
        "direct_lift_flap",
        dc,
        1.0,
    )
    assert r9["lower"] / DEG == pytest.approx(4.7, abs=0.2) and r9["upper"] / DEG == pytest.approx(14.3, abs=0.2)
    assert r0["lower"] / DEG == pytest.approx(-1.6, abs=0.2) and r0["upper"] / DEG == pytest.approx(2.2, abs=0.2)
