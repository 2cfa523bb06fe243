"""The generated aerodynamics of one aircraft (:mod:`.codegen`): the definitions, coefficients and tables of
its file, the thrust, and the force and moment assembly as source lines, geometry baked in as constants.

Design notes (each generated function): docs/physics.md.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .codegen_expr import RATE_STEP, Hoist, closure_of, dependencies, emit, literal, parse_expression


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


class AeroBuilder:
    """Source lines of the aerodynamics of one aircraft (geometry baked in as constants)."""

    def __init__(self, aircraft, rate_vars: Sequence[str] = ()):
        ac = aircraft
        self.ac = ac
        self.wind = ac.force_axes == "wind"
        forces = len(ac.force_names)
        names = ac.coefficient_names
        self.layout = AeroLayout(names[:forces], names[forces:], tuple(rate_vars), tuple(ac.controls))
        self.trees = {n: parse_expression(e) for n, e in ac.expressions.items()}
        self.deps = dependencies(self.trees)
        self.tables = frozenset(ac.tables)
        self.outputs = self.layout.coefficient_names
        needed = closure_of(self.outputs, self.deps, stop=frozenset({"T"}))
        needed.add("T")
        t_only = closure_of(["T"], self.deps) - closure_of(self.outputs, self.deps, stop=frozenset({"T"})) - {"T"}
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
            lines.append(f"_v_{name} = {flow[name]} / {literal(factor)}")
        for i, rv in enumerate(self.layout.rate_vars):
            if rv in self.var_factor:
                lines.append(f"_p{i}_{rv} = {rate_inputs[rv]} / {literal(self.var_factor[rv])}")
        return lines

    def expressions(self, thrust_arg: str, indent: str = "    ") -> list[str]:
        """Lines computing every needed expression of the flow, its probed variants, the thrust (given or the
        fit); what depends on the controls alone goes to :meth:`prep`."""
        lines: list[str] = []
        tf = literal(self.ac._thrust_factor)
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
                lines.append(f"_v_{symbol} = {controls[i]} / {literal(factor)}")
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
            f"fx{s} = {qs} * cx{s} + thrust_n * {literal(ct)}",
            f"fy{s} = {qs} * cy{s}",
            f"fz{s} = {qs} * cz{s} - thrust_n * {literal(st)}",
            f"mx{s} = {qs} * {literal(ac.span)} * {c_l}",
            f"my{s} = {qs} * {literal(ac.chord)} * {c_m}",
            f"mz{s} = {qs} * {literal(ac.span)} * {c_n}",
        ]
        if ac._thrust_offset:
            a0, a1, a2 = (literal(v) for v in ac.thrust_point)
            lines += [
                f"mx{s} = mx{s} + ({a1} * (-thrust_n * {literal(st)}) - {a2} * (0.0 * thrust_n))",
                f"my{s} = my{s} + ({a2} * (thrust_n * {literal(ct)}) - {a0} * (-thrust_n * {literal(st)}))",
                f"mz{s} = mz{s} + ({a0} * (0.0 * thrust_n) - {a1} * (thrust_n * {literal(ct)}))",
            ]
        if np.any(ac.cg != 0.0):
            a0, a1, a2 = (literal(-v) for v in ac.cg)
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
        lines.append(f"thrust_n = _v_T * {literal(self.ac._thrust_factor)}")
        lines.append(f"qs = {flow['qbar']} * {literal(self.ac.wing_area)}")
        if self.wind:
            a, b = flow["alpha"], flow["beta"]
            lines.append(f"ca = cos({a}); sa = sin({a}); cb = cos({b}); sb = sin({b})")
        lines += self.assembly(self.base, "", flow["alpha"], flow["beta"], "qs")
        for i in range(len(self.layout.rate_vars)):
            lines += self.assembly(self.variant(i), f"_{i}", flow["alpha"], flow["beta"], "qs")
        return lines

    def thrust_block(self) -> list[str] | None:
        """Lines of the static thrust [N] from V, h_p and the controls, or None if the fit needs more."""
        closure = closure_of(["T"], self.deps)
        free = set().union(*(self.deps[n] for n in closure)) - set(self.ac.expressions)
        allowed = {"V", "h_p"} | set(self.symbols)
        if not free <= allowed:
            return None
        used = free
        lines = []
        for name in ("V", "h_p"):
            if name in used:
                lines.append(f"_v_{name} = {name} / {literal(self.var_factor[name])}")
        for symbol, (i, factor) in self.symbols.items():
            if symbol in used:
                lines.append(f"_v_{symbol} = c{i} / {literal(factor)}")
        for n in self.ac.order:
            if n in closure:
                lines.append(f"_v_{n} = {emit(self.trees[n], self.base, self.tables)}")
        lines.append(f"return _v_T * {literal(self.ac._thrust_factor)}")
        return lines
