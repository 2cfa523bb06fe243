"""Trim of the TIFS and of any model aircraft: level flight, climb or glide, steady sideslip, coordinated
turn and pull-up (AFFDL-TR-72-39 Sections 3.3, 3.4 and 4.4).

The six force and moment equations with zero accelerations plus the flight-path condition, solved by
Levenberg-Marquardt from several starting points; the TIFS matches a model's alpha with its direct-lift flaps
(Section 3.3.1). Flight conditions: ``config/conditions/*.yaml``. Design notes: docs/physics.md.

Late import for the nodes' memory (docs/performance.md, Memory): scipy.optimize, where it is used.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..contract import units
from ..contract.config import Section
from ..contract.units import DEG, G0
from . import atmosphere, transforms
from .aircraft import AircraftModel
from .rigid_body import FlightDynamics, body_rates_for_turn

AIRSPEED_KINDS = ("tas", "eas", "cas", "ias")


class TrimError(ValueError):
    """The trim problem is ill-posed (not square) or has no solution; the message says what to change."""


@dataclass
class FlightCondition:
    """A flight condition to trim at. SI units; None means "solve for it" (or its default, see docs/physics.md)."""

    altitude: float  # pressure altitude [m]
    airspeed: float  # [m/s], of kind airspeed_kind
    airspeed_kind: str = "tas"
    gamma: float = 0.0  # [rad]
    alpha: float | None = None  # [rad]
    beta: float | None = None  # [rad]
    bank: float | None = None  # phi [rad]
    turn_rate: float | None = None  # [rad/s]; default 0 (straight flight)
    coordinated_turn: bool = False  # bank given, turn rate solved, beta 0 unless given
    load_factor: float | None = None  # pull-up normal load factor [g]
    configuration: dict[str, float] = field(default_factory=dict)  # [SI] by control name
    fixed: dict[str, float] = field(default_factory=dict)  # [SI] by control name
    name: str = ""
    description: str = ""
    source: str = ""

    def __post_init__(self):
        if self.airspeed_kind not in AIRSPEED_KINDS:
            raise ValueError(f"airspeed_kind {self.airspeed_kind!r}: expected one of {AIRSPEED_KINDS}")

    @property
    def true_airspeed(self) -> float:
        return float(atmosphere.tas_from(self.airspeed, self.airspeed_kind, self.altitude))

    def replace(self, **kw) -> FlightCondition:
        return dataclasses.replace(self, **kw)

    def applicable(self, aircraft: AircraftModel) -> tuple[FlightCondition, list[str]]:
        """This condition without the configuration/fixed entries ``aircraft`` has no control for (a condition
        file describes the flight and the TIFS configuration; a model simply lacks the DLF), with a note each."""
        notes = []
        groups = {}
        for group in ("configuration", "fixed"):
            kept = {}
            for cname, v in getattr(self, group).items():
                if cname in aircraft.controls:
                    kept[cname] = v
                else:
                    notes.append(f"{group}.{cname} ignored: {aircraft.name} has no such control")
            groups[group] = kept
        return self.replace(**groups), notes


def load_condition(path: str | os.PathLike) -> FlightCondition:
    """Read a flight-condition YAML file (schema in docs/physics.md); ConfigError on any problem."""
    sec = Section.open(path)
    cond = condition_from_section(sec)
    sec.finish()
    return cond


def condition_from_section(sec: Section) -> FlightCondition:
    """A FlightCondition from a config Section (the keys of docs/physics.md)."""
    kw: dict[str, Any] = {
        "name": sec.text("name", required=False, default=""),
        "description": sec.text("description", required=False, default=""),
        "source": sec.text("source", required=False, default=""),
        "altitude": sec.si("altitude", "length", bounds=(atmosphere.H_MIN, atmosphere.H_MAX), bounds_unit="m"),
        "airspeed": sec.si("airspeed", "speed", bounds=(0.0, None)),
        "airspeed_kind": sec.choice("airspeed_kind", AIRSPEED_KINDS, required=False, default="tas"),
        "gamma": sec.si("gamma", "angle", required=False, default=0.0, bounds=(-90.0, 90.0), bounds_unit="deg"),
    }
    if not kw["airspeed"] > 0:
        raise sec.error("airspeed", kw["airspeed"], "a positive airspeed")
    for key in ("alpha", "beta", "bank"):
        if sec.has(key):
            kw[key] = sec.si(key, "angle", bounds=(-90.0, 90.0), bounds_unit="deg")
    if sec.has("turn_rate"):
        kw["turn_rate"] = sec.si("turn_rate", "angular_rate")
    kw["coordinated_turn"] = sec.flag("coordinated_turn", required=False, default=False)
    if sec.has("load_factor"):
        kw["load_factor"] = sec.number("load_factor", bounds=(-3.0, 5.0))
    for group in ("configuration", "fixed"):
        if sec.has(group):
            g = sec.section(group)
            values = {}
            for cname in g.keys():
                raw = g.raw(cname)
                if cname == "gear" and raw in ("up", "down", 0, 1):
                    values[cname] = 1.0 if raw in ("down", 1) else 0.0
                    continue
                if not isinstance(raw, dict) or "unit" not in raw:
                    raise g.error(cname, raw, "a mapping {value: ..., unit: ...} (gear: up or down)")
                try:
                    dim = units.dimension(str(raw["unit"]))
                except KeyError:
                    raise g.error(cname, raw["unit"], "a known unit") from None
                values[cname] = g.si(cname, dim)
            kw[group] = values
    sec.skip("notes")
    return FlightCondition(**kw)


@dataclass
class TrimResult:
    """A solved trim. ``x`` is the full 12-state (SI), ``controls`` every control [SI], ``outputs`` the
    AircraftState quantities at the trim, ``residual`` the scaled equation residuals."""

    aircraft: AircraftModel
    condition: FlightCondition
    dynamics: FlightDynamics
    x: np.ndarray
    controls: dict[str, float]
    thrust: float
    outputs: dict[str, float]
    coefficients: dict[str, float]
    residual: np.ndarray
    solved: tuple[str, ...]
    warnings: list[str]
    converged: bool

    @property
    def residual_norm(self) -> float:
        return float(np.linalg.norm(self.residual))

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly: SI values, plus the report's units (deg, kt, ft, lb) for reading."""
        o = self.outputs
        c = self.condition
        return {
            "aircraft": self.aircraft.name,
            "condition": {
                "name": c.name,
                "altitude_m": c.altitude,
                "airspeed_m_s": c.airspeed,
                "airspeed_kind": c.airspeed_kind,
                "gamma_rad": c.gamma,
                "alpha_rad": c.alpha,
                "beta_rad": c.beta,
                "bank_rad": c.bank,
                "turn_rate_rad_s": c.turn_rate,
                "coordinated_turn": c.coordinated_turn,
                "load_factor": c.load_factor,
                "configuration": c.configuration,
                "fixed": c.fixed,
            },
            "converged": self.converged,
            "residual_norm": self.residual_norm,
            "solved": list(self.solved),
            "warnings": list(self.warnings),
            "state_si": {k: float(o[k]) for k in o},
            "controls_si": {k: float(v) for k, v in self.controls.items()},
            "thrust_n": float(self.thrust),
            "coefficients": {k: float(v) for k, v in self.coefficients.items()},
            "report_units": {
                "alpha_deg": o["alpha"] / DEG,
                "beta_deg": o["beta"] / DEG,
                "theta_deg": o["theta"] / DEG,
                "phi_deg": o["phi"] / DEG,
                "gamma_deg": o["gamma"] / DEG,
                "tas_kt": o["airspeed"] / units.KT,
                "eas_kt": o["equivalent_airspeed"] / units.KT,
                "qbar_psf": o["dynamic_pressure"] / units.PSF,
                "altitude_ft": o["altitude"] / units.FT,
                "thrust_lb": self.thrust / units.LBF,
                "controls": {
                    k: v / self.aircraft.controls[k].factor for k, v in self.controls.items()
                },  # in each control's fit unit
            },
        }


_KINEMATIC = ("alpha", "theta", "beta", "phi", "turn_rate", "airspeed")


def plan(aircraft: AircraftModel, condition: FlightCondition) -> tuple[list[str], list[str]]:
    """The unknowns of a trim: (kinematic names, control names). Raises TrimError if not square."""
    for group in ("configuration", "fixed"):
        for cname in getattr(condition, group):
            if cname not in aircraft.controls:
                raise TrimError(f"{group}: {cname!r} is not a control of {aircraft.name} ({list(aircraft.controls)})")
    free_controls = [n for n in aircraft.vss_controls if n not in condition.fixed]
    kin = ["theta"]
    if condition.alpha is None:
        kin.append("alpha")
    if condition.coordinated_turn:
        if condition.bank is None or condition.turn_rate is not None:
            raise TrimError("a coordinated turn needs 'bank' and no 'turn_rate' (the turn rate is solved)")
        kin.append("turn_rate")
    n_equations = 7
    need = n_equations - len(kin) - len(free_controls)
    if need >= 1 and condition.bank is None:
        kin.append("phi")
        need -= 1
    if need >= 1 and condition.alpha is not None:
        kin.append("airspeed")  # alpha given and too few controls: the airspeed of that alpha is solved
        need -= 1
    if need >= 1 and condition.beta is None:
        kin.append("beta")
        need -= 1
    if need < 0:
        extra = -need
        hint = []
        if "direct_lift_flap" in free_controls and condition.alpha is None:
            hint.append("fix direct_lift_flap or give alpha")
        if "side_force_surface" in free_controls:
            hint.append("fix side_force_surface or give both beta and bank")
        raise TrimError(
            f"{aircraft.name}: {extra} unknown(s) too many for the 7 trim equations "
            f"(solving {kin + free_controls}); " + ("; ".join(hint) if hint else "fix controls with 'fixed'")
        )
    if need > 0:
        raise TrimError(
            f"{aircraft.name}: {need} unknown(s) too few for the 7 trim equations (solving {kin + free_controls}); "
            "free a control or leave alpha, beta or bank unspecified"
        )
    return kin, free_controls


def _state(aircraft, condition, tas, kin_values):
    tas = kin_values.get("airspeed", tas)
    alpha = kin_values.get("alpha", condition.alpha)
    beta = kin_values.get("beta", condition.beta if condition.beta is not None else 0.0)
    phi = kin_values.get("phi", condition.bank if condition.bank is not None else 0.0)
    theta = kin_values["theta"]
    turn = kin_values.get("turn_rate", condition.turn_rate if condition.turn_rate is not None else 0.0)
    omega = body_rates_for_turn(phi, theta, turn)
    if condition.load_factor is not None:
        omega = omega + np.array([0.0, G0 * (condition.load_factor - math.cos(condition.gamma)) / tas, 0.0])
    vel = transforms.velocity_from_angles(tas, alpha, beta)
    return np.concatenate([[0.0, 0.0, 0.0], vel, omega, [phi, theta, 0.0]])


def trim(
    aircraft: AircraftModel,
    condition: FlightCondition,
    *,
    equations: str = "full",
    tol: float = 1e-10,
    initial: Mapping[str, float] | None = None,
) -> TrimResult:
    """Trim ``aircraft`` at ``condition`` (see docs/physics.md). Raises TrimError when ill-posed or unsolvable."""
    condition, notes = condition.applicable(aircraft)
    kin, free = plan(aircraft, condition)
    tas = condition.true_airspeed
    if not (math.isfinite(tas) and tas > 0):
        raise TrimError(f"airspeed {condition.airspeed} m/s ({condition.airspeed_kind}) gives no true airspeed")
    dyn = FlightDynamics(aircraft, equations, altitude_origin=condition.altitude)
    base = aircraft.default_controls()
    base.update(condition.configuration)
    base.update(condition.fixed)
    names = kin + free

    # scales: angles in rad, turn rate in rad/s, controls in their travel span
    def span(n):
        if n == "airspeed":
            return tas
        if n in _KINEMATIC:
            return 1.0
        lo, hi = aircraft.controls[n].travel
        return hi - lo

    scale = np.array([span(n) for n in names])

    def unpack(z):
        vals = dict(zip(names, z * scale, strict=True))
        ctl = dict(base)
        ctl.update({n: vals[n] for n in free})
        return vals, ctl

    def residual(z):
        vals, ctl = unpack(z)
        x = dyn.from_full(_state(aircraft, condition, tas, vals))
        xd = dyn.derivatives(x, ctl)
        if equations == "full":
            acc = xd[3:6] / G0
        else:
            acc = np.array([xd[3] / G0, xd[4], xd[5]])
        gamma_err = -xd[2] / vals.get("airspeed", tas) - math.sin(condition.gamma)
        return np.concatenate([acc, xd[6:9], [gamma_err]])

    starts = _starting_points(names, condition, base, tas, initial, scale)
    sol, norm = _solve(
        residual, starts, tol, f"{aircraft.name}: trim found no finite solution at {condition.name or condition}"
    )
    vals, ctl = unpack(sol.x)
    return _trim_result(aircraft, condition, dyn, tas, vals, ctl, sol, norm, tol, notes, names)


def _starting_points(names, condition, base, tas, initial, scale) -> list[np.ndarray]:
    """Four starts, alpha 3, 0, 8 and -3 deg (``initial`` values where given), scaled as the solver sees them."""
    starts = []
    for alpha0 in (3.0 * DEG, 0.0, 8.0 * DEG, -3.0 * DEG):
        z0 = []
        for n in names:
            if n == "alpha":
                z0.append(alpha0)
            elif n == "theta":
                z0.append(condition.gamma + (condition.alpha if condition.alpha is not None else alpha0))
            elif n in ("beta", "phi", "turn_rate"):
                z0.append(0.0)
            elif n == "airspeed":
                z0.append(tas)
            else:
                z0.append(base[n])
        if initial:
            z0 = [initial.get(n, v) for n, v in zip(names, z0, strict=True)]
        starts.append(np.array(z0) / scale)
    return starts


def _solve(residual, starts, tol: float, failure: str):
    """Levenberg-Marquardt from each start until one converges: the best (solution, residual norm)."""
    from scipy.optimize import least_squares

    best = None
    for z0 in starts:
        try:
            sol = least_squares(residual, z0, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=4000)
        except (ValueError, FloatingPointError):
            continue
        norm = float(np.linalg.norm(sol.fun)) if np.all(np.isfinite(sol.fun)) else math.inf
        if best is None or norm < best[1]:
            best = (sol, norm)
        if norm < tol:
            break
    if best is None or not math.isfinite(best[1]):
        raise TrimError(failure)
    return best


def _trim_result(aircraft, condition, dyn, tas, vals, ctl, sol, norm, tol, notes, names) -> TrimResult:
    """The trim's state, controls, outputs and coefficients, with warnings for travel and convergence."""
    x_full = _state(aircraft, condition, tas, vals)
    x = dyn.from_full(x_full)
    ev = dyn.evaluate(x, ctl)
    outputs = dyn.outputs(x, ctl, ev=ev)
    coeffs = {k: float(v) for k, v in ev.aero.coefficients.items()}
    warnings = list(notes)
    for n, v in aircraft.controls_outside_travel(ctl).items():
        lo, hi = aircraft.controls[n].travel
        f = aircraft.controls[n].factor
        warnings.append(
            f"{n} = {v / f:.3g} {aircraft.controls[n].unit} outside its travel [{lo / f:.3g}, {hi / f:.3g}]"
        )
    converged = norm < tol
    if not converged:
        warnings.append(f"trim did not converge: residual {norm:.3g} >= {tol:g}")
    return TrimResult(
        aircraft=aircraft,
        condition=condition,
        dynamics=dyn,
        x=x_full,
        controls={k: float(v) for k, v in ctl.items()},
        thrust=float(ev.aero.thrust),
        outputs=outputs,
        coefficients=coeffs,
        residual=np.asarray(sol.fun),
        solved=tuple(names),
        warnings=warnings,
        converged=converged,
    )


def require_converged(result: TrimResult) -> TrimResult:
    """The result, or TrimError if it did not converge."""
    if not result.converged:
        raise TrimError(f"{result.aircraft.name}: " + "; ".join(result.warnings))
    return result
