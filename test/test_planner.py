"""The capability planner (tifs_vss/core/planner/) against the worked examples of AFFDL-TR-72-39 Sections 3.3,
3.4, 4.4 and 4.5: the Table 3.1 bomber simulated at 190 KEAS at sea level (and, for 3.4 and 4.5, flying at
380 KEAS with its flaps up while the TIFS flies 190 KEAS).

Every published number is computed by the planner and printed beside the report's (``pytest -s``), with a
tolerance and, where they differ by more than rounding, the reason -- and each reason is itself checked by
a test below (``test_explained_*``). The report solved by hand and read Figure 3.2, 3.3 and 4.4 graphically:

* "graphical" tolerances are a tenth of a degree of alpha (the finest the report quotes, "-2.4 ... 9.4") and
  a quarter of a degree on a curve crossing read at a shallow angle (Figure 3.3's beta limits), +-1.5 kt on a
  speed (V_e goes as C_L^-1/2: 1 % of C_L is 0.5 %, 1 kt at 200 kt, plus rounding);
* the report rounds its intermediate values: W/S = 56.5 and 179.0 (exact 56.52 and 179.49), C_L,trim = .458
  at 190 kt (W/(q-bar S) = .4625 with q-bar = 122.2 psf); ratios of these give 1 % to 1.5 %;
* where the report's number rests on a slip (a sign, an increment taken from zero, an OCR-dropped decimal), the
  comparison row uses the report's own reading and the reason test computes both.

Two planner methods appear: ``report`` (the report's approximations: T_zW and C_L,delta_e neglected, the DLF
alone matches the lift) and 6-DOF trims (``*_trim`` items); the published numbers are compared with the
first, and the second is shown for what the TIFS would actually do.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy import optimize

from tifs_vss.core import planner
from tifs_vss.core.contract.config import ConfigError, config_dir
from tifs_vss.core.contract.units import DEG, FT, KT, LBF, PSF
from tifs_vss.core.physics import limits, trim
from tifs_vss.core.planner import limit_label

MODEL = "models/bomber_table_3_1.yaml"
CONDITION = "conditions/section_3_3_190kt_sea_level.yaml"


@pytest.fixture(scope="module")
def inputs():
    return planner.PlanInputs.load(MODEL, CONDITION)


@pytest.fixture(scope="module")
def report(inputs):
    """The whole plan, both methods (about 20 s on one core: the 6-DOF trim sweeps)."""
    return planner.plan(inputs)


@pytest.fixture(scope="module")
def report_point(inputs):
    """The TIFS trim the report uses in Section 4.4.1: alpha .68 deg, delta_z 9 deg, throttle 66.3 deg, gear up."""
    ctl = {**inputs.tifs.default_controls(), "direct_lift_flap": 9 * DEG, "throttle": 66.3 * DEG, "elevator": 0.0}
    cl = inputs.tifs.weight / (inputs.dynamic_pressure * inputs.tifs.wing_area)
    return planner.OperatingPoint("report's trim", 0.68 * DEG, inputs.true_airspeed, 0.0, ctl, 0.0, cl)


def _abrupt(inputs, op):
    rows = {r["control"]: r for r in planner.abrupt_accelerations(inputs, op)}
    out = {}
    for ch, (key, _, unit) in planner._PRIMARY.items():
        r = rows[ch]
        f = 1 / DEG if unit == "deg/s^2" else 1.0
        out[ch] = (r["lower_response"][key] * f, r["upper_response"][key] * f, r)
    return out


# ---------------------------------------------------------------------------------------------------------
# The comparison table: (id, section, quantity, report value, computed, unit, tolerance (abs), reason)
# ---------------------------------------------------------------------------------------------------------
GRAPH = "graphical reading of the report's figure"


def _rows(report, inputs, report_point):
    R = report
    v = lambda s, k: R[s][k].shown  # noqa: E731
    ab = _abrupt(inputs, report_point)
    v_t = inputs.true_airspeed
    thrust = lambda x: float(planner.tifs_aero.thrust(x * DEG, v_t, 0.0, inputs.tifs)) / LBF  # noqa: E731
    dt_max, dt_min = thrust(90) - thrust(66.3), thrust(34) - thrust(66.3)
    hm_sfs = planner.hinge_limits(inputs, "side_force_surface", qbar=inputs.dynamic_pressure, alpha=0.68 * DEG)[1]
    sr = planner.steady_roll(inputs, report_point)
    dc = 0.1 * report_point.lift_coefficient
    sy5 = planner.sinusoid_requirement(
        inputs, dataclasses.replace(report_point, alpha=5 * DEG), "side_force_surface", dc, 1.0
    )
    sz = planner.sinusoid_requirement(inputs, report_point, "direct_lift_flap", dc, 1.0)
    qs_w = inputs.dynamic_pressure * inputs.tifs.wing_area / inputs.tifs.weight
    sfs = ab["side_force_surface"][2]  # the SFS moved from trim to its available limit at the report's trim
    side_force = lambda ctl: planner.coefficients(  # noqa: E731
        inputs.tifs, ctl, tas=v_t, altitude=0.0, alpha=report_point.alpha
    )["C_Y"]
    cy_stall = float(
        side_force({**report_point.controls, "side_force_surface": sfs["upper"]}) - side_force(report_point.controls)
    )
    ms = R["mismatch_steady"]
    rows = [
        # 3.3.1
        (
            "3.3.1 model C_L,m,trim: intercept",
            1.38,
            v("speed_and_alpha", "model_line_intercept"),
            "",
            0.005,
            "1.47 - .015 x 6.2 = 1.377: the report rounds",
        ),
        ("3.3.1 model C_L,m,trim: slope /deg", 0.126, v("speed_and_alpha", "model_line_slope"), "1/deg", 0.0005, ""),
        (
            "3.3.1 C_L,TIFS,trim: intercept",
            0.435,
            v("speed_and_alpha", "tifs_line_intercept"),
            "",
            0.002,
            "(W/S)/(W/S)_m = .3149 exact, .3156 with the report's 56.5/179.0; and 1.377 vs 1.38",
        ),
        ("3.3.1 C_L,TIFS,trim: slope /deg", 0.0398, v("speed_and_alpha", "tifs_line_slope"), "1/deg", 0.0002, ""),
        ("3.3.1 alpha_min [deg]", -2.4, v("speed_and_alpha", "alpha_min"), "deg", 0.1, GRAPH + " 3.2"),
        ("3.3.1 alpha_max [deg]", 9.4, v("speed_and_alpha", "alpha_max"), "deg", 0.1, GRAPH + " 3.2"),
        (
            "3.3.1 V_e,min [kt]",
            145.0,
            v("speed_and_alpha", "ve_min"),
            "kt",
            1.5,
            GRAPH + " 3.2, then (295 W/S/C_L)^1/2",
        ),
        ("3.3.1 V_e,max [kt]", 222.0, v("speed_and_alpha", "ve_max"), "kt", 1.5, GRAPH + " 3.2"),
        # 3.3.2
        (
            "3.3.2 C_L,trim on the glide slope",
            0.458,
            v("flight_path", "approach_lift_coefficient"),
            "",
            0.0069,
            "W/(q-bar S) = 56.52/122.2 = .4625; the report's .458 needs q-bar = 123.4 psf (1.5 %)",
        ),
        (
            "3.3.2 C_D on the glide slope",
            0.0654,
            v("flight_path", "approach_drag_coefficient"),
            "",
            0.0013,
            "(3.13) at delta_z 8.0 (the report's 9) and C_L .4625: 2 %",
        ),
        (
            "3.3.2 T/(q-bar S)",
            0.0414,
            v("flight_path", "thrust_coefficient"),
            "",
            0.0012,
            "C_L tan gamma + C_D with the two values above: 3 %",
        ),
        ("3.3.2 T_m/(q-bar_m S_m)", 0.125, v("flight_path", "thrust_coefficient_model"), "", 0.0025, "2 % (rounding)"),
        # 3.3.3
        (
            "3.3.3 C_Y,m,trim per beta_m",
            -0.0053,
            v("trim_sideslip", "model_side_force_slope"),
            "1/deg",
            0.00025,
            "the report's delta_a = -.149 beta has the wrong sign (its own equations give +.149 and delta_r = 2.47 "
            "beta, not 2.6: test_model_sideslip_closed_form)",
        ),
        (
            "3.3.3 C_Y,TIFS per beta (3.27)",
            -0.0017,
            v("trim_sideslip", "required_side_force_slope"),
            "1/deg",
            0.00005,
            "rounding",
        ),
        (
            "3.3.3 |beta|_trim, SFS stall, Figure 3.3 (alpha 5 deg) [deg]",
            9.4,
            v("trim_sideslip", "beta[sfs_stall]_figure_alpha"),
            "deg",
            0.2,
            GRAPH + " 3.3",
        ),
        (
            "3.3.3 crab sideslip, Figure 3.3 read at C_Y = -.000723 beta [deg]",
            8.8,
            v("crosswind", "beta_thrust_sign_reversed[sfs_stall]_figure_alpha"),
            "deg",
            0.25,
            GRAPH + " 3.3; with the sign of (3.20) the planner gives 7.7 deg (test_explained_crosswind_sign)",
        ),
        (
            "3.3.3 crosswind at that sideslip [kt]",
            29.2,
            190 * v("crosswind", "beta_thrust_sign_reversed[sfs_stall]_figure_alpha") / 57.3,
            "kt",
            0.83,
            "the report's arithmetic 190 beta/57.3 (190 x 8.8/57.3 = 29.2) on the sideslip above; .25 deg of the "
            "figure reading is .83 kt (test_explained_crosswind_sign)",
        ),
        (
            "3.3.3 (sin mu_m)_max (3.30)",
            0.219,
            v("crosswind", "sin_mu_max_figure_alpha"),
            "",
            0.005,
            GRAPH + " 3.3 (C_Y,max,beta=0 = .0999 at alpha 5 deg)",
        ),
        ("3.3.3 mu_m,max [deg]", 12.7, v("crosswind", "mu_max_figure_alpha"), "deg", 0.3, "from the line above"),
        (
            "3.3.3 decrab bank mu_m / beta_m",
            0.304,
            v("crosswind", "model_bank_per_beta"),
            "",
            0.006,
            "2 %: the report's C_Y,m = -.0053 beta",
        ),
        (
            "3.3.3 model bank for an 8.8 deg decrab [deg]",
            2.7,
            8.8 * v("crosswind", "model_bank_per_beta"),
            "deg",
            0.1,
            "the ratio above times 8.8",
        ),
        # 3.4
        ("3.4 model alpha_m,trim = theta_m at 380 kt [deg]", 1.4, v("mismatch_steady", "model_alpha"), "deg", 0.05, ""),
        ("3.4 model C_L,m,trim at 380 kt", 0.366, v("mismatch_steady", "model_lift_coefficient"), "", 0.001, ""),
        ("3.4 alpha_min (delta_z = 35 deg) [deg]", -1.8, v("mismatch_steady", "alpha_min"), "deg", 0.2, GRAPH + " 3.2"),
        (
            "3.4 |beta|_max, Figure 3.3, C_Y = 0 [deg]",
            8.2,
            v("mismatch_steady", "beta[sfs_stall]_figure_alpha"),
            "deg",
            0.15,
            GRAPH + " 3.3 (SFS stall; the fin ellipse, which 3.4 does not apply, gives 7.6)",
        ),
        (
            "3.4 |Delta chi_m|_max [deg]",
            8.2,
            v("mismatch_steady", "beta[sfs_stall]_figure_alpha") / ms["speed_factor"].value,
            "deg",
            0.15,
            "(3.43) with the beta above",
        ),
        (
            "3.4 Delta gamma_max [deg]",
            1.8,
            v("mismatch_steady", "gamma_m_max_report_form"),
            "deg",
            0.2,
            "the report's -alpha_min; with the increment it is 3.1",
        ),
        # 4.4.1 at the report's trim point
        ("4.4.1 Delta T_max [lb]", 4800.0, dt_max, "lb", 50.0, "(3.21) as reconstructed, at delta_T,trim = 66.3 deg"),
        ("4.4.1 Delta T_min [lb]", -6600.0, dt_min, "lb", 50.0, "as above"),
        ("4.4.1 Delta n_x,min [g]", -0.13, ab["throttle"][0], "g", 0.005, "rounding"),
        ("4.4.1 Delta n_x,max [g]", 0.09, ab["throttle"][1], "g", 0.005, "rounding"),
        (
            "4.4.1 SFS hinge-moment limit [deg]",
            26.2,
            hm_sfs / DEG,
            "deg",
            0.05,
            "3200/122.2 (the text's '127.3' is not the divisor: 3200/127.3 = 25.1)",
        ),
        (
            "4.4.1 Delta C_Y,max (SFS stall, alpha .68)",
            0.103,
            cy_stall,
            "",
            0.0015,
            "(3.22) at the SFS's available limit (stall, 21.1 deg to the flow); the report prints 3 figures",
        ),
        ("4.4.1 Delta n_y,max [g]", 0.22, ab["side_force_surface"][1], "g", 0.01, "rounding"),
        (
            "4.4.1 Delta n_z at delta_z = +35 [g]",
            -0.526,
            ab["direct_lift_flap"][1],
            "g",
            0.008,
            "1.5 %: the report's C_L,trim .458 (q-bar S/W 1 % higher)",
        ),
        ("4.4.1 Delta n_z at delta_z = -35 [g]", 1.44, ab["direct_lift_flap"][0], "g", 0.022, "1.5 %, as above"),
        (
            "4.4.1 aileron hinge-moment limit [deg]",
            17.4,
            ab["aileron"][2]["upper"] / DEG,
            "deg",
            0.1,
            "2230/(q-bar (1 + 2 alpha/30)) = 17.46",
        ),
        ("4.4.1 p-dot [deg/s^2]", 75.0, abs(ab["aileron"][0]), "deg/s^2", 0.75, "1 % (rounding)"),
        (
            "4.4.1 q-dot [deg/s^2]",
            20.8,
            abs(ab["elevator"][0]),
            "deg/s^2",
            0.21,
            "632/q-bar = 5.17 deg (the report's 5.2)",
        ),
        ("4.4.1 r-dot [deg/s^2]", 27.4, abs(ab["rudder"][0]), "deg/s^2", 0.27, "1 %"),
        # 4.4.2
        (
            "4.4.2 steady roll rate (4.23) [deg/s]",
            17.9,
            abs(sr["p_approx_upper"]) / DEG,
            "deg/s",
            0.27,
            "1.5 %: (4.24) with the rounded 29 q-bar^1/2 and .023",
        ),
        (
            "4.4.2 steady roll rate, C_Y = C_l = C_n = 0 [deg/s]",
            17.9,
            min(abs(sr["p_upper"]), abs(sr["p_lower"])) / DEG,
            "deg/s",
            0.27,
            "the slower direction: the rudder that trims (4.17)'s thrust term rolls with .0005 delta_r",
        ),
        # 4.4.3
        ("4.4.3 model pull-up line: intercept", 1.38, v("normal_acceleration", "model_line_intercept"), "", 0.005, ""),
        (
            "4.4.3 model pull-up line: slope /deg",
            0.128,
            v("normal_acceleration", "model_line_slope"),
            "1/deg",
            0.0005,
            "",
        ),
        (
            "4.4.3 TIFS line: intercept",
            0.435,
            v("normal_acceleration", "tifs_line_intercept"),
            "",
            0.002,
            "W/S rounding",
        ),
        ("4.4.3 TIFS line: slope /deg", 0.0404, v("normal_acceleration", "tifs_line_slope"), "1/deg", 0.0002, ""),
        (
            "4.4.3 -n_z,min (DLF) [g]",
            0.7,
            v("normal_acceleration", "load_factor[dlf_operational]_lower"),
            "g",
            0.05,
            GRAPH + " 4.4, drawn for 196 kt; the aft-fuselage line (3.17), not applied there, governs at .73",
        ),
        (
            "4.4.3 -n_z,max (DLF) [g]",
            1.85,
            v("normal_acceleration", "load_factor[dlf_operational]_upper"),
            "g",
            0.05,
            GRAPH + " 4.4 (196 kt)",
        ),
        # 4.4.4
        ("4.4.4 Delta C for .1 g", 0.0458, dc, "", 0.0007, "C_L,trim .4625 vs the report's .458"),
        (
            "4.4.4 delta_y peak for .1 g [deg]",
            7.0,
            sy5["upper"] / DEG,
            "deg",
            0.3,
            "(3.22) at the Figure 3.3 alpha of 5 deg; 6.5 deg at the trim alpha",
        ),
        ("4.4.4 delta_z highest for +-.1 g from 9 deg [deg]", 14.0, sz["upper"] / DEG, "deg", 0.5, "rounding"),
        ("4.4.4 peak delta_y rate at 1 Hz [deg/s]", 44.0, sy5["peak_rate"] / DEG, "deg/s", 1.0, "2 pi x 7"),
        (
            "4.4.4 peak delta_z rate at 1 Hz [deg/s]",
            31.0,
            sz["peak_rate"] / DEG,
            "deg/s",
            1.5,
            "'approximate since delta_z will not be sinusoidal': the planner inverts (3.12) exactly",
        ),
        ("4.4.4 Rice N_0 [1/s] (Memo 130)", 1.65, v("rice", "n0[reference]"), "1/s", 0.0165, "1 %"),
        (
            "4.4.4 sigma_rate / sigma_wg [deg/s per ft/s]",
            1.50,
            v("rice", "sigma_rate_per_fps[reference]"),
            "deg/s per ft/s",
            0.015,
            "1 % (test_turbulence.py)",
        ),
        (
            "4.4.4 time between 60 deg/s exceedances [h]",
            22.2,
            v("rice", "time_between[reference][60]") / 3600,
            "h",
            3.0,
            "13.5 %: exp(-12.5) amplifies the rounding of sigma (test_turbulence.py)",
        ),
        (
            "4.4.4 time between 40 deg/s exceedances [s]",
            76.0,
            v("rice", "time_between[reference][40]"),
            "s",
            5.0,
            "6.6 % (test_turbulence.py)",
        ),
        # 4.5.2
        ("4.5.2 model C_L,m = a + b alpha: a (4.50)", 0.187, v("pull_up", "model_line_intercept"), "", 0.001, ""),
        ("4.5.2 model: b /deg", 0.128, v("pull_up", "model_line_slope"), "1/deg", 0.0005, ""),
        ("4.5.2 C_L / C_L,m (4.48)", 1.26, v("pull_up", "lift_ratio"), "", 0.005, ""),
        ("4.5.2 TIFS line: a", 0.236, v("pull_up", "tifs_line_intercept"), "", 0.002, ""),
        ("4.5.2 TIFS line: b /deg", 0.161, v("pull_up", "tifs_line_slope"), "1/deg", 0.001, ""),
        ("4.5.2 model alpha_m at 1.1 g [deg]", 1.7, v("pull_up", "model_alpha"), "deg", 0.05, ""),
        ("4.5.2 TIFS C_L at 1.1 g", 0.507, v("pull_up", "tifs_lift"), "", 0.003, "1.26 x .402 vs 1.1 x .4625"),
        ("4.5.2 TIFS alpha at delta_z = 35 [deg]", -1.2, v("pull_up", "tifs_alpha_limit"), "deg", 0.05, ""),
        ("4.5.2 gamma_m,max [deg]", 2.9, v("pull_up", "gamma_m_max"), "deg", 0.05, ""),
        ("4.5.2 seconds of sustained pull-up", 10.0, v("pull_up", "duration"), "s", 0.5, "'about 10 seconds'"),
        # 4.5.3
        (
            "4.5.3 chi_m,max, SFS stall, 1.1 g [deg]",
            9.0,
            v("level_turn", "chi_m_max_sfs_stall_figure_alpha"),
            "deg",
            0.3,
            "8.2 x 1.1 = 9.0 rounded; Figure 3.3 at alpha 5 deg as in 3.4",
        ),
        ("4.5.3 cot phi_m", 2.2, 1 / math.tan(R["level_turn"]["bank"].value), "", 0.03, "1/sqrt(1.1^2 - 1) = 2.18"),
        ("4.5.3 (beta - beta_m)_max [deg]", 6.4, v("level_turn", "beta_difference_max"), "deg", 0.1, ""),
        ("4.5.3 chi_m,max, DLF limit [deg]", 7.0, v("level_turn", "chi_m_max_dlf"), "deg", 0.1, ""),
        ("4.5.3 seconds in the turn", 5.0, v("level_turn", "duration"), "s", 0.5, "'about 5 seconds'"),
    ]
    del qs_w
    return rows


@pytest.fixture(scope="module")
def table(report, inputs, report_point):
    return _rows(report, inputs, report_point)


N_ROWS = 72  # rows of the table (kept in step with _rows by test_table_is_complete)


def test_table_is_complete(table):
    assert len(table) == N_ROWS


def test_print_comparison_table(table, report):
    """The full comparison: report value, computed value, difference, tolerance, reason (run with -s)."""
    print("\nAFFDL-TR-72-39 worked examples vs tifs plan (Table 3.1 bomber, 190 KEAS, sea level):")
    print(f"  {'quantity':66s} {'report':>9s} {'computed':>10s} {'diff':>9s} {'tol':>7s}  reason")
    for name, pub, comp, _unit, tol, why in table:
        print(f"  {name:66s} {pub:9.4g} {comp:10.4g} {comp - pub:+9.3g} {tol:7.3g}  {why}")
    print("\n6-DOF trims (what the TIFS does with its elevator lift and thrust terms):")
    for s, k in (
        ("speed_and_alpha", "ve_min_trim"),
        ("speed_and_alpha", "ve_max_trim"),
        ("speed_and_alpha", "delta_z_trim_6dof"),
        ("trim_sideslip", "beta_max_trim"),
        ("mismatch_steady", "delta_z_trim_6dof"),
        ("mismatch_steady", "alpha_min_trim"),
        ("mismatch_steady", "alpha_max_trim"),
        ("pull_up", "gamma_m_max_trim"),
        ("normal_acceleration", "load_factor_min_trim"),
        ("normal_acceleration", "load_factor_max_trim"),
        ("steady_roll", "roll_rate_trim"),
    ):
        it = report[s][k]
        print(f"  {it.label:66s} {it.shown:10.4g} {it.unit:6s} {planner.limit_label(it.limit) if it.limit else ''}")


@pytest.mark.parametrize("i", range(N_ROWS))
def test_worked_example(table, i):
    name, published, computed, _unit, tol, why = table[i]
    assert math.isfinite(computed), name
    assert abs(computed - published) <= tol, f"{name}: report {published}, computed {computed:.5g} ({why})"


# ---------------------------------------------------------------------------------------------------------
# Known discrepancies: the computed value pinned at the tolerance a reproduction has, the report's beside it,
# and the test that explains the difference from the report's own numbers
# ---------------------------------------------------------------------------------------------------------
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


def test_governing_limits_are_the_reports(report):
    """The limits the report names: 3.3.1 'the aft fuselage structure at the high-speed end and the operational
    limit of 1.15 V at the low-speed end'; 3.3.3 'the structural limit governs'; 3.4 alpha_min 'determined by
    delta_z = 35', alpha_max 'by the buffet boundary'; 4.5.2 delta_z,limit = 35; 4.5.3 the DLF governs."""
    sa = report["speed_and_alpha"]
    assert sa["alpha_min"].limit == sa["ve_max"].limit == "aft_fuselage"
    assert sa["alpha_max"].limit == sa["ve_min"].limit == "min_speed"
    assert sa["ve_max_trim"].limit == "aft_fuselage" and sa["ve_min_trim"].limit == "min_speed"
    assert report["trim_sideslip"]["beta_max"].limit == "vertical_tail"
    assert report["trim_sideslip"]["beta_max_trim"].limit == "vertical_tail"
    ms = report["mismatch_steady"]
    assert ms["alpha_min"].limit == "dlf_operational" and ms["alpha_max"].limit == "buffet"
    assert report["pull_up"]["tifs_alpha_limit"].limit == "dlf_operational"
    assert report["level_turn"]["chi_m_max"].limit == "dlf_operational"
    ab = report["abrupt"]
    assert ab["n_y_upper"].limit == "sfs_stall"  # "past the stall angle of the surface"
    assert ab["p_dot_lower"].limit == "hinge_moment.aileron" and ab["r_dot_lower"].limit == "hinge_moment.rudder"
    assert ab["n_z_lower"].limit == "dlf_operational"  # "full surface deflection is available"
    st = report["structural"]
    assert st["delta_y_rate_margin"].value < 1 and st["delta_z_rate_margin"].value < 1  # "below the rate limits"


# ---------------------------------------------------------------------------------------------------------
# The reasons, computed
# ---------------------------------------------------------------------------------------------------------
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


# ---------------------------------------------------------------------------------------------------------
# The pieces, against closed forms
# ---------------------------------------------------------------------------------------------------------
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


# ---------------------------------------------------------------------------------------------------------
# Simulation in the loop (core/sim/batch.py)
# ---------------------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_monte_carlo_beside_rice(inputs, report):
    """Section 4.4.4: the DLF rate of the closed loop in canned Dryden turbulence (the model's gust, velocity
    matched: (4.36), (4.37)) measured by a vectorized ensemble of the batch simulator, beside Rice's equation.

    The law commands the flap position that makes the lift increment (the (3.12) shape), so the flap's rate is
    the Gaussian lift demand over the local lift slope: 1.1 per 30 deg at the 4.9-deg trim, 2.3 at 0 deg, 0.8
    at 15 deg. The rate is not Gaussian (kurtosis 4.2 measured; 3.0 with the linear law): fewer small
    exceedances, four times the 40 deg/s ones that (4.37) with a linear flap predicts. Rice's level-crossing
    integral through the (3.12) shape (``shaped_flap_rate``) gives the rate sigma within 10 % and, at the levels
    from 2 sigma up to the design-load rate, a count inside the measured count's 99 % Poisson interval (exact,
    Garwood), where the linear (4.37) lies below it. Below 2 sigma the closed loop's count is lower than either
    prediction: its flap wanders about 10 deg rms against (4.37)'s 4.5 deg (the law follows the model's motion,
    not only the gust lift), so the shape slows it more often; both predictions bound it from above."""
    mc = planner.monte_carlo(inputs, report, ensemble=8, duration=8.0)
    print("\n" + "\n".join(mc["summary"]))
    rows = [r for r in mc["tables"][0]["rows"] if r[0] == "direct_lift_flap"]
    for r in rows:
        print(
            f"  level {r[1]:6.2f} deg/s: {r[2]:5d} counts, {r[3]:.4g}/s [{r[4]:.3g}, {r[5]:.3g}], "
            f"Rice {r[6]:.4g}/s, through (3.12) {r[8]:.4g}/s"
        )
    assert mc["exposure_s"] >= 0.5 * 8 * 8.0
    case = report["rice"].data["cases"][0]
    sigma_meas = float(mc["summary"][0].split("sigma_rate ")[1].split(" ")[0]) * DEG
    sigma_shaped = float(mc["summary"][0].split("(3.12) flap: sigma_rate ")[1].split(" ")[0]) * DEG
    assert sigma_shaped > 1.05 * case["sigma"]  # the shape adds rate: the (3.12) slope varies over the travel
    assert sigma_meas == pytest.approx(sigma_shaped, rel=0.10)
    design_load = inputs.servos.hydraulic["direct_lift_flap"].rate_design_load / DEG
    checked = 0
    for _, level, k, _, _, _, rice, _, shaped in rows:
        lo, hi = planner._poisson_interval(k, mc["exposure_s"], 0.99)
        if level < 2.0 * case["sigma"] / DEG:
            assert k / mc["exposure_s"] <= min(rice, shaped) * 1.05, f"{level:.1f} deg/s"
        elif level <= design_load + 1e-9:
            assert lo <= shaped <= hi, f"{level:.1f} deg/s: shaped Rice {shaped:.3g} outside [{lo:.3g}, {hi:.3g}]"
            checked += 1
        if 2.5 * case["sigma"] / DEG < level <= design_load + 1e-9:
            assert rice < lo, f"{level:.1f} deg/s: the linear (4.37) {rice:.3g} inside [{lo:.3g}, {hi:.3g}]"
    assert checked >= 2


@pytest.mark.slow
def test_verify_flies_the_edges(inputs, report):
    """--verify: just beyond the high-speed edge the safety trip refuses engagement on the predicted check
    (limits.aft_fuselage, 3.17); beyond the abrupt elevator step (4.22, the DLF's room measured as lift through
    the (3.12) shape) it trips on the check of the predicted limit (the elevator hinge moment, cmd.elevator);
    inside the low-speed edge the loop engages and does not trip; the 1.15 V_s edge is reported as unmonitored.
    The step is flown as the shortest ramp that keeps the planned DLF command under the command-rate monitor,
    so that no run trips on that monitor. Just inside the largest step the closed loop's commands overshoot the
    instantaneous (4.22) requirement (it trips too): that is measured and reported."""
    v = planner.verify(inputs, report, duration=3.0)
    print("\n" + "\n".join(v["summary"]))
    by = {(c["edge"], c["where"]): c for c in v["cases"]}
    assert by[("ve_max_trim", "beyond")]["agrees"] is True
    assert "limits.aft_fuselage" in by[("ve_max_trim", "beyond")]["reached"]
    assert by[("ve_min_trim", "inside")]["agrees"] is True
    assert by[("ve_min_trim", "beyond")]["agrees"] is None  # 1.15 V_s: no safety monitor
    step = by[("largest_elevator_step", "beyond")]
    assert step["limit"] == report["cg_offset"]["largest_elevator_step"].limit
    assert step["agrees"] is True and step["trip_signal"] in step["safety_checks"]
    rate = inputs.command_rate_max["direct_lift_flap"]
    for where in ("inside", "beyond"):
        run = by[("largest_elevator_step", where)]
        assert "rate monitor" not in run.get("trip_message", "")
        assert 0 < run["ramp"] <= 0.1 and abs(run["predicted_increment.direct_lift_flap"]) / run["ramp"] < rate
    inside = by[("largest_elevator_step", "inside")]
    ratio = inside["peak_command_increment.direct_lift_flap"] / inside["predicted_increment.direct_lift_flap"]
    assert 0.9 < ratio < 1.4  # the (4.22) requirement, with the law's overshoot
