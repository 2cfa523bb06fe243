"""The hot path, generated: an aircraft file compiled into plain Python functions, and the fused RK4 step.

Once per aircraft, the parsed expressions of :mod:`.aircraft` (definitions, thrust, coefficients, tables),
the force and moment assembly and the equations of motion of :mod:`.rigid_body` become the source of a few
functions (``aero``, ``thrust``, ``prep``, ``deriv_p``/``deriv``, ``evaluate``, ``rk4``), compiled twice: with
:mod:`math` for one airplane (**scalar**) and with numpy ufuncs for an ensemble (**vector**). Same operations in
the same order as the reference numpy code, so the results agree to rounding; a scalar call that raises falls
back to the reference path. Mass, geometry and c.g. are constants of the source (:func:`compile_aircraft`
caches per aircraft).

Design notes (why, each generated function, scalar semantics): docs/physics.md.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..contract.units import G0
from . import atmosphere
from .codegen_aero import AeroBuilder
from .codegen_expr import FLOW_ARGS, RATE_STEP, SCALAR_NAMESPACE, VECTOR_NAMESPACE, literal, scalar_table

N_STATES = 12
GUST_NONE, GUST_VELOCITY, GUST_ANGLES = 0, 1, 2
FALLBACK_ERRORS = (ArithmeticError, ValueError, TypeError)  # a scalar kernel's way of saying "NaN or inf"


# ---------------------------------------------------------------------------------------------------------
# The equations of motion
# ---------------------------------------------------------------------------------------------------------
def _indent(lines: Sequence[str], n: int = 1) -> list[str]:
    pad = "    " * n
    return [pad + ln for ln in lines]


def _gust_lines(full: bool) -> list[str]:
    """Total aerodynamic quantities from the inertial ones and the held gust (rigid_body.FlightDynamics._flow)."""
    return [
        "if gk == 0:",
        "    V_t = V_i; a_t = alpha_i; b_t = beta_i; pt = p; qt = q; rt = r",
        "elif gk == 1:",
        "    ut = u - g0; vt = v - g1; wt = w - g2",
        "    V_t = sqrt(ut * ut + vt * vt + wt * wt)",
        "    a_t = atan2(wt, ut)",
        "    b_t = asin(clip1(vt / V_t))",
        "    pt = p + g3; qt = q + g4; rt = r + g5",
        "else:",
        "    V_t = V_i + g0; a_t = alpha_i + g1; b_t = beta_i + g2",
        "    pt = p + g3; qt = q + g4; rt = r + g5",
        "h_p = origin - x2",
        "rho, a_snd = isa(h_p)",
        "qbar = 0.5 * rho * V_t ** 2",
        f"V_e = V_t * sqrt(rho / {literal(atmosphere.RHO0)})",
        "mach = V_t / a_snd",
    ]


def _angle_rates(prefix: str, uu: str, vv: str, ww: str, ud: str, vd: str, wd: str) -> list[str]:
    """transforms.angle_rates_from_velocity: (V-dot, alpha-dot, beta-dot) of a velocity and its body rate."""
    p = prefix
    return [
        f"{p}s = sqrt({uu} * {uu} + {vv} * {vv} + {ww} * {ww})",
        f"{p}Vd = ({uu} * {ud} + {vv} * {vd} + {ww} * {wd}) / {p}s",
        f"{p}ad = ({uu} * {wd} - {ww} * {ud}) / ({uu} * {uu} + {ww} * {ww})",
        f"{p}bd = ({p}s * {vd} - {vv} * {p}Vd) / ({p}s * sqrt({uu} * {uu} + {ww} * {ww}))",
    ]


# AircraftState output -> local of the generated ``evaluate``
_EVALUATE_OUTPUTS = {
    "north": "x0",
    "east": "x1",
    "down": "x2",
    "altitude": "h_p",
    "u": "u",
    "v": "v",
    "w": "w",
    "p": "p",
    "q": "q",
    "r": "r",
    "phi": "phi",
    "theta": "theta",
    "psi": "psi",
    "p_dot": "pd",
    "q_dot": "qd",
    "r_dot": "rd",
    "airspeed": "V_t",
    "alpha": "a_t",
    "beta": "b_t",
    "airspeed_dot": "tVd",
    "alpha_dot": "tad",
    "beta_dot": "tbd",
    "dynamic_pressure": "qbar",
    "equivalent_airspeed": "V_e",
    "mach": "mach",
    "inertial_speed": "V_i",
    "alpha_inertial": "alpha_i",
    "beta_inertial": "beta_i",
    "gamma": "atan2(-dd, hypot(nd, ed))",
    "chi": "atan2(ed, nd)",
    "n_x": "n_x",
    "n_y": "n_y",
    "n_z": "n_z",
    "n_x_pilot": "n_xp",
    "n_y_pilot": "n_yp",
    "n_z_pilot": "n_zp",
}


class DynamicsSource:
    """The generated source of one aircraft's equations of motion (full or small-angle set).

    ``inertia_inv`` and ``g`` as :class:`.FlightDynamics` holds them."""

    def __init__(self, aircraft, equations: str, rate_vars: Sequence[str], inertia_inv: np.ndarray, g: float):
        self.ac = aircraft
        self.equations = equations
        self.rate_vars = tuple(rate_vars)
        self.aero = AeroBuilder(aircraft, rate_vars)
        if equations == "small_angle" and not self.aero.wind:
            raise NotImplementedError("the small-angle set with body-axis force fits uses the reference path")
        self.inertia = np.asarray(aircraft.inertia, dtype=float)
        self.inv = np.asarray(inertia_inv, dtype=float)
        self.g = float(g)
        self.n_controls = len(aircraft.controls)
        self.controls = [f"c{i}" for i in range(self.n_controls)]
        self.args = ", ".join([*(f"x{i}" for i in range(N_STATES)), *self.controls, "thrust", "gk"])
        self.args += ", g0, g1, g2, g3, g4, g5, origin"

    # -- pieces -----------------------------------------------------------------------------------------
    def _kinematics(self) -> list[str]:
        """Trigonometry of the attitude, NED velocity (body_to_earth) and Euler rates (euler_rates)."""
        return [
            "sf = sin(phi); cf = cos(phi); st = sin(theta); ct = cos(theta); ss = sin(psi); cs = cos(psi)",
            "e00 = ct * cs; e01 = ct * ss; e02 = -st",
            "e10 = sf * st * cs - cf * ss; e11 = sf * st * ss + cf * cs; e12 = sf * ct",
            "e20 = cf * st * cs + sf * ss; e21 = cf * st * ss - sf * cs; e22 = cf * ct",
            "nd = e00 * u + e10 * v + e20 * w",
            "ed = e01 * u + e11 * v + e21 * w",
            "dd = e02 * u + e12 * v + e22 * w",
            "tt = tan(theta)",
            "qsrc = q * sf + r * cf",
            "phid = p + tt * qsrc",
            "thetad = q * cf - r * sf",
            "psid = qsrc / ct",
        ]

    def _omega_dot(self, s: str, coupling: bool) -> list[str]:
        """omega-dot = I^-1 (M - omega x I omega) (angular_acceleration), for moment set ``s``."""
        inv = self.inv
        lines = []
        if coupling:
            i_ = self.inertia
            rows = []
            for k in range(3):
                rows.append(f"{literal(i_[k, 0])} * p + {literal(i_[k, 1])} * q + {literal(i_[k, 2])} * r")
            if not s:
                lines += [f"hx = {rows[0]}", f"hy = {rows[1]}", f"hz = {rows[2]}"]
                lines += ["crx = q * hz - r * hy", "cry = r * hx - p * hz", "crz = p * hy - q * hx"]
            lines += [f"rx{s} = mx{s} - crx", f"ry{s} = my{s} - cry", f"rz{s} = mz{s} - crz"]
        else:
            lines += [f"rx{s} = mx{s}", f"ry{s} = my{s}", f"rz{s} = mz{s}"]
        for k, n in enumerate(("pd", "qd", "rd")):
            lines.append(
                f"{n}{s} = {literal(inv[k, 0])} * rx{s} + {literal(inv[k, 1])} * ry{s} + {literal(inv[k, 2])} * rz{s}"
            )
        return lines

    def _full_forces(self, s: str) -> list[str]:
        """Translational accelerations of the full set (rigid_body_derivatives) for force set ``s``."""
        m = literal(self.ac.mass)
        lines = []
        if not s:
            g = literal(self.g)
            lines += [
                f"gx = -{g} * st; gy = {g} * sf * ct; gz = {g} * cf * ct",
                "cvx = q * w - r * v; cvy = r * u - p * w; cvz = p * v - q * u",
            ]
        lines += [
            f"ud{s} = fx{s} / {m} + gx - cvx",
            f"vd{s} = fy{s} / {m} + gy - cvy",
            f"wd{s} = fz{s} / {m} + gz - cvz",
        ]
        lines += self._omega_dot(s, coupling=True)
        return lines

    def _small_forces(self, s: str, names: Callable[[str], str]) -> list[str]:
        """The small-angle set (2.2), (2.3), (2.8), (2.18), (2.13), (2.22) for coefficient set ``s``."""
        m = literal(self.ac.mass)
        g = literal(self.g)
        c_lift, c_drag, c_side = (names(n) for n in self.aero.layout.force_names)
        lines = []
        if not s:
            lines.append("sin_gamma = st - beta_i * sf * ct - alpha_i * ct * cf")
        lines += [
            f"Vd{s} = -{g} * sin_gamma - qs * {c_drag} / {m} + thrust_n / {m}",
            f"c_z{s} = -({c_lift} + {c_drag} * a_t)",
            f"c_y{s} = {c_side} - {c_drag} * b_t",
            f"ad{s} = qs * c_z{s} / ({m} * V_i) + {g} * cf * ct / V_i + q - p * beta_i - alpha_i * Vd{s} / V_i",
            f"bd{s} = qs * c_y{s} / ({m} * V_i) + {g} * sf * ct / V_i - beta_i * Vd{s} / V_i - r + p * alpha_i",
            f"ud{s} = Vd{s} * sca * scb - V_i * ssa * scb * ad{s} - V_i * sca * ssb * bd{s}",
            f"vd{s} = Vd{s} * ssb + V_i * scb * bd{s}",
            f"wd{s} = Vd{s} * ssa * scb + V_i * sca * scb * ad{s} - V_i * ssa * ssb * bd{s}",
        ]
        lines += self._omega_dot(s, coupling=False)
        return lines

    def _totals(self, s: str) -> list[str]:
        """Rates of the inertial and total (V, alpha, beta) for force set ``s`` (FlightDynamics._total_rates)."""
        lines = []
        if self.equations == "full":
            lines += _angle_rates(f"ir{s}_", "u", "v", "w", f"ud{s}", f"vd{s}", f"wd{s}")
            lines.append(f"iVd{s} = ir{s}_Vd; iad{s} = ir{s}_ad; ibd{s} = ir{s}_bd")
        else:
            lines.append(f"iVd{s} = Vd{s}; iad{s} = ad{s}; ibd{s} = bd{s}")
        lines.append("if gk == 1:")
        lines += _indent(_angle_rates(f"tr{s}_", "ut", "vt", "wt", f"ud{s}", f"vd{s}", f"wd{s}"))
        lines.append(f"    tVd{s} = tr{s}_Vd; tad{s} = tr{s}_ad; tbd{s} = tr{s}_bd")
        lines.append("else:")
        lines.append(f"    tVd{s} = iVd{s}; tad{s} = iad{s}; tbd{s} = ibd{s}")
        return lines

    def _body(self, want_all: bool) -> list[str]:
        """The body of ``deriv`` (``want_all`` False: the state derivative) or ``evaluate`` (every output):
        state, gusted flow, aerodynamics, forces per rate probe, the alpha-dot / beta-dot solve, the combination."""
        full = self.equations == "full"
        lines = [
            "p = x6; q = x7; r = x8; phi = x9; theta = x10; psi = x11",
        ]
        if full:
            lines += [
                "u = x3; v = x4; w = x5",
                "V_i = sqrt(u * u + v * v + w * w)",
                "alpha_i = atan2(w, u)",
                "beta_i = asin(clip1(v / V_i))",
            ]
        else:
            lines += [
                "V_i = x3; alpha_i = x4; beta_i = x5",
                "sca = cos(alpha_i); ssa = sin(alpha_i); scb = cos(beta_i); ssb = sin(beta_i)",
                "u = V_i * sca * scb; v = V_i * ssb; w = V_i * ssa * scb",
            ]
        lines += _gust_lines(full)
        flow = {"alpha": "a_t", "beta": "b_t", "p": "pt", "q": "qt", "r": "rt", "alpha_dot": "0.0"}
        flow.update({"beta_dot": "0.0", "V": "V_t", "V_e": "V_e", "mach": "mach", "qbar": "qbar", "h_p": "h_p"})
        lines += self.aero.block(flow, "thrust")
        lines += self._kinematics()
        n_rates = len(self.rate_vars)
        sets = [""] + [f"_{i}" for i in range(n_rates)]
        for i, s in enumerate(sets):
            names = self.aero.base if i == 0 else self.aero.variant(i - 1)
            lines += self._full_forces(s) if full else self._small_forces(s, names)
            lines += self._totals(s)
        # the affine alpha-dot / beta-dot equation: out = b + A in, solve (I - A) in = b
        tot = {"alpha_dot": "tad", "beta_dot": "tbd"}
        combined = ["ud", "vd", "wd", "pd", "qd", "rd"]
        if full:
            names_x = ["nd", "ed", "dd", "ud", "vd", "wd", "pd", "qd", "rd", "phid", "thetad", "psid"]
        else:
            names_x = ["nd", "ed", "dd", "Vd", "ad", "bd", "pd", "qd", "rd", "phid", "thetad", "psid"]
            combined = ["Vd", "ad", "bd", "pd", "qd", "rd"]
        quantities = list(combined)
        if want_all:
            quantities += ["iVd", "iad", "ibd", "tVd", "tad", "tbd", "fx", "fy", "fz", "mx", "my", "mz"]
            quantities += [f"_v_{n}" for n in self.aero.layout.coefficient_names]
        lines += self._rate_solution(tot, n_rates)
        lines += self._combination(quantities, n_rates)
        if not want_all:
            lines.append(f"return ({', '.join(names_x)},)")
            return lines
        return lines + self._evaluation_return(names_x)

    def _rate_solution(self, tot: dict[str, str], n_rates: int) -> list[str]:
        """The affine alpha-dot / beta-dot equation out = b + A in, solved as (I - A) in = b: weights w_i."""
        lines: list[str] = []
        if n_rates == 1:
            m0 = tot[self.rate_vars[0]]
            lines += [
                f"a00 = ({m0}_0 - {m0}) / {RATE_STEP!r}",
                f"sol0 = {m0} / (1.0 - a00)",
                f"w0 = sol0 / {RATE_STEP!r}",
            ]
        elif n_rates == 2:
            m0, m1 = tot[self.rate_vars[0]], tot[self.rate_vars[1]]
            lines += [
                f"a00 = ({m0}_0 - {m0}) / {RATE_STEP!r}; a10 = ({m1}_0 - {m1}) / {RATE_STEP!r}",
                f"a01 = ({m0}_1 - {m0}) / {RATE_STEP!r}; a11 = ({m1}_1 - {m1}) / {RATE_STEP!r}",
                "d00 = 1.0 - a00; d11 = 1.0 - a11; det = d00 * d11 - a01 * a10",
                f"sol0 = ({m0} * d11 + a01 * {m1}) / det",
                f"sol1 = (d00 * {m1} + a10 * {m0}) / det",
                f"w0 = sol0 / {RATE_STEP!r}; w1 = sol1 / {RATE_STEP!r}",
            ]
        return lines

    def _combination(self, quantities: list[str], n_rates: int) -> list[str]:
        """Every quantity = base + sum_i w_i (probe_i - base), as rigid_body._combine."""
        lines: list[str] = []
        for n in quantities:
            probes = [(i, self._probe_name(n, i)) for i in range(n_rates)]
            acc = n
            for i, pn in probes:
                if pn != n:
                    lines.append(f"{n}_c = {acc} + w{i} * ({pn} - {n})")
                    acc = f"{n}_c"
            if acc != n:
                lines.append(f"{n} = {acc}")
        return lines

    def _evaluation_return(self, names_x: list[str]) -> list[str]:
        """The specific forces, pilot-station accelerations (4.5) and the dict ``evaluate`` returns."""
        lines: list[str] = []
        rv = {rvn: f"sol{i}" for i, rvn in enumerate(self.rate_vars)}
        ps = self.ac.pilot_from_cg
        m = literal(self.ac.mass)
        g0 = literal(G0)
        lines += [
            f"sfx = fx / {m}; sfy = fy / {m}; sfz = fz / {m}",
            f"n_x = sfx / {g0}; n_y = sfy / {g0}; n_z = sfz / {g0}",
            f"rpx = {literal(ps[0])}; rpy = {literal(ps[1])}; rpz = {literal(ps[2])}",
            # eq. (4.5): n + (omega_dot x r + omega x (omega x r)) / g
            "wrx = q * rpz - r * rpy; wry = r * rpx - p * rpz; wrz = p * rpy - q * rpx",
            f"n_xp = n_x + ((qd * rpz - rd * rpy) + (q * wrz - r * wry)) / {g0}",
            f"n_yp = n_y + ((rd * rpx - pd * rpz) + (r * wrx - p * wrz)) / {g0}",
            f"n_zp = n_z + ((pd * rpy - qd * rpx) + (p * wry - q * wrx)) / {g0}",
        ]
        coeffs = ", ".join(f"{n!r}: _v_{n}" for n in self.aero.layout.coefficient_names)
        flow = {
            "alpha": "a_t",
            "beta": "b_t",
            "V": "V_t",
            "p": "pt",
            "q": "qt",
            "r": "rt",
            "alpha_dot": rv.get("alpha_dot", "0.0"),
            "beta_dot": rv.get("beta_dot", "0.0"),
            "qbar": "qbar",
            "V_e": "V_e",
            "mach": "mach",
            "h_p": "h_p",
        }
        lines += [
            "return {",
            f"    'xdot': ({', '.join(names_x)},),",
            f"    'flow': {{{', '.join(f'{k!r}: {v}' for k, v in flow.items())}}},",
            "    'inertial': (V_i, alpha_i, beta_i, u, v, w, p, q, r, iVd, iad, ibd),",
            "    'total': (tVd, tad, tbd),",
            f"    'coefficients': {{{coeffs}, 'T': _v_T}},",
            "    'thrust': thrust_n,",
            "    'force': (fx, fy, fz),",
            "    'moment': (mx, my, mz),",
            "    'omega_dot': (pd, qd, rd),",
            "    'specific_force': (sfx, sfy, sfz),",
            f"    'outputs': {{{', '.join(f'{k!r}: {v}' for k, v in _EVALUATE_OUTPUTS.items())}}},",
            "}",
        ]
        return lines

    def _probe_name(self, n: str, i: int) -> str:
        """The local holding quantity ``n`` of probe i (the base name if the probe cannot change it)."""
        return self.aero.variant(i)(n[3:]) if n.startswith("_v_") else f"{n}_{i}"

    def source(self) -> str:
        """The module source: ``prep``, ``deriv_p``, ``deriv``, ``evaluate`` and ``rk4``.

        ``prep(controls)`` computes what depends on the controls alone (held over a step); ``deriv_p`` is the
        derivative given it, so ``rk4`` runs ``prep`` once and ``deriv_p`` four times."""
        xs = [f"x{i}" for i in range(N_STATES)]
        flow_args = ["thrust", "gk", "g0", "g1", "g2", "g3", "g4", "g5", "origin"]
        body = self._body(want_all=False)
        full = self._body(want_all=True)
        prep_lines, names = self.aero.prep(self.controls, body)
        full_prep, _ = self.aero.prep(self.controls, full)
        pn = ", ".join(names)
        unpack = f"{pn}{',' if len(names) == 1 else ''} = prep({', '.join(self.controls)})" if names else ""
        out = [f"# generated by tifs_vss.core.physics.codegen from {self.ac.file} ({self.equations} equations)"]
        out.append(f"def prep({', '.join(self.controls)}):")
        out += _indent([*prep_lines, f"return ({pn}{',' if names else ''})"])
        out.append("")
        out.append(f"def deriv_p({', '.join([*xs, *flow_args, *names])}):")
        out += _indent(body)
        out.append("")
        call = ", ".join([*xs, *flow_args, *names])
        out.append(f"def deriv({self.args}):")
        out += _indent([unpack, f"return deriv_p({call})"] if names else [f"return deriv_p({call})"])
        out.append("")
        out.append(f"def evaluate({self.args}):")
        out += _indent([*full_prep, *full])
        out.append("")
        rest = ", ".join([*self.controls, *flow_args])
        tail = ", ".join([*flow_args, *names])
        out.append(f"def rk4({', '.join(xs)}, dt, {rest}):")
        steps = [unpack] if names else []
        steps.append("h = 0.5 * dt")
        steps.append(f"{', '.join(f'k1_{i}' for i in range(N_STATES))} = deriv_p({', '.join(xs)}, {tail})")
        for stage, (prev, factor) in enumerate((("k1", "h"), ("k2", "h"), ("k3", "dt")), start=2):
            args = ", ".join(f"x{i} + {factor} * {prev}_{i}" for i in range(N_STATES))
            steps.append(f"{', '.join(f'k{stage}_{i}' for i in range(N_STATES))} = deriv_p({args}, {tail})")
        steps.append("d6 = dt / 6.0")
        steps.append(
            "return ("
            + ", ".join(f"x{i} + d6 * (k1_{i} + 2.0 * k2_{i} + 2.0 * k3_{i} + k4_{i})" for i in range(N_STATES))
            + ",)"
        )
        out += _indent(steps)
        return "\n".join(out) + "\n"


def _aero_source(builder: AeroBuilder) -> str:
    """``aero(alpha, ..., h_p, c0.., thrust)`` and ``thrust(V, h_p, c0..)`` for the AircraftModel API."""
    controls = [f"c{i}" for i in range(len(builder.layout.control_names))]
    flow = {n: n for n in FLOW_ARGS}
    lines = [f"def aero({', '.join([*FLOW_ARGS, *controls, 'thrust'])}):"]
    body = builder.block(flow, "thrust")
    coeffs = ", ".join(f"_v_{n}" for n in builder.layout.coefficient_names)
    body.append(f"return ({coeffs}, _v_T, thrust_n, fx, fy, fz, mx, my, mz)")
    prep, _ = builder.prep(controls, body)
    lines += _indent([*prep, *body])
    t = builder.thrust_block()
    if t is not None:
        lines.append("")
        lines.append(f"def thrust(V, h_p, {', '.join(controls)}):")
        lines += _indent(t)
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------------------
# Compilation and caching
# ---------------------------------------------------------------------------------------------------------
@dataclass
class Compiled:
    """One generated source compiled with the scalar and the vector namespaces."""

    source: str
    scalar: dict[str, Callable]
    vector: dict[str, Callable]


def _compile(source: str, tables: dict[str, Any], filename: str) -> Compiled:
    code = compile(source, filename, "exec")
    spaces = []
    for base, table_fn in ((SCALAR_NAMESPACE, scalar_table), (VECTOR_NAMESPACE, lambda t: t)):
        ns = dict(base)
        ns.update({f"_T_{n}": table_fn(t) for n, t in tables.items()})
        exec(code, ns)  # the source is generated from the whitelisted AST only
        spaces.append({k: v for k, v in ns.items() if k in ("aero", "thrust", "prep", "deriv", "evaluate", "rk4")})
    return Compiled(source, spaces[0], spaces[1])


def _geometry_key(ac) -> tuple:
    return (
        ac.force_axes,
        float(ac.mass),
        ac.inertia.tobytes(),
        float(ac.wing_area),
        float(ac.chord),
        float(ac.span),
        np.asarray(ac.cg, float).tobytes(),
        np.asarray(ac.pilot_station, float).tobytes(),
        np.asarray(ac.thrust_point, float).tobytes(),
        float(ac.thrust_incidence),
        ac.thrust_unit,
    )


def _cache(ac) -> dict:
    # shared by with_cg/with_mass copies (their __dict__ is copied): keys carry the geometry
    cache = ac.__dict__.get("_codegen_cache")
    if cache is None:
        cache = ac.__dict__["_codegen_cache"] = {}
    return cache


def compile_aero(aircraft) -> Compiled:
    """The generated ``aero`` (and ``thrust``) of an aircraft, cached."""
    key = ("aero", _geometry_key(aircraft))
    cache = _cache(aircraft)
    if key not in cache:
        b = AeroBuilder(aircraft)
        cache[key] = _compile(_aero_source(b), aircraft.tables, f"<aero {aircraft.name}>")
    return cache[key]


def compile_dynamics(aircraft, equations: str, rate_vars: Sequence[str], inertia_inv: np.ndarray, g: float) -> Compiled:
    """The generated ``deriv``, ``evaluate`` and ``rk4`` of an aircraft's equations of motion, cached."""
    key = (
        "dynamics",
        equations,
        tuple(rate_vars),
        float(g),
        np.asarray(inertia_inv).tobytes(),
        _geometry_key(aircraft),
    )
    cache = _cache(aircraft)
    if key not in cache:
        src = DynamicsSource(aircraft, equations, rate_vars, inertia_inv, g).source()
        cache[key] = _compile(src, aircraft.tables, f"<dynamics {aircraft.name} {equations}>")
    return cache[key]


def gust_arguments(gust) -> tuple:
    """(gk, g0..g5) of a :class:`.rigid_body.Gust` (or None) for the generated kernels: the velocity form
    (u_g, v_g, w_g) or the angle form (airspeed_g, alpha_g, beta_g), then p_g, q_g, r_g; NaN counts as zero."""
    if gust is None:
        return (GUST_NONE, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    z = _zero_nan
    rates = (z(gust.p_g), z(gust.q_g), z(gust.r_g))
    if gust.velocity_form:
        return (GUST_VELOCITY, z(gust.u_g), z(gust.v_g), z(gust.w_g), *rates)
    return (GUST_ANGLES, z(gust.airspeed_g), z(gust.alpha_g), z(gust.beta_g), *rates)


def _zero_nan(x):
    if isinstance(x, float):
        return 0.0 if x != x else x
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        v = float(a)
        return 0.0 if v != v else v
    return np.nan_to_num(a, nan=0.0)
