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

import ast
import bisect
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import reduce
from typing import Any

import numpy as np

from ..contract.units import G0
from . import atmosphere

RATE_STEP = 0.01  # [rad/s] the alpha-dot / beta-dot probe of rigid_body (exact for affine fits)
N_STATES = 12
GUST_NONE, GUST_VELOCITY, GUST_ANGLES = 0, 1, 2
FALLBACK_ERRORS = (ArithmeticError, ValueError, TypeError)  # a scalar kernel's way of saying "NaN or inf"

# flow quantity -> local name in the generated functions (the arguments of ``aero``)
FLOW_ARGS = ("alpha", "beta", "p", "q", "r", "alpha_dot", "beta_dot", "V", "V_e", "mach", "qbar", "h_p")


# ---------------------------------------------------------------------------------------------------------
# Plain-float helpers: numpy's semantics (NaN propagation) for the scalar kernels
# ---------------------------------------------------------------------------------------------------------
def _smax2(a, b):
    return a if a > b else (b if b >= a else a + b)


def _smin2(a, b):
    return a if a < b else (b if b <= a else a + b)


def _smax(*args):
    if len(args) < 2:
        raise TypeError("min/max need at least two arguments")
    return reduce(_smax2, args)


def _smin(*args):
    if len(args) < 2:
        raise TypeError("min/max need at least two arguments")
    return reduce(_smin2, args)


def _sclip(x, lo, hi):
    return _smin2(_smax2(x, lo), hi)


def clip1_scalar(x):
    """clip(x, -1, 1) for asin, NaN-propagating."""
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


def _ssign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else (0.0 if x == 0.0 else x))


def _swhere(c, a, b):
    return a if c != 0 else b


def _spow(a, b):
    out = a**b
    return math.nan if isinstance(out, complex) else out


def _vmax(*args):
    if len(args) < 2:
        raise TypeError("min/max need at least two arguments")
    return reduce(np.maximum, args)


def _vmin(*args):
    if len(args) < 2:
        raise TypeError("min/max need at least two arguments")
    return reduce(np.minimum, args)


def _vwhere(c, a, b):
    return np.where(np.asarray(c) != 0, a, b)


def _vbool(x):
    return np.asarray(x, dtype=float)


def clip1_vector(x):
    return np.clip(x, -1.0, 1.0)


# ISA layers of tifs_vss.core.physics.atmosphere (the single source of the numbers), for one altitude
_LAYERS = tuple(
    (h0, t0, lapse, atmosphere._P_BASE[i], atmosphere._LAYERS[i + 1][0] if i + 1 < len(atmosphere._LAYERS) else None)
    for i, (h0, t0, lapse) in enumerate(atmosphere._LAYERS)
)


def isa_scalar(h):
    """(density, speed of sound) of atmosphere.isa for one float altitude; NaN outside the table."""
    if not (h >= atmosphere.H_MIN and h <= atmosphere.H_MAX):
        return math.nan, math.nan
    for i, (h0, t0, lapse, p_base, top) in enumerate(_LAYERS):
        if (h > h0 or i == 0) and (top is None or h <= top):
            dh = h - h0
            temperature = t0 + lapse * dh
            if lapse == 0.0:
                pressure = p_base * math.exp(-G0 * dh / (atmosphere.R_AIR * t0))
            else:
                pressure = p_base * ((t0 + lapse * dh) / t0) ** (-G0 / (atmosphere.R_AIR * lapse))
            return pressure / (atmosphere.R_AIR * temperature), math.sqrt(
                atmosphere.GAMMA * atmosphere.R_AIR * temperature
            )
    return math.nan, math.nan  # pragma: no cover - the layers cover [H_MIN, H_MAX]


def isa_vector(h):
    """(density, speed of sound) of atmosphere.isa for an array of altitudes: the formulas of the one layer every
    altitude is in without masks (the usual case), else atmosphere.isa itself."""
    h = np.asarray(h, dtype=float)
    if h.ndim:
        lo, hi = float(h.min()), float(h.max())  # NaN fails every comparison below
        for i, (h0, t0, lapse, p_base, top) in enumerate(_LAYERS):
            if (lo >= atmosphere.H_MIN if i == 0 else lo > h0) and hi <= (atmosphere.H_MAX if top is None else top):
                dh = h - h0
                temperature = t0 + lapse * dh
                if lapse == 0.0:
                    pressure = p_base * np.exp(-G0 * dh / (atmosphere.R_AIR * t0))
                else:
                    pressure = p_base * ((t0 + lapse * dh) / t0) ** (-G0 / (atmosphere.R_AIR * lapse))
                return pressure / (atmosphere.R_AIR * temperature), np.sqrt(
                    atmosphere.GAMMA * atmosphere.R_AIR * temperature
                )
    atm = atmosphere.isa(h)
    return atm.density, atm.speed_of_sound


def scalar_table(table) -> Callable:
    """A plain-float twin of :class:`.aircraft.Table` (same interpolation and extrapolation, NaN in, NaN out)."""
    bps = [list(map(float, b)) for b in table.breakpoints]
    values = table.values.tolist()
    clamp = table.extrapolation == "clamp"

    def locate(x, bp):
        n = len(bp)
        i = bisect.bisect_right(bp, x) - 1
        i = 0 if i < 0 else (n - 2 if i > n - 2 else i)
        t = (x - bp[i]) / (bp[i + 1] - bp[i])
        if clamp:
            t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        return i, t

    if len(bps) == 1:
        (bp,) = bps

        def table1(x):
            i, t = locate(x, bp)
            return values[i] * (1 - t) + values[i + 1] * t

        return table1
    bx, by = bps

    def table2(x, y):
        ix, tx = locate(x, bx)
        iy, ty = locate(y, by)
        v = values
        return (
            v[ix][iy] * (1 - tx) * (1 - ty)
            + v[ix + 1][iy] * tx * (1 - ty)
            + v[ix][iy + 1] * (1 - tx) * ty
            + v[ix + 1][iy + 1] * tx * ty
        )

    return table2


SCALAR_NAMESPACE: dict[str, Any] = {
    "__builtins__": {},
    "_F_abs": abs,
    "_F_min": _smin,
    "_F_max": _smax,
    "_F_sqrt": math.sqrt,
    "_F_exp": math.exp,
    "_F_log": math.log,
    "_F_sin": math.sin,
    "_F_cos": math.cos,
    "_F_tan": math.tan,
    "_F_atan": math.atan,
    "_F_atan2": math.atan2,
    "_F_sign": _ssign,
    "_F_clip": _sclip,
    "_F_where": _swhere,
    "_B": float,
    "_POW": _spow,
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "sqrt": math.sqrt,
    "atan2": math.atan2,
    "asin": math.asin,
    "hypot": math.hypot,
    "clip1": clip1_scalar,
    "isa": isa_scalar,
}
VECTOR_NAMESPACE: dict[str, Any] = {
    "__builtins__": {},
    "_F_abs": np.abs,
    "_F_min": _vmin,
    "_F_max": _vmax,
    "_F_sqrt": np.sqrt,
    "_F_exp": np.exp,
    "_F_log": np.log,
    "_F_sin": np.sin,
    "_F_cos": np.cos,
    "_F_tan": np.tan,
    "_F_atan": np.arctan,
    "_F_atan2": np.arctan2,
    "_F_sign": np.sign,
    "_F_clip": np.clip,
    "_F_where": _vwhere,
    "_B": _vbool,
    "_POW": np.power,
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "sqrt": np.sqrt,
    "atan2": np.arctan2,
    "asin": np.arcsin,
    "hypot": np.hypot,
    "clip1": clip1_vector,
    "isa": isa_vector,
}
_DEGREE_FUNCTIONS = {"sind": "_F_sin", "cosd": "_F_cos", "tand": "_F_tan"}
_OPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_CMP = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">="}


# ---------------------------------------------------------------------------------------------------------
# Expressions to source
# ---------------------------------------------------------------------------------------------------------
def _constant(node: ast.AST) -> float | None:
    """The value of a (signed) numeric constant node, else None."""
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _constant(node.operand)
        if v is not None:
            return -v if isinstance(node.op, ast.USub) else +v
    return None


class Hoist:
    """Collects the sub-expressions that depend on constant names only (the controls, held over a step).

    :func:`emit` replaces each such sub-expression by a temporary ``_h<k>`` (identical sub-expressions share
    one); :attr:`lines` compute the temporaries, once per RK4 step instead of once per stage."""

    def __init__(self, constant_names: set[str] | frozenset[str]):
        self.constant_names = frozenset(constant_names)
        self.temps: dict[str, str] = {}  # source -> temporary

    def applies(self, node: ast.AST) -> bool:
        if isinstance(node, (ast.Constant, ast.Name, ast.Expression)):
            return False
        free = _free_names(node)
        return bool(free) and free <= self.constant_names

    def take(self, source: str) -> str:
        if source not in self.temps:
            self.temps[source] = f"_h{len(self.temps)}"
        return self.temps[source]

    @property
    def lines(self) -> list[str]:
        return [f"{t} = {src}" for src, t in self.temps.items()]


def _free_names(node: ast.AST) -> set[str]:
    funcs = {id(n.func) for n in ast.walk(node) if isinstance(n, ast.Call)}
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name) and id(n) not in funcs}


def emit(
    node: ast.AST, names: Callable[[str], str], tables: frozenset[str] | set[str], hoist: Hoist | None = None
) -> str:
    """Python source of a validated expression AST (:func:`.aircraft.compile_expression`'s whitelist).

    ``names`` maps an expression name to its local variable; functions become the ``_F_*`` helpers of the
    namespaces above, tables ``_T_<name>``, comparisons ``_B(a < b)`` (0.0 or 1.0). Every operation keeps its
    operands' order, so the generated arithmetic is the expression's. With ``hoist``, sub-expressions of
    constant names become temporaries (:class:`Hoist`): the same operations, evaluated earlier."""
    if hoist is not None and hoist.applies(node):
        return hoist.take(emit(node, names, tables))

    def sub(n):
        return emit(n, names, tables, hoist)

    if isinstance(node, ast.Expression):
        return sub(node.body)
    if isinstance(node, ast.Constant):
        return f"({node.value!r})"
    if isinstance(node, ast.Name):
        return names(node.id)
    if isinstance(node, ast.UnaryOp):
        op = "-" if isinstance(node.op, ast.USub) else "+"
        return f"({op}{sub(node.operand)})"
    if isinstance(node, ast.BinOp):
        left, right = sub(node.left), sub(node.right)
        if isinstance(node.op, ast.Pow):
            k = _constant(node.right)
            if k is not None and float(k).is_integer():
                return f"({left} ** {right})"  # a real result for any base, as in numpy
            return f"_POW({left}, {right})"
        return f"({left} {_OPS[type(node.op)]} {right})"
    if isinstance(node, ast.Compare):
        return f"_B({sub(node.left)} {_CMP[type(node.ops[0])]} {sub(node.comparators[0])})"
    if isinstance(node, ast.Call):
        fname = node.func.id
        args = [sub(a) for a in node.args]
        if fname in _DEGREE_FUNCTIONS:
            if len(args) != 1:
                raise TypeError(f"{fname} takes one argument")
            return f"{_DEGREE_FUNCTIONS[fname]}(({args[0]}) * {math.pi / 180.0!r})"  # np.radians: x * (pi/180)
        target = f"_T_{fname}" if fname in tables else f"_F_{fname}"
        return f"{target}({', '.join(args)})"
    raise TypeError(f"cannot generate code for {type(node).__name__}")  # pragma: no cover - validated input


def _parse(expr) -> ast.Expression:
    return ast.parse(expr.text, mode="eval")


def _deps(trees: dict[str, ast.Expression]) -> dict[str, set[str]]:
    called = {}
    for name, tree in trees.items():
        funcs = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
        called[name] = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and id(n) not in funcs}
    return called


def _closure(roots: Sequence[str], deps: dict[str, set[str]], stop: frozenset[str] = frozenset()) -> set[str]:
    out: set[str] = set()
    todo = list(roots)
    while todo:
        n = todo.pop()
        if n in out or n not in deps:
            continue
        out.add(n)
        if n not in stop:
            todo.extend(deps[n])
    return out


def _fmt(x: float) -> str:
    return f"({float(x)!r})"


# ---------------------------------------------------------------------------------------------------------
# The aircraft block: expressions, thrust and the force and moment assembly
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AeroLayout:
    """What the generated aerodynamics compute: the coefficient names and the probed rate variables."""

    force_names: tuple[str, ...]  # (C_L, C_D, C_Y) or (C_X, C_Y, C_Z)
    moment_names: tuple[str, ...]  # (C_l, C_m, C_n)
    rate_vars: tuple[str, ...]  # alpha_dot / beta_dot probed in the dynamics kernels
    control_names: tuple[str, ...]

    @property
    def coefficient_names(self) -> tuple[str, ...]:
        return (*self.force_names, *self.moment_names)


class _AeroBuilder:
    """Source lines of the aerodynamics of one aircraft (geometry baked in as constants)."""

    def __init__(self, aircraft, rate_vars: Sequence[str] = ()):
        ac = aircraft
        self.ac = ac
        self.wind = ac.force_axes == "wind"
        forces = len(ac.force_names)
        names = ac.coefficient_names
        self.layout = AeroLayout(names[:forces], names[forces:], tuple(rate_vars), tuple(ac.controls))
        self.trees = {n: _parse(e) for n, e in ac.expressions.items()}
        self.deps = _deps(self.trees)
        self.tables = frozenset(ac.tables)
        self.outputs = self.layout.coefficient_names
        needed = _closure(self.outputs, self.deps, stop=frozenset({"T"}))
        needed.add("T")
        t_only = _closure(["T"], self.deps) - _closure(self.outputs, self.deps, stop=frozenset({"T"})) - {"T"}
        self.order = [n for n in ac.order if n in needed]
        self.t_only = [n for n in ac.order if n in t_only]
        self.symbols = {c.symbol: (i, c.factor) for i, c in enumerate(ac.controls.values())}
        self.var_factor = dict(ac._var_factor)
        # definitions of the controls alone: constant over an RK4 step (the thrust stays apart: it may be given)
        self.control_only: list[str] = []
        for n in ac.order:
            if n != "T" and n in needed | t_only and self.deps[n] <= set(self.symbols) | set(self.control_only):
                self.control_only.append(n)
        self.hoist = Hoist(set(self.symbols) | set(self.control_only))
        # the expressions that change with each probed rate (transitively)
        self.dependents: list[set[str]] = []
        for rv in rate_vars:
            dep: set[str] = set()
            changed = True
            while changed:
                changed = False
                for n in ac.order:
                    if n not in dep and (rv in self.deps[n] or self.deps[n] & dep):
                        dep.add(n)
                        changed = True
            self.dependents.append(dep)

    # local names
    @staticmethod
    def base(name: str) -> str:
        return f"_v_{name}"

    def variant(self, i: int) -> Callable[[str], str]:
        dep = self.dependents[i]
        rv = self.layout.rate_vars[i]
        return lambda n: f"_p{i}_{n}" if (n in dep or n == rv) else f"_v_{n}"

    def inputs(self, flow: dict[str, str], rate_inputs: dict[str, str]) -> list[str]:
        """Lines setting the flow variables (fits' units) from SI locals."""
        used = set().union(*(self.deps[n] for n in self.order + self.t_only))
        lines = []
        for name, factor in self.var_factor.items():
            if name == "T" or name not in used or name not in flow:
                continue
            lines.append(f"_v_{name} = {flow[name]} / {_fmt(factor)}")
        for i, rv in enumerate(self.layout.rate_vars):
            if rv in self.var_factor:
                lines.append(f"_p{i}_{rv} = {rate_inputs[rv]} / {_fmt(self.var_factor[rv])}")
        return lines

    def expressions(self, thrust_arg: str, indent: str = "    ") -> list[str]:
        """Lines computing every needed expression of the flow, its probed variants, the thrust (given or the
        fit); what depends on the controls alone goes to :meth:`prep`."""
        lines: list[str] = []
        tf = _fmt(self.ac._thrust_factor)
        h, const = self.hoist, set(self.control_only)
        for name in self.order:
            if name in const:
                continue
            if name == "T":
                lines.append(f"if {thrust_arg} is None:")
                for n in self.t_only:
                    if n not in const:
                        lines.append(f"{indent}_v_{n} = {emit(self.trees[n], self.base, self.tables, h)}")
                lines.append(f"{indent}_v_T = {emit(self.trees['T'], self.base, self.tables, h)}")
                lines.append("else:")
                lines.append(f"{indent}_v_T = {thrust_arg} / {tf}")
                continue
            lines.append(f"_v_{name} = {emit(self.trees[name], self.base, self.tables, h)}")
            for i, dep in enumerate(self.dependents):
                if name in dep:
                    lines.append(f"_p{i}_{name} = {emit(self.trees[name], self.variant(i), self.tables, h)}")
        return lines

    def prep(self, controls: Sequence[str], body: Sequence[str]) -> tuple[list[str], list[str]]:
        """(lines, names): everything of the controls alone that ``body`` (generated first) uses -- the controls
        in the fits' units, the definitions of the controls alone and the hoisted sub-expressions."""
        used = set().union(*(self.deps[n] for n in self.order + self.t_only))
        lines = []
        for symbol, (i, factor) in self.symbols.items():
            if symbol in used:
                lines.append(f"_v_{symbol} = {controls[i]} / {_fmt(factor)}")
        for n in self.control_only:
            lines.append(f"_v_{n} = {emit(self.trees[n], self.base, self.tables)}")
        lines += self.hoist.lines
        text = "\n".join(body)
        defined = [ln.split(" = ", 1)[0] for ln in lines]
        names = [n for n in defined if re.search(rf"\b{n}\b", text)]
        return lines, names

    def assembly(self, names: Callable[[str], str], suffix: str, alpha: str, beta: str, qs: str) -> list[str]:
        """Body force and moment about the c.g. [N, N m] of one set of coefficients (AircraftModel.aero)."""
        ac, s = self.ac, suffix
        lines = []
        if self.wind:
            cl, cd, cy = (names(n) for n in self.layout.force_names)
            lines += [
                f"cx{s} = -{cd} * ca * cb - {cy} * ca * sb + {cl} * sa",
                f"cy{s} = -{cd} * sb + {cy} * cb",
                f"cz{s} = -{cd} * sa * cb - {cy} * sa * sb - {cl} * ca",
            ]
        else:
            cxn, cyn, czn = (names(n) for n in self.layout.force_names)
            lines += [f"cx{s} = {cxn}", f"cy{s} = {cyn}", f"cz{s} = {czn}"]
        c_l, c_m, c_n = (names(n) for n in self.layout.moment_names)
        ct, st = ac._thrust_dir
        lines += [
            f"fx{s} = {qs} * cx{s} + thrust_n * {_fmt(ct)}",
            f"fy{s} = {qs} * cy{s}",
            f"fz{s} = {qs} * cz{s} - thrust_n * {_fmt(st)}",
            f"mx{s} = {qs} * {_fmt(ac.span)} * {c_l}",
            f"my{s} = {qs} * {_fmt(ac.chord)} * {c_m}",
            f"mz{s} = {qs} * {_fmt(ac.span)} * {c_n}",
        ]
        if ac._thrust_offset:
            a0, a1, a2 = (_fmt(v) for v in ac.thrust_point)
            lines += [
                f"mx{s} = mx{s} + ({a1} * (-thrust_n * {_fmt(st)}) - {a2} * (0.0 * thrust_n))",
                f"my{s} = my{s} + ({a2} * (thrust_n * {_fmt(ct)}) - {a0} * (-thrust_n * {_fmt(st)}))",
                f"mz{s} = mz{s} + ({a0} * (0.0 * thrust_n) - {a1} * (thrust_n * {_fmt(ct)}))",
            ]
        if np.any(ac.cg != 0.0):
            a0, a1, a2 = (_fmt(-v) for v in ac.cg)
            lines += [
                f"mx{s} = mx{s} + ({a1} * fz{s} - {a2} * fy{s})",
                f"my{s} = my{s} + ({a2} * fx{s} - {a0} * fz{s})",
                f"mz{s} = mz{s} + ({a0} * fy{s} - {a1} * fx{s})",
            ]
        return lines

    def block(self, flow: dict[str, str], thrust_arg: str) -> list[str]:
        """The aerodynamics of the flow: inputs, expressions, thrust, assembly of the base and every probe (the
        controls' part comes from :meth:`prep`, called after this).

        Defines ``thrust_n``, ``fx, fy, fz, mx, my, mz`` and, for probe i, ``fx_i ... mz_i``; the coefficients
        are ``_v_<name>`` and ``_p<i>_<name>``."""
        rate_inputs = {rv: f"({flow[rv]} + {RATE_STEP!r})" for rv in self.layout.rate_vars}
        lines = self.inputs(flow, rate_inputs)
        lines += self.expressions(thrust_arg)
        lines.append(f"thrust_n = _v_T * {_fmt(self.ac._thrust_factor)}")
        lines.append(f"qs = {flow['qbar']} * {_fmt(self.ac.wing_area)}")
        if self.wind:
            a, b = flow["alpha"], flow["beta"]
            lines.append(f"ca = cos({a}); sa = sin({a}); cb = cos({b}); sb = sin({b})")
        lines += self.assembly(self.base, "", flow["alpha"], flow["beta"], "qs")
        for i in range(len(self.layout.rate_vars)):
            lines += self.assembly(self.variant(i), f"_{i}", flow["alpha"], flow["beta"], "qs")
        return lines

    def thrust_block(self) -> list[str] | None:
        """Lines of the static thrust [N] from V, h_p and the controls, or None if the fit needs more."""
        closure = _closure(["T"], self.deps)
        free = set().union(*(self.deps[n] for n in closure)) - set(self.ac.expressions)
        allowed = {"V", "h_p"} | set(self.symbols)
        if not free <= allowed:
            return None
        used = free
        lines = []
        for name in ("V", "h_p"):
            if name in used:
                lines.append(f"_v_{name} = {name} / {_fmt(self.var_factor[name])}")
        for symbol, (i, factor) in self.symbols.items():
            if symbol in used:
                lines.append(f"_v_{symbol} = c{i} / {_fmt(factor)}")
        for n in self.ac.order:
            if n in closure:
                lines.append(f"_v_{n} = {emit(self.trees[n], self.base, self.tables)}")
        lines.append(f"return _v_T * {_fmt(self.ac._thrust_factor)}")
        return lines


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
        f"V_e = V_t * sqrt(rho / {_fmt(atmosphere.RHO0)})",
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


class DynamicsSource:
    """The generated source of one aircraft's equations of motion (full or small-angle set).

    ``inertia_inv`` and ``g`` as :class:`.FlightDynamics` holds them."""

    def __init__(self, aircraft, equations: str, rate_vars: Sequence[str], inertia_inv: np.ndarray, g: float):
        self.ac = aircraft
        self.equations = equations
        self.rate_vars = tuple(rate_vars)
        self.aero = _AeroBuilder(aircraft, rate_vars)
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
                rows.append(f"{_fmt(i_[k, 0])} * p + {_fmt(i_[k, 1])} * q + {_fmt(i_[k, 2])} * r")
            if not s:
                lines += [f"hx = {rows[0]}", f"hy = {rows[1]}", f"hz = {rows[2]}"]
                lines += ["crx = q * hz - r * hy", "cry = r * hx - p * hz", "crz = p * hy - q * hx"]
            lines += [f"rx{s} = mx{s} - crx", f"ry{s} = my{s} - cry", f"rz{s} = mz{s} - crz"]
        else:
            lines += [f"rx{s} = mx{s}", f"ry{s} = my{s}", f"rz{s} = mz{s}"]
        for k, n in enumerate(("pd", "qd", "rd")):
            lines.append(f"{n}{s} = {_fmt(inv[k, 0])} * rx{s} + {_fmt(inv[k, 1])} * ry{s} + {_fmt(inv[k, 2])} * rz{s}")
        return lines

    def _full_forces(self, s: str) -> list[str]:
        """Translational accelerations of the full set (rigid_body_derivatives) for force set ``s``."""
        m = _fmt(self.ac.mass)
        lines = []
        if not s:
            g = _fmt(self.g)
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
        m = _fmt(self.ac.mass)
        g = _fmt(self.g)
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
        # every quantity = base + sum_i w_i (probe_i - base), as rigid_body._combine
        for n in quantities:
            probes = [(i, self._probe_name(n, i)) for i in range(n_rates)]
            acc = n
            for i, pn in probes:
                if pn != n:
                    lines.append(f"{n}_c = {acc} + w{i} * ({pn} - {n})")
                    acc = f"{n}_c"
            if acc != n:
                lines.append(f"{n} = {acc}")
        if not want_all:
            lines.append(f"return ({', '.join(names_x)},)")
            return lines
        rv = {rvn: f"sol{i}" for i, rvn in enumerate(self.rate_vars)}
        ps = self.ac.pilot_from_cg
        m = _fmt(self.ac.mass)
        g0 = _fmt(G0)
        lines += [
            f"sfx = fx / {m}; sfy = fy / {m}; sfz = fz / {m}",
            f"n_x = sfx / {g0}; n_y = sfy / {g0}; n_z = sfz / {g0}",
            f"rpx = {_fmt(ps[0])}; rpy = {_fmt(ps[1])}; rpz = {_fmt(ps[2])}",
            # eq. (4.5): n + (omega_dot x r + omega x (omega x r)) / g
            "wrx = q * rpz - r * rpy; wry = r * rpx - p * rpz; wrz = p * rpy - q * rpx",
            f"n_xp = n_x + ((qd * rpz - rd * rpy) + (q * wrz - r * wry)) / {g0}",
            f"n_yp = n_y + ((rd * rpx - pd * rpz) + (r * wrx - p * wrz)) / {g0}",
            f"n_zp = n_z + ((pd * rpy - qd * rpx) + (p * wry - q * wrx)) / {g0}",
        ]
        coeffs = ", ".join(f"{n!r}: _v_{n}" for n in self.aero.layout.coefficient_names)
        outputs = {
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
            f"    'outputs': {{{', '.join(f'{k!r}: {v}' for k, v in outputs.items())}}},",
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


def _aero_source(builder: _AeroBuilder) -> str:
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
        b = _AeroBuilder(aircraft)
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
