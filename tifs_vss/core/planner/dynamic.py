"""Sections 4.4.1 to 4.4.3: dynamic motion -- each TIFS control abruptly to its limit (4.21), abrupt model inputs with
the c.g.'s apart (4.5)-(4.9), (4.22), the steady roll (4.23), (4.24), one-to-one pull-ups (Figure 4.4)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy import optimize

from ..blocks import model_following
from ..contract.units import DEG, G0
from ..physics import tifs_aero, trim
from ..physics.aircraft import AircraftModel
from .aero import _root, coefficients, dlf_for_lift
from .edges import find_edges
from .inputs import FRAME_RATE, VSS_CHANNELS, PlanInputs
from .margins import available_range, dlf_lift_envelope, lift_margins, trim_margins
from .operating_points import (
    OperatingPoint,
    TrimSweep,
    _fit_line,
    _model_alpha_for_lift,
    matched_trim,
    trim_operating_point,
)
from .results import PlanSection, limit_label

_PRIMARY = {
    "throttle": ("n_x", "Delta n_xW", "g"),
    "side_force_surface": ("n_y", "Delta n_yW", "g"),
    "direct_lift_flap": ("n_z", "Delta n_zW", "g"),
    "direct_lift_flap@envelope": ("n_z", "Delta n_zW within the lift envelope", "g"),
    "aileron": ("p_dot", "p-dot", "deg/s^2"),
    "elevator": ("q_dot", "q-dot", "deg/s^2"),
    "rudder": ("r_dot", "r-dot", "deg/s^2"),
}


_RESPONSES = ("n_x", "n_y", "n_z", "p_dot", "q_dot", "r_dot")


def responses(aircraft: AircraftModel, op: OperatingPoint, **override: float) -> np.ndarray:
    """Wind-axis specific forces n_xW, n_yW, n_zW [g] (aerodynamics and thrust, (4.21)) and body angular
    accelerations p-dot, q-dot, r-dot [rad/s^2] (I omega-dot = M, rates zero) at ``op`` with controls changed."""
    c = op.coefficients(aircraft, **override)
    t, a, b = c["thrust"], op.alpha, op.beta
    qs = c["qS"]
    fw = np.array(
        [
            t * math.cos(a) * math.cos(b) - qs * c["C_D"],
            qs * c["C_Y"] - t * math.cos(a) * math.sin(b),
            -qs * c["C_L"] - t * math.sin(a),
        ]
    )
    omega_dot = np.linalg.solve(aircraft.inertia, c["moment"])
    return np.concatenate([fw / aircraft.weight, omega_dot])


def abrupt_accelerations(inputs: PlanInputs, op: OperatingPoint) -> list[dict[str, Any]]:
    """(4.21): each TIFS control moved from its trim to the limit available at ``op`` (travel, hinge moment,
    DLF operational limit, SFS stall), the resulting abrupt accelerations (all six: the coupling the report
    neglects is in the same rows) and the time to get there at the Table 4.1 rates. The DLF appears twice: to
    +-35 deg as the report moves it, and within the lift envelope at the trim alpha (``direct_lift_flap@envelope``,
    :func:`dlf_lift_envelope`: stall, buffet and the aft-fuselage line, which the safety trip checks against the
    command before alpha changes)."""
    rows = []
    base = responses(inputs.tifs, op)
    for ch in (
        "throttle",
        "side_force_surface",
        "direct_lift_flap",
        "direct_lift_flap@envelope",
        "aileron",
        "elevator",
        "rudder",
    ):
        name, ch = ch, ch.partition("@")[0]
        u0 = op.controls[ch]
        ref = u0 if ch == "elevator" else 0.0
        if name.endswith("@envelope"):
            (lo, llim), (hi, hlim) = dlf_lift_envelope(inputs, op)
        else:
            (lo, llim), (hi, hlim) = available_range(
                inputs, ch, qbar=op.qbar, alpha=op.alpha, reference=ref, beta=op.beta
            )
        row = {"control": name, "trim": u0, "lower": lo, "lower_limit": llim, "upper": hi, "upper_limit": hlim}
        for end, u in (("lower", lo), ("upper", hi)):
            d = responses(inputs.tifs, op, **{ch: u}) - base
            row[f"{end}_response"] = dict(zip(_RESPONSES, d.tolist(), strict=True))
        if ch in inputs.servos.hydraulic:
            p = inputs.servos.hydraulic[ch]
            rates = (float(p.rate_no_load), float(p.rate_design_load))
        else:
            rates = (float(inputs.servos.drive[ch].rate_limit),) * 2
        row["time_no_load"] = max(abs(hi - u0), abs(u0 - lo)) / rates[0]
        row["time_design_load"] = max(abs(hi - u0), abs(u0 - lo)) / rates[1]
        rows.append(row)
    return rows


def _abrupt_section(inputs: PlanInputs, ops: Sequence[OperatingPoint]) -> PlanSection:
    sec = PlanSection("abrupt", "Abrupt accelerations from full-rate control deflection", "Section 4.4.1, (4.21)")
    for op, tag in zip(ops, ("", "_trim"), strict=False):
        rows = abrupt_accelerations(inputs, op)
        for row in rows:
            name = row["control"]
            ch, _, env = name.partition("@")
            key, label, unit = _PRIMARY[name]
            suffix = f"_{env}" if env else ""
            sec.add(f"{ch}_trim{tag}", f"{ch} at trim ({op.label})", row["trim"], "deg")
            for end in ("lower", "upper"):
                sec.add(
                    f"{ch}_{end}{suffix}{tag}",
                    f"{ch} {end} end{' (lift envelope)' if env else ''} ({op.label})",
                    row[end],
                    "deg",
                    limit=row[f"{end}_limit"],
                )
                v = row[f"{end}_response"][key]
                sec.add(
                    f"{key}_{end}{suffix}{tag}",
                    f"{label} at the {end} {ch} limit ({op.label})",
                    v,
                    unit,
                    limit=row[f"{end}_limit"],
                    equation="(4.21)",
                )
            if ch == "throttle":
                c = [
                    float(tifs_aero.thrust(row[x], op.tas, op.altitude, inputs.tifs))
                    for x in ("trim", "lower", "upper")
                ]
                sec.add(f"thrust_increase{tag}", f"Delta T_max ({op.label})", c[2] - c[0], "lb")
                sec.add(f"thrust_decrease{tag}", f"Delta T_min ({op.label})", c[1] - c[0], "lb")
        sec.tables[f"abrupt{tag}"] = {
            "caption": f"Abrupt accelerations, {op.label}: every response of each control (the coupling of 4.21)",
            "columns": ["control", "trim [deg]", "to [deg]", "limit", *[f"{r}" for r in _RESPONSES], "t_no_load [s]"],
            "rows": [
                [
                    r["control"],
                    r["trim"] / DEG,
                    r[end] / DEG,
                    r[f"{end}_limit"],
                    *[r[f"{end}_response"][k] / (DEG if k.endswith("dot") else 1.0) for k in _RESPONSES],
                    r["time_no_load"],
                ]
                for r in rows
                for end in ("lower", "upper")
            ],
        }
        _one_frame_steps(inputs, sec, op, tag)
        sec.add(f"alpha{tag}", f"alpha ({op.label})", op.alpha, "deg")
        sec.add(f"qbar{tag}", f"dynamic pressure ({op.label})", op.qbar, "psf")
    sec.notes.append(
        "n in g (wind axes, 4.21), angular accelerations in deg/s^2 (body axes, I omega-dot = Delta M). The "
        "elevator's hinge-moment limit is about its trim (the trim tab, Table 4.1); the others about zero. "
        "The report moves the DLF abruptly to +-35 deg; 'within the lift envelope' keeps it inside stall, buffet "
        "and the aft-fuselage line at the trim alpha, which the safety trip enforces on the command."
    )
    return sec


def _one_frame_steps(inputs: PlanInputs, sec: PlanSection, op: OperatingPoint, tag: str) -> None:
    """For :func:`_abrupt_section`: a truly one-frame step is bounded by the safety trip's command-rate monitors
    (config/safety.yaml rate_max on cmd.<control>, a VSS malfunction detector), not by (4.21)'s limits."""
    for ch, rate in inputs.command_rate_max.items():
        step = rate / FRAME_RATE
        sec.add(
            f"{ch}_one_frame_step{tag}",
            f"largest one-frame {ch} command step ({op.label})",
            step,
            "deg",
            limit=f"rate_monitor.{ch}",
        )
        if ch in _PRIMARY:
            key, label, unit = _PRIMARY[ch]
            d = responses(inputs.tifs, op, **{ch: op.controls[ch] - step}) - responses(inputs.tifs, op)
            sec.add(
                f"{key}_one_frame{tag}",
                f"{label} of a one-frame {ch} step down ({op.label})",
                float(d[_RESPONSES.index(key)]),
                unit,
                limit=f"rate_monitor.{ch}",
                equation="(4.21)",
            )


def control_jacobian(aircraft: AircraftModel, op: OperatingPoint, names: Sequence[str], h: float = 1e-4) -> np.ndarray:
    """d(body force [N], body moment about the c.g. [N m]) / d(control [rad]) at ``op``, central differences."""
    cols = []
    for n in names:
        up = op.coefficients(aircraft, **{n: op.controls[n] + h})
        dn = op.coefficients(aircraft, **{n: op.controls[n] - h})
        cols.append(np.concatenate([up["force"] - dn["force"], up["moment"] - dn["moment"]]) / (2 * h))
    return np.array(cols).T


def cg_offset(inputs: PlanInputs, op: OperatingPoint, model_trim: trim.TrimResult) -> PlanSection:
    """Section 4.4.1 with the c.g.'s apart, (4.5)-(4.9) at the instant after an abrupt model input (rates zero,
    body axes parallel, so (4.22)): the TIFS c.g. must feel n_m + omega-dot_m x r (r: TIFS c.g. from the model
    c.g., seats aligned) and the angular accelerations of the model. Each model control is stepped; the TIFS
    control increments that match it follow from the control-effectiveness matrix at ``op`` (linear in the
    step), with and without the offset, and the largest step the TIFS can follow."""
    sec = PlanSection("cg_offset", "Abrupt model inputs, with the c.g. offset", "Section 4.4.1, (4.5)-(4.9), (4.22)")
    st = inputs.settings
    m, t = inputs.model, inputs.tifs
    r = m.pilot_from_cg - t.pilot_from_cg  # TIFS c.g. in the model's body axes [m]
    sec.add("offset_x", "x-bar (TIFS c.g. ahead of the model c.g.)", r[0], "ft")
    sec.add("offset_z", "z-bar (TIFS c.g. below the model c.g.)", r[2], "ft")
    mo = trim_operating_point(model_trim, "model trim")
    names = list(VSS_CHANNELS)
    jac = control_jacobian(t, op, names)
    step = st.model_elevator_step
    rows = []
    for mc_name in [c for c in ("elevator", "aileron", "rudder") if c in m.controls]:
        c0 = mo.coefficients(m)
        c1 = mo.coefficients(m, **{mc_name: mo.controls[mc_name] + step})
        d_force_m, d_moment_m = c1["force"] - c0["force"], c1["moment"] - c0["moment"]
        omega_dot = np.linalg.solve(m.inertia, d_moment_m)
        for tag, rr in (("", r), ("_coincident", np.zeros(3))):
            need = np.concatenate([t.mass * (d_force_m / m.mass + np.cross(omega_dot, rr)), t.inertia @ omega_dot])
            du, *_ = np.linalg.lstsq(jac, need, rcond=None)
            s_max, lim, sign = _largest_step(inputs, op, names, du)
            mlo, mhi = m.controls[mc_name].travel
            room_m = min(mhi - mo.controls[mc_name], mo.controls[mc_name] - mlo) / step
            if room_m < s_max:
                s_max, lim = room_m, f"model_travel.{mc_name}"
            if tag == "":
                sec.data[f"{mc_name}_step_sign"] = sign
                if mc_name == "elevator":
                    _one_frame_model_step(inputs, sec, op, du[names.index("direct_lift_flap")] * sign, step)
            rows.append(
                {
                    "model_control": mc_name,
                    "offset": tag == "",
                    "per_unit": dict(zip(names, du.tolist(), strict=True)),
                    "largest_step": s_max * step,
                    "limit": lim,
                    "omega_dot": omega_dot.tolist(),
                }
            )
            sec.add(
                f"largest_{mc_name}_step{tag}",
                f"largest abrupt model {mc_name} step the TIFS follows{' (c.g.s coincident)' if tag else ''}",
                s_max * step,
                "deg",
                limit=lim,
            )
            for ch in ("direct_lift_flap", "elevator", "side_force_surface", "throttle"):
                sec.add(
                    f"{ch}_per_model_{mc_name}{tag}",
                    f"TIFS Delta {ch} per model Delta {mc_name}{' (coincident)' if tag else ''}",
                    du[names.index(ch)] / step,
                )
        if mc_name == "elevator":
            _elevator_offset_terms(sec, op, t, model_trim, r, omega_dot, step)
    sec.tables["steps"] = {
        "caption": "TIFS control increments [deg per deg of model control] that match an abrupt model input",
        "columns": ["model control", "c.g. offset", *names, "largest step [deg]", "limit"],
        "rows": [
            [
                r_["model_control"],
                "yes" if r_["offset"] else "no",
                *[r_["per_unit"][n] / step for n in names],
                r_["largest_step"] / DEG,
                r_["limit"],
            ]
            for r_ in rows
        ],
    }
    sec.data["direct_lift_flap_trim"] = op.controls["direct_lift_flap"]
    sec.notes.append(
        "linear in the step about the trim: the TIFS control effectiveness is taken at the trim; the DLF's room "
        "is its lift through (3.12) (a lift decrement needs less travel below the trim, where the flap is steeper)"
    )
    return sec


def _one_frame_model_step(inputs: PlanInputs, sec: PlanSection, op: OperatingPoint, du: float, step: float) -> None:
    """For :func:`cg_offset`: the largest model elevator step taken in one frame whose DLF command (through the
    (3.12) shape, as the law commands it) stays under the command-rate monitor (config/safety.yaml rate_max)."""
    rate = inputs.command_rate_max.get("direct_lift_flap")
    if rate is None or abs(du) < 1e-12:
        return
    u0 = op.controls["direct_lift_flap"]
    (linear,) = dlf_linear_equivalent(inputs, u0, (u0 + math.copysign(rate / FRAME_RATE, du),))
    sec.add(
        "largest_one_frame_elevator_step",
        "largest model elevator step in one frame (the DLF command-rate monitor)",
        abs((linear - u0) / du) * step,
        "deg",
        limit="rate_monitor.direct_lift_flap",
    )


def _largest_step(inputs: PlanInputs, op: OperatingPoint, names: Sequence[str], du: np.ndarray):
    """For :func:`cg_offset`: the largest multiple of the TIFS control increments ``du`` (per unit model step)
    that every control can reach from ``op``, the limit met first, and the model step's sign that meets it."""
    s_max, lim, sign = math.inf, "", -1.0
    for j, ch in enumerate(names):
        if abs(du[j]) < 1e-12:
            continue
        ref = op.controls[ch] if ch == "elevator" else 0.0
        if ch == "direct_lift_flap":
            (lo, llim), (hi, hlim) = dlf_lift_envelope(inputs, op)
            lo, hi = dlf_linear_equivalent(inputs, op.controls[ch], (lo, hi))
        else:
            (lo, llim), (hi, hlim) = available_range(inputs, ch, qbar=op.qbar, alpha=op.alpha, reference=ref)
        u0 = op.controls[ch]
        room = min((hi - u0) / abs(du[j]), (u0 - lo) / abs(du[j]))  # the step may have either sign
        if room < s_max:
            up = (hi - u0) <= (u0 - lo)  # the control's binding end is its upper one
            s_max, lim = room, hlim if up else llim
            sign = 1.0 if up == (du[j] > 0) else -1.0  # the model step's sign that drives it there
    return s_max, lim, sign


def dlf_linear_equivalent(inputs: PlanInputs, trim_position: float, positions):
    """The DLF increments at the trim's lift slope that make the lift of ``positions`` through the (3.12) shape,
    as the law commands them (docs/model_following.md, "Control shapes"): u0 + (E(u) - E(u0)) / E'(u0)."""
    shape = model_following.control_shapes(inputs.tifs)["direct_lift_flap"]
    e0, k0 = shape.value(trim_position), shape.derivative(trim_position)
    return tuple(float(trim_position + (shape.value(u) - e0) / k0) for u in positions)


def dlf_shaped_position(inputs: PlanInputs, trim_position: float, increment: float) -> float:
    """The DLF position that makes the lift of a linear ``increment`` at the trim's slope, through (3.12)."""
    shape = model_following.control_shapes(inputs.tifs)["direct_lift_flap"]
    return float(shape.position(trim_position, increment))


def _elevator_offset_terms(
    sec: PlanSection,
    op: OperatingPoint,
    t: AircraftModel,
    model_trim: trim.TrimResult,
    r: np.ndarray,
    omega_dot: np.ndarray,
    step: float,
) -> None:
    """For :func:`cg_offset`: the lift and drag terms of (4.22) for an abrupt model elevator step, per degree."""
    qd = omega_dot[1]
    am = model_trim.outputs["alpha"]
    sec.add("model_q_dot_per_deg", "model q-dot per degree of elevator", qd / (step / DEG), "deg/s^2")
    sec.add(
        "lift_term",
        "q-dot_m (alpha_m z-bar - x-bar) per degree",
        qd * (am * r[2] - r[0]) / (step / DEG),
        "ft/s^2",
        equation="(4.22), lift",
    )
    sec.add(
        "drag_term",
        "q-dot_m (z-bar - alpha_m x-bar) per degree",
        qd * (r[2] - am * r[0]) / (step / DEG),
        "ft/s^2",
        equation="(4.22), drag",
    )
    sec.add(
        "lift_coefficient_term",
        "TIFS Delta C_L for the offset, per degree",
        -t.mass * qd * (am * r[2] - r[0]) / (op.qbar * t.wing_area) / (step / DEG),
    )


def steady_roll(inputs: PlanInputs, op: OperatingPoint) -> dict[str, float]:
    """Section 4.4.2: the steady roll rate with the aileron at its hinge-moment (or travel) limit.

    (4.23): C_l(delta_a,EXT, p) = 0 alone (rudder and SFS at trim), the report's approximation; and the full
    solution of (3.22), (4.16), (4.17) "simultaneously for delta_a maximum ... C_Y = 0 and C_l = C_n = 0" with
    the rudder and SFS solved too (beta = 0, r = 0).
    """
    t = inputs.tifs
    (lo, llim), (hi, hlim) = available_range(inputs, "aileron", qbar=op.qbar, alpha=op.alpha)
    out: dict[str, float] = {"aileron_lower": lo, "aileron_upper": hi}
    out["aileron_limit"] = hlim  # type: ignore[assignment]

    def coeffs(da, p, dr=None, dy=None):
        ctl = {**op.controls, "aileron": da}
        if dr is not None:
            ctl.update(rudder=dr, side_force_surface=dy)
        return coefficients(t, ctl, tas=op.tas, altitude=op.altitude, alpha=op.alpha, beta=op.beta, p=p)

    scale = op.qbar * t.wing_area * t.span
    for end, da in (("upper", hi), ("lower", lo)):
        p_approx = _root(lambda p, da=da: coeffs(da, p)["moment"][0], -3.0, 3.0)

        def eqs(x, da=da):
            c = coeffs(da, x[0], x[1], x[2])
            return [c["force"][1] / (op.qbar * t.wing_area), c["moment"][0] / scale, c["moment"][2] / scale]

        x0 = [p_approx, op.controls["rudder"], op.controls["side_force_surface"]]
        sol = optimize.least_squares(eqs, x0, xtol=1e-14, ftol=1e-14, gtol=1e-14)
        out[f"p_approx_{end}"] = p_approx
        out[f"p_{end}"] = float(sol.x[0])
        out[f"rudder_{end}"] = float(sol.x[1])
        out[f"side_force_surface_{end}"] = float(sol.x[2])
        out[f"residual_{end}"] = float(np.max(np.abs(sol.fun)))
    return out


def _steady_roll_section(inputs: PlanInputs, ops: Sequence[OperatingPoint]) -> PlanSection:
    sec = PlanSection("steady_roll", "Steady rolling performance", "Section 4.4.2, (4.23), (4.24)")
    for op, tag in zip(ops, ("", "_trim"), strict=False):
        r = steady_roll(inputs, op)
        sec.add(
            f"aileron_limit{tag}",
            f"delta_a,EXT ({op.label})",
            r["aileron_upper"],
            "deg",
            limit=str(r["aileron_limit"]),
            equation="(4.23), Table 4.1",
        )
        p = min(abs(r["p_approx_upper"]), abs(r["p_approx_lower"]))
        sec.add(f"roll_rate_approx{tag}", f"steady roll rate, (4.23) alone ({op.label})", p, "deg/s", equation="(4.23)")
        pf = min(abs(r["p_upper"]), abs(r["p_lower"]))
        sec.add(
            f"roll_rate{tag}",
            f"steady roll rate, C_Y = C_l = C_n = 0 ({op.label})",
            pf,
            "deg/s",
            equation="(3.22), (4.16), (4.17)",
        )
        sec.add(
            f"rudder_in_roll{tag}",
            f"rudder needed in the roll ({op.label})",
            max(abs(r["rudder_upper"]), abs(r["rudder_lower"])),
            "deg",
        )
        sec.add(
            f"sfs_in_roll{tag}",
            f"SFS needed in the roll ({op.label})",
            max(abs(r["side_force_surface_upper"]), abs(r["side_force_surface_lower"])),
            "deg",
        )
    return sec


def normal_acceleration(inputs: PlanInputs, *, with_trims: bool = True) -> PlanSection:
    """Section 4.4.3: steady normal acceleration, one-to-one. The model's pull-up line (elevator trimming C_m
    with the pitch rate of the maneuver, 4.49), the TIFS's C_L = (W/S)/(W/S)_m C_L,m and its DLF at the model's
    alpha, against the DLF limits and the 75 % load-factor envelope (Figures 4.2-4.7 as derived in
    core/physics/envelopes.py)."""
    sec = PlanSection("normal_acceleration", "Steady normal acceleration, one-to-one", "Section 4.4.3, Figure 4.4")
    ve = inputs.equivalent_airspeed
    ratio = inputs.wing_loading_ratio()
    v = inputs.true_airspeed
    cfg = inputs.configuration
    qbar = inputs.dynamic_pressure
    m = inputs.model

    def model_at(n):
        """(4.49): the model at load factor n, pitch rate g (n - 1)/V, elevator trimming C_m."""
        clm = n * m.weight / (qbar * m.wing_area)
        return _model_alpha_for_lift(inputs, clm, tas=v, q=G0 * (n - 1.0) / v), clm

    loads = np.linspace(0.6, 2.0, 8)
    a, b = _fit_line(*zip(*[model_at(float(n)) for n in loads], strict=True))
    sec.add("model_line_intercept", "model pull-up line C_L,m = a + b alpha_m: a", a, equation="(4.49)")
    sec.add("model_line_slope", "model pull-up line: b", b, "1/deg")
    sec.add("tifs_line_intercept", "TIFS C_L = a + b alpha_m: a", ratio * a, equation="(4.25)")
    sec.add("tifs_line_slope", "TIFS line: b", ratio * b, "1/deg")
    points = {}

    def margins(n):
        am, clm = model_at(n)
        cl = ratio * clm
        dz = dlf_for_lift(inputs.tifs, cl, alpha=am, tas=v, altitude=inputs.altitude, controls=cfg)
        points[n] = {"load_factor": n, "alpha_deg": am / DEG, "C_L": cl, "delta_z_deg": dz / DEG}
        return lift_margins(inputs, alpha=am, delta_z=dz, lift_coefficient=cl, ve=ve, configuration=cfg, load_factor=n)

    res = find_edges(margins, 1.0, 0.0, 3.0, 24, xtol=1e-5)
    for side in ("lower", "upper"):
        for lim in ("dlf_operational", "aft_fuselage", "stall", "buffet", "load_factor"):
            v = res[f"{side}_crossings"].get(lim, math.nan)
            sec.add(
                f"load_factor[{lim}]_{side}",
                f"{side} load factor where {limit_label(lim)} is reached",
                v,
                "g",
                limit=lim,
            )
    sec.add(
        "load_factor_min",
        "lowest load factor n = -n_z (report method)",
        res["lower"].value,
        "g",
        limit=res["lower"].limit,
    )
    sec.add("load_factor_max", "highest load factor (report method)", res["upper"].value, "g", limit=res["upper"].limit)
    nlo, nhi = inputs.envelope.limits(ve, 0.0)
    sec.add("envelope_min", "75 % envelope n_min at this speed (derived)", float(nlo), "g")
    sec.add("envelope_max", "75 % envelope n_max at this speed (derived)", float(nhi), "g")
    if with_trims:
        _load_factor_trim_range(inputs, sec, res)
    sec.data["points"] = [points[k] for k in sorted(points)]
    sec.data["envelope"] = {"n_min": float(nlo), "n_max": float(nhi)}
    sec.notes.append(
        "The load-factor limits of Figures 4.2-4.7 are images the text does not hold; the envelope is the one "
        "the safety trip enforces (config/safety.yaml: derived from the C-131H design values at 75 %)."
    )
    return sec


def _load_factor_trim_range(inputs: PlanInputs, sec: PlanSection, res: Mapping[str, Any]) -> None:
    """The 6-DOF pull-up trims of :func:`normal_acceleration`, searched near the report method's edges ``res``."""
    ve = inputs.equivalent_airspeed
    sweep = TrimSweep(lambda n, near: matched_trim(inputs, ve, load_factor=n, near=near))
    tres = find_edges(
        lambda n: trim_margins(inputs, sweep(n)[1], load_factor=n),
        1.0,
        0.0,
        3.0,
        10,
        xtol=1e-4,
        stop_at_first=True,
        guess=(res["lower"].value, res["upper"].value),
    )
    sec.add(
        "load_factor_min_trim",
        "lowest load factor (6-DOF trims)",
        tres["lower"].value,
        "g",
        limit=tres["lower"].limit,
    )
    sec.add(
        "load_factor_max_trim",
        "highest load factor (6-DOF trims)",
        tres["upper"].value,
        "g",
        limit=tres["upper"].limit,
    )
