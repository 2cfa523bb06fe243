"""Section 3.3.2 and Figure 3.4: the range in flight-path angle (3.23) of each TIFS configuration against the
model's, the approach on the glide slope, and the speed up to which a full-throttle go-around is matched.
The report's "T_MAX = 50,000 lb" is its own formula's 60,000 lb (docs/planner.md, Reconstructions)."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy import optimize

from ..physics import limits, tifs_aero
from .aero import coefficients, dlf_for_lift, pitch_trim, throttle_for_thrust
from .inputs import _RHO0, PlanInputs
from .operating_points import _model_alpha_for_lift
from .results import PlanSection


def _gamma_from_thrust(thrust_coefficient: float, drag_coefficient: float, lift_coefficient: float) -> float:
    """(3.23): tan gamma = (T/(q-bar S) - C_D) / C_L."""
    return math.atan2(thrust_coefficient - drag_coefficient, lift_coefficient)


def flight_path_point(inputs: PlanInputs, ve: float, configuration: Mapping[str, float]) -> dict[str, float]:
    """The TIFS and model flight-path range at one speed (3.23): the model pitch-trimmed at its lift, the TIFS at
    the model's alpha with the DLF of (3.12), thrust at the ends of each throttle's travel."""
    h, v = inputs.altitude, inputs.tas(ve)
    q = 0.5 * _RHO0 * ve**2
    m, t = inputs.model, inputs.tifs
    clm = m.weight / (q * m.wing_area)
    alpha = _model_alpha_for_lift(inputs, clm, tas=v)
    _, dem = pitch_trim(m, alpha, tas=v, altitude=h)
    cm = coefficients(m, {"elevator": dem}, tas=v, altitude=h, alpha=alpha)
    cl = t.weight / (q * t.wing_area)
    dz = dlf_for_lift(t, cl, alpha=alpha, tas=v, altitude=h, controls=configuration)
    ct = coefficients(t, {**configuration, "direct_lift_flap": dz}, tas=v, altitude=h, alpha=alpha)
    out = {
        "ve": ve,
        "alpha": alpha,
        "delta_z": dz,
        "C_L": cl,
        "C_D": ct["C_D"],
        "C_L_model": clm,
        "C_D_model": cm["C_D"],
    }
    for who, ac, cd, c_l in (("tifs", t, ct["C_D"], cl), ("model", m, cm["C_D"], clm)):
        lo, hi = ac.controls["throttle"].travel
        for end, thr in (("min", lo), ("max", hi)):
            tq = float(tifs_aero.thrust(thr, v, h, ac)) / (q * ac.wing_area)
            out[f"gamma_{who}_{end}"] = _gamma_from_thrust(tq, cd, c_l)
            out[f"thrust_coefficient_{who}_{end}"] = tq
    fowler_ok = configuration.get("fowler_flap", 0.0) <= float(limits.fowler_flap_max_deflection(ve)) + 1e-9
    if not fowler_ok or not math.isfinite(dz) or abs(dz) > limits.DLF_OPERATIONAL_LIMIT:
        for end in ("min", "max"):
            out[f"gamma_tifs_{end}"] = math.nan
    return out


def approach_point(inputs: PlanInputs) -> dict[str, float]:
    """The nominal approach point of Section 3.3.2 (the condition's speed on the glide slope, the first
    flight-path option's configuration): thrust coefficients T/(q-bar S) = C_L tan gamma + C_D of both airplanes
    and the TIFS throttle that holds the glide slope."""
    st = inputs.settings
    cfg = st.flight_path_options[0].configuration
    ve = inputs.equivalent_airspeed
    p = flight_path_point(inputs, ve, cfg)
    g = st.glide_slope
    v, h = inputs.tas(ve), inputs.altitude
    q = 0.5 * _RHO0 * ve**2
    tq = p["C_L"] * math.tan(g) + p["C_D"]
    tqm = p["C_L_model"] * math.tan(g) + p["C_D_model"]
    throttle = throttle_for_thrust(inputs.tifs, tq * q * inputs.tifs.wing_area, tas=v, altitude=h)
    return {
        **p,
        "gamma": g,
        "thrust_coefficient": tq,
        "thrust_coefficient_model": tqm,
        "throttle": throttle,
        "tas": v,
        "qbar": q,
        "configuration": dict(cfg),
    }


def flight_path_range(inputs: PlanInputs) -> PlanSection:
    """Section 3.3.2 and Figure 3.4: the range of gamma at each trim speed for each TIFS gear/Fowler-flap option,
    against the model's, and the speed up to which a full-throttle go-around can be matched."""
    sec = PlanSection("flight_path", "Range in flight-path angle, one-to-one", "Section 3.3.2, Figure 3.4, (3.23)")
    st = inputs.settings
    ves = np.linspace(st.speed_min, min(st.speed_max, limits.MAX_EQUIVALENT_AIRSPEED), st.sweep_points)
    ve0 = inputs.equivalent_airspeed
    curves = []
    for opt in st.flight_path_options:
        pts = [flight_path_point(inputs, float(ve), opt.configuration) for ve in ves]
        curves.append({"name": opt.name, "configuration": opt.configuration, "points": pts})
        p0 = flight_path_point(inputs, ve0, opt.configuration)
        tag = f"[{opt.name}]"
        sec.add(
            f"gamma_min[{opt.name}]",
            f"TIFS gamma_min at the condition {tag}",
            p0["gamma_tifs_min"],
            "deg",
            equation="(3.23)",
        )
        sec.add(
            f"gamma_max[{opt.name}]",
            f"TIFS gamma_max at the condition {tag}",
            p0["gamma_tifs_max"],
            "deg",
            equation="(3.23)",
        )

        def go_around(ve, cfg=opt.configuration):
            p = flight_path_point(inputs, ve, cfg)
            return p["gamma_tifs_max"] - p["gamma_model_max"]

        vals = [go_around(float(ve)) for ve in ves]
        up_to = math.nan
        for (v1, g1), (v2, g2) in zip(zip(ves, vals, strict=True), zip(ves[1:], vals[1:], strict=True), strict=False):
            if v2 < ve0:
                continue
            if g1 >= 0 > g2 or (g1 >= 0 and not math.isfinite(g2)):
                up_to = float(optimize.brentq(go_around, v1, v2, xtol=1e-4)) if math.isfinite(g2) else float(v1)
                break
        sec.add(
            f"go_around_matched_up_to[{opt.name}]",
            f"full-throttle go-around matched up to {tag}",
            up_to,
            "kt",
            note="NaN: matched over the whole sweep above the condition, or not at the condition",
        )
    p0 = flight_path_point(inputs, ve0, st.flight_path_options[0].configuration)
    sec.add("gamma_model_min", "model gamma_min at the condition (idle)", p0["gamma_model_min"], "deg")
    sec.add("gamma_model_max", "model gamma_max at the condition (full throttle)", p0["gamma_model_max"], "deg")
    ap = approach_point(inputs)
    sec.add("glide_slope", "approach glide slope", ap["gamma"], "deg")
    sec.add("approach_lift_coefficient", "TIFS C_L,trim on the approach", ap["C_L"], equation="C_L = W/(q-bar S)")
    sec.add("approach_drag_coefficient", "TIFS C_D on the approach", ap["C_D"], equation="(3.13)")
    sec.add(
        "thrust_coefficient",
        "TIFS T/(q-bar S) on the glide slope",
        ap["thrust_coefficient"],
        equation="C_L tan gamma + C_D",
    )
    sec.add(
        "thrust_coefficient_model",
        "model T_m/(q-bar S_m) on the glide slope",
        ap["thrust_coefficient_model"],
        equation="C_L,m tan gamma + C_D,m",
    )
    sec.add("approach_throttle", "TIFS throttle on the glide slope", ap["throttle"], "deg", equation="(3.21)")
    lo, hi = inputs.tifs.controls["throttle"].travel
    sec.add(
        "approach_throttle_fraction",
        "TIFS throttle on the glide slope, fraction of travel",
        (ap["throttle"] - lo) / (hi - lo),
    )
    sec.data["curves"] = curves
    sec.data["approach"] = ap
    sec.notes.append(
        "gamma from (3.23) with C_L = W/(q-bar S) and C_D of (3.13) at the matched alpha and delta_z; an option is "
        "left out (NaN) where its Fowler flap exceeds (3.19) or the DLF needed exceeds 35 deg."
    )
    return sec
