"""Section 3.3.3: trim sideslip (Figure 3.3, (3.24)-(3.27)) with SFS stall, hinge moments and the fin ellipse (4.19),
(4.20), and the crosswind (3.28)-(3.30). The crab uses the sign of (3.20); the report read Figure 3.3 with it
reversed, so both are reported (docs/planner.md, the crosswind step by step)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..contract.units import DEG
from ..physics import limits
from ..physics.aircraft import AircraftModel
from .aero import lateral_trim, pitch_trim
from .edges import find_edges
from .flight_path import approach_point
from .inputs import PlanInputs
from .margins import _travel, hinge_limits, trim_margins
from .operating_points import TrimSweep, matched_trim
from .results import PlanSection, limit_label

_SFS_GRID = 361  # points of the delta_y grid of a side-force curve


@dataclass(frozen=True)
class SideForcePoint:
    """Where the TIFS flies at a sideslip: flow and the controls held (the DLF etc.); SI."""

    alpha: float
    tas: float
    altitude: float
    qbar: float
    controls: dict[str, float]


def side_force_curve(inputs: PlanInputs, point: SideForcePoint, beta: float) -> dict[str, np.ndarray]:
    """The TIFS side force at ``beta`` with the SFS over its travel, aileron and rudder trimming C_l = C_n = 0
    (the C_Y,TRIM of Figure 3.3: (3.22), (4.16), (4.17)). Arrays over the delta_y grid."""
    lo, hi = _travel(inputs, "side_force_surface")
    dy = np.linspace(lo, hi, _SFS_GRID)
    lt = lateral_trim(
        inputs.tifs,
        beta,
        alpha=point.alpha,
        tas=point.tas,
        altitude=point.altitude,
        controls={**point.controls, "side_force_surface": dy},
    )
    return {"delta_y": dy, "C_Y": lt["C_Y"], "rudder": lt["rudder"], "aileron": lt["aileron"]}


def side_force_range(inputs: PlanInputs, point: SideForcePoint, beta: float, *, bounds=None) -> dict[str, float]:
    """The smallest and largest trimmed C_Y at ``beta`` (and the delta_y giving them) with the SFS within
    ``bounds`` [rad] (default: travel): the SFS-stall capability of Figure 3.3."""
    c = side_force_curve(inputs, point, beta)
    ok = (
        np.ones_like(c["delta_y"], dtype=bool)
        if bounds is None
        else (c["delta_y"] >= bounds[0]) & (c["delta_y"] <= bounds[1])
    )
    cy = np.where(ok, c["C_Y"], np.nan)
    i_max, i_min = int(np.nanargmax(cy)), int(np.nanargmin(cy))
    return {
        "C_Y_max": float(cy[i_max]),
        "delta_y_max": float(c["delta_y"][i_max]),
        "C_Y_min": float(cy[i_min]),
        "delta_y_min": float(c["delta_y"][i_min]),
    }


def sideslip_controls(inputs: PlanInputs, point: SideForcePoint, beta: float, required_cy: float) -> dict[str, float]:
    """SFS, rudder and aileron [rad] of the steady sideslip giving ``required_cy``, on the unstalled branch of
    the side-force curve (clipped at its extremes when the side force is out of reach), and the capability
    margin min(C_Y,max - C_Y, C_Y - C_Y,min)."""
    c = side_force_curve(inputs, point, beta)
    cy = c["C_Y"]
    i_min, i_max = int(np.argmin(cy)), int(np.argmax(cy))
    a, b = sorted((i_min, i_max))
    branch = slice(a, b + 1)
    order = np.argsort(cy[branch])
    x = np.clip(required_cy, cy[i_min], cy[i_max])
    out = {
        k: float(np.interp(x, cy[branch][order], c[v][branch][order]))
        for k, v in (("side_force_surface", "delta_y"), ("rudder", "rudder"), ("aileron", "aileron"))
    }
    out["capability_margin"] = float(min(cy[i_max] - required_cy, required_cy - cy[i_min]))
    return out


def sideslip_margins(inputs: PlanInputs, point: SideForcePoint, beta: float, required_cy: float) -> dict[str, float]:
    """Every limit of a steady sideslip needing side force ``required_cy``: SFS stall (the C_Y capability of
    Figure 3.3), SFS travel and hinge moment, the vertical-tail ellipse (4.19) at the trimmed rudder, rudder
    travel and hinge moment, aileron hinge moment."""
    ctl = sideslip_controls(inputs, point, beta, required_cy)
    m = {"sfs_stall": ctl["capability_margin"]}
    dy_req, rudder, aileron = ctl["side_force_surface"], ctl["rudder"], ctl["aileron"]
    q, al = point.qbar, point.alpha
    for ch, val in (("side_force_surface", dy_req), ("rudder", rudder), ("aileron", aileron)):
        lo, hi = _travel(inputs, ch)
        m[f"travel.{ch}"] = min(val - lo, hi - val)
        hlo, hhi = hinge_limits(inputs, ch, qbar=q, alpha=al)
        m[f"hinge_moment.{ch}"] = min(val - hlo, hhi - val)
    ratio = limits.vertical_tail_load_ratio(beta, rudder, 0.0, 0.0, point.tas, q)
    m["vertical_tail"] = 1.0 - float(ratio)
    return m


def _sideslip_point(inputs: PlanInputs, alpha: float, ap: Mapping[str, Any]) -> SideForcePoint:
    ctl = {**ap["configuration"], "direct_lift_flap": ap["delta_z"]}
    return SideForcePoint(alpha, ap["tas"], inputs.altitude, ap["qbar"], ctl)


def model_sideslip(inputs: PlanInputs, beta: float, ap: Mapping[str, Any], model: AircraftModel | None = None):
    """The model's steady sideslip trim (C_l = C_n = 0, Table 3.1): its C_Y,m (3.26)."""
    m = model or inputs.model
    _, dem = pitch_trim(m, ap["alpha"], tas=ap["tas"], altitude=inputs.altitude)
    return lateral_trim(m, beta, alpha=ap["alpha"], tas=ap["tas"], altitude=inputs.altitude, controls={"elevator": dem})


def required_side_force(inputs: PlanInputs, beta: float, ap: Mapping[str, Any]) -> float:
    """(3.24): C_Y = T/(q-bar S) sin beta + (W/S)/(W/S)_m (C_Y,m - T_m/(q-bar_m S_m) sin beta_m), beta_m = beta."""
    cym = model_sideslip(inputs, beta, ap)["C_Y"]
    sb = math.sin(beta)
    return ap["thrust_coefficient"] * sb + inputs.wing_loading_ratio() * (cym - ap["thrust_coefficient_model"] * sb)


def _beta_limits(inputs, point, required: Callable[[float], float], bmax: float) -> dict[str, Any]:
    res = find_edges(lambda b: sideslip_margins(inputs, point, b, required(b)), 0.0, -bmax, bmax, 24, xtol=1e-6)
    return res


def trim_sideslip_range(inputs: PlanInputs, *, with_trims: bool = True) -> PlanSection:
    """Section 3.3.3: the trim-sideslip range of a one-to-one simulation: the side force (3.24)-(3.27) against
    the TIFS's trimmed side-force capability (Figure 3.3), the vertical tail (4.19), (4.20) and the SFS, rudder
    and aileron limits; at the approach point of Section 3.3.2."""
    sec = PlanSection(
        "trim_sideslip",
        "Range in trim sideslip, one-to-one",
        "Section 3.3.3, Figure 3.3, (3.24)-(3.27), (4.19), (4.20)",
    )
    ap = approach_point(inputs)
    h = 1.0 * DEG
    ms = model_sideslip(inputs, h, ap)
    sec.add("model_rudder_per_beta", "model delta_r,trim / beta_m", ms["rudder"] / h, equation="C_l,m = C_n,m = 0")
    sec.add("model_aileron_per_beta", "model delta_a,trim / beta_m", ms["aileron"] / h, equation="C_l,m = C_n,m = 0")
    sec.add("model_side_force_slope", "model C_Y,m,trim per beta_m", ms["C_Y"] / h, "1/deg", equation="(3.26)")
    slope = required_side_force(inputs, h, ap) / h
    sec.add("required_side_force_slope", "TIFS C_Y needed per beta", slope, "1/deg", equation="(3.25), (3.27)")
    required = lambda b: required_side_force(inputs, b, ap)  # noqa: E731
    _sideslip_limits(inputs, sec, ap, required)
    sec.add("alpha", "TIFS alpha at the approach point", ap["alpha"], "deg")
    q = ap["qbar"]
    sec.add(
        "tail_limit_4_20",
        "vertical-tail trim-sideslip limit 1010/q-bar (4.20)",
        float(limits.vertical_tail_trim_sideslip_limit(q)),
        "deg",
        equation="(4.20)",
    )
    _figure_3_3(inputs, sec, ap, required)
    if with_trims:
        _sideslip_trim_range(inputs, sec, ap)
    sec.notes.append(
        "C_Y,TRIM (Figure 3.3) is the side force with aileron and rudder trimming C_l = C_n = 0 (4.16), (4.17); "
        "'SFS stall' is its extreme over the SFS travel. The report draws Figure 3.3 at alpha = 5 deg; both that "
        "and the approach alpha are computed."
    )
    return sec


def _sideslip_limits(inputs: PlanInputs, sec: PlanSection, ap: Mapping[str, Any], required: Callable[[float], float]):
    """The trim-sideslip limits of :func:`trim_sideslip_range` at the trim alpha and at Figure 3.3's alpha."""
    st = inputs.settings
    bmax = st.beta_max
    for tag, alpha in (("", ap["alpha"]), ("_figure_alpha", st.figure_alpha)):
        point = _sideslip_point(inputs, alpha, ap)
        res = _beta_limits(inputs, point, required, bmax)
        where = "at the trim alpha" if not tag else f"at alpha = {st.figure_alpha / DEG:g} deg (Figure 3.3)"
        for side, sign in (("upper", "+"), ("lower", "-")):
            e = res[side]
            sec.add(
                f"beta_{'max' if side == 'upper' else 'min'}{tag}",
                f"trim sideslip limit {sign} {where}",
                e.value,
                "deg",
                limit=e.limit,
            )
        for k in (
            "sfs_stall",
            "vertical_tail",
            "hinge_moment.side_force_surface",
            "travel.rudder",
            "hinge_moment.rudder",
        ):
            v = res["upper_crossings"].get(k, math.nan)
            sec.add(f"beta[{k}]{tag}", f"beta where {limit_label(k)} is reached, {where}", v, "deg", limit=k)
        bt = res["upper_crossings"].get("vertical_tail", math.nan)
        if math.isfinite(bt):
            k_r = sideslip_controls(inputs, point, bt, required(bt))["rudder"] / bt
            sec.add(
                f"rudder_per_beta_at_tail_limit{tag}", f"delta_r/beta at the fin limit, {where}", k_r, equation="(4.19)"
            )
        sec.data[f"crossings{tag}_deg"] = {
            s: {k: v / DEG for k, v in res[f"{s}_crossings"].items()} for s in ("lower", "upper")
        }


def _figure_3_3(inputs: PlanInputs, sec: PlanSection, ap: Mapping[str, Any], required: Callable[[float], float]):
    """Figure 3.3's curves for :func:`trim_sideslip_range`: the side force needed and the trimmed C_Y capability."""
    st = inputs.settings
    bmax = st.beta_max
    q = ap["qbar"]
    # Figure 3.3 curves
    betas = np.linspace(-bmax, bmax, 49)
    fig = {"beta_deg": (betas / DEG).tolist(), "required": [required(b) for b in betas]}
    for tag, alpha in (("trim_alpha", ap["alpha"]), ("figure_alpha", st.figure_alpha)):
        point = _sideslip_point(inputs, alpha, ap)
        hb = hinge_limits(inputs, "side_force_surface", qbar=q, alpha=alpha)
        rng = [side_force_range(inputs, point, b) for b in betas]
        rng_h = [side_force_range(inputs, point, b, bounds=hb) for b in betas]
        zero = [
            float(
                lateral_trim(
                    inputs.tifs,
                    b,
                    alpha=alpha,
                    tas=point.tas,
                    altitude=inputs.altitude,
                    controls={**point.controls, "side_force_surface": 0.0},
                )["C_Y"]
            )
            for b in betas
        ]
        fig[tag] = {
            "alpha_deg": alpha / DEG,
            "C_Y_max": [r["C_Y_max"] for r in rng],
            "C_Y_min": [r["C_Y_min"] for r in rng],
            "C_Y_max_hinge": [r["C_Y_max"] for r in rng_h],
            "C_Y_min_hinge": [r["C_Y_min"] for r in rng_h],
            "C_Y_sfs_zero": zero,
        }
    sec.data["figure_3_3"] = fig


def _sideslip_trim_range(inputs: PlanInputs, sec: PlanSection, ap: Mapping[str, Any]) -> None:
    """The 6-DOF trims of :func:`trim_sideslip_range`: matched trims in a steady sideslip on the glide slope."""
    st = inputs.settings
    bmax = st.beta_max
    trims = TrimSweep(
        lambda b, near: matched_trim(
            inputs,
            inputs.equivalent_airspeed,
            gamma=st.glide_slope,
            beta=b,
            configuration=ap["configuration"],
            near=near,
        )
    )
    tres = find_edges(
        lambda b: trim_margins(inputs, trims(b)[1]),
        0.0,
        -bmax,
        bmax,
        12,
        xtol=1e-5,
        stop_at_first=True,
        guess=(sec.items["beta_min"].value, sec.items["beta_max"].value),
    )
    for side in ("upper", "lower"):
        e = tres[side]
        sec.add(
            f"beta_{'max' if side == 'upper' else 'min'}_trim",
            f"trim sideslip limit ({side}, 6-DOF trims)",
            e.value,
            "deg",
            limit=e.limit,
        )
    e = tres["upper"]
    if e.limit not in ("no_trim", "search_end"):
        mt, tt = trims(e.value)
        sec.add("model_bank_at_beta_max_trim", "model bank at that sideslip (6-DOF trim)", mt.outputs["phi"], "deg")
        sec.add("rudder_at_beta_max_trim", "TIFS rudder at that sideslip (6-DOF trim)", tt.controls["rudder"], "deg")
        sec.add(
            "sfs_at_beta_max_trim",
            "TIFS SFS at that sideslip (6-DOF trim)",
            tt.controls["side_force_surface"],
            "deg",
        )


def crosswind_limits(inputs: PlanInputs) -> PlanSection:
    """Section 3.3.3, crosswind simulation: the largest crab sideslip of the TIFS flying wings level in still air
    ((3.28) with mu = 0: C_Y = T/(q-bar S) sin beta), the crosswind it represents, the largest bank after the
    decrab ((3.30): sin mu = q-bar S C_Y,max,beta=0 / (m g cos gamma)) and the model's decrab bank (3.29)."""
    sec = PlanSection(
        "crosswind", "Crosswind simulation: crab sideslip and decrab bank", "Section 3.3.3, (3.28)-(3.30)"
    )
    ap = approach_point(inputs)
    g = ap["gamma"]
    _crab_limits(inputs, sec, ap)
    # the model's bank for a wing-down decrab at beta_m: (3.28) with C_l,m = C_n,m = 0
    m = inputs.model
    qsm = ap["qbar"] * m.wing_area

    def model_bank(beta):
        cym = model_sideslip(inputs, beta, ap)["C_Y"]
        t_yw = -ap["thrust_coefficient_model"] * qsm * math.sin(beta)
        return math.asin(-(t_yw + qsm * cym) / (m.weight * math.cos(g)))

    h = 1.0 * DEG
    sec.add("model_bank_per_beta", "model decrab bank mu_m / beta_m", model_bank(h) / h, equation="(3.28), (3.29)")
    b = sec.items["beta_max"].value
    sec.add("model_bank_for_beta_max", "model bank for a decrab of the largest crab sideslip", model_bank(b), "deg")
    sec.notes.append(
        "(3.20): T_yW = -T sin beta, so a wings-level crab needs C_Y = +T/(q-bar S) sin beta: the SFS must also "
        "balance the thrust's side component, and the limit lies inside the C_Y = 0 limit of Section 3.4."
    )
    return sec


def _crab_limits(inputs: PlanInputs, sec: PlanSection, ap: Mapping[str, Any]) -> None:
    """The crab sideslip, crosswind and decrab bank of :func:`crosswind_limits`, at the trim alpha and Figure 3.3's."""
    st = inputs.settings
    tq, g, v = ap["thrust_coefficient"], ap["gamma"], ap["tas"]
    for tag, alpha in (("", ap["alpha"]), ("_figure_alpha", st.figure_alpha)):
        point = _sideslip_point(inputs, alpha, ap)
        where = "at the trim alpha" if not tag else f"at alpha = {st.figure_alpha / DEG:g} deg"
        res = _beta_limits(inputs, point, lambda b: tq * math.sin(b), st.beta_max)
        e = res["upper"]
        sec.add(
            f"beta_max{tag}",
            f"largest crab sideslip, wings level, {where}",
            e.value,
            "deg",
            limit=e.limit,
            equation="(3.28), mu = 0",
        )
        rres = _beta_limits(inputs, point, lambda b: -tq * math.sin(b), st.beta_max)
        rev = rres["upper"]
        sec.add(
            f"beta_max_thrust_sign_reversed{tag}",
            f"the same with T_yW of the opposite sign, {where}",
            rev.value,
            "deg",
            limit=rev.limit,
            note="the report's reading of Figure 3.3 (docs/planner.md)",
        )
        for k in ("sfs_stall", "vertical_tail", "hinge_moment.side_force_surface"):
            sec.add(
                f"beta[{k}]{tag}",
                f"crab sideslip where {limit_label(k)} is reached, {where}",
                res["upper_crossings"].get(k, math.nan),
                "deg",
                limit=k,
            )
            sec.add(
                f"beta_thrust_sign_reversed[{k}]{tag}",
                f"the same, T_yW of the opposite sign, {where}",
                rres["upper_crossings"].get(k, math.nan),
                "deg",
                limit=k,
            )
        sec.add(
            f"crosswind_max{tag}",
            f"largest crosswind, {where}",
            v * math.sin(e.value),
            "kt",
            equation="y_dot = V_m sin beta",
        )
        b_m = max(e.value - st.crosswind_margin, 0.0)
        sec.add(
            f"crosswind_with_margin{tag}",
            f"crosswind keeping +-{st.crosswind_margin / DEG:g} deg for perturbations, {where}",
            v * math.sin(b_m),
            "kt",
        )
        hb = hinge_limits(inputs, "side_force_surface", qbar=ap["qbar"], alpha=alpha)
        r0 = side_force_range(inputs, point, 0.0, bounds=hb)
        cy_max = min(r0["C_Y_max"], -r0["C_Y_min"])
        sin_mu = ap["qbar"] * inputs.tifs.wing_area * cy_max / (inputs.tifs.weight * math.cos(g))
        sec.add(f"side_force_max_beta0{tag}", f"C_Y,max at beta = 0 (SFS stall or hinge moment), {where}", cy_max)
        sec.add(f"sin_mu_max{tag}", f"(sin mu_m)_max, {where}", sin_mu, equation="(3.30)")
        sec.add(
            f"mu_max{tag}",
            f"largest bank after the decrab, {where}",
            math.asin(min(sin_mu, 1.0)),
            "deg",
            equation="(3.30)",
        )
