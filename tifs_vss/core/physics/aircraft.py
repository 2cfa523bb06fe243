"""Model aircraft as data: a YAML schema for a simulated airplane and its compiled aerodynamics.

One schema describes every airplane of the project -- the bomber of Table 3.1, any other model, and the TIFS
itself (``config/tifs.yaml``) -- written like the report (fits in degrees and fps with their equation
numbers), so plant and model go through the same linearization code and the identity model
(``config/models/tifs_identity.yaml``) compares literally the same numbers. Expressions are parsed with
:mod:`ast` into a small checked language, validated and compiled once on load (a bad value, key or name is a
one-line ConfigError); :meth:`AircraftModel.aero` and :meth:`AircraftModel.thrust` run code generated from
them (:mod:`.codegen`), with :meth:`AircraftModel.evaluate` as the reference.

Design notes (why one schema, the schema, the expression language): docs/physics.md.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..contract import units
from ..contract.config import ConfigError, Section, load_yaml, resolve
from ..contract.units import G0
from ..contract.values import scalar_or_array
from . import codegen
from .codegen_expr import FLOW_ARGS
from .expressions import FUNCTIONS, Expression, ExpressionError, Table, compile_expression, read_table
from .transforms import cross, vec3

# Built-in variables: name -> (dimension, description)
BUILTIN_VARIABLES: dict[str, tuple[str, str]] = {
    "alpha": ("angle", "total aerodynamic angle of attack alpha_T"),
    "beta": ("angle", "total aerodynamic sideslip beta_T"),
    "alpha_dot": ("angular_rate", "d alpha_T / dt"),
    "beta_dot": ("angular_rate", "d beta_T / dt"),
    "p": ("angular_rate", "total roll rate p_T = p_I + p_g"),
    "q": ("angular_rate", "total pitch rate q_T = q_I + q_g"),
    "r": ("angular_rate", "total yaw rate r_T = r_I + r_g"),
    "V": ("speed", "true airspeed V_T"),
    "V_e": ("speed", "equivalent airspeed"),
    "mach": ("dimensionless", "Mach number"),
    "qbar": ("pressure", "dynamic pressure"),
    "h_p": ("length", "pressure altitude"),
    "T": ("force", "thrust"),
}

WIND_FORCES = ("C_L", "C_D", "C_Y")
BODY_FORCES = ("C_X", "C_Y", "C_Z")
MOMENTS = ("C_l", "C_m", "C_n")


def _all_floats(*values) -> bool:
    """Every value a Python or numpy scalar (or a 0-d array): the plain-float generated code applies."""
    for v in values:
        if type(v) is float:
            continue
        if isinstance(v, (int, np.floating, np.integer)) and not isinstance(v, bool):
            continue
        if isinstance(v, np.ndarray) and v.ndim == 0:
            continue
        return False
    return True


@dataclass(frozen=True)
class ControlSpec:
    """One control of an aircraft: its expression symbol, the unit the fits use, travel [SI]."""

    name: str
    symbol: str
    unit: str
    travel: tuple[float, float]
    configuration: bool = False
    source: str = ""
    description: str = ""

    @property
    def factor(self) -> float:
        """SI value per unit of the fits' unit (rad per deg for an angle)."""
        return units.to_si(1.0, self.unit)


@dataclass(frozen=True)
class ModelSpec:
    """How a model file connects to the model computer's inputs (ModelControls)."""

    inputs: dict[str, str]  # ModelControls field -> control name
    held: dict[str, float | str]  # control name -> SI value, or "trim"


@dataclass(frozen=True)
class AeroResult:
    """Coefficients and SI forces/moments of one evaluation. Arrays broadcast over the inputs.

    ``force_body`` and ``moment_body`` (..., 3) are body-axis FRD [N] and [N m] about the **c.g.**, thrust
    included; ``coefficients`` are the fits' values (moments about the moment reference point).
    """

    coefficients: dict[str, Any]
    thrust: Any  # [N]
    force_body: np.ndarray
    moment_body: np.ndarray
    qbar: Any  # [Pa]


class AircraftModel:
    """A loaded, validated aircraft: mass properties, geometry, controls and compiled aerodynamics (SI API)."""

    def __init__(self, **kw: Any):
        self.file: str = kw["file"]
        self.name: str = kw["name"]
        self.description: str = kw.get("description", "")
        self.source: str = kw.get("source", "")
        self.mass: float = kw["mass"]
        self.inertia: np.ndarray = kw["inertia"]  # 3x3 [kg m^2]
        self.wing_area: float = kw["wing_area"]
        self.chord: float = kw["chord"]
        self.span: float = kw["span"]
        self.cg: np.ndarray = np.asarray(kw["cg"], dtype=float)  # relative to the MRP, FRD [m]
        self.pilot_station: np.ndarray = np.asarray(kw["pilot_station"], dtype=float)  # relative to the MRP [m]
        self.controls: dict[str, ControlSpec] = kw["controls"]
        self.variable_units: dict[str, str] = kw["variable_units"]
        self.force_axes: str = kw["force_axes"]
        self.expressions: dict[str, Expression] = kw["expressions"]  # definitions, thrust and coefficients
        self.order: tuple[str, ...] = kw["order"]
        self.tables: dict[str, Table] = kw["tables"]
        self.thrust_unit: str = kw["thrust_unit"]
        self.thrust_point: np.ndarray = np.asarray(kw["thrust_point"], dtype=float)
        self.thrust_incidence: float = kw["thrust_incidence"]
        self.model: ModelSpec | None = kw.get("model")
        self._symbols = {c.symbol: c for c in self.controls.values()}
        self._thrust_factor = units.to_si(1.0, self.thrust_unit)
        self._thrust_dir = (math.cos(self.thrust_incidence), math.sin(self.thrust_incidence))
        self._thrust_offset = bool(np.any(self.thrust_point != 0.0))
        self._var_factor = {n: units.to_si(1.0, u) for n, u in self.variable_units.items()}
        used = set().union(*(e.names for e in self.expressions.values()))
        self.uses_alpha_dot = "alpha_dot" in used
        self.uses_beta_dot = "beta_dot" in used

    # -- derived properties ------------------------------------------------------------------------------
    @property
    def weight(self) -> float:
        """W = m g0 [N]."""
        return self.mass * G0

    @property
    def pilot_from_cg(self) -> np.ndarray:
        """Pilot station relative to the c.g., body axes FRD [m]."""
        return self.pilot_station - self.cg

    @property
    def control_names(self) -> tuple[str, ...]:
        return tuple(self.controls)

    @property
    def vss_controls(self) -> tuple[str, ...]:
        """Controls a trim may solve for (not configuration items such as gear and Fowler flap)."""
        return tuple(n for n, c in self.controls.items() if not c.configuration)

    @property
    def configuration_controls(self) -> tuple[str, ...]:
        return tuple(n for n, c in self.controls.items() if c.configuration)

    def symbol(self, control: str) -> str:
        return self.controls[control].symbol

    def with_cg(self, cg) -> AircraftModel:
        """A copy with the c.g. at ``cg`` (FRD, relative to the moment reference point) [m]."""
        new = object.__new__(AircraftModel)
        new.__dict__.update(self.__dict__)
        new.cg = np.asarray(cg, dtype=float)
        return new

    def with_mass(self, mass: float, inertia: np.ndarray | None = None) -> AircraftModel:
        """A copy with another mass [kg] (and optionally inertia [kg m^2])."""
        new = object.__new__(AircraftModel)
        new.__dict__.update(self.__dict__)
        new.mass = float(mass)
        if inertia is not None:
            new.inertia = np.asarray(inertia, dtype=float)
        return new

    def default_controls(self) -> dict[str, float]:
        """Every control at zero, or at mid-travel where zero is outside the travel (the throttle) [SI]."""
        out = {}
        for n, c in self.controls.items():
            lo, hi = c.travel
            out[n] = 0.0 if lo <= 0.0 <= hi else 0.5 * (lo + hi)
        return out

    def controls_outside_travel(self, controls: Mapping[str, float], tol: float = 1e-9) -> dict[str, float]:
        """The controls beyond their travel, with their values [SI]."""
        out = {}
        for n, v in controls.items():
            lo, hi = self.controls[n].travel
            if np.any(np.asarray(v) < lo - tol) or np.any(np.asarray(v) > hi + tol):
                out[n] = v
        return out

    # -- evaluation --------------------------------------------------------------------------------------
    def environment(self, flow: Mapping[str, Any], controls: Mapping[str, Any]) -> dict[str, Any]:
        """The expression variables in the fits' units from SI ``flow`` and ``controls`` values."""
        env: dict[str, Any] = {}
        for name, factor in self._var_factor.items():
            if name in flow:
                env[name] = scalar_or_array(flow[name], float) / factor
        for name, spec in self.controls.items():
            if name not in controls:
                raise KeyError(f"{self.name}: control {name!r} has no value")
            env[spec.symbol] = scalar_or_array(controls[name], float) / spec.factor
        return env

    def evaluate(self, flow: Mapping[str, Any], controls: Mapping[str, Any], thrust=None) -> dict[str, Any]:
        """Every definition, the thrust (in the fits' unit) and every coefficient, in dependency order.

        ``flow`` holds SI values of the built-in variables (alpha, beta [rad], p, q, r [rad/s], V [m/s], ...).
        ``thrust`` [N], if given, replaces the thrust expression (the TIFS airframe takes thrust from its
        engine/servo model).
        """
        env = self.environment(flow, controls)
        if thrust is not None:
            env["T"] = np.asarray(thrust, dtype=float) / units.to_si(1.0, self.thrust_unit)
        for name in self.order:
            if name == "T" and thrust is not None:
                continue
            env[name] = self.expressions[name](env, self.tables)
        return env

    def _generated(self):
        return codegen.compile_aero(self)

    def _control_values(self, controls: Mapping[str, Any]) -> list | None:
        try:
            return [controls[n] for n in self.controls]
        except KeyError:
            return None  # the reference raises its own error

    def thrust(self, controls: Mapping[str, Any], tas, h_p) -> Any:
        """Static thrust [N] from the thrust expression (no engine lag)."""
        gen = self._generated()
        cs = self._control_values(controls)
        fn = gen.scalar.get("thrust")
        if cs is not None and fn is not None:
            if _all_floats(tas, h_p, *cs):
                try:
                    return fn(float(tas), float(h_p), *map(float, cs))
                except (ArithmeticError, ValueError, TypeError):
                    pass  # the reference gives numpy's NaN or inf
            else:
                with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                    out = gen.vector["thrust"](
                        np.asarray(tas, dtype=float),
                        np.asarray(h_p, dtype=float),
                        *(scalar_or_array(c, float) for c in cs),
                    )
                return scalar_or_array(out, float)
        return self._thrust_reference(controls, tas, h_p)

    def _thrust_reference(self, controls: Mapping[str, Any], tas, h_p) -> Any:
        flow = {"V": tas, "h_p": h_p}
        env = self.environment(flow, controls)
        needed = self._closure("T")
        for name in self.order:
            if name in needed:
                env[name] = self.expressions[name](env, self.tables)
        return env["T"] * units.to_si(1.0, self.thrust_unit)

    def _closure(self, name: str) -> set[str]:
        out, todo = set(), [name]
        while todo:
            n = todo.pop()
            if n in out or n not in self.expressions:
                continue
            out.add(n)
            todo.extend(self.expressions[n].names)
        return out

    def aero(self, flow: Mapping[str, Any], controls: Mapping[str, Any], thrust=None) -> AeroResult:
        """Forces and moments about the c.g. in body axes [N, N m], from total aerodynamic ``flow`` (SI).

        ``flow`` needs alpha, beta [rad], p, q, r, alpha_dot, beta_dot [rad/s], V [m/s], qbar [Pa], h_p [m]
        and, if the fits use them, V_e [m/s] and mach.
        """
        cs = self._control_values(controls)
        used = self._flow_used
        if cs is not None and all(n in flow for n in used):
            gen = self._generated()
            args = [flow.get(n, 0.0) for n in FLOW_ARGS]
            if _all_floats(*args, *cs) and (thrust is None or _all_floats(thrust)):
                try:
                    out = gen.scalar["aero"](
                        *map(float, args), *map(float, cs), None if thrust is None else float(thrust)
                    )
                except (ArithmeticError, ValueError, TypeError):
                    return self._aero_reference(flow, controls, thrust)  # numpy's NaN or inf
                return self._aero_result(out, float(flow["qbar"]), np.array)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                out = gen.vector["aero"](
                    *(np.asarray(a, dtype=float) for a in args),
                    *(scalar_or_array(c, float) for c in cs),
                    None if thrust is None else np.asarray(thrust, dtype=float),
                )
            return self._aero_result(out, np.asarray(flow["qbar"], dtype=float), lambda t: vec3(*t))
        return self._aero_reference(flow, controls, thrust)

    @functools.cached_property
    def _flow_used(self) -> tuple[str, ...]:
        """The flow quantities the generated aerodynamics read (the fits' variables, alpha and beta)."""
        used = set().union(*(e.names for e in self.expressions.values()))
        return tuple(n for n in self._var_factor if n in used and n != "T") + ("alpha", "beta", "qbar")

    def _aero_result(self, out, qbar, vec) -> AeroResult:
        names = self.coefficient_names
        coeffs = dict(zip(names, out[:6], strict=True))
        coeffs["T"] = out[6]
        return AeroResult(coeffs, out[7], vec(out[8:11]), vec(out[11:14]), qbar)

    def _aero_reference(self, flow: Mapping[str, Any], controls: Mapping[str, Any], thrust=None) -> AeroResult:
        env = self.evaluate(flow, controls, thrust)
        qbar = np.asarray(flow["qbar"], dtype=float)
        alpha = np.asarray(flow["alpha"], dtype=float)
        beta = np.asarray(flow["beta"], dtype=float)
        qs = qbar * self.wing_area
        if self.force_axes == "wind":
            c_lift, c_drag, c_side = env["C_L"], env["C_D"], env["C_Y"]
            ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
            # body = [L_W->B] [-C_D, C_Y, -C_L], [L_W->B] = [alpha][beta]' (eq. 4.8)
            cx = -c_drag * ca * cb - c_side * ca * sb + c_lift * sa
            cy = -c_drag * sb + c_side * cb
            cz = -c_drag * sa * cb - c_side * sa * sb - c_lift * ca
        else:
            cx, cy, cz = env["C_X"], env["C_Y"], env["C_Z"]
        thrust_n = np.asarray(env["T"], dtype=float) * self._thrust_factor
        ct, st = self._thrust_dir
        force = vec3(qs * cx + thrust_n * ct, qs * cy, qs * cz - thrust_n * st)
        moment = vec3(qs * self.span * env["C_l"], qs * self.chord * env["C_m"], qs * self.span * env["C_n"])
        # aerodynamic moments are about the MRP; the thrust acts at thrust_point (relative to the MRP)
        if self._thrust_offset:
            moment = moment + cross(self.thrust_point, vec3(thrust_n * ct, 0.0 * thrust_n, -thrust_n * st))
        if np.any(self.cg != 0.0):
            moment = moment + cross(-self.cg, force)
        coeffs = {k: env[k] for k in self.coefficient_names}
        coeffs["T"] = env["T"]
        return AeroResult(coeffs, thrust_n, force, moment, qbar)

    @property
    def force_names(self) -> tuple[str, ...]:
        """The force coefficients of the fits: (C_L, C_D, C_Y) in wind axes or (C_X, C_Y, C_Z) in body axes."""
        return WIND_FORCES if self.force_axes == "wind" else BODY_FORCES

    @property
    def coefficient_names(self) -> tuple[str, ...]:
        """The force coefficients, then the moment coefficients (C_l, C_m, C_n)."""
        return (*self.force_names, *MOMENTS)

    def describe(self) -> dict[str, Any]:
        """A JSON-friendly summary (SI)."""
        return {
            "name": self.name,
            "file": self.file,
            "mass_kg": self.mass,
            "inertia_kg_m2": self.inertia.tolist(),
            "wing_area_m2": self.wing_area,
            "chord_m": self.chord,
            "span_m": self.span,
            "cg_m": self.cg.tolist(),
            "pilot_station_m": self.pilot_station.tolist(),
            "controls": {n: dataclasses.asdict(c) for n, c in self.controls.items()},
            "coefficients": {
                k: {"expression": e.text, "source": e.source} for k, e in self.expressions.items() if k in self.order
            },
        }


# -- loading ---------------------------------------------------------------------------------------------


def load_aircraft(path: str | os.PathLike) -> AircraftModel:
    """Load and validate an aircraft or model file. Raises :class:`ConfigError` on any problem."""
    p = resolve(path).resolve() if resolve(path).exists() else resolve(path)
    data = load_yaml(p)
    top = Section(data, p)
    model = None
    if top.has("model"):
        model_raw = top.section("model")
    else:
        model_raw = None
    if top.has("aircraft_file"):
        target = top.text("aircraft_file")
        target_path = ((p.parent / target) if not Path(target).is_absolute() else Path(target)).resolve()
        if not target_path.exists():
            raise top.error("aircraft_file", target, "an existing aircraft file (relative to this file)")
        top.skip("name", "description", "source", "notes")
        base = load_aircraft(target_path)
        if base.model is not None and model_raw is None:
            model = base.model
        if model_raw is not None:
            model = _read_model(model_raw, base.controls)
        top.finish()
        new = object.__new__(AircraftModel)
        new.__dict__.update(base.__dict__)
        new.model = model
        new.name = str(data.get("name", base.name))
        return new
    aircraft = _read_aircraft(top, p)
    if model_raw is not None:
        aircraft.model = _read_model(model_raw, aircraft.controls)
    top.finish()
    return aircraft


def _xyz(sec: Section, name: str, required: bool = True) -> np.ndarray:
    if not sec.has(name) and not required:
        return np.zeros(3)
    s = sec.section(name)
    return np.array([s.si(k, "length", required=False, default=0.0) for k in ("x", "y", "z")])


def _read_aircraft(top: Section, path: Path) -> AircraftModel:
    """One aircraft file, section by section in the schema's order (the first problem is the one reported)."""
    name = top.text("name")
    description = top.text("description", required=False, default="")
    source = top.text("source", required=False, default="")
    top.skip("notes")
    mass, inertia = _read_mass(top.section("mass"))
    wing_area, chord, span = _read_geometry(top.section("geometry"))
    pts = top.section("points", required=False)
    cg = _xyz(pts, "cg", required=False)
    pilot = _xyz(pts, "pilot_station", required=False)
    variable_units = _read_variables(top.section("variables"))
    controls, symbols = _read_controls(top.section("controls"))
    tables = _read_tables(top)
    expressions: dict[str, Expression] = {}
    if top.has("definitions"):
        ds = top.section("definitions")
        for dname in ds.keys():
            if not dname.isidentifier() or dname in BUILTIN_VARIABLES or dname in symbols or dname in FUNCTIONS:
                raise ds.error(dname, ds.raw(dname), "a new identifier (not a variable, control symbol or function)")
            expressions[dname] = _read_expression(ds, dname, tables)
    th = top.section("thrust")
    expressions["T"] = _read_expression(th, "expression", tables)
    thrust_unit = th.text("unit")
    if thrust_unit not in units.known_units() or units.dimension(thrust_unit) != "force":
        raise th.error("unit", thrust_unit, "a force unit (lb, N)")
    thrust_point = _xyz(th, "point", required=False)
    thrust_incidence = th.si("incidence", "angle", required=False, default=0.0)
    th.skip("source", "description")
    ae = top.section("aerodynamics")
    force_axes = ae.choice("force_axes", ["wind", "body"], required=False, default="wind")
    force_names = WIND_FORCES if force_axes == "wind" else BODY_FORCES
    for cname in (*force_names, *MOMENTS):
        expressions[cname] = _read_expression(ae, cname, tables)
    ae.skip("notes", "source")
    _check_free_names(expressions, set(variable_units) | symbols | set(expressions), force_names, path)
    order = _topological(expressions, path)
    return AircraftModel(
        file=str(path),
        name=name,
        description=description,
        source=source,
        mass=mass,
        inertia=inertia,
        wing_area=wing_area,
        chord=chord,
        span=span,
        cg=cg,
        pilot_station=pilot,
        controls=controls,
        variable_units=variable_units,
        force_axes=force_axes,
        expressions=expressions,
        order=order,
        tables=tables,
        thrust_unit=thrust_unit,
        thrust_point=thrust_point,
        thrust_incidence=thrust_incidence,
    )


def _read_mass(ms: Section) -> tuple[float, np.ndarray]:
    """Mass [kg] (from weight or mass) and the inertia tensor [kg m^2], positive definite."""
    if ms.has("weight"):
        mass = ms.si("weight", "force", bounds=(0.0, None)) / G0
    else:
        mass = ms.si("mass", "mass", bounds=(0.0, None))
    if not mass > 0:
        raise ms.error("weight", mass, "a positive weight or mass")
    ixx = ms.si("I_xx", "inertia", bounds=(0.0, None))
    iyy = ms.si("I_yy", "inertia", bounds=(0.0, None))
    izz = ms.si("I_zz", "inertia", bounds=(0.0, None))
    ixz = ms.si("I_xz", "inertia", required=False, default=0.0)
    inertia = np.array([[ixx, 0.0, -ixz], [0.0, iyy, 0.0], [-ixz, 0.0, izz]])
    if not (ixx > 0 and iyy > 0 and izz > 0 and ixx * izz > ixz**2):
        raise ms.error("I_xz", ixz, "a positive-definite inertia (I_xx I_zz > I_xz^2, all moments > 0)")
    if ixx + iyy < izz * (1 - 1e-9) or iyy + izz < ixx * (1 - 1e-9) or izz + ixx < iyy * (1 - 1e-9):
        raise ms.error("I_zz", izz, "moments of inertia satisfying the triangle inequality")
    return mass, inertia


def _read_geometry(gs: Section) -> tuple[float, float, float]:
    """Wing area [m^2], chord and span [m], each positive."""
    wing_area = gs.si("wing_area", "area", bounds=(0.0, None))
    chord = gs.si("chord", "length", bounds=(0.0, None))
    span = gs.si("span", "length", bounds=(0.0, None))
    for key, v in (("wing_area", wing_area), ("chord", chord), ("span", span)):
        if not v > 0:
            raise gs.error(key, v, "a positive value")
    return wing_area, chord, span


def _read_variables(vs: Section) -> dict[str, str]:
    """The unit each used built-in variable is written in, checked against the variable's dimension."""
    variable_units: dict[str, str] = {}
    for var in vs.keys():
        unit = vs.text(var)
        if var not in BUILTIN_VARIABLES:
            raise vs.error(var, unit, f"a built-in variable name ({sorted(BUILTIN_VARIABLES)})")
        dim = BUILTIN_VARIABLES[var][0]
        try:
            got = units.dimension(unit)
        except KeyError:
            raise vs.error(var, unit, f"a known {dim} unit") from None
        if got != dim:
            raise vs.error(var, unit, f"a {dim} unit, not {got}")
        variable_units[var] = unit
    return variable_units


def _read_controls(cs: Section) -> tuple[dict[str, ControlSpec], set[str]]:
    """The controls by name, and the set of their symbols (unique, not a variable or a function)."""
    controls: dict[str, ControlSpec] = {}
    symbols: set[str] = set()
    for cname, c in cs.sections():
        symbol = c.text("symbol")
        if not symbol.isidentifier() or symbol in BUILTIN_VARIABLES or symbol in FUNCTIONS or symbol in symbols:
            raise c.error("symbol", symbol, "a unique identifier, not a built-in variable or function")
        symbols.add(symbol)
        unit = c.text("unit")
        try:
            dim = units.dimension(unit)
        except KeyError:
            raise c.error("unit", unit, "a known unit (deg, rad, 1, ...)") from None
        travel = c.array("travel", dim, length=2)
        if not travel[0] < travel[1]:
            raise c.error("travel", travel, "[lower, upper] with lower < upper")
        controls[cname] = ControlSpec(
            name=cname,
            symbol=symbol,
            unit=unit,
            travel=(travel[0], travel[1]),
            configuration=c.flag("configuration", required=False, default=False),
            source=c.text("source", required=False, default=""),
            description=c.text("description", required=False, default=""),
        )
    if not controls:
        raise cs.error("", {}, "at least one control")
    return controls, symbols


def _read_tables(top: Section) -> dict[str, Table]:
    tables: dict[str, Table] = {}
    if top.has("tables"):
        for tname, t in top.section("tables").sections():
            if not tname.isidentifier() or tname in FUNCTIONS:
                raise t.error("", tname, "a table name that is an identifier and not a built-in function")
            tables[tname] = read_table(t, tname)
    return tables


def _read_expression(sec: Section, key: str, tables: Mapping[str, Table]) -> Expression:
    """An expression string, or {expression, source, description}, compiled (it may call the tables)."""
    raw = sec.raw(key)
    meta = {"source": "", "description": ""}
    text = raw
    if isinstance(raw, dict):
        unknown = set(raw) - {"expression", "source", "description"}
        if unknown or "expression" not in raw:
            raise sec.error(key, raw, "an expression string or {expression, source, description}")
        text = raw["expression"]
        meta = {"source": str(raw.get("source", "")), "description": str(raw.get("description", ""))}
    try:
        return compile_expression(text, set(tables), **meta)
    except ExpressionError as exc:
        raise sec.error(key, text, f"a valid expression ({exc})") from None


def _check_free_names(
    expressions: Mapping[str, Expression], known: set[str], force_names: tuple[str, ...], path
) -> None:
    """Every free name must be a declared variable, a control symbol, a definition or an output."""
    where = {n: ("definitions" if n not in ("T", *force_names, *MOMENTS) else None) for n in expressions}
    for ename, expr in expressions.items():
        missing = sorted(expr.names - known)
        if missing:
            sec_name = (
                f"definitions.{ename}"
                if where[ename]
                else ("thrust.expression" if ename == "T" else f"aerodynamics.{ename}")
            )
            undeclared_builtins = [m for m in missing if m in BUILTIN_VARIABLES]
            hint = (
                f"declare the unit of {undeclared_builtins} under 'variables'"
                if undeclared_builtins
                else f"declared names only ({sorted(known)})"
            )
            raise ConfigError(path, sec_name, missing[0], hint)


def _topological(expressions: dict[str, Expression], path) -> tuple[str, ...]:
    order: list[str] = []
    state: dict[str, int] = {}

    def visit(n: str, chain: list[str]):
        if state.get(n) == 2:
            return
        if state.get(n) == 1:
            cycle = " -> ".join([*chain[chain.index(n) :], n])
            raise ConfigError(path, n, cycle, "expressions without circular references")
        state[n] = 1
        for m in sorted(expressions[n].names):
            if m in expressions:
                visit(m, [*chain, n])
        state[n] = 2
        order.append(n)

    for n in expressions:
        visit(n, [])
    return tuple(order)


MODEL_INPUT_FIELDS = ("elevator", "aileron", "rudder", "throttle", "flap")


def _read_model(sec: Section, controls: dict[str, ControlSpec]) -> ModelSpec:
    inputs: dict[str, str] = {}
    ins = sec.section("inputs")
    for fld in ins.keys():
        target = ins.text(fld)
        if fld not in MODEL_INPUT_FIELDS:
            raise ins.error(fld, target, f"a ModelControls field ({list(MODEL_INPUT_FIELDS)})")
        if target not in controls:
            raise ins.error(fld, target, f"a control of this aircraft ({list(controls)})")
        inputs[fld] = target
    held: dict[str, float | str] = {}
    if sec.has("held"):
        hs = sec.section("held")
        for cname in hs.keys():
            if cname not in controls:
                raise hs.error(cname, hs.raw(cname), f"a control of this aircraft ({list(controls)})")
            raw = hs.raw(cname)
            if raw == "trim":
                held[cname] = "trim"
            else:
                dim = units.dimension(controls[cname].unit)
                held[cname] = hs.si(cname, dim)
    sec.skip("description", "source")
    return ModelSpec(inputs=inputs, held=held)
