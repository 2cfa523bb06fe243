"""Trims and operating points: the one-to-one matched trims (3.9)-(3.11), TIFS trims at a given alpha, warm-started
sweeps, the report-method and 6-DOF operating points of Section 4.4, and the linear trim lines."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..contract.units import DEG, KT
from ..physics import atmosphere, trim
from ..physics.aircraft import AircraftModel
from .aero import _root, coefficients, dlf_for_lift, pitch_trim, throttle_for_thrust
from .inputs import PlanInputs


def model_condition(
    inputs: PlanInputs,
    ve: float,
    *,
    gamma: float | None = None,
    beta: float | None = None,
    load_factor: float | None = None,
    altitude: float | None = None,
) -> trim.FlightCondition:
    """A condition at equivalent airspeed ``ve`` (the plan's altitude unless given), straight flight."""
    c = inputs.condition
    return trim.FlightCondition(
        altitude=c.altitude if altitude is None else altitude,
        airspeed=ve,
        airspeed_kind="eas",
        gamma=c.gamma if gamma is None else gamma,
        beta=beta,
        load_factor=load_factor,
        name=f"{c.name or 'condition'} at {ve / KT:.1f} KEAS",
    )


def initial_from(tr: trim.TrimResult | None) -> dict[str, float] | None:
    """Starting values for :func:`..trim.trim` from a neighbouring trim (a warm start along a sweep)."""
    if tr is None:
        return None
    o = tr.outputs
    out = {k: float(o[k]) for k in ("theta", "alpha", "beta", "phi")}
    out.update({k: float(v) for k, v in tr.controls.items()})
    return out


def matched_trim(
    inputs: PlanInputs,
    ve: float,
    *,
    gamma: float | None = None,
    beta: float | None = None,
    load_factor: float | None = None,
    configuration: Mapping[str, float] | None = None,
    model: AircraftModel | None = None,
    near: tuple[trim.TrimResult, trim.TrimResult] | None = None,
) -> tuple[trim.TrimResult, trim.TrimResult]:
    """One-to-one trims: the model at ``ve`` (gamma, sideslip or load factor as given), then the TIFS at the
    same speed, flight path, alpha (and beta and bank, in a sideslip) with the DLF matching alpha (3.9-3.11).
    Without a sideslip the SFS is held at zero (wings-level straight flight). ``near`` warm-starts both trims.
    Raises TrimError."""
    m = model or inputs.model
    cond = model_condition(inputs, ve, gamma=gamma, beta=beta, load_factor=load_factor)
    mt = trim.require_converged(trim.trim(m, cond, initial=initial_from(near[0] if near else None)))
    cfg = dict(inputs.configuration if configuration is None else configuration)
    if beta is None:
        tc = cond.replace(alpha=mt.outputs["alpha"], configuration=cfg, fixed={"side_force_surface": 0.0})
    else:
        tc = cond.replace(alpha=mt.outputs["alpha"], beta=beta, bank=mt.outputs["phi"], configuration=cfg, fixed={})
    tt = trim.require_converged(trim.trim(inputs.tifs, tc, initial=initial_from(near[1] if near else None)))
    return mt, tt


class TrimSweep:
    """Matched (or TIFS-only) trims along one parameter, cached, each warm-started from the nearest one done."""

    def __init__(self, solve: Callable[..., Any]):
        self.solve = solve
        self.done: dict[float, Any] = {}

    def __call__(self, s: float):
        if s not in self.done:
            near = self.done[min(self.done, key=lambda k: abs(k - s))] if self.done else None
            self.done[s] = self.solve(s, near)
        return self.done[s]


def tifs_trim_at(
    inputs: PlanInputs,
    ve: float,
    alpha: float,
    *,
    gamma: float = 0.0,
    load_factor: float | None = None,
    configuration: Mapping[str, float] | None = None,
    near: trim.TrimResult | None = None,
) -> trim.TrimResult:
    """The TIFS trimmed at ``ve`` and ``alpha`` (DLF solved, SFS at zero), wings level, optionally in a pull-up."""
    cfg = dict(inputs.configuration if configuration is None else configuration)
    cond = model_condition(inputs, ve, gamma=gamma, load_factor=load_factor).replace(
        alpha=alpha, configuration=cfg, fixed={"side_force_surface": 0.0}
    )
    return trim.require_converged(trim.trim(inputs.tifs, cond, initial=initial_from(near)))


@dataclass(frozen=True)
class OperatingPoint:
    """A TIFS flight state for the dynamic analyses (Section 4.4): flow and every control [SI]."""

    label: str
    alpha: float
    tas: float
    altitude: float
    controls: dict[str, float]
    beta: float = 0.0
    lift_coefficient: float = math.nan  # C_L,trim of (4.26), (4.27)

    @property
    def qbar(self) -> float:
        return float(atmosphere.dynamic_pressure(self.tas, self.altitude))

    @property
    def equivalent_airspeed(self) -> float:
        return float(atmosphere.eas_from_tas(self.tas, self.altitude))

    def coefficients(self, aircraft: AircraftModel, **override: float) -> dict[str, Any]:
        return coefficients(
            aircraft,
            {**self.controls, **override},
            tas=self.tas,
            altitude=self.altitude,
            alpha=self.alpha,
            beta=self.beta,
        )


def report_operating_point(inputs: PlanInputs) -> OperatingPoint:
    """The one-to-one trim as the report builds it (Section 4.4.1): alpha matched to the model's, the DLF from
    the lift (3.12) with the elevator at zero, the throttle from the drag balance of level flight (or the
    condition's gamma), everything else zero."""
    tas, h, gamma = inputs.true_airspeed, inputs.altitude, inputs.condition.gamma
    cfg = inputs.configuration
    cl = inputs.tifs.weight * math.cos(gamma) / (inputs.dynamic_pressure * inputs.tifs.wing_area)
    alpha = _model_alpha_for_lift(inputs, cl / inputs.wing_loading_ratio(), tas=tas)
    dz = dlf_for_lift(inputs.tifs, cl, alpha=alpha, tas=tas, altitude=h, controls=cfg)
    ctl = {**inputs.tifs.default_controls(), **cfg, "direct_lift_flap": dz, "elevator": 0.0}
    c = coefficients(inputs.tifs, ctl, tas=tas, altitude=h, alpha=alpha)
    thrust = c["C_D"] * c["qS"] + inputs.tifs.weight * math.sin(gamma)
    ctl["throttle"] = throttle_for_thrust(inputs.tifs, thrust, tas=tas, altitude=h)
    return OperatingPoint("report method", alpha, tas, h, ctl, lift_coefficient=cl)


def trim_operating_point(tr: trim.TrimResult, label: str = "6-DOF trim") -> OperatingPoint:
    o = tr.outputs
    return OperatingPoint(
        label, o["alpha"], o["airspeed"], o["altitude"], dict(tr.controls), o["beta"], tr.coefficients["C_L"]
    )


def _model_alpha_for_lift(
    inputs: PlanInputs, cl_model: float, *, tas: float, model: AircraftModel | None = None, q: float = 0.0
) -> float:
    """The model's angle of attack at which its pitch-trimmed C_L equals ``cl_model``."""
    m = model or inputs.model

    def err(a):
        return pitch_trim(m, a, tas=tas, altitude=inputs.altitude, q=q)[0] - cl_model

    return _root(err, -20 * DEG, 30 * DEG, x0=2 * DEG, xtol=1e-12)


def _fit_line(alpha: np.ndarray, cl: np.ndarray) -> tuple[float, float]:
    """C_L = a + b alpha (alpha in rad): the report's linear trim lines (3.3.1, 4.4.3, 4.5.2)."""
    b, a = np.polyfit(np.asarray(alpha, float), np.asarray(cl, float), 1)
    return float(a), float(b)


def _line_text(a: float, b: float) -> str:
    return f"{a:.3f} {'+' if b >= 0 else '-'} {abs(b) * DEG:.4f} alpha_deg"
