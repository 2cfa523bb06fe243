"""The building blocks of the generated hot path (:mod:`.codegen`): plain-float twins of numpy's functions
with numpy's NaN semantics, the ISA and the tables for one altitude or one airplane, the namespaces the generated
functions run in, and the emitter that writes one parsed aircraft expression (:mod:`.aircraft`) as Python source.

Design notes (scalar semantics): docs/physics.md.
"""

from __future__ import annotations

import ast
import bisect
import math
from collections.abc import Callable, Sequence
from functools import reduce
from typing import Any

import numpy as np

from ..contract.units import G0
from . import atmosphere

RATE_STEP = 0.01  # [rad/s] the alpha-dot / beta-dot probe of rigid_body (exact for affine fits)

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
    """A plain-float twin of :class:`.expressions.Table` (same interpolation and extrapolation, NaN in, NaN out)."""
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
    """Python source of a validated expression AST (:func:`.expressions.compile_expression`'s whitelist).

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


def parse_expression(expr) -> ast.Expression:
    return ast.parse(expr.text, mode="eval")


def dependencies(trees: dict[str, ast.Expression]) -> dict[str, set[str]]:
    called = {}
    for name, tree in trees.items():
        funcs = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
        called[name] = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and id(n) not in funcs}
    return called


def closure_of(roots: Sequence[str], deps: dict[str, set[str]], stop: frozenset[str] = frozenset()) -> set[str]:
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


def literal(x: float) -> str:
    return f"({float(x)!r})"
