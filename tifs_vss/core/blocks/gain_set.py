"""The gain set the model-following block flies (report Section V, Tables 5.1 to 5.4): the signals its gains
act on, each gain with its unit, the lumped and the equations-of-motion forms (5.2)-(5.4), and the gain file
``config/gains/*.yaml`` in the report's units, converted to SI on load (:func:`load_gain_set`, :func:`ratio_unit`).
Also the signals of a rigid-body motion, shared by the control law and the synthesis (:mod:`..design`).
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..contract import units
from ..contract.config import ConfigError, Section, resolve
from ..contract.units import DEG, FT, G0
from ..contract.values import scalar_or_array
from ..physics import transforms
from ..physics.linearize import STATES
from ..physics.rigid_body import gravity_body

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
    """The equations-of-motion feedforward (5.2)-(5.4), generalized (docs/model_following.md): which equations,
    which controls, the dimensional derivatives (SI) and the design airspeed of the g/V terms."""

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
    design = _read_design(top.section("design")) if top.has("design") else None
    feedforward, forms, eoms, gust = _read_feedforward(top.section("feedforward", required=False), path, seen)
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


def _read_design(d: Section) -> DesignPoint:
    return DesignPoint(
        condition=d.text("condition", required=False, default=""),
        model=d.text("model", required=False, default=""),
        altitude=d.si("altitude", "length"),
        airspeed=d.si("airspeed", "speed", bounds=(1.0, None), bounds_unit="m/s"),
        alpha=d.si("alpha", "angle", required=False, default=math.nan, allow_nan=True),
        theta=d.si("theta", "angle", required=False, default=math.nan, allow_nan=True),
        dynamic_pressure=d.si("dynamic_pressure", "pressure", required=False, default=math.nan, allow_nan=True),
        speed_ratio=d.number("speed_ratio", required=False, default=1.0, bounds=(0.2, 5.0)),
    )


def _read_feedforward(ff: Section, path: Path, seen: frozenset[str]):
    """Each channel's feedforward, lumped or equations of motion, or ``from`` another gain file (with that
    file's gust gains of the channel). Returns (feedforward, forms, equations of motion, gust)."""
    feedforward: dict[str, dict[str, Gain]] = {}
    forms: dict[str, str] = {}
    eoms: dict[str, EquationsOfMotion] = {}
    gust: dict[str, dict[str, Gain]] = {}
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
            feedforward.update(eom_gains(eom))
    return feedforward, forms, eoms, gust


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


def eom_gains(eom: EquationsOfMotion) -> dict[str, dict[str, Gain]]:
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
    return {k: scalar_or_array(v) for k, v in out.items()}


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
