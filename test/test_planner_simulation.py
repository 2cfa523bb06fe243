"""The planner's simulation in the loop (core/planner/simulation.py, verification.py): the Monte Carlo ensemble
beside Rice's exceedance rates (Section 4.4.4) and ``--verify`` flying the predicted edges (core/sim/batch.py)."""

from __future__ import annotations

import planner_case
import pytest

from tifs_vss.core import planner
from tifs_vss.core.contract.units import DEG

# the shared plan's fixtures, found by pytest under these names
inputs, report = planner_case.inputs, planner_case.report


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
