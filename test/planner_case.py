"""The planner's worked case for its tests: the Table 3.1 bomber simulated at 190 KEAS at sea level (AFFDL-TR-72-39
Section 3.3), its plan computed once per test session and shared by the test_planner_* modules as fixtures."""

from __future__ import annotations

import functools

import pytest

from tifs_vss.core import planner
from tifs_vss.core.contract.units import DEG

MODEL = "models/bomber_table_3_1.yaml"
CONDITION = "conditions/section_3_3_190kt_sea_level.yaml"
GRAPH = "graphical reading of the report's figure"


@functools.cache
def _inputs() -> planner.PlanInputs:
    return planner.PlanInputs.load(MODEL, CONDITION)


@functools.cache
def _plan() -> planner.PlanReport:
    return planner.plan(_inputs())


@pytest.fixture(scope="module")
def inputs():
    return _inputs()


@pytest.fixture(scope="module")
def report(inputs):
    """The whole plan, both methods (about 20 s on one core: the 6-DOF trim sweeps), once per session."""
    return _plan()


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
