"""The restricted expression language of an aircraft file (:mod:`.aircraft`): a checked subset of Python
expressions parsed with :mod:`ast` (arithmetic, comparisons as 0/1, the functions of :data:`FUNCTIONS`), compiled
once, and the tables they may call (multilinear interpolation, held at the ends).

Design notes (the expression language): docs/physics.md.
"""

from __future__ import annotations

import ast
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import CodeType
from typing import Any

import numpy as np

from ..contract.config import Section

FUNCTIONS: dict[str, Callable] = {
    "abs": np.abs,
    "min": lambda *a: _reduce(np.minimum, a),
    "max": lambda *a: _reduce(np.maximum, a),
    "sqrt": np.sqrt,
    "exp": np.exp,
    "log": np.log,
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "sind": lambda x: np.sin(np.radians(x)),
    "cosd": lambda x: np.cos(np.radians(x)),
    "tand": lambda x: np.tan(np.radians(x)),
    "atan": np.arctan,
    "atan2": np.arctan2,
    "sign": np.sign,
    "clip": np.clip,
    "where": lambda c, a, b: np.where(np.asarray(c) != 0, a, b),
}
_BOOL = "_as_float"  # injected around comparisons so that (a < b) is 0.0/1.0 and adds as a number


def _reduce(fn, args):
    if len(args) < 2:
        raise TypeError("min/max need at least two arguments")
    out = args[0]
    for a in args[1:]:
        out = fn(out, a)
    return out


def _as_float(x):
    return np.asarray(x, dtype=float) if isinstance(x, np.ndarray) else float(x)


_ALLOWED_NODES = (
    ast.Expression,
    ast.BinOp,
    ast.UnaryOp,
    ast.Constant,
    ast.Name,
    ast.Load,
    ast.Call,
    ast.Compare,
    ast.Add,
    ast.Sub,
    ast.Mult,
    ast.Div,
    ast.Pow,
    ast.USub,
    ast.UAdd,
    ast.Lt,
    ast.LtE,
    ast.Gt,
    ast.GtE,
)


class ExpressionError(ValueError):
    """An expression outside the restricted language, with the reason."""


@dataclass(frozen=True)
class Expression:
    """A validated, compiled coefficient expression. Call with a mapping of names to floats or arrays."""

    text: str
    names: frozenset[str]
    code: CodeType = field(repr=False, compare=False)
    source: str = ""
    description: str = ""

    def __call__(self, env: Mapping[str, Any], functions: Mapping[str, Callable] | None = None) -> Any:
        glb = {"__builtins__": {}, _BOOL: _as_float, **FUNCTIONS, **(functions or {})}
        return eval(self.code, glb, dict(env))  # the AST was validated against a whitelist


class _WrapCompare(ast.NodeTransformer):
    def visit_Compare(self, node):
        self.generic_visit(node)
        return ast.copy_location(ast.Call(func=ast.Name(id=_BOOL, ctx=ast.Load()), args=[node], keywords=[]), node)


def compile_expression(text: str, callables: set[str] | frozenset[str] = frozenset(), **meta: str) -> Expression:
    """Parse and validate ``text`` in the restricted language; return the compiled :class:`Expression`.

    ``callables`` are the extra function names allowed (the file's tables). Free names are returned in
    ``Expression.names`` for the caller to check against its declared variables.
    """
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        text = repr(float(text))
    if not isinstance(text, str) or not text.strip():
        raise ExpressionError("an expression must be a non-empty string or a number")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"syntax error at column {exc.offset}: {exc.msg}") from None
    allowed_calls = set(FUNCTIONS) | set(callables)
    names: set[str] = set()
    called = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
    for node in ast.walk(tree):
        if not isinstance(node, _ALLOWED_NODES):
            raise ExpressionError(
                f"{type(node).__name__} is not allowed (only numbers, names, + - * / **, comparisons and calls)"
            )
        if isinstance(node, ast.Constant) and (
            isinstance(node.value, bool) or not isinstance(node.value, (int, float))
        ):
            raise ExpressionError(f"constant {node.value!r} is not a number")
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in allowed_calls:
                fname = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
                raise ExpressionError(f"unknown function {fname!r} (allowed: {sorted(allowed_calls)})")
            if node.keywords:
                raise ExpressionError("keyword arguments are not allowed")
        if isinstance(node, ast.Compare) and len(node.ops) != 1:
            raise ExpressionError("chained comparisons are not allowed; use two comparisons")
        if isinstance(node, ast.Name) and id(node) not in called:
            names.add(node.id)
    tree = ast.fix_missing_locations(_WrapCompare().visit(tree))
    code = compile(tree, "<expression>", "eval")
    return Expression(text=text.strip(), names=frozenset(names), code=code, **meta)


# -- tables ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Table:
    """A 1-D or 2-D lookup table with linear interpolation; ``clamp`` or ``linear`` extrapolation."""

    name: str
    breakpoints: tuple[np.ndarray, ...]
    values: np.ndarray
    extrapolation: str = "clamp"

    def __call__(self, *args):
        if len(args) != len(self.breakpoints):
            raise TypeError(f"table {self.name} takes {len(self.breakpoints)} argument(s), got {len(args)}")
        if len(args) == 1:
            return self._interp1(np.asarray(args[0], dtype=float), self.breakpoints[0], self.values)
        x = np.asarray(args[0], dtype=float)
        y = np.asarray(args[1], dtype=float)
        bx, by = self.breakpoints
        ix, tx = self._locate(x, bx)
        iy, ty = self._locate(y, by)
        v = self.values
        return (
            v[ix, iy] * (1 - tx) * (1 - ty)
            + v[ix + 1, iy] * tx * (1 - ty)
            + v[ix, iy + 1] * (1 - tx) * ty
            + v[ix + 1, iy + 1] * tx * ty
        )

    def _locate(self, x, bp):
        i = np.clip(np.searchsorted(bp, x, side="right") - 1, 0, len(bp) - 2)
        t = (x - bp[i]) / (bp[i + 1] - bp[i])
        if self.extrapolation == "clamp":
            t = np.clip(t, 0.0, 1.0)
        return i, t

    def _interp1(self, x, bp, v):
        i, t = self._locate(x, bp)
        return v[i] * (1 - t) + v[i + 1] * t


def read_table(sec: Section, name: str) -> Table:
    bps = sec.raw("breakpoints")
    vals = sec.raw("values")
    extrap = sec.choice("extrapolation", ["clamp", "linear"], required=False, default="clamp")
    sec.skip("inputs", "description", "source")
    if not isinstance(bps, list) or not bps or not all(isinstance(b, list) for b in bps) or len(bps) > 2:
        raise sec.error("breakpoints", bps, "a list of one or two lists of numbers")
    arrays = []
    for k, b in enumerate(bps):
        try:
            a = np.asarray(b, dtype=float)
        except (TypeError, ValueError):
            raise sec.error(f"breakpoints[{k}]", b, "numbers") from None
        if a.ndim != 1 or len(a) < 2 or not np.all(np.isfinite(a)) or np.any(np.diff(a) <= 0):
            raise sec.error(f"breakpoints[{k}]", b, "at least two finite, strictly increasing numbers")
        arrays.append(a)
    try:
        v = np.asarray(vals, dtype=float)
    except (TypeError, ValueError):
        raise sec.error("values", vals, "numbers (nested lists for 2-D)") from None
    shape = tuple(len(a) for a in arrays)
    if v.shape != shape or not np.all(np.isfinite(v)):
        raise sec.error("values", f"shape {v.shape}", f"finite values of shape {shape} (one per breakpoint)")
    return Table(name, tuple(arrays), v, extrap)


# -- the aircraft ----------------------------------------------------------------------------------------
