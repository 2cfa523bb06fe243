"""Sections 3.4 and 4.5: velocity not matched -- the steady case (3.39)-(3.46), the sustained pull-up (4.47)-(4.50)
and the level turn (4.51)-(4.53). The OCR's 3.4 trim "-4 deg" is +4 (4.5.2 repeats it; the planner solves
(3.12)), and Delta gamma is given from increments and in the report's form (docs/planner.md, Reconstructions)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..contract.units import DEG, G0
from ..physics import limits, trim
from .aero import coefficients, dlf_for_lift
from .edges import find_edges
from .inputs import _RHO0, PlanInputs
from .margins import lift_margins, trim_margins
from .operating_points import TrimSweep, _fit_line, model_condition, tifs_trim_at
from .results import PlanSection, limit_label
from .sideslip import _beta_limits, _sideslip_point


def alpha_range_at_lift(
    inputs: PlanInputs,
    lift_coefficient: float,
    alpha0: float,
    *,
    ve: float,
    load_factor: float = 1.0,
    configuration=None,
) -> dict[str, Any]:
    """The angle-of-attack range over which the TIFS holds ``lift_coefficient`` (report method: the DLF of (3.12)
    at each alpha, delta_e = 0), from ``alpha0``: Figure 3.2 read along a horizontal line (3.46)."""
    cfg = dict(inputs.configuration if configuration is None else configuration)
    v = inputs.tas(ve)

    def margins(a):
        dz = dlf_for_lift(inputs.tifs, lift_coefficient, alpha=a, tas=v, altitude=inputs.altitude, controls=cfg)
        return lift_margins(
            inputs,
            alpha=a,
            delta_z=dz,
            lift_coefficient=lift_coefficient,
            ve=ve,
            configuration=cfg,
            load_factor=load_factor,
        )

    return find_edges(margins, alpha0, alpha0 - 15 * DEG, alpha0 + 15 * DEG, 30, xtol=1e-7)


def alpha_range_trim(
    inputs: PlanInputs,
    alpha0: float,
    *,
    ve: float,
    load_factor: float | None = None,
    configuration=None,
    guess: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """The same with 6-DOF TIFS trims at each alpha (wings level, in a pull-up at ``load_factor``); ``guess``:
    the report method's edges (see :func:`find_edges`)."""
    sweep = TrimSweep(
        lambda a, near: tifs_trim_at(inputs, ve, a, load_factor=load_factor, configuration=configuration, near=near)
    )
    n = 1.0 if load_factor is None else load_factor
    res = find_edges(
        lambda a: trim_margins(inputs, sweep(a), load_factor=n),
        alpha0,
        alpha0 - 12 * DEG,
        alpha0 + 12 * DEG,
        16,
        xtol=1e-6,
        stop_at_first=True,
        guess=guess,
    )
    res["trims"] = sweep
    return res


@dataclass
class MismatchCase:
    """The velocity-mismatch case of Section 3.4: model trim at V_m, TIFS trim at V with theta matched."""

    model_trim: trim.TrimResult
    ve: float  # TIFS [m/s]
    tas: float
    model_tas: float
    lift_coefficient: float  # TIFS C_L,trim = W/(q-bar S) (3.46, thrust neglected)
    alpha: float  # TIFS alpha = theta_m (level)
    delta_z: float  # report method
    thrust_coefficient: float

    @property
    def speed_factor(self) -> float:
        """V_m / V - 1 of (3.39)-(3.44), (4.42)-(4.53)."""
        return self.model_tas / self.tas - 1.0


def mismatch_case(inputs: PlanInputs) -> MismatchCase:
    st = inputs.settings
    mm = inputs.mismatch_model
    mt = trim.require_converged(
        trim.trim(mm, model_condition(inputs, st.mismatch_model_airspeed, gamma=0.0).replace(name="model, mismatched"))
    )
    ve = inputs.equivalent_airspeed
    v = inputs.tas(ve)
    q = 0.5 * _RHO0 * ve**2
    cl = inputs.tifs.weight / (q * inputs.tifs.wing_area)
    alpha = mt.outputs["theta"]  # level flight: theta = alpha
    dz = dlf_for_lift(inputs.tifs, cl, alpha=alpha, tas=v, altitude=inputs.altitude, controls=inputs.configuration)
    c = coefficients(
        inputs.tifs, {**inputs.configuration, "direct_lift_flap": dz}, tas=v, altitude=inputs.altitude, alpha=alpha
    )
    return MismatchCase(mt, ve, v, mt.outputs["airspeed"], cl, alpha, dz, c["C_D"])


def mismatch_steady(inputs: PlanInputs, *, with_trims: bool = True) -> PlanSection:
    """Section 3.4: attitude matching with velocity not matched, steady flight. The TIFS matches theta at its own
    speed; the new rates of climb and headings it can follow are set by its alpha and beta ranges at that speed
    (3.43)-(3.46)."""
    sec = PlanSection(
        "mismatch_steady", "Attitude matching with velocity not matched: steady flight", "Section 3.4, (3.39)-(3.46)"
    )
    st = inputs.settings
    mc = mismatch_case(inputs)
    mt = mc.model_trim
    k = mc.speed_factor
    sec.add("model_airspeed", "model equivalent airspeed", st.mismatch_model_airspeed, "kt")
    sec.add("model_lift_coefficient", "model C_L,m,trim", mt.coefficients["C_L"])
    sec.add("model_alpha", "model alpha_m,trim = theta_m,trim (level)", mt.outputs["alpha"], "deg")
    sec.add("speed_ratio", "V_m / V", mc.model_tas / mc.tas)
    sec.add("tifs_lift_coefficient", "TIFS C_L,trim = W/(q-bar S)", mc.lift_coefficient, equation="(3.46)")
    sec.add("tifs_alpha", "TIFS alpha,trim for theta matched", mc.alpha, "deg", equation="(3.1)")
    sec.add("delta_z_trim", "TIFS delta_z,trim (report method)", mc.delta_z, "deg", equation="(3.12)")
    res = alpha_range_at_lift(inputs, mc.lift_coefficient, mc.alpha, ve=mc.ve)
    lo, hi = res["lower"], res["upper"]
    sec.add("alpha_min", "TIFS alpha_min (report method)", lo.value, "deg", limit=lo.limit, equation="Figure 3.2")
    sec.add("alpha_max", "TIFS alpha_max (report method)", hi.value, "deg", limit=hi.limit, equation="Figure 3.2")
    _mismatch_sideslip(inputs, sec, mc)
    beta0, beta_t = sec["beta_max"], sec["beta_max_thrust"]
    if abs(k) < 1e-6:
        sec.notes.append("velocity matched (V_m = V): no flight-path or heading limit from (3.43), (3.44)")
        return sec
    sec.add("speed_factor", "(V_m/V - 1)", k)
    sec.add("chi_m_max", "|Delta chi_m|_max", beta0.value / abs(k), "deg", limit=beta0.limit, equation="(3.43)")
    sec.add(
        "chi_m_max_thrust",
        "|Delta chi_m|_max, thrust side force included",
        beta_t.value / abs(k),
        "deg",
        limit=beta_t.limit,
        equation="(3.43)",
    )
    sec.add("gamma_m_min", "Delta gamma_m,min", -(hi.value - mc.alpha) / k, "deg", limit=hi.limit, equation="(3.44)")
    sec.add("gamma_m_max", "Delta gamma_m,max", -(lo.value - mc.alpha) / k, "deg", limit=lo.limit, equation="(3.44)")
    sec.add(
        "gamma_m_min_report_form",
        "-alpha_max/(V_m/V - 1) (the report's figure)",
        -hi.value / k,
        "deg",
        note="the report's Delta gamma uses alpha_max, not alpha_max - alpha_trim",
    )
    sec.add("gamma_m_max_report_form", "-alpha_min/(V_m/V - 1) (the report's figure)", -lo.value / k, "deg")
    if with_trims:
        tt = tifs_trim_at(inputs, mc.ve, mc.alpha, gamma=0.0)
        sec.add("delta_z_trim_6dof", "TIFS delta_z,trim (6-DOF trim)", tt.controls["direct_lift_flap"], "deg")
        sec.add("elevator_trim_6dof", "TIFS elevator (6-DOF trim)", tt.controls["elevator"], "deg")
        tr = alpha_range_trim(inputs, mc.alpha, ve=mc.ve, guess=(lo.value, hi.value))
        sec.add("alpha_min_trim", "TIFS alpha_min (6-DOF trims)", tr["lower"].value, "deg", limit=tr["lower"].limit)
        sec.add("alpha_max_trim", "TIFS alpha_max (6-DOF trims)", tr["upper"].value, "deg", limit=tr["upper"].limit)
        sec.add(
            "gamma_m_min_trim",
            "Delta gamma_m,min (6-DOF trims)",
            -(tr["upper"].value - mc.alpha) / k,
            "deg",
            limit=tr["upper"].limit,
        )
        sec.add(
            "gamma_m_max_trim",
            "Delta gamma_m,max (6-DOF trims)",
            -(tr["lower"].value - mc.alpha) / k,
            "deg",
            limit=tr["lower"].limit,
        )
    sec.data["alpha_crossings_deg"] = {
        s: {kk: v / DEG for kk, v in res[f"{s}_crossings"].items()} for s in ("lower", "upper")
    }
    return sec


def _mismatch_sideslip(inputs: PlanInputs, sec: PlanSection, mc: MismatchCase) -> None:
    """The TIFS sideslip limits of :func:`mismatch_steady` at its own speed (3.45): C_Y = 0, with thrust, Figure 3.3."""
    st = inputs.settings
    ap = {
        "alpha": mc.alpha,
        "tas": mc.tas,
        "qbar": 0.5 * _RHO0 * mc.ve**2,
        "delta_z": mc.delta_z,
        "configuration": inputs.configuration,
    }
    point = _sideslip_point(inputs, mc.alpha, ap)
    tq = mc.thrust_coefficient
    cases = (
        ("", point, lambda b: 0.0, "C_Y = 0 (thrust neglected)"),
        ("_thrust", point, lambda b: tq * math.sin(b), "C_Y = T/(q-bar S) sin beta"),
        (
            "_figure_alpha",
            _sideslip_point(inputs, st.figure_alpha, ap),
            lambda b: 0.0,
            f"C_Y = 0 at alpha = {st.figure_alpha / DEG:g} deg (Figure 3.3)",
        ),
    )
    for tag, pt, req, what in cases:
        r = _beta_limits(inputs, pt, req, st.beta_max)
        e = r["upper"]
        sec.add(f"beta_max{tag}", f"TIFS |beta|_max, {what}", e.value, "deg", limit=e.limit, equation="(3.45)")
        for lim in ("sfs_stall", "vertical_tail", "hinge_moment.side_force_surface"):
            sec.add(
                f"beta[{lim}]{tag}",
                f"beta where {limit_label(lim)} is reached, {what}",
                r["upper_crossings"].get(lim, math.nan),
                "deg",
                limit=lim,
            )


def pull_up(inputs: PlanInputs, *, with_trims: bool = True) -> PlanSection:
    """Section 4.5.2: a sustained pull-up (and push-over) with velocity not matched. The TIFS matches the model's
    normal acceleration ((4.46), (4.48): C_L = n C_L,trim) and attitude; its alpha falls as the flight path
    steepens until a lift limit is met: gamma_m,max = (V_m/V - 1)^-1 (alpha_m - alpha) (4.47)."""
    sec = PlanSection("pull_up", "Pull-up with velocity not matched", "Section 4.5.2, (4.47)-(4.50)")
    mc = mismatch_case(inputs)
    _pull_up_lines(sec, inputs, mc)
    n = inputs.settings.maneuver_load_factor
    for tag, nn in (("", n), ("_push_over", 2.0 - n)):
        _sustained_maneuver(sec, inputs, mc, tag, nn, with_trims)
    return sec


def _pull_up_lines(sec: PlanSection, inputs: PlanInputs, mc: MismatchCase) -> None:
    """The model's pull-up line C_L,m = a + b alpha_m (4.49), (4.50), fitted to model trims from 1 g to n + 0.1 g,
    and the TIFS line it asks for, scaled by C_L,trim / C_L,m,trim (4.48)."""
    st = inputs.settings
    loads = np.linspace(1.0, st.maneuver_load_factor + 0.1, 5)
    mts = [
        trim.require_converged(
            trim.trim(
                inputs.mismatch_model,
                model_condition(inputs, st.mismatch_model_airspeed, gamma=0.0, load_factor=float(x)),
            )
        )
        for x in loads
    ]
    a, b = _fit_line([t.outputs["alpha"] for t in mts], [t.coefficients["C_L"] for t in mts])
    sec.add("model_line_intercept", "model C_L,m = a + b alpha_m in pull-ups: a", a, equation="(4.49), (4.50)")
    sec.add("model_line_slope", "model pull-up line: b", b, "1/deg", equation="(4.50)")
    ratio = mc.lift_coefficient / mt_cl if (mt_cl := mts[0].coefficients["C_L"]) else math.nan
    sec.add("lift_ratio", "C_L,trim / C_L,m,trim", ratio, equation="(4.48)")
    sec.add("tifs_line_intercept", "TIFS C_L = a + b alpha_m: a", ratio * a, equation="(4.48)")
    sec.add("tifs_line_slope", "TIFS line: b", ratio * b, "1/deg", equation="(4.48)")


def _sustained_maneuver(
    sec: PlanSection, inputs: PlanInputs, mc: MismatchCase, tag: str, nn: float, with_trims: bool
) -> None:
    """One sustained maneuver at load factor ``nn`` (a pull-up above 1 g, a push-over below): the TIFS alpha at
    its lift limit, gamma_m,max (4.47) and how long it lasts, by the report's method and by 6-DOF trims."""
    st = inputs.settings
    k = mc.speed_factor
    mtn = trim.require_converged(
        trim.trim(inputs.mismatch_model, model_condition(inputs, st.mismatch_model_airspeed, gamma=0.0, load_factor=nn))
    )
    am = mtn.outputs["alpha"]
    cl = nn * mc.lift_coefficient
    res = alpha_range_at_lift(inputs, cl, am, ve=mc.ve, load_factor=nn)
    e = res["lower"] if nn > 1 else res["upper"]
    gm = (am - e.value) / k
    what = "pull-up" if nn > 1 else "push-over"
    sec.add(f"load_factor{tag}", f"{what} load factor", nn, "g")
    sec.add(f"model_lift{tag}", f"model C_L,m in the {what}", mtn.coefficients["C_L"])
    sec.add(f"model_alpha{tag}", f"model alpha_m in the {what}", am, "deg")
    sec.add(f"tifs_lift{tag}", f"TIFS C_L in the {what}", cl, equation="(4.48)")
    sec.add(f"tifs_alpha_limit{tag}", f"TIFS alpha at the limit ({what}, report method)", e.value, "deg", limit=e.limit)
    sec.add(f"gamma_m_max{tag}", f"gamma_m reached ({what})", gm, "deg", limit=e.limit, equation="(4.47)")
    rate = G0 * (nn - 1.0) / mc.model_tas
    sec.add(
        f"duration{tag}",
        f"seconds of sustained {what}",
        gm / rate,
        "s",
        limit=e.limit,
        equation="gamma_m,max / (g (n - 1) / V_m)",
    )
    nlo, nhi = inputs.envelope.limits(mc.ve, limits.DLF_OPERATIONAL_LIMIT if nn > 1 else -limits.DLF_OPERATIONAL_LIMIT)
    sec.add(f"envelope_margin{tag}", f"load-factor envelope margin at {nn:g} g", float(min(nhi - nn, nn - nlo)), "g")
    if not with_trims:
        return
    tr = alpha_range_trim(inputs, am, ve=mc.ve, load_factor=nn, guess=(res["lower"].value, res["upper"].value))
    et = tr["lower"] if nn > 1 else tr["upper"]
    sec.add(
        f"tifs_alpha_limit_trim{tag}", f"TIFS alpha at the limit ({what}, 6-DOF trims)", et.value, "deg", limit=et.limit
    )
    gm_trim = (am - et.value) / k
    sec.add(f"gamma_m_max_trim{tag}", f"gamma_m reached ({what}, 6-DOF trims)", gm_trim, "deg", limit=et.limit)
    sec.add(
        f"duration_trim{tag}",
        f"seconds of sustained {what} (6-DOF trims)",
        gm_trim / rate,
        "s",
        limit=et.limit,
    )


def level_turn(inputs: PlanInputs, pull: PlanSection | None = None, steady: PlanSection | None = None) -> PlanSection:
    """Section 4.5.3: a coordinated level turn with velocity not matched. Heading is matched, so the TIFS
    sideslips: chi_m = (V_m/V - 1)^-1 (beta_m - beta) n (4.53), limited by the SFS (C_Y ~ 0 in the coordinated
    turn) and, through (4.51) (beta - beta_m) = (alpha_m - alpha) cot phi_m, by the DLF limit of 4.5.2."""
    sec = PlanSection("level_turn", "Level turn with velocity not matched", "Section 4.5.3, (4.51)-(4.53)")
    st = inputs.settings
    mc = mismatch_case(inputs)
    k = mc.speed_factor
    n = st.maneuver_load_factor
    pull = pull or pull_up(inputs, with_trims=False)
    steady = steady or mismatch_steady(inputs, with_trims=False)
    phi = math.acos(1.0 / n)
    sec.add("load_factor", "turn load factor", n, "g")
    sec.add("bank", "bank angle phi_m = arccos(1/n)", phi, "deg")
    beta = steady["beta_max"].value
    chi_sfs = abs(beta) * n / abs(k)
    sec.add("beta_max", "TIFS |beta|_max (C_Y = 0, coordinated turn)", beta, "deg", limit=steady["beta_max"].limit)
    sec.add(
        "chi_m_max_sfs",
        "chi_m,max from the sideslip limit",
        chi_sfs,
        "deg",
        limit=steady["beta_max"].limit,
        equation="(4.53)",
    )
    for tag, what in (("", "at the trim alpha"), ("_figure_alpha", "at the Figure 3.3 alpha")):
        b_stall = steady[f"beta[sfs_stall]{tag}"].value
        sec.add(
            f"chi_m_max_sfs_stall{tag}",
            f"chi_m,max from SFS stall alone, {what}",
            abs(b_stall) * n / abs(k),
            "deg",
            limit="sfs_stall",
            equation="(4.53)",
        )
    da = pull["gamma_m_max"].value * k  # (alpha_m - alpha)_max of the pull-up at the same load factor
    sec.add(
        "alpha_difference_max",
        "(alpha_m - alpha)_max from the pull-up analysis",
        da,
        "deg",
        limit=pull["gamma_m_max"].limit,
    )
    db = da / math.tan(phi)
    sec.add(
        "beta_difference_max",
        "(beta - beta_m)_max = (alpha_m - alpha)_max cot phi_m",
        db,
        "deg",
        limit=pull["gamma_m_max"].limit,
        equation="(4.51)",
    )
    chi_dlf = abs(db) * n / abs(k)
    sec.add(
        "chi_m_max_dlf",
        "chi_m,max from the DLF limit",
        chi_dlf,
        "deg",
        limit=pull["gamma_m_max"].limit,
        equation="(4.53)",
    )
    if chi_sfs <= chi_dlf:
        chi, lim = chi_sfs, steady["beta_max"].limit
    else:
        chi, lim = chi_dlf, pull["gamma_m_max"].limit
    sec.add("chi_m_max", "chi_m,max (the smaller)", chi, "deg", limit=lim)
    rate = G0 * math.tan(phi) / mc.model_tas
    sec.add("turn_rate", "model turn rate g tan(phi)/V_m", rate, "deg/s")
    sec.add("duration", "seconds in the turn", chi / rate, "s", limit=lim)
    return sec
