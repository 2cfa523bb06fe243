"""Section 3.3.1 and Figure 3.2: the range in V and alpha of one-to-one unaccelerated flight (report method and
6-DOF trims), the speeds at which the VSS can be engaged, and the lift-capability chart."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..contract.units import DEG, KT
from ..physics import limits, tifs_aero
from .aero import coefficients, dlf_for_lift, eas_from_lift, pitch_trim
from .edges import find_edges
from .inputs import _RHO0, PlanInputs
from .margins import engage_margins, lift_margins, trim_margins
from .operating_points import TrimSweep, _fit_line, _model_alpha_for_lift, matched_trim
from .results import PlanSection


def _report_lift_point(inputs: PlanInputs, alpha: float, *, tas: float, configuration, model=None, ratio=None):
    """The report's one-to-one point at ``alpha``: model pitch-trimmed C_L, TIFS C_L through W/S (3.11 without
    T_zW), the speed it flies at (1 g), the DLF of (3.12) and the margins."""
    m = model or inputs.model
    clm, dem = pitch_trim(m, alpha, tas=tas, altitude=inputs.altitude)
    cl = (ratio or inputs.wing_loading_ratio(m)) * clm
    ve = eas_from_lift(inputs.tifs, cl, gamma=inputs.condition.gamma)
    if not math.isfinite(ve):
        raise ValueError(f"no positive lift at alpha = {alpha / DEG:.2f} deg")
    v = inputs.tas(ve)
    dz = dlf_for_lift(inputs.tifs, cl, alpha=alpha, tas=v, altitude=inputs.altitude, controls=configuration)
    point = {"alpha": alpha, "C_L_model": clm, "elevator_model": dem, "C_L": cl, "ve": ve, "delta_z": dz}
    return point, lift_margins(inputs, alpha=alpha, delta_z=dz, lift_coefficient=cl, ve=ve, configuration=configuration)


def speed_and_alpha_range(inputs: PlanInputs, *, with_trims: bool = True) -> PlanSection:
    """Section 3.3.1: the range in V and alpha of one-to-one, unaccelerated flight.

    Report method: along the model's trim line C_L,m(alpha) (elevator trimming C_m), the TIFS lift C_L =
    (W/S)/(W/S)_m C_L,m (3.11) is produced with the DLF at the same alpha (3.12), at the speed V_e = (2 W cos
    gamma/(rho_0 S C_L))^1/2; the edges are where the first of (3.14)-(3.19) or 1.15 V_s is reached.
    Trim method: both airplanes trimmed in 6 DOF at each V_e, alpha matched (3.9)-(3.11) with the DLF.
    """
    sec = PlanSection("speed_and_alpha", "Range in V and alpha, one-to-one unaccelerated flight", "Section 3.3.1")
    _report_speed_range(inputs, sec)
    sec.notes.append(
        "Report method: T_zW and C_L_delta_e neglected (3.3.1, 'as suggested on page 40'); 6-DOF trims include "
        "the TIFS elevator's lift (.012/deg), which lowers the DLF needed and moves the aft-fuselage edge."
    )
    if inputs.condition.fixed:
        sec.notes.append("the condition's fixed controls are not used here: the DLF is solved to match alpha")
    if not with_trims:
        return sec
    _trim_speed_range(inputs, sec)
    return sec


def _report_speed_range(inputs: PlanInputs, sec: PlanSection) -> None:
    """The report-method half of :func:`speed_and_alpha_range`: alpha and V_e edges, the trim lines, Figure 3.2."""
    st = inputs.settings
    cfg = inputs.configuration
    ratio = inputs.wing_loading_ratio()
    tas0 = inputs.true_airspeed
    cl0 = inputs.tifs.weight * math.cos(inputs.condition.gamma) / (inputs.dynamic_pressure * inputs.tifs.wing_area)
    alpha0 = _model_alpha_for_lift(inputs, cl0 / ratio, tas=tas0)
    points: dict[float, dict] = {}

    def margins(a):
        p, mg = _report_lift_point(inputs, a, tas=tas0, configuration=cfg, ratio=ratio)
        points[a] = p
        return mg

    res = find_edges(margins, alpha0, alpha0 - 15 * DEG, alpha0 + 15 * DEG, 2 * st.sweep_points, xtol=1e-7)
    lo, hi = res["lower"], res["upper"]
    a_grid = np.linspace(lo.value, hi.value, 25) if lo.inside else np.array([alpha0 - DEG, alpha0 + DEG])
    clm = np.array([pitch_trim(inputs.model, a, tas=tas0, altitude=inputs.altitude)[0] for a in a_grid])
    am, bm = _fit_line(a_grid, clm)
    sec.add("W_S_ratio", "(W/S) / (W/S)_m", ratio, equation="(3.9)-(3.11)")
    sec.add("model_line_intercept", "model trim line C_L,m = a + b alpha: a", am, equation="3.3.1")
    sec.add("model_line_slope", "model trim line: b", bm, "1/deg", equation="3.3.1")
    sec.add("tifs_line_intercept", "TIFS line C_L,TIFS,trim = a + b alpha: a", ratio * am, equation="(3.11)")
    sec.add("tifs_line_slope", "TIFS line: b", ratio * bm, "1/deg", equation="(3.11)")
    sec.add("lift_coefficient", "C_L,TIFS at the condition (1 g)", cl0, equation="(3.11)")
    sec.add("alpha_trim", "alpha at the condition (report method)", alpha0, "deg")
    p0 = _report_lift_point(inputs, alpha0, tas=tas0, configuration=cfg, ratio=ratio)[0]
    sec.add(
        "delta_z_trim", "delta_z at the condition (report method, delta_e = 0)", p0["delta_z"], "deg", equation="(3.12)"
    )
    for name, e, vlabel in (("alpha_min", lo, "ve_max"), ("alpha_max", hi, "ve_min")):
        sec.add(
            name,
            f"{'lowest' if name == 'alpha_min' else 'highest'} alpha (report method)",
            e.value,
            "deg",
            limit=e.limit,
            equation="(3.14)-(3.19)",
        )
        ve = eas_from_lift(
            inputs.tifs,
            ratio * pitch_trim(inputs.model, e.value, tas=tas0, altitude=inputs.altitude)[0],
            gamma=inputs.condition.gamma,
        )
        sec.add(
            vlabel,
            f"{'highest' if vlabel == 've_max' else 'lowest'} V_e (report method)",
            ve,
            "kt",
            limit=e.limit,
            equation="V_e = (295 (W/S)/C_L)^1/2",
        )
    for side in ("lower", "upper"):
        for k, v in res[f"{side}_crossings"].items():
            sec.data.setdefault(f"report_{side}_crossings_deg", {})[k] = v / DEG
    sec.data["report_line"] = {"alpha_deg": (a_grid / DEG).tolist(), "C_L": (ratio * clm).tolist()}
    sec.data["figure_3_2"] = lift_chart(inputs, cfg)
    sec.data["report_points"] = [
        {
            "alpha_deg": a / DEG,
            "C_L": p["C_L"],
            "C_L_model": p["C_L_model"],
            "ve_kt": p["ve"] / KT,
            "delta_z_deg": p["delta_z"] / DEG,
        }
        for a, p in sorted(points.items())
    ]


def _trim_speed_range(inputs: PlanInputs, sec: PlanSection) -> None:
    """The 6-DOF half of :func:`speed_and_alpha_range`: matched trims along V_e, and where the VSS can be engaged."""
    st = inputs.settings
    ve0 = inputs.equivalent_airspeed
    # the six-degree-of-freedom trims along V_e
    trims = TrimSweep(lambda ve, near: matched_trim(inputs, ve, near=near))

    def trim_margins_at(ve):
        return trim_margins(inputs, trims(ve)[1])

    tres = find_edges(
        trim_margins_at,
        ve0,
        st.speed_min,
        st.speed_max,
        st.sweep_points // 2,
        xtol=0.01 * KT,
        stop_at_first=True,
        guess=(sec.items["ve_min"].value, sec.items["ve_max"].value),
    )
    tlo, thi = tres["lower"], tres["upper"]
    sec.add("ve_min_trim", "lowest V_e (6-DOF trims)", tlo.value, "kt", limit=tlo.limit)
    sec.add("ve_max_trim", "highest V_e (6-DOF trims)", thi.value, "kt", limit=thi.limit)
    for name, e in (("alpha_max_trim", tlo), ("alpha_min_trim", thi)):
        a = trims(e.value)[0].outputs["alpha"] if e.limit != "no_trim" else math.nan
        sec.add(
            name,
            f"alpha at {'lowest' if name == 'alpha_max_trim' else 'highest'} V_e (6-DOF trims)",
            a,
            "deg",
            limit=e.limit,
        )
    if ve0 in trims.done:
        mt, tt = trims(ve0)
        sec.add("delta_z_trim_6dof", "delta_z at the condition (6-DOF trim)", tt.controls["direct_lift_flap"], "deg")
        sec.add("elevator_trim_6dof", "TIFS elevator at the condition (6-DOF trim)", tt.controls["elevator"], "deg")
        sec.add("alpha_trim_6dof", "alpha at the condition (6-DOF trim)", tt.outputs["alpha"], "deg")
        sec.data["trim_at_condition"] = {"model": mt.to_dict(), "tifs": tt.to_dict()}
        em = engage_margins(inputs, tt)
        for k, v in em.items():
            sec.add(
                f"{k}_fraction",
                f"{k.partition('.')[2]} |hinge moment| / limit at the condition",
                inputs.engage_hinge_moment_fraction - v,
                equation="engage condition (Section VIII)",
            )
        # where the TIFS can still be engaged (the hinge-moment engage condition at the trim): a narrower range
        # than it can be flown in once engaged, since the report's range is flown from an engaged trim
        eres = find_edges(
            lambda ve: engage_margins(inputs, trims(ve)[1]),
            ve0,
            tlo.value,
            thi.value,
            8,
            xtol=0.01 * KT,
            stop_at_first=True,
        )
        for name, e in (("ve_min_engage", eres["lower"]), ("ve_max_engage", eres["upper"])):
            sec.add(
                name,
                f"{'lowest' if 'min' in name else 'highest'} V_e at which the VSS can be engaged",
                e.value,
                "kt",
                limit=e.limit if e.limit != "search_end" else "",
            )
    sec.data["trim_points"] = [
        {
            "ve_kt": ve / KT,
            "alpha_deg": mt.outputs["alpha"] / DEG,
            "C_L": tt.coefficients["C_L"],
            "delta_z_deg": tt.controls["direct_lift_flap"] / DEG,
            "elevator_deg": tt.controls["elevator"] / DEG,
            "throttle_deg": tt.controls["throttle"] / DEG,
            "margins": trim_margins(inputs, tt),
        }
        for ve, (mt, tt) in sorted(trims.done.items())
    ]


def lift_chart(inputs: PlanInputs, configuration: Mapping[str, float] | None = None) -> dict[str, Any]:
    """The curves of a Figure 3.2-style lift-capability chart (delta_e = 0, the condition's gear and Fowler flap):
    C_L(alpha) of (3.12) for DLF deflections every 5 deg, and the limits (3.14)-(3.18) and 1.15 V_s drawn in the
    (alpha, C_L) plane, each parametrized by delta_z over the operational range. Angles in deg."""
    cfg = dict(inputs.configuration if configuration is None else configuration)
    t, v, h = inputs.tifs, inputs.true_airspeed, inputs.altitude
    alphas = np.linspace(-6.0, 14.0, 41) * DEG
    lines = {}
    for dz_deg in range(-35, 40, 5):
        c = coefficients(t, {**cfg, "direct_lift_flap": dz_deg * DEG}, tas=v, altitude=h, alpha=alphas)["C_L"]
        lines[str(dz_deg)] = {"alpha_deg": (alphas / DEG).tolist(), "C_L": np.asarray(c).tolist()}
    dz = np.linspace(-limits.DLF_OPERATIONAL_LIMIT, limits.DLF_OPERATIONAL_LIMIT, 71)
    c0 = np.asarray(coefficients(t, {**cfg, "direct_lift_flap": dz}, tas=v, altitude=h, alpha=0.0)["C_L"])
    c1 = np.asarray(coefficients(t, {**cfg, "direct_lift_flap": dz}, tas=v, altitude=h, alpha=DEG)["C_L"])
    slope = (c1 - c0) / DEG  # (3.12) is linear in alpha

    def at_alpha(a):
        return {"alpha_deg": (np.asarray(a) / DEG).tolist(), "C_L": (c0 + slope * np.asarray(a)).tolist()}

    def at_lift(cl):
        return {"alpha_deg": (((np.asarray(cl) - c0) / slope) / DEG).tolist(), "C_L": np.asarray(cl).tolist()}

    fowler = cfg.get("fowler_flap", 0.0)
    cl_stall = np.asarray(tifs_aero.stall_lift_coefficient(dz, fowler, 0.0, t))
    bounds = {
        "stall": at_alpha(np.asarray(limits.stall_angle_of_attack(dz))),
        "buffet": at_alpha(np.asarray(limits.buffet_angle_of_attack(dz))),
        "aft_fuselage": at_lift(np.asarray(limits.aft_fuselage_min_lift_coefficient(dz))),
        "min_speed": at_lift(cl_stall / limits.MIN_SPEED_OVER_STALL_SPEED**2),
    }
    q_max = 0.5 * _RHO0 * limits.MAX_EQUIVALENT_AIRSPEED**2
    return {
        "dlf_lines": lines,
        "bounds": bounds,
        "max_speed_lift_coefficient": t.weight / (q_max * t.wing_area),
        "configuration": cfg,
    }
