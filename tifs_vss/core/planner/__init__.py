"""The capability planner: over what envelope can the TIFS simulate a model aircraft (AFFDL-TR-72-39, Sections III
and IV). One module per report section or job; this package runs them (:func:`plan`) and re-exports their API."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..contract.units import DEG, FT, KT
from ..physics import tifs_aero as tifs_aero
from ..physics import trim
from .aero import coefficients, dlf_for_lift, eas_from_lift, lateral_trim, pitch_trim, throttle_for_thrust
from .dynamic import _PRIMARY as _PRIMARY
from .dynamic import (
    _abrupt_section,
    _steady_roll_section,
    abrupt_accelerations,
    cg_offset,
    control_jacobian,
    normal_acceleration,
    responses,
    steady_roll,
)
from .edges import Edge, crossings, edge_from, find_edges
from .flight_path import approach_point, flight_path_point, flight_path_range
from .inputs import VSS_CHANNELS, PlanInputs
from .lift_range import lift_chart, speed_and_alpha_range
from .margins import available_range, dlf_lift_envelope, engage_margins, hinge_limits, lift_margins, trim_margins
from .mismatch import (
    MismatchCase,
    alpha_range_at_lift,
    alpha_range_trim,
    level_turn,
    mismatch_case,
    mismatch_steady,
    pull_up,
)
from .operating_points import (
    OperatingPoint,
    TrimSweep,
    initial_from,
    matched_trim,
    model_condition,
    report_operating_point,
    tifs_trim_at,
    trim_operating_point,
)
from .results import LIMIT_LABELS, Item, PlanReport, PlanSection, limit_label, to_display
from .rice import RiceCase, rice_case, rice_cases, rice_section, shaped_flap_rate
from .settings import FlightPathOption, PlanSettings, StructuralMode, load_settings
from .sideslip import (
    SideForcePoint,
    crosswind_limits,
    model_sideslip,
    required_side_force,
    side_force_curve,
    side_force_range,
    sideslip_controls,
    sideslip_margins,
    trim_sideslip_range,
)
from .simulation import MC_PIECE, monte_carlo, monte_carlo_scenario, one_to_one_condition, planned_scenario
from .simulation import _poisson_interval as _poisson_interval
from .structural_modes import servo_response, sinusoid_requirement, structural
from .verification import SAFETY_CHECKS, safety_checks_for, verify

__all__ = [
    "Edge",
    "FlightPathOption",
    "Item",
    "LIMIT_LABELS",
    "METHODS",
    "MismatchCase",
    "OperatingPoint",
    "PlanInputs",
    "PlanReport",
    "PlanSection",
    "PlanSettings",
    "RiceCase",
    "SAFETY_CHECKS",
    "SECTIONS",
    "SideForcePoint",
    "StructuralMode",
    "TrimSweep",
    "VSS_CHANNELS",
    "abrupt_accelerations",
    "alpha_range_at_lift",
    "alpha_range_trim",
    "approach_point",
    "available_range",
    "cg_offset",
    "coefficients",
    "control_jacobian",
    "crossings",
    "crosswind_limits",
    "dlf_for_lift",
    "dlf_lift_envelope",
    "eas_from_lift",
    "edge_from",
    "engage_margins",
    "find_edges",
    "flight_path_point",
    "flight_path_range",
    "hinge_limits",
    "initial_from",
    "lateral_trim",
    "level_turn",
    "lift_chart",
    "lift_margins",
    "limit_label",
    "load_settings",
    "matched_trim",
    "mismatch_case",
    "mismatch_steady",
    "model_condition",
    "model_sideslip",
    "MC_PIECE",
    "monte_carlo",
    "monte_carlo_scenario",
    "normal_acceleration",
    "one_to_one_condition",
    "pitch_trim",
    "plan",
    "planned_scenario",
    "pull_up",
    "report_operating_point",
    "required_side_force",
    "responses",
    "rice_case",
    "rice_cases",
    "rice_section",
    "safety_checks_for",
    "servo_response",
    "shaped_flap_rate",
    "side_force_curve",
    "side_force_range",
    "sideslip_controls",
    "sideslip_margins",
    "sinusoid_requirement",
    "speed_and_alpha_range",
    "steady_roll",
    "structural",
    "throttle_for_thrust",
    "tifs_trim_at",
    "to_display",
    "trim_margins",
    "trim_operating_point",
    "trim_sideslip_range",
    "verify",
]

METHODS = ("report", "trim")


SECTIONS = (
    "speed_and_alpha",
    "flight_path",
    "trim_sideslip",
    "crosswind",
    "mismatch_steady",
    "pull_up",
    "level_turn",
    "abrupt",
    "cg_offset",
    "steady_roll",
    "normal_acceleration",
    "structural",
    "rice",
)


def plan(
    inputs: PlanInputs,
    *,
    sections: Sequence[str] | None = None,
    with_trims: bool = True,
    progress: Callable[[str], None] | None = None,
) -> PlanReport:
    """Every analysis of Sections III and IV for ``inputs`` (or the chosen ``sections``). ``with_trims=False``
    leaves out the 6-DOF trim sweeps (the report's method only; several times faster). A section that fails
    (no trim at the condition, a model outside the fits) is kept with its error; the others still run. Each section
    is called through this package's namespace, so replacing one here (``planner.flight_path_range = f``) works."""
    wanted = tuple(sections or SECTIONS)
    unknown = [s for s in wanted if s not in SECTIONS]
    if unknown:
        raise ValueError(f"unknown plan sections {unknown}; known: {list(SECTIONS)}")
    out: dict[str, PlanSection] = {}
    warnings: list[str] = []
    cache: dict[str, Any] = {}

    def one_to_one_trim():
        if "trim" not in cache:
            cache["trim"] = matched_trim(inputs, inputs.equivalent_airspeed)
        return cache["trim"]

    def ops():
        if "ops" not in cache:
            lst = [report_operating_point(inputs)]
            if with_trims:
                lst.append(trim_operating_point(one_to_one_trim()[1]))
            cache["ops"] = lst
        return cache["ops"]

    builders: dict[str, Callable[[], PlanSection]] = {
        "speed_and_alpha": lambda: speed_and_alpha_range(inputs, with_trims=with_trims),
        "flight_path": lambda: flight_path_range(inputs),
        "trim_sideslip": lambda: trim_sideslip_range(inputs, with_trims=with_trims),
        "crosswind": lambda: crosswind_limits(inputs),
        "mismatch_steady": lambda: mismatch_steady(inputs, with_trims=with_trims),
        "pull_up": lambda: pull_up(inputs, with_trims=with_trims),
        "level_turn": lambda: level_turn(inputs, out.get("pull_up"), out.get("mismatch_steady")),
        "abrupt": lambda: _abrupt_section(inputs, ops()),
        "cg_offset": lambda: cg_offset(inputs, ops()[-1], one_to_one_trim()[0]),
        "steady_roll": lambda: _steady_roll_section(inputs, ops()),
        "normal_acceleration": lambda: normal_acceleration(inputs, with_trims=with_trims),
        "structural": lambda: structural(inputs, ops()),
        "rice": lambda: rice_section(inputs, ops()[-1]),
    }
    for key in SECTIONS:
        if key not in wanted:
            continue
        if progress:
            progress(key)
        try:
            out[key] = builders[key]()
        except (trim.TrimError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            sec = PlanSection(key, key.replace("_", " "), "")
            sec.error = f"{type(exc).__name__}: {exc}"
            out[key] = sec
            warnings.append(f"{key}: {sec.error}")
    summary = {
        "model": inputs.model.name,
        "mismatch_model": inputs.mismatch_model.name,
        "tifs": inputs.tifs.name,
        "condition": inputs.condition.name,
        "altitude_ft": inputs.altitude / FT,
        "equivalent_airspeed_kt": inputs.equivalent_airspeed / KT,
        "true_airspeed_kt": inputs.true_airspeed / KT,
        "gamma_deg": inputs.condition.gamma / DEG,
        "configuration": {
            "gear": inputs.configuration["gear"],
            "fowler_flap_deg": inputs.configuration["fowler_flap"] / DEG,
        },
        "wing_loading_ratio": inputs.wing_loading_ratio(),
        "files": dict(inputs.files),
        "methods": ["report", "trim"] if with_trims else ["report"],
    }
    if "trim" in cache:
        warnings.extend(f"one-to-one trim: {w}" for w in cache["trim"][0].warnings + cache["trim"][1].warnings)
    return PlanReport(summary, out, warnings)
