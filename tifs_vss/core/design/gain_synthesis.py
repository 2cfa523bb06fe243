"""Gain synthesis of the TIFS model-following system (AFFDL-TR-72-39 Sections II.3, II.4, V and VI).

Every command of the control law is feedforward of model signals + feedback of model-minus-TIFS errors + gust
compensation (Section V). This module computes all three for any trim condition from the linearized TIFS
(:mod:`.linearize`), and holds the gain set that :mod:`.model_following` flies and ``config/gains/*.yaml``
store: the feedforward of eq. (2.34) (:class:`FeedforwardSolution`), its lumped form of Tables 5.1 and 5.3
(:func:`lumped_gains`, :func:`compare`), the equations-of-motion form (5.2)-(5.4) (:class:`EquationsOfMotion`),
gust compensation (6.2)-(6.5) (:func:`gust_compensation`), the velocity-mismatch pseudo state (2.40)-(2.54)
(:func:`pseudo_state_matrix`, :func:`pseudo_state_dlf`) and the feedback of Tables 5.2 and 5.4, loaded or
designed (:func:`design_structured_feedback`, :func:`design_feedback`, :func:`closed_loop`).

SI in code; gain files in the report's units, converted on load (:func:`load_gain_set`, :func:`ratio_unit`).
Design notes (the motion vector, each form's equations, the feedback design): docs/model_following.md.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy.linalg import solve_continuous_are, solve_continuous_lyapunov
from scipy.optimize import minimize

from ..blocks import servo
from ..contract import units
from ..contract.config import ConfigError, Section, resolve
from ..contract.units import DEG, FT, G0
from ..physics import atmosphere, transforms
from ..physics.aircraft import load_aircraft
from ..physics.linearize import GUSTS, STATES, LinearModel, linearize
from ..physics.rigid_body import gravity_body
from ..physics.trim import TrimError, require_converged, trim

# -- names ----------------------------------------------------------------------------------------------------

CONTROLS = ("elevator", "aileron", "rudder", "throttle", "side_force_surface", "direct_lift_flap")
LONGITUDINAL_CONTROLS = ("elevator", "throttle", "direct_lift_flap")
LATERAL_CONTROLS = ("aileron", "rudder", "side_force_surface")
CHANNEL_CONTROLS = {"longitudinal": LONGITUDINAL_CONTROLS, "lateral": LATERAL_CONTROLS}
# The symbols of config/tifs.yaml (the derivative names of linearize: Z_delta_z, M_delta_e, ...)
CONTROL_SYMBOLS = {
    "elevator": "delta_e",
    "aileron": "delta_a",
    "rudder": "delta_r",
    "throttle": "delta_T",
    "side_force_surface": "delta_y",
    "direct_lift_flap": "delta_z",
}
SYMBOL_CONTROLS = {s: c for c, s in CONTROL_SYMBOLS.items()}

DYNAMIC_ROWS = ("V", "alpha", "beta", "p", "q", "r")
RATE_OF = {"V": "V_dot", "alpha": "alpha_dot", "beta": "beta_dot", "p": "p_dot", "q": "q_dot", "r": "r_dot"}
MOTION = tuple(RATE_OF[s] for s in DYNAMIC_ROWS) + STATES
FORMS = ("lumped", "equations_of_motion")


@dataclass(frozen=True)
class SignalSpec:
    """A signal the gains act on: its dimension (units.py names, products with '*'), the report's unit."""

    dimension: str
    report_unit: str
    description: str


def _spec(dimension: str, report_unit: str, description: str) -> SignalSpec:
    return SignalSpec(dimension, report_unit, description)


# Model signals at the TIFS c.g. (feedforward), increments from the engage (trim) reference.
SIGNALS: dict[str, SignalSpec] = {
    "V_dot": _spec("acceleration", "ft/s^2", "rate of the inertial speed"),
    "alpha_dot": _spec("angular_rate", "deg/s", "rate of the inertial angle of attack"),
    "beta_dot": _spec("angular_rate", "deg/s", "rate of the inertial sideslip"),
    "p_dot": _spec("angular_acceleration", "deg/s^2", "roll acceleration"),
    "q_dot": _spec("angular_acceleration", "deg/s^2", "pitch acceleration"),
    "r_dot": _spec("angular_acceleration", "deg/s^2", "yaw acceleration"),
    "V": _spec("speed", "ft/s", "inertial speed increment"),
    "alpha": _spec("angle", "deg", "inertial angle of attack increment"),
    "beta": _spec("angle", "deg", "inertial sideslip increment"),
    "p": _spec("angular_rate", "deg/s", "roll rate"),
    "q": _spec("angular_rate", "deg/s", "pitch rate"),
    "r": _spec("angular_rate", "deg/s", "yaw rate"),
    "phi": _spec("angle", "deg", "bank increment"),
    "theta": _spec("angle", "deg", "pitch attitude increment"),
    "psi": _spec("angle", "deg", "heading increment"),
    "h": _spec("length", "ft", "pressure altitude increment (density feedforward, eq. 5.7)"),
    "n_x": _spec("dimensionless", "g", "specific force along body x"),
    "n_y": _spec("dimensionless", "g", "specific force along body y (lateral accelerometer)"),
    "n_z": _spec("dimensionless", "g", "specific force along body z, -1 in level flight"),
    "n_x_wind": _spec("dimensionless", "g", "specific force along the inertial velocity"),
    "n_y_wind": _spec("dimensionless", "g", "specific force along the wind y axis"),
    "n_z_wind": _spec("dimensionless", "g", "specific force along the wind z axis"),
    "sin_gamma": _spec("dimensionless", "1", "sine of the flight-path angle"),
}
GUST_SIGNALS: dict[str, SignalSpec] = {
    "V_g": _spec("speed", "ft/s", "gust airspeed, V_T = V_I + V_g"),
    "alpha_g": _spec("angle", "deg", "gust angle of attack, alpha_T = alpha_I + alpha_g"),
    "beta_g": _spec("angle", "deg", "gust sideslip, beta_T = beta_I + beta_g"),
    "p_g": _spec("angular_rate", "deg/s", "gust roll rate"),
    "q_g": _spec("angular_rate", "deg/s", "gust pitch rate"),
    "r_g": _spec("angular_rate", "deg/s", "gust yaw rate"),
}
GUST_FIELDS = {"V_g": "airspeed_g", "alpha_g": "alpha_g", "beta_g": "beta_g", "p_g": "p_g", "q_g": "q_g", "r_g": "r_g"}
# Model-minus-TIFS errors (e_p = p_m - p, eq. 5.1) and their integrals (Tables 5.2, 5.4)
ERRORS: dict[str, SignalSpec] = {
    "airspeed": _spec("speed", "ft/s", "e of the inertial speed increment"),
    "airspeed_dot": _spec("acceleration", "ft/s^2", "e of V-dot"),
    "alpha": _spec("angle", "deg", "e of Delta alpha (pseudo angle of attack with speed mismatch)"),
    "alpha_dot": _spec("angular_rate", "deg/s", "e of alpha-dot"),
    "beta": _spec("angle", "deg", "e of beta at the TIFS c.g."),
    "beta_dot": _spec("angular_rate", "deg/s", "e of beta-dot"),
    "theta": _spec("angle", "deg", "e of Delta theta"),
    "phi": _spec("angle", "deg", "e of Delta phi"),
    "psi": _spec("angle", "deg", "e of Delta psi, wrapped to +-180 deg"),
    "sin_psi": _spec("dimensionless", "1", "sin(e_psi) (Table 5.2, previous gains)"),
    "p": _spec("angular_rate", "deg/s", "e of p"),
    "q": _spec("angular_rate", "deg/s", "e of q"),
    "r": _spec("angular_rate", "deg/s", "e of r"),
    "n_y": _spec("dimensionless", "g", "e of n_y"),
    "n_z": _spec("dimensionless", "g", "e of n_z"),
    "sin_gamma": _spec("dimensionless", "1", "e of sin(gamma)"),
    "int_airspeed": _spec("length", "ft", "integral of e_airspeed"),
    "int_alpha": _spec("angle*time", "deg*s", "integral of e_alpha"),
    "int_beta": _spec("angle*time", "deg*s", "integral of e_beta"),
    "int_theta": _spec("angle*time", "deg*s", "integral of e_theta"),
    "int_n_y": _spec("time", "s", "integral of e_n_y [g s]"),
}
INTEGRAL_OF = {
    "int_airspeed": "airspeed",
    "int_alpha": "alpha",
    "int_beta": "beta",
    "int_theta": "theta",
    "int_n_y": "n_y",
}
# the model signal whose error each error signal is (sin_psi linearized as psi)
ERROR_SIGNAL = {
    "airspeed": "V",
    "airspeed_dot": "V_dot",
    "sin_psi": "psi",
    **{n: n for n in ("alpha", "alpha_dot", "beta", "beta_dot", "theta", "phi", "psi", "p", "q", "r")},
    **{n: n for n in ("n_y", "n_z", "sin_gamma")},
}

# Table layouts: the motion variables each control's lumped gains replace by another signal.
DEFAULT_SUBSTITUTIONS: dict[str, dict[str, str]] = {
    **{c: {"theta": "sin_gamma"} for c in CONTROLS},
    "side_force_surface": {"theta": "sin_gamma", "beta_dot": "n_y"},
}
DEFAULT_GUSTS = ("alpha_g", "beta_g")
# As Phase I/II (Table 5.3) the throttle gets no gust gain: the ~1 s thrust lag (Section 5.3) is far below the
# gust band, and the X-force row goes out of (6.3) with it.
DEFAULT_GUST_CONTROLS = tuple(c for c in CONTROLS if c != "throttle")
DEFAULT_INTEGRATOR_AUTHORITY = {  # [deg]; ours: the report gives integral gains but no authority
    "elevator": 5.0,
    "aileron": 10.0,
    "rudder": 5.0,
    "throttle": 10.0,
    "side_force_surface": 10.0,
    "direct_lift_flap": 10.0,
}


class SynthesisError(ValueError):
    """The synthesis is ill-posed (a singular basis, an unknown signal); the message says what to change."""


# -- ratio units -----------------------------------------------------------------------------------------------

_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def _split_top(text: str) -> list[str]:
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
            if depth < 0:
                raise ValueError("unbalanced parentheses")
        elif ch == "/" and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    if depth:
        raise ValueError("unbalanced parentheses")
    parts.append(text[start:])
    return parts


def _side(text: str) -> tuple[float, tuple[str, ...]]:
    t = text.strip()
    if t.startswith("(") and t.endswith(")"):
        t = t[1:-1].strip()
    if t in units.known_units():
        return units.to_si(1.0, t), (units.dimension(t),)
    factors = [f.strip() for f in t.split("*")]
    if len(factors) < 2 or not all(f in units.known_units() for f in factors):
        raise ValueError(f"{text!r} is not a known unit or a product of known units")
    return math.prod(units.to_si(1.0, f) for f in factors), tuple(units.dimension(f) for f in factors)


def ratio_unit(text: str) -> tuple[float, tuple[str, ...], tuple[str, ...]]:
    """Parse a gain or derivative unit ``"num/(den)"``: (SI factor, numerator dimensions, denominator dimensions).

    Each side is a unit of :mod:`.units` or a product ``a*b`` of them, in parentheses when it contains a
    slash: ``deg/(deg/s^2)``, ``deg/g``, ``deg/(deg*s)``, ``(rad/s^2)/(m/s)``, ``deg/1``. The SI factor
    converts a value written in the unit to SI (rad per rad/s^2, ...). Raises ValueError.
    """
    parts = _split_top(str(text))
    if len(parts) != 2:
        raise ValueError(f"{text!r}: expected 'numerator/(denominator)' with one top-level '/'")
    fn, dn = _side(parts[0])
    fd, dd = _side(parts[1])
    return fn / fd, dn, dd


_EQUIVALENT = {("speed", "time"): ("length",), ("dimensionless", "time"): ("time",)}


def _normal(dims: Sequence[str]) -> tuple[str, ...]:
    d = tuple(sorted(x for x in dims if x != "dimensionless")) or ("dimensionless",)
    for k, v in _EQUIVALENT.items():
        if tuple(sorted(k)) == tuple(sorted(dims)):
            return v
    return d


def dimensions_match(dims: Sequence[str], expected: str) -> bool:
    """True if the unit dimensions ``dims`` (a product) are those of ``expected`` (``"angle*time"``)."""
    return _normal(dims) == _normal(expected.split("*"))


# -- gains and gain sets -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Gain:
    """A gain (or derivative): ``value`` in SI, as written ``raw`` in ``unit``, with its table of origin."""

    value: float
    unit: str
    raw: float
    source: str = ""
    description: str = ""

    @classmethod
    def from_si(cls, value: float, unit: str, source: str = "", description: str = "") -> Gain:
        factor = ratio_unit(unit)[0]
        return cls(float(value), unit, float(value) / factor, source, description)

    def to_yaml(self, digits: int = 7) -> dict[str, Any]:
        out: dict[str, Any] = {"value": _round(self.raw, digits), "unit": self.unit}
        if self.source:
            out["source"] = self.source
        if self.description:
            out["description"] = self.description
        return out


def _round(x: float, digits: int) -> float:
    if x == 0 or not math.isfinite(x):
        return float(x)
    return float(f"{x:.{digits}g}")


def report_unit(control: str, signal: str, kind: str = "signal") -> str:
    """The report-style unit of a gain from ``signal`` (feedforward, gust or error) to ``control``."""
    spec = {"signal": SIGNALS, "gust": GUST_SIGNALS, "error": ERRORS}[kind][signal]
    den = spec.report_unit
    return f"deg/({den})" if ("/" in den or "*" in den) else f"deg/{den}"


@dataclass(frozen=True)
class DesignPoint:
    """The trim the gains were synthesized (or published) for. SI units."""

    condition: str
    altitude: float  # pressure altitude [m]
    airspeed: float  # true airspeed [m/s]
    alpha: float = math.nan  # [rad]
    theta: float = math.nan  # [rad]
    dynamic_pressure: float = math.nan  # [Pa]
    model: str = ""
    speed_ratio: float = 1.0  # V_m / V_p of the pseudo state (2.46)


# Equations of the equations-of-motion form: derivative prefix, sign s (LHS s X_c du_c), signals on the left
# (coefficient, or "g/V" for g over the design airspeed), report equation.
@dataclass(frozen=True)
class EomEquation:
    prefix: str
    sign: float
    signals: tuple[tuple[str, Any], ...]
    source: str


EOM_EQUATIONS: dict[str, EomEquation] = {
    "x_force": EomEquation("D", -1.0, (("V_dot", 1.0), ("sin_gamma", G0)), "eq. (5.2)"),
    "z_force": EomEquation("Z", 1.0, (("n_z_wind", "g/V"),), "eq. (5.3)"),
    "pitch": EomEquation("M", 1.0, (("q_dot", 1.0),), "eq. (5.4)"),
    "y_force": EomEquation("Y", 1.0, (("n_y_wind", "g/V"),), "lateral analog of (5.3)"),
    "roll": EomEquation("Lp", 1.0, (("p_dot", 1.0),), "primed rolling moment, (2.22)"),
    "yaw": EomEquation("Np", 1.0, (("r_dot", 1.0),), "primed yawing moment, (2.23)"),
}
CHANNEL_EQUATIONS = {"longitudinal": ("x_force", "z_force", "pitch"), "lateral": ("y_force", "roll", "yaw")}
EOM_VARIABLES = ("V", "alpha", "alpha_dot", "beta", "beta_dot", "p", "q", "r", "h")
_EOM_NUM = {"D": "acceleration", "Z": "inverse_time", "Y": "inverse_time", "M": "angular_acceleration"}
_EOM_NUM.update({"Lp": "angular_acceleration", "Np": "angular_acceleration"})
_EOM_DEN = {"V": "speed", "alpha": "angle", "beta": "angle", "h": "length"}
_EOM_DEN.update(dict.fromkeys(("alpha_dot", "beta_dot", "p", "q", "r"), "angular_rate"))
_EOM_SI_UNIT = {"acceleration": "m/s^2", "inverse_time": "1/s", "angular_acceleration": "rad/s^2"}
_EOM_SI_UNIT.update({"speed": "m/s", "angle": "rad", "length": "m", "angular_rate": "rad/s"})


def _eom_name(name: str) -> tuple[str, str]:
    """("Z", "delta_z") of "Z_delta_z"; ("Lp", "beta") of "Lp_beta"."""
    prefix, _, var = name.partition("_")
    if prefix not in _EOM_NUM or not var:
        raise KeyError(name)
    return prefix, var


def eom_derivative_unit(name: str) -> str:
    """The SI ratio unit of a dimensional derivative, e.g. ``(1/s)/rad`` for Z_delta_z."""
    prefix, var = _eom_name(name)
    den = "angle" if var in SYMBOL_CONTROLS else _EOM_DEN[var]
    return f"({_EOM_SI_UNIT[_EOM_NUM[prefix]]})/({_EOM_SI_UNIT[den]})"


@dataclass
class EquationsOfMotion:
    """The equations-of-motion feedforward (5.2)-(5.4), generalized (module doc): which equations, which
    controls, the dimensional derivatives (SI) and the design airspeed of the g/V terms."""

    equations: tuple[str, ...]
    controls: tuple[str, ...]
    derivatives: dict[str, Gain]
    airspeed: float  # V0 [m/s]

    def __post_init__(self):
        for e in self.equations:
            if e not in EOM_EQUATIONS:
                raise SynthesisError(f"equation {e!r}: expected one of {list(EOM_EQUATIONS)}")
        for c in self.controls:
            if c not in CONTROL_SYMBOLS:
                raise SynthesisError(f"control {c!r}: expected one of {list(CONTROL_SYMBOLS)}")

    def d(self, name: str) -> float:
        g = self.derivatives.get(name)
        return 0.0 if g is None else g.value

    def matrices(self) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
        """(A, B, signals) with A du = B s: A (equations x controls), B (equations x signals)."""
        sig: list[str] = []
        rows = []
        for e in self.equations:
            eq = EOM_EQUATIONS[e]
            coeffs: dict[str, float] = {}
            for s, c in eq.signals:
                coeffs[s] = coeffs.get(s, 0.0) + (G0 / self.airspeed if c == "g/V" else float(c))
            for v in EOM_VARIABLES:
                x = self.d(f"{eq.prefix}_{v}")
                if x:
                    coeffs[v] = coeffs.get(v, 0.0) - eq.sign * x
            rows.append(coeffs)
            sig += [s for s in coeffs if s not in sig]
        A = np.array(
            [
                [
                    EOM_EQUATIONS[e].sign * self.d(f"{EOM_EQUATIONS[e].prefix}_{CONTROL_SYMBOLS[c]}")
                    for c in self.controls
                ]
                for e in self.equations
            ]
        )
        B = np.array([[r.get(s, 0.0) for s in sig] for r in rows])
        return A, B, tuple(sig)

    def weights(self) -> np.ndarray:
        # x_force rows in m/s^2 -> rad/s by 1/V; the others already rad/s or rad/s^2 (x 1 s)
        return np.array([1.0 / self.airspeed if e == "x_force" else 1.0 for e in self.equations])

    def lumped(self) -> dict[str, dict[str, float]]:
        """The lumped gains of the simultaneous solution u = (W A)^+ W B s (SI)."""
        A, B, sig = self.matrices()
        W = self.weights()[:, None]
        if np.linalg.matrix_rank(W * A) < len(self.controls):
            raise SynthesisError(
                f"equations {list(self.equations)} do not determine the controls {list(self.controls)} "
                "(rank-deficient control matrix): remove a control or add an equation"
            )
        K = np.linalg.pinv(W * A) @ (W * B)
        return {c: {s: float(K[i, j]) for j, s in enumerate(sig)} for i, c in enumerate(self.controls)}


@dataclass
class GainSet:
    """A complete gain set of the model-following law. Gains are SI (rad per SI unit of the signal).

    ``feedforward[control][signal]`` is what the law applies (for an equations-of-motion channel it is compiled
    from ``equations_of_motion[channel]``); ``gust[control][gust]``; ``feedback[control][error]`` including the
    integral errors ``int_*``; ``integrator_authority[control]`` [rad] bounds each integral's contribution.
    """

    name: str
    description: str = ""
    source: str = ""
    design: DesignPoint | None = None
    feedforward: dict[str, dict[str, Gain]] = field(default_factory=dict)
    forms: dict[str, str] = field(default_factory=dict)
    equations_of_motion: dict[str, EquationsOfMotion] = field(default_factory=dict)
    gust: dict[str, dict[str, Gain]] = field(default_factory=dict)
    feedback: dict[str, dict[str, Gain]] = field(default_factory=dict)
    integrator_authority: dict[str, float] = field(default_factory=dict)
    open_loops: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    file: str = ""

    def values(self, part: str) -> dict[str, dict[str, float]]:
        """``{control: {signal: SI value}}`` of ``feedforward``, ``gust`` or ``feedback``."""
        return {c: {s: g.value for s, g in d.items()} for c, d in getattr(self, part).items()}

    def to_yaml(self) -> dict[str, Any]:
        """The gain file mapping (report units as written; see :func:`load_gain_set`)."""
        out: dict[str, Any] = {"name": self.name, "description": self.description, "source": self.source}
        if self.design is not None:
            d = self.design
            des: dict[str, Any] = {"condition": d.condition}
            if d.model:
                des["model"] = d.model
            des["altitude"] = {"value": _round(d.altitude / FT, 6), "unit": "ft"}
            des["airspeed"] = {"value": _round(d.airspeed / FT, 6), "unit": "ft/s", "description": "true airspeed"}
            for key, scale, unit in (
                ("alpha", DEG, "deg"),
                ("theta", DEG, "deg"),
                ("dynamic_pressure", units.PSF, "psf"),
            ):
                v = getattr(d, key)
                if math.isfinite(v):
                    des[key] = {"value": _round(v / scale, 6), "unit": unit}
            des["speed_ratio"] = {"value": _round(d.speed_ratio, 8), "unit": "1", "description": "V_m/V_p, eq. (2.46)"}
            out["design"] = des
        ff: dict[str, Any] = {}
        for channel, controls in CHANNEL_CONTROLS.items():
            form = self.forms.get(channel, "lumped")
            present = [c for c in controls if c in self.feedforward]
            if not present and channel not in self.equations_of_motion:
                continue
            block: dict[str, Any] = {"form": form}
            if form == "equations_of_motion":
                eom = self.equations_of_motion[channel]
                block["equations"] = list(eom.equations)
                block["controls"] = list(eom.controls)
                block["airspeed"] = {"value": _round(eom.airspeed / FT, 6), "unit": "ft/s"}
                block["derivatives"] = {k: g.to_yaml() for k, g in eom.derivatives.items()}
            else:
                block["gains"] = {c: {s: g.to_yaml() for s, g in self.feedforward[c].items()} for c in present}
            ff[channel] = block
        out["feedforward"] = ff
        out["gust_compensation"] = {c: {s: g.to_yaml() for s, g in d.items()} for c, d in self.gust.items()}
        out["feedback"] = {c: {s: g.to_yaml() for s, g in d.items()} for c, d in self.feedback.items()}
        if self.integrator_authority:
            out["integrator_authority"] = {
                c: {"value": _round(v / DEG, 6), "unit": "deg"} for c, v in self.integrator_authority.items()
            }
        if self.open_loops:
            out["open_loops"] = list(self.open_loops)
        if self.notes:
            out["notes"] = list(self.notes)
        return out


# -- loading and writing gain files ------------------------------------------------------------------------------


def _read_gain(sec: Section, name: str, num: str, den: str) -> Gain:
    raw = sec.raw(name)
    if not isinstance(raw, dict) or "value" not in raw or "unit" not in raw:
        raise sec.error(name, raw, "a mapping {value: ..., unit: ..., source: ...}")
    extra = set(raw) - {"value", "unit", "source", "description", "min", "max"}
    if extra:
        raise sec.error(name, sorted(extra), "only the keys value, unit, min, max, source, description")
    value = raw["value"]
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise sec.error(name, value, "a finite number")
    unit = str(raw["unit"])
    try:
        factor, dn, dd = ratio_unit(unit)
    except ValueError as exc:
        raise sec.error(name, unit, f"a ratio unit like deg/(deg/s) ({exc})") from None
    if not dimensions_match(dn, num) or not dimensions_match(dd, den):
        raise sec.error(name, unit, f"a unit of {num} per {den}, e.g. {_example_unit(num, den)}")
    for label in ("min", "max"):
        if label in raw:
            b = raw[label]
            if not isinstance(b, (int, float)) or isinstance(b, bool):
                raise sec.error(f"{name}.{label}", b, "a number")
    lo, hi = raw.get("min"), raw.get("max")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise sec.error(name, f"{value:g} {unit}", f"a value in [{lo}, {hi}] {unit}")
    return Gain(float(value) * factor, unit, float(value), str(raw.get("source", "")), str(raw.get("description", "")))


def _example_unit(num: str, den: str) -> str:
    names = {
        "angle": "deg",
        "angular_rate": "deg/s",
        "angular_acceleration": "deg/s^2",
        "speed": "ft/s",
        "acceleration": "ft/s^2",
        "length": "ft",
        "dimensionless": "g",
        "time": "s",
        "angle*time": "deg*s",
        "inverse_time": "1/s",
    }
    n, d = names.get(num, num), names.get(den, den)
    return f"{n}/({d})" if ("/" in d or "*" in d) else f"{n}/{d}"


def _read_gain_table(sec: Section, catalogue: Mapping[str, SignalSpec], what: str) -> dict[str, dict[str, Gain]]:
    out: dict[str, dict[str, Gain]] = {}
    for control in sec.keys():
        if control not in CONTROLS:
            raise sec.error(control, control, f"one of the VSS controls {list(CONTROLS)}")
        csec = sec.section(control)
        gains = {}
        for sig in csec.keys():
            if sig not in catalogue:
                raise csec.error(sig, sig, f"a {what} signal, one of {sorted(catalogue)}")
            gains[sig] = _read_gain(csec, sig, "angle", catalogue[sig].dimension)
        out[control] = gains
    return out


def _include(sec: Section, here: Path, seen: frozenset[str]) -> GainSet:
    """The gain set a ``from: <file>`` key names, relative to the including file (or the config directory)."""
    name = sec.text("from")
    p = here.parent / name
    p = p if p.exists() else resolve(name)
    key = str(p.resolve()) if p.exists() else str(p)
    if key in seen:
        raise sec.error("from", name, "a gain file that does not include this one (circular 'from')")
    return _load_gain_set(p, seen)


def load_gain_set(path: str | os.PathLike) -> GainSet:
    """Read ``config/gains/<name>.yaml`` (schema: :meth:`GainSet.to_yaml`); a one-line ConfigError on any problem.

    A channel of ``feedforward`` may be ``{from: <gain file>}``: that file's feedforward of the channel and its
    gust compensation of the channel's controls are taken (gust gains written here override). ``feedback`` may be
    ``{from: <gain file>}`` likewise (with its integrator authority unless this file gives one). Tables 5.1 and
    5.2 are shared by several programs this way, one source of truth."""
    return _load_gain_set(resolve(path), frozenset())


def _load_gain_set(path: Path, seen: frozenset[str]) -> GainSet:
    top = Section.open(path)
    file = str(path)
    seen = seen | {str(path.resolve()) if path.exists() else file}
    design = None
    if top.has("design"):
        d = top.section("design")
        design = DesignPoint(
            condition=d.text("condition", required=False, default=""),
            model=d.text("model", required=False, default=""),
            altitude=d.si("altitude", "length"),
            airspeed=d.si("airspeed", "speed", bounds=(1.0, None), bounds_unit="m/s"),
            alpha=d.si("alpha", "angle", required=False, default=math.nan, allow_nan=True),
            theta=d.si("theta", "angle", required=False, default=math.nan, allow_nan=True),
            dynamic_pressure=d.si("dynamic_pressure", "pressure", required=False, default=math.nan, allow_nan=True),
            speed_ratio=d.number("speed_ratio", required=False, default=1.0, bounds=(0.2, 5.0)),
        )
    feedforward: dict[str, dict[str, Gain]] = {}
    forms: dict[str, str] = {}
    eoms: dict[str, EquationsOfMotion] = {}
    gust: dict[str, dict[str, Gain]] = {}
    ff = top.section("feedforward", required=False)
    for channel in ff.keys():
        if channel not in CHANNEL_CONTROLS:
            raise ff.error(channel, channel, f"a channel, one of {list(CHANNEL_CONTROLS)}")
        ch = ff.section(channel)
        if ch.has("from"):
            other = _include(ch, path, seen)
            if channel not in other.forms:
                raise ch.error("from", ch.text("from"), f"a gain file with a {channel} feedforward")
            forms[channel] = other.forms[channel]
            if channel in other.equations_of_motion:
                eoms[channel] = other.equations_of_motion[channel]
            for c in CHANNEL_CONTROLS[channel]:
                if c in other.feedforward:
                    feedforward[c] = other.feedforward[c]
                if c in other.gust:
                    gust[c] = dict(other.gust[c])
            continue
        form = ch.choice("form", FORMS)
        forms[channel] = form
        if form == "lumped":
            table = _read_gain_table(ch.section("gains"), SIGNALS, "feedforward")
            wrong = [c for c in table if c not in CHANNEL_CONTROLS[channel]]
            if wrong:
                raise ch.error("gains", wrong[0], f"a {channel} control, one of {list(CHANNEL_CONTROLS[channel])}")
            feedforward.update(table)
        else:
            eom = _read_eom(ch, channel)
            eoms[channel] = eom
            feedforward.update(_eom_gains(eom))
    for c, d in _read_gain_table(top.section("gust_compensation", required=False), GUST_SIGNALS, "gust").items():
        gust.setdefault(c, {}).update(d)
    authority = dict.fromkeys(CONTROLS, 0.0)
    authority.update({c: v * DEG for c, v in DEFAULT_INTEGRATOR_AUTHORITY.items()})
    fsec = top.section("feedback", required=False)
    if fsec.has("from"):
        other = _include(fsec, path, seen)
        feedback = {c: dict(d) for c, d in other.feedback.items()}
        authority.update(other.integrator_authority)
    else:
        feedback = _read_gain_table(fsec, ERRORS, "error")
    if top.has("integrator_authority"):
        a = top.section("integrator_authority")
        for c in a.keys():
            if c not in CONTROLS:
                raise a.error(c, c, f"one of {list(CONTROLS)}")
            authority[c] = a.si(c, "angle", bounds=(0.0, 90.0), bounds_unit="deg")
    open_loops = top.raw("open_loops", required=False, default=[]) or []
    if not isinstance(open_loops, list):
        raise top.error("open_loops", open_loops, "a list of '<control>' or '<control>.<error>'")
    for item in open_loops:
        control, _, err = str(item).partition(".")
        if control not in CONTROLS or (err and err not in ERRORS):
            raise top.error("open_loops", item, "'<control>' or '<control>.<error>' of the gain set")
    notes = top.raw("notes", required=False, default=[]) or []
    if not isinstance(notes, list):
        raise top.error("notes", notes, "a list of strings")
    gs = GainSet(
        name=top.text("name"),
        description=top.text("description", required=False, default=""),
        source=top.text("source", required=False, default=""),
        design=design,
        feedforward=feedforward,
        forms=forms,
        equations_of_motion=eoms,
        gust=gust,
        feedback=feedback,
        integrator_authority=authority,
        open_loops=tuple(str(x) for x in open_loops),
        notes=tuple(str(n) for n in notes),
        file=file,
    )
    top.finish()
    return gs


def _read_eom(ch: Section, channel: str) -> EquationsOfMotion:
    equations = ch.raw("equations")
    controls = ch.raw("controls", required=False, default=list(CHANNEL_CONTROLS[channel]))
    if not isinstance(equations, list) or not all(e in EOM_EQUATIONS for e in equations):
        raise ch.error("equations", equations, f"a list of {list(EOM_EQUATIONS)}")
    if not isinstance(controls, list) or not all(c in CONTROLS for c in controls):
        raise ch.error("controls", controls, f"a list of {list(CONTROLS)}")
    airspeed = ch.si("airspeed", "speed", bounds=(1.0, None), bounds_unit="m/s")
    dsec = ch.section("derivatives")
    derivs = {}
    for name in dsec.keys():
        try:
            prefix, var = _eom_name(name)
        except KeyError:
            raise dsec.error(name, name, "a dimensional derivative like Z_alpha, M_delta_e, Lp_beta") from None
        if var not in EOM_VARIABLES and var not in SYMBOL_CONTROLS:
            raise dsec.error(name, name, f"a derivative w.r.t. {list(EOM_VARIABLES)} or a control symbol")
        den = "angle" if var in SYMBOL_CONTROLS else _EOM_DEN[var]
        derivs[name] = _read_gain(dsec, name, _EOM_NUM[prefix], den)
    try:
        return EquationsOfMotion(tuple(equations), tuple(controls), derivs, airspeed)
    except SynthesisError as exc:
        raise ch.error("equations", equations, str(exc)) from None


def _eom_gains(eom: EquationsOfMotion) -> dict[str, dict[str, Gain]]:
    try:
        k = eom.lumped()
    except SynthesisError as exc:
        raise ConfigError(None, "feedforward", list(eom.equations), str(exc)) from None
    src = "simultaneous solution of the equations of motion (5.2)-(5.4)"
    return {c: {s: Gain.from_si(v, report_unit(c, s), src) for s, v in d.items() if v != 0.0} for c, d in k.items()}


def write_gain_set(gains: GainSet, path: str | os.PathLike, header: str = "") -> Path:
    """Write a gain file (report units) that :func:`load_gain_set` reads back to the same SI values."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    text = yaml.safe_dump(gains.to_yaml(), sort_keys=False, default_flow_style=None, width=200, allow_unicode=True)
    lines = "".join(f"# {ln}\n" if ln else "#\n" for ln in header.splitlines()) if header else ""
    p.write_text(lines + text)
    return p


# -- signals of a motion: the kinematics shared by the synthesis and the control law --------------------------------


def motion_signals(m: Mapping[str, Any]) -> dict[str, Any]:
    """Every model signal (:data:`SIGNALS`, absolute values, SI) of a rigid-body motion given by the
    :data:`MOTION` names (V, alpha, beta inertial, their rates, body rates and accelerations, attitude, h).

    n = (v-dot + omega x v - g_body) / g0 in body axes and rotated to the inertial wind axes; sin(gamma) from
    the NED velocity. Broadcasts over arrays.
    """
    V, a, b = (np.asarray(m[k], dtype=float) for k in ("V", "alpha", "beta"))
    vel = transforms.velocity_from_angles(V, a, b)
    vdot = transforms.velocity_rate_from_angle_rates(V, a, b, m["V_dot"], m["alpha_dot"], m["beta_dot"])
    omega = np.stack(np.broadcast_arrays(*(np.asarray(m[k], dtype=float) for k in ("p", "q", "r"))), axis=-1)
    phi, theta, psi = (np.asarray(m[k], dtype=float) for k in ("phi", "theta", "psi"))
    n_b = (vdot + transforms.cross(omega, vel) - gravity_body(phi, theta)) / G0
    n_w = transforms.apply(transforms.body_to_wind(a, b), n_b)
    v_ned = transforms.apply(transforms.body_to_earth(phi, theta, psi), vel)
    with np.errstate(invalid="ignore", divide="ignore"):
        sin_gamma = -v_ned[..., 2] / V
    out = {k: m[k] for k in MOTION}
    out.update(
        n_x=n_b[..., 0],
        n_y=n_b[..., 1],
        n_z=n_b[..., 2],
        n_x_wind=n_w[..., 0],
        n_y_wind=n_w[..., 1],
        n_z_wind=n_w[..., 2],
        sin_gamma=sin_gamma,
    )
    return {k: _scalar(v) for k, v in out.items()}


def state_signals(rec: Any) -> dict[str, Any]:
    """The signals of an AircraftState record (model at the TIFS c.g. or the TIFS), inertial.

    V, alpha, beta from the inertial body velocity (u, v, w); their rates from the kinematics
    v-dot = g0 n + g_body - omega x v with the record's specific force n (accelerometers), so they are the
    inertial rates even when the record's air-data rates carry a gust.
    """
    vel = np.stack(np.broadcast_arrays(*(np.asarray(getattr(rec, k), dtype=float) for k in ("u", "v", "w"))), -1)
    omega = np.stack(np.broadcast_arrays(*(np.asarray(getattr(rec, k), dtype=float) for k in ("p", "q", "r"))), -1)
    n = np.stack(np.broadcast_arrays(*(np.asarray(getattr(rec, k), dtype=float) for k in ("n_x", "n_y", "n_z"))), -1)
    phi, theta = np.asarray(rec.phi, dtype=float), np.asarray(rec.theta, dtype=float)
    vdot = G0 * n + gravity_body(phi, theta) - transforms.cross(omega, vel)
    V, alpha, beta = transforms.angles_from_velocity(vel)
    V_dot, alpha_dot, beta_dot = transforms.angle_rates_from_velocity(vel, vdot)
    m = {
        "V": V,
        "alpha": alpha,
        "beta": beta,
        "V_dot": V_dot,
        "alpha_dot": alpha_dot,
        "beta_dot": beta_dot,
        "p": rec.p,
        "q": rec.q,
        "r": rec.r,
        "p_dot": rec.p_dot,
        "q_dot": rec.q_dot,
        "r_dot": rec.r_dot,
        "phi": phi,
        "theta": theta,
        "psi": rec.psi,
        "h": rec.altitude,
    }
    return motion_signals(m)


def _scalar(x: Any) -> Any:
    return float(x) if np.ndim(x) == 0 else np.asarray(x)


_MOTION_STEP = {"V": 1e-3, "V_dot": 1e-3, "h": 0.5}


def trim_motion(lin: LinearModel) -> dict[str, float]:
    """The motion at the trim of ``lin``: states at their trim values, rates zero."""
    out = dict.fromkeys(MOTION, 0.0)
    out.update({k: float(lin.x0[k]) for k in STATES})
    return out


def signal_map(lin: LinearModel, names: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """d(signal)/d(z) at the trim of ``lin``: one row over :data:`MOTION` per signal (central differences of
    :func:`motion_signals`), so that the increment of each signal is S z for a small motion z."""
    z0 = trim_motion(lin)
    names = tuple(names or SIGNALS)
    cols = []
    for k in MOTION:
        h = _MOTION_STEP.get(k, 1e-6)
        zp, zm = dict(z0), dict(z0)
        zp[k] += h
        zm[k] -= h
        sp, sm = motion_signals(zp), motion_signals(zm)
        cols.append([(sp[n] - sm[n]) / (2 * h) for n in names])
    S = np.array(cols).T
    return {n: S[i] for i, n in enumerate(names)}


# -- feedforward (2.34) and its lumped form -----------------------------------------------------------------------


def default_row_weights(lin: LinearModel, rows: Sequence[str] = DYNAMIC_ROWS) -> np.ndarray:
    """Row weights of the least-squares solve: V-dot / V_trim; rad/s rows as they are; rad/s^2 rows x 1 s."""
    return np.array([1.0 / lin.x0["V"] if r == "V" else 1.0 for r in rows])


@dataclass
class FeedforwardSolution:
    """u = P z, the solution of G_p u_p = x_m-dot - F_p x_m (2.34) over ``rows``; P is (controls x MOTION).

    ``unmatched`` (rows x MOTION) is the part of (x-dot - F x) that the controls cannot produce: zero when G_p
    is square and regular. ``rank`` and ``condition`` describe W G_p.
    """

    controls: tuple[str, ...]
    rows: tuple[str, ...]
    P: np.ndarray
    G: np.ndarray
    F: np.ndarray
    weights: np.ndarray
    unmatched: np.ndarray
    rank: int
    condition: float

    def command(self, z: np.ndarray) -> np.ndarray:
        """u for a motion z (..., 16)."""
        return np.asarray(z) @ self.P.T


def _motion_selectors(rows: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """E_xdot (rows x 16) picks the rates of ``rows``; E_x (states x 16) the states."""
    E_xd = np.zeros((len(rows), len(MOTION)))
    for i, r in enumerate(rows):
        E_xd[i, MOTION.index(RATE_OF[r])] = 1.0
    E_x = np.zeros((len(STATES), len(MOTION)))
    for i, s in enumerate(STATES):
        E_x[i, MOTION.index(s)] = 1.0
    return E_xd, E_x


def feedforward_solution(
    lin: LinearModel,
    controls: Sequence[str] = CONTROLS,
    rows: Sequence[str] = DYNAMIC_ROWS,
    weights: Sequence[float] | None = None,
) -> FeedforwardSolution:
    """Eq. (2.34) by weighted least squares (module doc)."""
    controls, rows = tuple(controls), tuple(rows)
    if tuple(lin.states) != STATES:
        raise SynthesisError(f"the linear model's states {lin.states} are not {STATES}")
    ri = lin.index(rows)
    G = lin.G[np.ix_(ri, lin.index(controls, "controls"))]
    F = lin.F[ri, :]
    w = default_row_weights(lin, rows) if weights is None else np.asarray(weights, dtype=float)
    Gw = w[:, None] * G
    pinv = np.linalg.pinv(Gw)
    E_xd, E_x = _motion_selectors(rows)
    rhs = w[:, None] * (E_xd - F @ E_x)  # W (x-dot - F x) over the motion
    P = pinv @ rhs
    unmatched = (np.eye(len(rows)) - Gw @ pinv) @ rhs / w[:, None]
    sv = np.linalg.svd(Gw, compute_uv=False)
    rank = int(np.sum(sv > 1e-10 * sv[0]))
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    return FeedforwardSolution(controls, rows, P, G, F, w, unmatched, rank, cond)


def basis(control: str, substitutions: Mapping[str, Mapping[str, str]] | None = None) -> tuple[str, ...]:
    """The 16 signals of ``control``'s lumped gains: :data:`MOTION` with the substitutions applied."""
    subs = (DEFAULT_SUBSTITUTIONS if substitutions is None else substitutions).get(control, {})
    for k, v in subs.items():
        if k not in MOTION or v not in SIGNALS:
            raise SynthesisError(f"substitution {k} -> {v} for {control}: {k} must be in MOTION, {v} a signal")
    return tuple(subs.get(k, k) for k in MOTION)


def lumped_gains(
    P: np.ndarray,
    controls: Sequence[str],
    smap: Mapping[str, np.ndarray],
    substitutions: Mapping[str, Mapping[str, str]] | None = None,
    *,
    tol: float = 1e-12,
) -> dict[str, dict[str, float]]:
    """The lumped gains of u = P z in each control's signal basis: K_c = P_c S_B^-1 (module doc), SI.

    Gains below ``tol`` times the control's largest |P| are dropped (they are round-off)."""
    out = {}
    for i, c in enumerate(controls):
        names = basis(c, substitutions)
        S = np.array([smap[n] for n in names])
        if np.linalg.cond(S) > 1e10:
            raise SynthesisError(f"the signals {list(names)} of {c} are not independent (singular basis)")
        k = np.linalg.solve(S.T, P[i])
        scale = max(float(np.max(np.abs(P[i]))), 1e-300)
        out[c] = {n: float(v) for n, v in zip(names, k, strict=True) if abs(v) > tol * scale}
    return out


# -- equations-of-motion form ---------------------------------------------------------------------------------------


def equations_of_motion(
    lin: LinearModel,
    channel: str | None = None,
    *,
    equations: Sequence[str] | None = None,
    controls: Sequence[str] | None = None,
    density_feedforward: bool = True,
) -> EquationsOfMotion:
    """The equations-of-motion form at the trim of ``lin`` with its dimensional derivatives (module doc).

    ``channel`` "longitudinal" is (5.2)-(5.4) with the elevator, throttle and direct-lift flaps; "lateral" the
    y-force, roll and yaw equations with aileron, rudder and side-force surfaces; None all six equations and
    controls. ``density_feedforward=False`` leaves out the h derivatives (the report did, Section 5.2)."""
    if channel is not None and channel not in CHANNEL_EQUATIONS:
        raise SynthesisError(f"channel {channel!r}: expected one of {list(CHANNEL_EQUATIONS)}")
    eqs = tuple(equations or (CHANNEL_EQUATIONS[channel] if channel else tuple(EOM_EQUATIONS)))
    ctl = tuple(controls or (CHANNEL_CONTROLS[channel] if channel else CONTROLS))
    d = lin.derivatives
    derivs: dict[str, Gain] = {}
    src = f"dimensional derivative at {lin.trim.condition.name if lin.trim else 'the trim'} (linearize)"
    for e in eqs:
        pre = EOM_EQUATIONS[e].prefix
        names = [f"{pre}_{v}" for v in EOM_VARIABLES if density_feedforward or v != "h"]
        names += [f"{pre}_{CONTROL_SYMBOLS[c]}" for c in ctl]
        for n in names:
            v = float(d.get(n, 0.0))
            if v != 0.0 and math.isfinite(v):
                derivs[n] = Gain.from_si(v, eom_derivative_unit(n), src)
    return EquationsOfMotion(eqs, ctl, derivs, float(lin.x0["V"]))


# -- gust compensation (6.3) -------------------------------------------------------------------------------------


def gust_compensation(
    lin: LinearModel,
    controls: Sequence[str] = CONTROLS,
    gusts: Sequence[str] = DEFAULT_GUSTS,
    rows: Sequence[str] = DYNAMIC_ROWS,
    weights: Sequence[float] | None = None,
) -> dict[str, dict[str, float]]:
    """u_p = -(G_p' W G_p)^-1 G_p' W J_p v_p (6.3), SI gains ``{control: {gust: value}}``."""
    for g in gusts:
        if g not in GUSTS:
            raise SynthesisError(f"gust {g!r}: expected one of {list(GUSTS)}")
    ri = lin.index(rows)
    G = lin.G[np.ix_(ri, lin.index(controls, "controls"))]
    J = lin.J[np.ix_(ri, lin.index(gusts, "gusts"))]
    w = default_row_weights(lin, rows) if weights is None else np.asarray(weights, dtype=float)
    K = -np.linalg.pinv(w[:, None] * G) @ (w[:, None] * J)
    return {c: {g: float(K[i, j]) for j, g in enumerate(gusts)} for i, c in enumerate(controls)}


# -- velocity mismatch: the pseudo state (2.40)-(2.54) --------------------------------------------------------------


def pseudo_state_matrix(lin: LinearModel, speed_ratio: float) -> np.ndarray:
    """[I + C] of (2.40)-(2.41) on the motion vector: alpha* = alpha + k (theta - alpha) (2.47) and
    alpha-dot* = alpha-dot + k (theta-dot - alpha-dot) (2.46), k = 1 - V_m/V_p, theta-dot = q cos(phi) - r sin(phi)
    linearized at the trim bank."""
    k = 1.0 - float(speed_ratio)
    T = np.eye(len(MOTION))
    ia, iad = MOTION.index("alpha"), MOTION.index("alpha_dot")
    phi0 = float(lin.x0["phi"])
    T[ia, ia] -= k
    T[ia, MOTION.index("theta")] += k
    T[iad, iad] -= k
    T[iad, MOTION.index("q")] += k * math.cos(phi0)
    T[iad, MOTION.index("r")] -= k * math.sin(phi0)
    return T


def pseudo_state_dlf(
    delta_n_z,
    delta_gamma_m,
    *,
    C_L_trim: float,
    C_z_delta_z: float,
    Z_alpha_p: float,
    Z_alpha_m: float,
    V_p: float,
    V_m: float,
    g: float = G0,
):
    """Direct-lift-flap increment of load-factor following with speed mismatch, eq. (2.54), reconstructed.

    Delta delta_z = (C_L,trim / C_z,delta_z) [Delta n_z (1 - Z_alpha,p V_p / (Z_alpha,m V_m))
                    - (1 - V_m/V_p) (Z_alpha,p V_p / g) Delta gamma_m]

    derived from (2.51) with (2.52) Delta n_z,m = (V_m/g) Z_alpha,m Delta alpha_m and (2.53) m/(q-bar S) =
    C_L,trim/g, so Z_delta_z = g C_z,delta_z / (C_L,trim V_p). Two OCR readings are corrected by the derivation:
    the report's "C_3" is the body-axis force derivative C_z,delta_z (= -C_L,delta_z, per rad), and the
    Delta gamma_m term enters with a minus sign (the OCR shows +). Delta n_z is positive down (n_z = -1 in level
    flight), gamma_m in rad, Z_alpha [1/s], V [m/s]. With V_m = V_p and Z_alpha,p = Z_alpha,m it is zero: the
    plant then needs no flap to follow.
    """
    k = 1.0 - V_m / V_p
    return (C_L_trim / C_z_delta_z) * (
        np.asarray(delta_n_z) * (1.0 - Z_alpha_p * V_p / (Z_alpha_m * V_m))
        - k * (Z_alpha_p * V_p / g) * np.asarray(delta_gamma_m)
    )


# -- feedback: closed loop and design -------------------------------------------------------------------------------

DEFAULT_MAX_ERROR = {  # Bryson's rule, largest acceptable error [SI]
    "V": 5.0 * FT,
    "alpha": 1.0 * DEG,
    "beta": 1.0 * DEG,
    "p": 5.0 * DEG,
    "q": 3.0 * DEG,
    "r": 3.0 * DEG,
    "phi": 2.0 * DEG,
    "theta": 1.0 * DEG,
    "int_theta": 1.0 * DEG,
    "int_beta": 1.0 * DEG,
    "int_airspeed": 25.0 * FT,  # the previous loops' integrals: their error held for 5 s
    "int_alpha": 5.0 * DEG,
    "psi": 2.0 * DEG,
    "h": 20.0 * FT,
}
DEFAULT_FEEDBACK_START = "gains/phase_i.yaml"  # the present gains of Tables 5.2 and 5.4
DEFAULT_FEEDBACK_ISLAND = "gains/landing_approach_island.yaml"  # the condition they were designed near
# Loops of the previous gains (Table 5.4, Ref. 4) the design keeps beside the present ones: the integrals of the
# angle-of-attack error to the flaps and of the speed error to the throttle. Without them the flaps and the
# throttle hold a steady error wherever the linear feedforward misses the trim of a new speed (the "improper
# flap motion ... at different flight speeds" of Section 5.2).
DEFAULT_FEEDBACK_PREVIOUS_LOOPS = (("direct_lift_flap", "int_alpha"), ("throttle", "int_airspeed"))
DEFAULT_MAX_CONTROL = {  # largest acceptable feedback increment [rad]
    "elevator": 5.0 * DEG,
    "aileron": 10.0 * DEG,
    "rudder": 5.0 * DEG,
    "throttle": 10.0 * DEG,
    "side_force_surface": 10.0 * DEG,
    "direct_lift_flap": 10.0 * DEG,
}
_STATE_ERROR = {"V": "airspeed", "alpha": "alpha", "beta": "beta", "p": "p", "q": "q", "r": "r"}
_STATE_ERROR.update({"phi": "phi", "theta": "theta", "psi": "psi"})


@dataclass
class ClosedLoop:
    """Error dynamics d/dt [e; xi] = A [e; xi] with the feedback gains (module doc)."""

    A: np.ndarray
    states: tuple[str, ...]
    eigenvalues: np.ndarray

    @property
    def stable(self) -> bool:
        return bool(np.all(self.eigenvalues.real < 0.0))

    def modes(self) -> list[dict[str, float]]:
        """Each eigenvalue with its frequency [rad/s] and damping ratio, slowest first."""
        out = []
        for lam in sorted(self.eigenvalues, key=lambda z: abs(z)):
            wn = abs(lam)
            out.append(
                {
                    "real": float(lam.real),
                    "imag": float(lam.imag),
                    "omega_n": float(wn),
                    "zeta": float(-lam.real / wn) if wn > 0 else math.nan,
                }
            )
        return out


def _error_row(name: str, smap: Mapping[str, np.ndarray]) -> np.ndarray:
    if name in ERROR_SIGNAL:
        return smap[ERROR_SIGNAL[name]]
    raise SynthesisError(f"error {name!r}: expected one of {sorted(ERRORS)}")


ACTUATOR_STATE = "act_"  # prefix of the actuator states of a loop with lags


def actuator_lags(path: str | os.PathLike = "servos.yaml") -> dict[str, float]:
    """The surfaces' equivalent first-order lags [s] for the feedback design: 2 zeta / omega_n of each servo of
    Table 4.1 (second order, omega_n = 2 pi f_90), the throttle its thrust lag (Section 5.3: "a time lag on the
    order of one second to a throttle step command")."""
    cfg = servo.load_config(path)
    lags = {c: 2.0 * p.damping_ratio / (2.0 * math.pi * p.phase_90_frequency) for c, p in cfg.hydraulic.items()}
    lags["throttle"] = cfg.thrust_time_constant
    return {c: float(lags[c]) for c in CONTROLS if c in lags}


def _loop_matrices(
    lin: LinearModel,
    feedback: Mapping[str, Mapping[str, float]],
    controls: Sequence[str],
    smap: Mapping[str, np.ndarray],
    lags: Mapping[str, float] | None = None,
) -> tuple[np.ndarray, tuple[str, ...], np.ndarray]:
    """(A, state names, K_eff) of the error loop; u_fb = K_eff [e; xi (; delta)]. Without ``lags`` the surfaces
    follow the command at once and the e-dot terms are solved algebraically; with ``lags`` (control -> tau [s],
    every control) each surface increment delta lags its command, delta-dot = (u_fb - delta)/tau, and e-dot =
    F e - G delta is a state expression (states ``act_<control>``). Complex gains give complex matrices (the
    complex-step derivative of :func:`_lq_cost_gradient`)."""
    feedback = {c: {e: k for e, k in d.items() if k != 0.0} for c, d in feedback.items()}  # a 0 gain is no loop
    dtype = np.result_type(float, *(k for d in feedback.values() for k in d.values()))
    nd, nx = len(DYNAMIC_ROWS), len(STATES)
    integrals = sorted({e for d in feedback.values() for e in d if e in INTEGRAL_OF})
    Kz = np.zeros((len(controls), len(MOTION)), dtype)
    Kxi = np.zeros((len(controls), len(integrals)), dtype)
    for c, d in feedback.items():
        if c not in controls:
            raise SynthesisError(f"feedback to {c!r}, which is not among the controls {list(controls)}")
        i = controls.index(c)
        for e, k in d.items():
            if e in INTEGRAL_OF:
                Kxi[i, integrals.index(e)] += k
            else:
                Kz[i] += k * _error_row(e, smap)
    ri = lin.index(DYNAMIC_ROWS)
    G_d = lin.G[np.ix_(ri, lin.index(controls, "controls"))]
    F = lin.F
    K_d, K_x = Kz[:, :nd], Kz[:, nd:]
    S_xi = np.array([_error_row(INTEGRAL_OF[e], smap) for e in integrals]).reshape(len(integrals), -1)
    if lags:
        return _lagged_loop(lin, controls, integrals, K_d, K_x, Kxi, S_xi, lags, feedback)
    M = np.eye(nd) + G_d @ K_d
    A_dx = np.linalg.solve(M, F[ri, :] - G_d @ K_x)
    A_dxi = np.linalg.solve(M, -G_d @ Kxi)
    A_x = F.astype(dtype)
    A_xi = np.zeros((nx, len(integrals)), dtype)
    A_x[ri, :] = A_dx
    A_xi[ri, :] = A_dxi
    A_ix = S_xi[:, :nd] @ A_dx + S_xi[:, nd:]
    A_ii = S_xi[:, :nd] @ A_dxi
    A = np.block([[A_x, A_xi], [A_ix, A_ii]])
    K_eff = np.hstack([K_d @ A_dx + K_x, K_d @ A_dxi + Kxi])
    return _keep(A, K_eff, [*STATES, *integrals], feedback)


def _lagged_loop(lin, controls, integrals, K_d, K_x, Kxi, S_xi, lags, feedback):
    """The error loop of :func:`_loop_matrices` with first-order surface lags: states [e; xi; delta]."""
    missing = [c for c in controls if not lags.get(c, 0.0) > 0.0]
    if missing:
        raise SynthesisError(f"actuator lags must be positive for every control: {missing}")
    nd, nx, ni, nc = len(DYNAMIC_ROWS), len(STATES), len(integrals), len(controls)
    ri = lin.index(DYNAMIC_ROWS)
    F = lin.F
    G = lin.G[:, lin.index(controls, "controls")]
    F_d, G_d = F[ri, :], G[ri, :]
    lam = np.diag([1.0 / lags[c] for c in controls])
    K_e = K_d @ F_d + K_x  # u_fb = K_e e + Kxi xi - K_d G_d delta
    K_eff = np.hstack([K_e, Kxi, -K_d @ G_d])
    A = np.block(
        [
            [F.astype(K_eff.dtype), np.zeros((nx, ni)), -G],
            [S_xi[:, :nd] @ F_d + S_xi[:, nd:], np.zeros((ni, ni)), -S_xi[:, :nd] @ G_d],
            [lam @ K_e, lam @ Kxi, -lam @ (np.eye(nc) + K_d @ G_d)],
        ]
    )
    return _keep(A, K_eff, [*STATES, *integrals, *(ACTUATOR_STATE + c for c in controls)], feedback)


def _keep(A, K_eff, names, feedback):
    """Leave out psi and h unless fed back (psi has no dynamics of its own)."""
    used = {ERROR_SIGNAL.get(e, e) for d in feedback.values() for e in d}
    keep = [i for i, n in enumerate(names) if not (n in ("psi", "h") and n not in used)]
    return A[np.ix_(keep, keep)], tuple(names[i] for i in keep), K_eff[:, keep]


def closed_loop(
    lin: LinearModel,
    feedback: Mapping[str, Mapping[str, float]],
    controls: Sequence[str] = CONTROLS,
    *,
    smap: Mapping[str, np.ndarray] | None = None,
    lags: Mapping[str, float] | None = None,
) -> ClosedLoop:
    """The error dynamics with perfect feedforward, e-dot = F e - G u_fb, u_fb = K (e, e-dot, integrals); with
    ``lags`` (:func:`actuator_lags`) through first-order surface lags (:func:`_loop_matrices`).

    e is the model-minus-TIFS motion over the states of :data:`.linearize.STATES`; error signals are rows of
    :func:`signal_map` over (e-dot, e), so rate errors (airspeed_dot) and accelerometer errors (n_y) are exact
    and the algebraic e-dot terms are solved. psi and h are left out unless fed back (psi has no dynamics of
    its own; leaving h out drops the density gradient from the error dynamics)."""
    A, names, _ = _loop_matrices(lin, feedback, tuple(controls), smap or signal_map(lin), lags)
    return ClosedLoop(A, names, np.linalg.eigvals(A))


def _weight(name: str, emax: Mapping[str, float]) -> float:
    if name not in emax:
        raise SynthesisError(f"no largest acceptable error for {name!r} (max_error)")
    return emax[name]


def lq_cost(
    lin: LinearModel,
    feedback: Mapping[str, Mapping[str, float]],
    controls: Sequence[str] = CONTROLS,
    *,
    max_error: Mapping[str, float] | None = None,
    max_control: Mapping[str, float] | None = None,
    smap: Mapping[str, np.ndarray] | None = None,
    lags: Mapping[str, float] | None = None,
) -> float:
    """J = E int (x' Q x + u' R u) dt over initial errors of covariance diag(e_max^2), Q = diag(1/e_max^2),
    R = diag(1/u_max^2) (Bryson's rule); inf if the loop is not stable. With ``lags`` the surface states start
    at zero and carry no weight; u is the feedback command."""
    emax = {**DEFAULT_MAX_ERROR, **(max_error or {})}
    umax = {**DEFAULT_MAX_CONTROL, **(max_control or {})}
    loop = _lq_loop(lin, feedback, tuple(controls), emax, umax, smap or signal_map(lin), lags)
    return math.inf if loop is None else loop[0]


def _lq_loop(lin, feedback, controls, emax, umax, smap, lags=None):
    """(J, P, L, K, R) of :func:`lq_cost`, None if the loop is not stable: A' P + P A + Q + K' R K = 0 and the
    adjoint A L + L A' + W = 0, W = diag(e_max^2) (0 for the surface states), Q = diag(1/e_max^2), J = tr(P W)."""
    A, names, K = _loop_matrices(lin, feedback, controls, smap, lags)
    if np.max(np.linalg.eigvals(A).real) >= 0.0:
        return None
    error = np.array([not n.startswith(ACTUATOR_STATE) for n in names])
    w2 = np.array([_weight(n, emax) if e else 1.0 for n, e in zip(names, error, strict=True)]) ** 2
    R = np.diag([1.0 / umax[c] ** 2 for c in controls])
    P = solve_continuous_lyapunov(A.T, -(np.diag(np.where(error, 1.0 / w2, 0.0)) + K.T @ R @ K))
    W = np.where(error, w2, 0.0)
    L = solve_continuous_lyapunov(A, -np.diag(W))
    return float(np.trace(P * W)), P, L, K, R


def _lq_cost_gradient(lin, gains_of, theta, controls, emax, umax, smap, lags=None, h: float = 1e-30):
    """J(theta) and its exact gradient (Levine-Athans): dJ = 2 tr(L P dA) + 2 tr(L K' R dK), with dA and dK of
    the loop matrices by complex step (rational in the gains, so exact to rounding). (1e12, 0) if not stable.

    An exact gradient lets the optimizer reach the stationary point itself; with finite differences it stopped
    where rounding hid the slope, and that point moved with the BLAS kernels (docs/reliability_inputs.md)."""
    loop = _lq_loop(lin, gains_of(theta), controls, emax, umax, smap, lags)
    if loop is None:
        return 1e12, np.zeros(len(theta))
    J, P, L, K, R = loop
    LP, LKR = L @ P, L @ K.T @ R
    grad = np.empty(len(theta))
    for j in range(len(theta)):
        probe = np.asarray(theta, dtype=complex)
        probe[j] += 1j * h
        A_j, _, K_j = _loop_matrices(lin, gains_of(probe), controls, smap, lags)
        grad[j] = 2.0 * (np.sum(LP.T * A_j.imag) + np.sum(LKR.T * K_j.imag)) / h
    return J, grad


def _newton_polish(fun_grad, theta: np.ndarray, steps: int = 6, fd: float = 1e-5) -> tuple[np.ndarray, int]:
    """Newton steps on the exact gradient (Hessian by central differences of it) to the stationary point: the
    point then depends on the cost alone, not on where a line search stopped. Returns (theta, steps taken)."""
    n = len(theta)
    for it in range(steps):
        g = fun_grad(theta)[1]
        H = np.empty((n, n))
        for j in range(n):
            d = np.zeros(n)
            d[j] = fd
            H[:, j] = (fun_grad(theta + d)[1] - fun_grad(theta - d)[1]) / (2.0 * fd)
        step = np.linalg.solve(0.5 * (H + H.T), g)
        j, j_new = fun_grad(theta)[0], fun_grad(theta - step)[0]
        if j_new > j + 1e-10 * abs(j):
            return theta, it  # not a descent (out of the stable region, or not near a minimum): keep the point
        theta = theta - step
        if np.max(np.abs(step)) <= 1e-12 * (1.0 + np.max(np.abs(theta))):
            return theta, it + 1
    return theta, steps


def design_structured_feedback(
    lin: LinearModel,
    structure: Mapping[str, Mapping[str, float]] | None = None,
    controls: Sequence[str] = CONTROLS,
    *,
    max_error: Mapping[str, float] | None = None,
    max_control: Mapping[str, float] | None = None,
    maxiter: int = 300,
    lags: Mapping[str, float] | str | None = "servos.yaml",
) -> tuple[dict[str, dict[str, float]], dict[str, float]]:
    """Feedback gains of a fixed structure minimizing :func:`lq_cost` (LQ-optimal output feedback, Levine-Athans),
    and a report ``{"initial_cost", "cost", "iterations", "newton_steps", "gradient"}``.

    The structure -- which error feeds which surface -- is the report's: "the elevator controls primarily pitch
    attitude and rate ... Similar physical arguments for the choice of feed-back error signals to the control
    surfaces are applicable" (Section 2.3). ``structure`` maps control -> error -> starting gain [SI]; default
    :func:`default_feedback_structure` (the present gains of Tables 5.2 and 5.4 with two loops of the previous
    ones, scaled by q-bar). The loop is designed through the surfaces' lags (``lags``: a servo file for
    :func:`actuator_lags`, a mapping, or None for surfaces without lag): without them the cost cannot see that
    a 2-Hz elevator or a 1-s thrust lag make high gains oscillate, and the rate-error gains (V-dot to the
    throttle) are free to grow without bound. Gains are optimized in units of u_max/e_max from that start by
    L-BFGS-B on the exact gradient, then Newton steps to the stationary point (:func:`_newton_polish`); a start
    that is not stable is halved until it is (SynthesisError if none is)."""
    controls = tuple(controls)
    emax = {**DEFAULT_MAX_ERROR, **(max_error or {})}
    umax = {**DEFAULT_MAX_CONTROL, **(max_control or {})}
    smap = signal_map(lin)
    lags = actuator_lags(lags) if isinstance(lags, str) else lags
    if structure is None:
        structure = default_feedback_structure(lin)
    pairs = [(c, e) for c, d in structure.items() if c in controls for e, v in d.items() if v != 0.0]
    if not pairs:
        raise SynthesisError("the feedback structure is empty")
    scale = np.array([umax[c] / _error_scale(e, emax) for c, e in pairs])

    def gains(theta):
        out: dict[str, dict[str, Any]] = {}
        for (c, e), t, sc in zip(pairs, theta, scale, strict=True):
            out.setdefault(c, {})[e] = t * sc if isinstance(t, complex) else float(t * sc)
        return out

    def cost(theta):
        return _lq_cost_gradient(lin, gains, theta, controls, emax, umax, smap, lags)

    theta0 = np.array([structure[c][e] for c, e in pairs]) / scale
    for _ in range(8):
        j0 = cost(theta0)[0]
        if j0 < 1e12:
            break
        theta0 = 0.5 * theta0
    else:
        raise SynthesisError("no stable start for the structured feedback design: give a stabilizing structure")
    res = minimize(cost, theta0, jac=True, method="L-BFGS-B", options={"maxiter": maxiter})
    best, newton = _newton_polish(cost, res.x) if res.fun < j0 else (theta0, 0)
    j, g = cost(best)
    report = {"initial_cost": j0, "cost": float(j), "iterations": int(res.nit), "newton_steps": newton}
    return gains(best), {**report, "gradient": float(np.max(np.abs(g)))}


def default_feedback_structure(lin: LinearModel) -> dict[str, dict[str, float]]:
    """The start of :func:`design_structured_feedback` [SI]: the present gains of Tables 5.2 and 5.4 with the
    previous loops of :data:`DEFAULT_FEEDBACK_PREVIOUS_LOOPS` at their Table 5.4 (Ref. 4) values, all scaled by
    q-bar_island / q-bar (the surfaces' effectiveness goes as q-bar)."""
    present = load_gain_set(DEFAULT_FEEDBACK_START).values("feedback")
    previous_set = load_gain_set(DEFAULT_FEEDBACK_ISLAND)
    previous, island = previous_set.values("feedback"), previous_set.design
    for c, e in DEFAULT_FEEDBACK_PREVIOUS_LOOPS:
        present.setdefault(c, {})[e] = previous[c][e]
    q_island = 0.5 * float(atmosphere.isa(island.altitude).density) * island.airspeed**2
    q_here = 0.5 * float(atmosphere.isa(lin.x0["h"]).density) * lin.x0["V"] ** 2
    return {c: {e: v * q_island / q_here for e, v in d.items()} for c, d in present.items()}


def _error_scale(error: str, emax: Mapping[str, float]) -> float:
    base = INTEGRAL_OF.get(error)
    if base is not None:
        return emax.get(error, emax.get(ERROR_SIGNAL[base], 1.0))
    sig = ERROR_SIGNAL.get(error, error)
    if sig in emax:
        return emax[sig]
    if sig.endswith("_dot") and sig[:-4] in emax:
        return emax[sig[:-4]]  # a rate error of that size over about a second
    return 1.0


def design_feedback(
    lin: LinearModel,
    controls: Sequence[str] = CONTROLS,
    *,
    max_error: Mapping[str, float] | None = None,
    max_control: Mapping[str, float] | None = None,
    integrators: Sequence[str] = ("int_theta", "int_beta", "int_airspeed"),
) -> dict[str, dict[str, float]]:
    """Feedback gains by LQR on the error dynamics (module doc), SI ``{control: {error: gain}}``.

    State (V, alpha, beta, p, q, r, phi, theta) errors plus the integrals ``integrators``; Q = diag(1/e_max^2),
    R = diag(1/u_max^2) (Bryson's rule, :data:`DEFAULT_MAX_ERROR`, :data:`DEFAULT_MAX_CONTROL`); u_fb = -K_lqr x
    with x-dot = F x + (-G) u_fb, so the gains are -K_lqr."""
    controls = tuple(controls)
    states = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta")
    emax = {**DEFAULT_MAX_ERROR, **(max_error or {})}
    umax = {**DEFAULT_MAX_CONTROL, **(max_control or {})}
    for e in integrators:
        if e not in INTEGRAL_OF or ERROR_SIGNAL[INTEGRAL_OF[e]] not in states:
            raise SynthesisError(f"integrator {e!r}: expected integrals of {states} ({sorted(INTEGRAL_OF)})")
    si = lin.index(states)
    F = lin.F[np.ix_(si, si)]
    G = lin.G[np.ix_(si, lin.index(controls, "controls"))]
    n, ni = len(states), len(integrators)
    A = np.zeros((n + ni, n + ni))
    A[:n, :n] = F
    for j, e in enumerate(integrators):
        A[n + j, states.index(ERROR_SIGNAL[INTEGRAL_OF[e]])] = 1.0
    B = np.vstack([-G, np.zeros((ni, len(controls)))])
    Q = np.diag([1.0 / emax[s] ** 2 for s in states] + [1.0 / emax[e] ** 2 for e in integrators])
    R = np.diag([1.0 / umax[c] ** 2 for c in controls])
    X = solve_continuous_are(A, B, Q, R)
    K = -np.linalg.solve(R, B.T @ X)  # u_fb = K [e; xi]
    names = [_STATE_ERROR[s] for s in states] + list(integrators)
    return {c: {e: float(K[i, j]) for j, e in enumerate(names)} for i, c in enumerate(controls)}


# -- the whole synthesis ---------------------------------------------------------------------------------------------


@dataclass
class Synthesis:
    """A synthesized gain set with what it came from and its checks."""

    gains: GainSet
    plant_trim: Any
    linear: LinearModel
    feedforward: FeedforwardSolution
    closed_loop: ClosedLoop
    model_trim: Any = None
    feedback_method: str = ""
    warnings: list[str] = field(default_factory=list)


def _table(values: Mapping[str, Mapping[str, float]], kind: str, source: str) -> dict[str, dict[str, Gain]]:
    return {c: {s: Gain.from_si(v, report_unit(c, s, kind), source) for s, v in d.items()} for c, d in values.items()}


def trim_for(
    condition,
    *,
    aircraft: str = "tifs.yaml",
    model: str | None = None,
    tifs_airspeed: float | None = None,
    match_alpha: bool = False,
    equations: str = "full",
):
    """(TIFS trim, model trim or None, warnings).

    The TIFS is trimmed at ``condition`` as written -- the trim the airframe flies -- at ``tifs_airspeed``
    [m/s TAS] if given (velocity mismatch, Section 2.4). A model is trimmed at ``condition`` too, for the design
    record (its speed against the TIFS's gives V_m/V_p of the pseudo state). With ``match_alpha`` the TIFS
    instead matches the model's angle of attack, hence its attitude, with the direct-lift flaps freed (Section
    3.3.1); if that trim fails or leaves a control outside its travel, the condition as written is used and a
    warning says so."""
    tifs = load_aircraft(aircraft)
    warnings: list[str] = []
    model_trim = None
    cond = condition if tifs_airspeed is None else condition.replace(airspeed=tifs_airspeed, airspeed_kind="tas")
    if model is not None:
        model_trim = require_converged(trim(load_aircraft(model), condition, equations=equations))
    if model_trim is not None and match_alpha:
        fixed = {k: v for k, v in cond.fixed.items() if k != "direct_lift_flap"}
        matched = cond.replace(alpha=model_trim.outputs["alpha"], fixed=fixed)
        try:
            plant = require_converged(trim(tifs, matched, equations=equations))
            outside = plant.aircraft.controls_outside_travel(plant.controls)
            if outside:
                raise TrimError(f"controls outside travel: {sorted(outside)}")
            return plant, model_trim, warnings + list(plant.warnings)
        except TrimError as exc:
            warnings.append(f"TIFS cannot match the model's alpha ({exc}); trimmed at the condition as written")
    plant = require_converged(trim(tifs, cond, equations=equations))
    return plant, model_trim, warnings + list(plant.warnings)


def synthesize(
    condition,
    *,
    aircraft: str = "tifs.yaml",
    model: str | None = None,
    tifs_airspeed: float | None = None,
    match_alpha: bool = False,
    equations: str = "full",
    forms: Mapping[str, str] | None = None,
    controls: Sequence[str] = CONTROLS,
    gusts: Sequence[str] = DEFAULT_GUSTS,
    gust_controls: Sequence[str] | None = None,
    feedback: GainSet | str = "design",
    substitutions: Mapping[str, Mapping[str, str]] | None = None,
    density_feedforward: bool = True,
    name: str | None = None,
    prune: float = 1e-9,
) -> Synthesis:
    """Trim the TIFS (:func:`trim_for`), linearize, and synthesize feedforward (lumped or
    equations-of-motion form per channel), gust compensation and feedback, with the closed-loop eigenvalues at
    the condition. ``feedback``: "design" (:func:`design_structured_feedback`, the report's loop structure),
    "lqr" (:func:`design_feedback`, full-state) or a loaded GainSet whose feedback is copied.
    ``gust_controls`` get gust compensation (default all but the throttle, :data:`DEFAULT_GUST_CONTROLS`;
    without the throttle the X-force row is left out of (6.3)). ``match_alpha``: see :func:`trim_for`.
    ``prune`` drops lumped gains below that many rad per SI unit (round-off)."""
    forms = {"longitudinal": "lumped", "lateral": "lumped", **(forms or {})}
    for ch, f in forms.items():
        if ch not in CHANNEL_CONTROLS or f not in FORMS:
            raise SynthesisError(f"form {ch}={f}: channels {list(CHANNEL_CONTROLS)}, forms {list(FORMS)}")
    controls = tuple(controls)
    plant, model_trim, warnings = trim_for(
        condition,
        aircraft=aircraft,
        model=model,
        tifs_airspeed=tifs_airspeed,
        match_alpha=match_alpha,
        equations=equations,
    )
    lin = linearize(plant)
    smap = signal_map(lin)
    lags = {c: v for c, v in actuator_lags().items() if c in controls}
    sol = feedforward_solution(lin, controls)
    if sol.rank < len(controls):
        warnings.append(f"G_p has rank {sol.rank} < {len(controls)} controls: the least-squares solution is used")
    subs = DEFAULT_SUBSTITUTIONS if substitutions is None else substitutions
    lumped = lumped_gains(sol.P, controls, smap, subs)
    src = "synthesized, eq. (2.34)"
    ff: dict[str, dict[str, Gain]] = {}
    eoms: dict[str, EquationsOfMotion] = {}
    for channel, chc in CHANNEL_CONTROLS.items():
        present = [c for c in chc if c in controls]
        if forms[channel] == "equations_of_motion" and present:
            eom = equations_of_motion(lin, channel, controls=present, density_feedforward=density_feedforward)
            eoms[channel] = eom
            ff.update(_eom_gains(eom))
            continue
        for c in present:
            gains = {s: v for s, v in lumped[c].items() if abs(v) > prune and (density_feedforward or s != "h")}
            ff[c] = {s: Gain.from_si(v, report_unit(c, s), src) for s, v in gains.items()}
    gctl = tuple(c for c in (DEFAULT_GUST_CONTROLS if gust_controls is None else gust_controls) if c in controls)
    grows = DYNAMIC_ROWS if "throttle" in gctl else tuple(r for r in DYNAMIC_ROWS if r != "V")
    gust = gust_compensation(lin, gctl, gusts, grows) if gusts and gctl else {}
    gust = {c: {g: v for g, v in d.items() if abs(v) > prune} for c, d in gust.items()}
    if isinstance(feedback, GainSet):
        fb_values = {c: d for c, d in feedback.values("feedback").items() if c in controls}
        fb = {c: dict(d) for c, d in feedback.feedback.items() if c in controls}
        authority = dict(feedback.integrator_authority)
        method = f"loaded from {feedback.name} ({feedback.file or 'gain set'})"
    elif feedback in ("design", "lqr"):
        if feedback == "design":
            fb_values, rep = design_structured_feedback(lin, controls=controls, lags=lags)
            src = "designed, LQ-optimal with the structure of Tables 5.2 and 5.4"
            method = (
                "LQ-optimal output feedback with the loop structure of Tables 5.2 and 5.4 (present gains and the "
                "previous flap and throttle integrals as the start, Bryson weights, through the servo lags): "
                f"cost {rep['initial_cost']:.4g} -> {rep['cost']:.4g}"
            )
        else:
            fb_values = design_feedback(lin, controls)
            src = "designed, full-state LQR"
            method = "full-state LQR on the error dynamics with integrals of theta, beta and V (Bryson weights)"
        fb_values = {c: {e: v for e, v in d.items() if abs(v) > prune} for c, d in fb_values.items()}
        fb = _table(fb_values, "error", src)
        authority = {c: v * DEG for c, v in DEFAULT_INTEGRATOR_AUTHORITY.items()}
    else:
        raise SynthesisError(f"feedback {feedback!r}: 'design', 'lqr' or a loaded GainSet")
    cl = closed_loop(lin, fb_values, controls, smap=smap, lags=lags)
    if not cl.stable:
        warnings.append("the closed-loop error dynamics (through the surface lags) are NOT stable at this condition")
    o = plant.outputs
    ratio = 1.0
    if model_trim is not None:
        ratio = float(model_trim.outputs["inertial_speed"] / o["inertial_speed"])
    design = DesignPoint(
        condition=plant.condition.name,
        altitude=float(o["altitude"]),
        airspeed=float(o["airspeed"]),
        alpha=float(o["alpha"]),
        theta=float(o["theta"]),
        dynamic_pressure=float(o["dynamic_pressure"]),
        model=model_trim.aircraft.name if model_trim is not None else "",
        speed_ratio=ratio,
    )
    eig = ", ".join(f"{z.real:.3g}{z.imag:+.3g}j" for z in sorted(cl.eigenvalues, key=lambda z: (z.real, z.imag)))
    notes = (
        f"feedforward: eq. (2.34) solved exactly (rank {sol.rank}, condition {sol.condition:.3g}); "
        f"forms: {dict(forms)}",
        f"gust compensation: eq. (6.3) for {list(gusts)} with {list(gctl)} over the rows {list(grows)}",
        f"feedback: {method}",
        f"closed-loop error eigenvalues through the servo lags [1/s]: {eig}",
        *warnings,
    )
    gs = GainSet(
        name=name or f"synthesized_{plant.condition.name or 'condition'}",
        description=f"Synthesized from the linearized TIFS at {plant.condition.name or 'the condition'}"
        + (f" for the model {design.model}" if design.model else ""),
        source="tifs gains --synthesize (tifs_vss.core.design.gain_synthesis)",
        design=design,
        feedforward=ff,
        forms=dict(forms),
        equations_of_motion=eoms,
        gust=_table(gust, "gust", "synthesized, eq. (6.3)"),
        feedback=fb,
        integrator_authority=authority,
        notes=notes,
    )
    return Synthesis(gs, plant, lin, sol, cl, model_trim, method, warnings)


# -- comparison with a published set -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Comparison:
    """One gain of a published set beside the synthesized one (SI values; ratio = synthesized / published)."""

    part: str
    control: str
    signal: str
    published: float
    synthesized: float
    unit: str
    source: str

    @property
    def ratio(self) -> float:
        return self.synthesized / self.published if self.published else math.nan

    @property
    def sign_agrees(self) -> bool:
        return bool(self.published != 0.0 and np.sign(self.published) == np.sign(self.synthesized))

    def report(self) -> tuple[float, float]:
        """(published, synthesized) in the published unit."""
        f = ratio_unit(self.unit)[0]
        return self.published / f, self.synthesized / f


COMPARE_ALIASES = {"n_z": "n_z_wind", "n_y": "n_y_wind"}


def compare(
    published: GainSet,
    synthesized: GainSet,
    parts: Sequence[str] = ("feedforward", "gust"),
    aliases: Mapping[str, str] = COMPARE_ALIASES,
) -> list[Comparison]:
    """Every gain of ``published`` in ``parts`` beside the synthesized gain on the same signal (0 if absent).

    Where the synthesized set lacks the signal, an alias stands in: the report's Delta n_z of the
    equations-of-motion form (5.3) is the wind-axis n_z of our form (the two differ by alpha n_x)."""
    rows = []
    for part in parts:
        pub, syn = getattr(published, part), getattr(synthesized, part)
        for c, d in pub.items():
            for s, g in d.items():
                mine = syn.get(c, {})
                v = mine.get(s) or mine.get(aliases.get(s, s))
                rows.append(Comparison(part, c, s, g.value, v.value if v else 0.0, g.unit, g.source))
    return rows


def format_comparison(rows: Sequence[Comparison]) -> str:
    """A table: gain, published, synthesized, ratio, sign agreement (published units)."""
    lines = [f"{'gain':<38} {'unit':<16} {'published':>11} {'synthesized':>12} {'ratio':>7}  sign  source"]
    for r in rows:
        p, s = r.report()
        ratio = f"{r.ratio:7.3f}" if r.published else "    -  "
        sign = ("yes" if r.sign_agrees else "NO") if r.published else "n/a"
        lines.append(
            f"{r.control + '/' + r.signal:<38} {r.unit:<16} {p:11.4g} {s:12.4g} {ratio}  {sign:<4}  {r.source}"
        )
    return "\n".join(lines)


def format_gain_set(gs: GainSet) -> str:
    """Human-readable gain set in the report's units."""
    lines = [f"gain set {gs.name}: {gs.description}"]
    if gs.design:
        d = gs.design
        lines.append(
            f"  design: {d.condition} h {d.altitude / FT:.0f} ft, V_t {d.airspeed / FT:.1f} ft/s, "
            f"alpha {d.alpha / DEG:.2f} deg, theta {d.theta / DEG:.2f} deg, "
            f"q-bar {d.dynamic_pressure / units.PSF:.1f} psf"
            + (f", model {d.model}, V_m/V_p {d.speed_ratio:.4f}" if d.model else "")
        )
    for part, title in (("feedforward", "feedforward"), ("gust", "gust compensation"), ("feedback", "feedback")):
        table = getattr(gs, part)
        if not table:
            continue
        lines.append(f"  {title}:")
        for c, d in table.items():
            for s, g in d.items():
                lines.append(f"    ({c}/{s}){'':<{max(1, 34 - len(c) - len(s))}} {g.raw: .5g} {g.unit}")
    for ch, eom in gs.equations_of_motion.items():
        lines.append(f"  {ch} equations of motion {list(eom.equations)} for {list(eom.controls)}:")
        for k, g in eom.derivatives.items():
            lines.append(f"    {k:<20} {g.raw: .6g} {g.unit}")
    for n in gs.notes:
        lines.append(f"  note: {n}")
    return "\n".join(lines)


def gain_set_json(gs: GainSet) -> dict[str, Any]:
    """JSON-friendly: SI values and the as-written report values."""

    def table(t):
        return {
            c: {s: {"si": g.value, "value": g.raw, "unit": g.unit, "source": g.source} for s, g in d.items()}
            for c, d in t.items()
        }

    return {
        "name": gs.name,
        "description": gs.description,
        "design": dataclasses.asdict(gs.design) if gs.design else None,
        "forms": gs.forms,
        "feedforward": table(gs.feedforward),
        "gust_compensation": table(gs.gust),
        "feedback": table(gs.feedback),
        "equations_of_motion": {
            ch: {
                "equations": list(e.equations),
                "controls": list(e.controls),
                "airspeed_m_s": e.airspeed,
                "derivatives_si": {k: g.value for k, g in e.derivatives.items()},
            }
            for ch, e in gs.equations_of_motion.items()
        },
        "integrator_authority_rad": gs.integrator_authority,
        "open_loops": list(gs.open_loops),
        "notes": list(gs.notes),
    }
