"""The model-following controller of the TIFS (AFFDL-TR-72-39 Section V, eqs. 5.1 to 5.5; Sections 2.3 to 2.5,
6.1 to 6.3): docs/architecture.md step 5.

Each command is feedforward of model signals, feedback of model-minus-TIFS errors (with their integrals) and gust
compensation (Section 5.1), for the six TIFS controls, with the gains of a :class:`~.gain_synthesis.GainSet`.
A non-finite input makes the commands NaN (the safety trip trips on them); everything broadcasts over an ensemble.
Design notes (signals, axes, gust reference, order of effects, control shapes): docs/model_following.md.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..contract import signals
from ..contract.values import scalar_or_array
from ..physics import transforms
from ..physics.aircraft import load_aircraft
from .gain_set import (
    CONTROLS,
    ERROR_SIGNAL,
    ERRORS,
    GUST_FIELDS,
    INTEGRAL_OF,
    SIGNALS,
    GainSet,
    load_gain_set,
    state_signals,
)

PARTS = ("feedforward", "feedback", "gust")
_THROTTLE = CONTROLS.index("throttle")
# FollowingErrors field <- error signal
ERROR_FIELDS = {
    "e_airspeed": "airspeed",
    "e_airspeed_dot": "airspeed_dot",
    "e_alpha": "alpha",
    "e_alpha_dot": "alpha_dot",
    "e_theta": "theta",
    "e_q": "q",
    "e_n_z": "n_z",
    "e_gamma": "sin_gamma",
    "e_beta": "beta",
    "e_phi": "phi",
    "e_psi": "psi",
    "e_p": "p",
    "e_r": "r",
    "e_n_y": "n_y",
}
INTEGRAL_FIELDS = {
    "int_e_beta": "int_beta",
    "int_e_n_y": "int_n_y",
    "int_e_theta": "int_theta",
    "int_e_airspeed": "int_airspeed",
    "int_e_alpha": "int_alpha",
}
INTEGRALS = tuple(INTEGRAL_OF)
_PROPORTIONAL = tuple(e for e in ERRORS if e not in INTEGRAL_OF)
_ERROR_SOURCES = sorted({ERROR_SIGNAL[e] for e in _PROPORTIONAL})


@dataclass
class ModelFollowingSettings:
    """How the law is flown (not the gains). Angles in rad.

    ``travel``: control -> (low, high) [rad] for saturation and anti-windup; default the TIFS travel of
    config/tifs.yaml. ``open_loops``: feedback loops opened, ``"<control>"`` (all its feedback) or
    ``"<control>.<error>"``; ``feedforward_off`` / ``gust_off``: controls without feedforward / gust
    compensation. ``speed_ratio``: V_m/V_p of the pseudo state (None: the gain set's design ratio, 1 without a
    design point); ``pseudo_state=False`` follows Delta alpha itself. ``gust_reference``: "engage" (the gust
    increment from engage is compensated) or "zero" (the whole gust). ``schedule_feedback``: feedback gains
    times q-bar_design / q-bar, limited to ``schedule_limits``. ``shapes``: control -> :class:`ControlShape`
    (design notes, "Control shapes"); None: :func:`control_shapes` of config/tifs.yaml; ``{}``: the linear law.
    ``plant_axes``: the model's motion in the axes of the TIFS at engage (design notes, "In the plant's axes").
    """

    travel: dict[str, tuple[float, float]] | None = None
    open_loops: tuple[str, ...] = ()
    feedforward_off: tuple[str, ...] = ()
    gust_off: tuple[str, ...] = ()
    speed_ratio: float | None = None
    pseudo_state: bool = True
    gust_reference: str = "engage"
    schedule_feedback: bool = False
    schedule_limits: tuple[float, float] = (0.25, 4.0)
    shapes: Mapping[str, ControlShape] | None = None
    plant_axes: bool = True


# The coefficient each shaped control is there to produce (the flaps: lift, eq. 3.12).
SHAPED_CONTROLS = {"direct_lift_flap": "C_L"}
_SHAPE_STEP = 0.05 * math.pi / 180.0  # table spacing [rad]


@dataclass(frozen=True)
class ControlShape:
    """A control's effect E over its travel (design notes, "Control shapes"): ``positions`` [rad] increasing,
    ``effect`` strictly increasing or decreasing, ``slope`` dE/d(position) at the positions. Beyond the table
    E goes on with its end slopes. Broadcasts."""

    positions: np.ndarray
    effect: np.ndarray
    slope: np.ndarray

    def __post_init__(self):
        d = np.diff(self.effect)
        if len(self.positions) < 3 or not (np.all(np.diff(self.positions) > 0) and (np.all(d > 0) or np.all(d < 0))):
            raise ValueError("a control shape needs increasing positions and a strictly monotonic effect")

    def value(self, u):
        x, e, k = self.positions, self.effect, self.slope
        u = np.asarray(u, dtype=float)
        return (
            np.interp(u, x, e)
            + np.where(u < x[0], k[0] * (u - x[0]), 0.0)
            + np.where(u > x[-1], k[-1] * (u - x[-1]), 0.0)
        )

    def derivative(self, u):
        return np.interp(np.asarray(u, dtype=float), self.positions, self.slope)

    def inverse(self, e):
        x, v, k = self.positions, self.effect, self.slope
        if v[0] > v[-1]:
            x, v, k = x[::-1], v[::-1], k[::-1]
        e = np.asarray(e, dtype=float)
        return (
            np.interp(e, v, x)
            + np.where(e < v[0], (e - v[0]) / k[0], 0.0)
            + np.where(e > v[-1], (e - v[-1]) / k[-1], 0.0)
        )

    def position(self, u_ref, du):
        """delta = E^-1(E(u_ref) + E'(u_ref) du): the position producing the effect the linear increment means."""
        return self.inverse(self.value(u_ref) + self.derivative(u_ref) * np.asarray(du, dtype=float))


def control_shapes(aircraft: Any = "tifs.yaml", controls: Iterable[str] = tuple(SHAPED_CONTROLS)):
    """{control: ControlShape} of the aircraft's coefficient for each control of :data:`SHAPED_CONTROLS` over its
    travel, everything else at the aircraft's default controls and a level, unyawed flow at alpha 0 (the (3.12)
    flap term adds to C_L whatever the rest: the table is exact for it). A control whose coefficient does not
    vary monotonically is left out (flown linearly)."""
    ac = load_aircraft(aircraft) if isinstance(aircraft, (str, os.PathLike)) else aircraft
    flow = {n: 0.0 for n in ("alpha", "beta", "alpha_dot", "p", "q", "r", "h_p")}
    flow.update(V=100.0, qbar=5000.0)
    out = {}
    for c in controls:
        if c not in ac.controls:
            continue
        lo, hi = ac.controls[c].travel
        x = np.linspace(lo, hi, int(round((hi - lo) / _SHAPE_STEP)) + 1)

        def coeff(u, c=c):
            ctl = dict(ac.default_controls())
            ctl[c] = u
            return np.broadcast_to(np.asarray(ac.evaluate(flow, ctl)[SHAPED_CONTROLS[c]], dtype=float), u.shape)

        e = coeff(x)
        h = 1e-6
        k = (coeff(x + h) - coeff(x - h)) / (2.0 * h)
        try:
            out[c] = ControlShape(x, e, k)
        except ValueError:
            continue
    return out


def _tifs_travel() -> dict[str, tuple[float, float]]:
    ac = load_aircraft("tifs.yaml")
    return {c: tuple(ac.controls[c].travel) for c in CONTROLS}


@dataclass
class _Matrix:
    names: tuple[str, ...]
    K: np.ndarray  # (controls x names), SI


def _compile(table: Mapping[str, Mapping[str, Any]], names: Iterable[str]) -> _Matrix:
    used = [n for n in names if any(table.get(c, {}).get(n) is not None for c in CONTROLS)]
    K = np.zeros((len(CONTROLS), len(used)))
    for i, c in enumerate(CONTROLS):
        for j, n in enumerate(used):
            g = table.get(c, {}).get(n)
            K[i, j] = 0.0 if g is None else g.value
    return _Matrix(tuple(used), K)


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def _stack(values: Mapping[str, Any], names: Iterable[str]) -> np.ndarray:
    names = list(names)
    if not names:
        return np.zeros((0,))
    return np.stack(np.broadcast_arrays(*(np.asarray(values[n], dtype=float) for n in names)), axis=-1)


class ModelFollowing:
    """``step(dt, model_tcg, tifs, gust, vss, safety_pilot) -> (SurfaceCommands, FollowingErrors)``
    (docs/architecture.md step 5; design notes for the law and the order of effects)."""

    def __init__(self, gains: GainSet, settings: ModelFollowingSettings | None = None):
        self.gains = gains
        self.settings = s = settings or ModelFollowingSettings()
        if s.gust_reference not in ("engage", "zero"):
            raise ValueError(f"gust_reference {s.gust_reference!r}: expected 'engage' or 'zero'")
        if s.speed_ratio is not None:
            self.speed_ratio = float(s.speed_ratio)
        else:
            self.speed_ratio = float(gains.design.speed_ratio) if gains.design is not None else 1.0
        if not (math.isfinite(self.speed_ratio) and self.speed_ratio > 0):
            raise ValueError(f"speed_ratio {self.speed_ratio!r}: expected V_m/V_p > 0")
        self.travel = s.travel or _tifs_travel()
        missing = [c for c in CONTROLS if c not in self.travel]
        if missing:
            raise ValueError(f"travel missing for {missing}")
        self.shapes = dict(control_shapes() if s.shapes is None else s.shapes)
        unknown = [c for c in self.shapes if c not in CONTROLS]
        if unknown:
            raise ValueError(f"shapes for {unknown}: expected controls of {list(CONTROLS)}")
        self._lo = np.array([self.travel[c][0] for c in CONTROLS])
        self._hi = np.array([self.travel[c][1] for c in CONTROLS])
        self._ff = _compile(gains.feedforward, SIGNALS)
        self._gust = _compile(gains.gust, GUST_FIELDS)
        self._fb = _compile(gains.feedback, _PROPORTIONAL)
        self._int = _compile(gains.feedback, INTEGRALS)
        self._authority = np.array([gains.integrator_authority.get(c, 0.0) for c in CONTROLS])
        if s.schedule_feedback:
            q = gains.design.dynamic_pressure if gains.design else math.nan
            if not (math.isfinite(q) and q > 0):
                raise ValueError(f"gain set {gains.name}: schedule_feedback needs design.dynamic_pressure")
        self._ff_on = np.ones(len(CONTROLS), dtype=bool)
        self._gust_on = np.ones(len(CONTROLS), dtype=bool)
        self._fb_on = np.ones(self._fb.K.shape, dtype=bool)
        self._int_on = np.ones(self._int.K.shape, dtype=bool)
        for c in s.feedforward_off:
            self.set_loop(c, "feedforward", closed=False)
        for c in s.gust_off:
            self.set_loop(c, "gust", closed=False)
        for item in (*gains.open_loops, *s.open_loops):
            control, _, err = str(item).partition(".")
            self.set_loop(control, "feedback", closed=False, error=err or None)
        self.reset()

    @classmethod
    def from_config(cls, gains: str | os.PathLike = "gains/landing_approach_island.yaml", **settings: Any):
        """The block for a gain file (ConfigError on a bad file) with :class:`ModelFollowingSettings` keywords."""
        return cls(load_gain_set(gains), ModelFollowingSettings(**settings))

    # -- switches ------------------------------------------------------------------------------------------
    def set_loop(self, control: str, part: str = "feedback", *, closed: bool = True, error: str | None = None):
        """Close or open one part of one control's law: ``part`` feedforward, gust or feedback; for feedback an
        ``error`` (``"beta"``, ``"int_beta"``) opens that loop alone, None all of the control's feedback."""
        if control not in CONTROLS:
            raise ValueError(f"control {control!r}: expected one of {list(CONTROLS)}")
        if part not in PARTS:
            raise ValueError(f"part {part!r}: expected one of {list(PARTS)}")
        i = CONTROLS.index(control)
        if part == "feedforward":
            self._ff_on[i] = closed
        elif part == "gust":
            self._gust_on[i] = closed
        elif error is None:
            self._fb_on[i, :] = closed
            self._int_on[i, :] = closed
        elif error in self._fb.names:
            self._fb_on[i, self._fb.names.index(error)] = closed
        elif error in self._int.names:
            self._int_on[i, self._int.names.index(error)] = closed
        elif error not in ERRORS:
            raise ValueError(f"error {error!r}: expected one of {sorted(ERRORS)}")
        # an error the gain set does not feed back: nothing to open

    def loop_closed(self, control: str, part: str = "feedback", error: str | None = None) -> bool:
        i = CONTROLS.index(control)
        if part == "feedforward":
            return bool(self._ff_on[i])
        if part == "gust":
            return bool(self._gust_on[i])
        if error is None:
            return bool(self._fb_on[i].any() or self._int_on[i].any())
        if error in self._fb.names:
            return bool(self._fb_on[i, self._fb.names.index(error)])
        if error in self._int.names:
            return bool(self._int_on[i, self._int.names.index(error)])
        return False

    # -- state ---------------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Disengaged, no references yet, integrators zero."""
        self._was_engaged: Any = False
        self._ref_m: dict[str, Any] | None = None
        self._ref_p: dict[str, Any] | None = None
        self._u_ref: Any = None
        self._gust_ref: Any = None
        self._axes: Any = None
        self._xi: Any = np.zeros(len(INTEGRALS))
        self.saturated: dict[str, Any] = dict.fromkeys(CONTROLS, False)
        self.engaged: Any = False
        self.increments: dict[str, Any] = {}

    @property
    def integrators(self) -> dict[str, Any]:
        """The error integrals [SI: rad s, m, g s] after the latest frame: what the next command uses (the
        FollowingErrors record of a frame carries the values its own command used)."""
        return {n: scalar_or_array(self._xi[..., j]) for j, n in enumerate(INTEGRALS)}

    # -- the frame -------------------------------------------------------------------------------------------
    def step(self, dt: float, model_tcg: Any, tifs: Any, gust: Any, vss: Any, safety_pilot: Any):
        """One frame (design notes). Returns (SurfaceCommands, FollowingErrors) stamped with the TIFS frame."""
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        s = self.settings
        with np.errstate(invalid="ignore", divide="ignore"):
            if s.plant_axes:
                model_tcg = self._in_plant_axes(model_tcg, tifs, self._engaged_from(vss))
            sm, sp = state_signals(model_tcg), state_signals(tifs)
            u_pilot = _stack({c: getattr(safety_pilot, c) for c in CONTROLS}, CONTROLS)
            batch = np.broadcast_shapes(np.shape(sm["V"]), np.shape(sp["V"]), u_pilot.shape[:-1])
            engaged = np.broadcast_to(self._engaged_from(vss), batch)
            first = engaged & ~np.broadcast_to(self._was_engaged, batch)
            track = ~engaged | first
            # 2. references track while disengaged and freeze at engage
            if self._ref_m is None:
                self._ref_m, self._ref_p, self._u_ref = dict(sm), dict(sp), u_pilot
            self._ref_m = {k: np.where(track, sm[k], self._ref_m[k]) for k in sm}
            self._ref_p = {k: np.where(track, sp[k], self._ref_p[k]) for k in sp}
            self._u_ref = np.where(track[..., None], u_pilot, self._u_ref)
            self._xi = np.where(track[..., None], 0.0, np.broadcast_to(self._xi, batch + (len(INTEGRALS),)))
            # 3. increments, pseudo state, errors
            dm = {k: np.asarray(sm[k]) - self._ref_m[k] for k in sm}
            dp = {k: np.asarray(sp[k]) - self._ref_p[k] for k in sp}
            dm["psi"], dp["psi"] = _wrap(dm["psi"]), _wrap(dp["psi"])
            if s.pseudo_state:
                k = 1.0 - self.speed_ratio
                theta_dot = _theta_dot(model_tcg) - _theta_dot_ref(self._ref_m)
                dm["alpha"] = dm["alpha"] + k * (dm["theta"] - dm["alpha"])  # (2.47)
                dm["alpha_dot"] = dm["alpha_dot"] + k * (theta_dot - dm["alpha_dot"])  # (2.46)
            offset = {n: np.where(engaged, 0.0, self._ref_m[n] - self._ref_p[n]) for n in _ERROR_SOURCES}
            e_sig = {n: dm[n] - dp[n] + offset[n] for n in _ERROR_SOURCES}
            e_sig["psi"] = _wrap(e_sig["psi"])
            errors = {e: e_sig[ERROR_SIGNAL[e]] for e in _PROPORTIONAL}
            errors["sin_psi"] = np.sin(e_sig["psi"])
            # 4. the three parts
            du_ff = (_stack(dm, self._ff.names) @ self._ff.K.T) * self._ff_on
            du_gust = self._gust_part(gust, batch, track) * self._gust_on
            Kfb = self._fb.K * self._fb_on
            Kint = self._int.K * self._int_on
            fb = (
                _stack(errors, self._fb.names) @ Kfb.T
                + self._xi[..., [INTEGRALS.index(n) for n in self._int.names]] @ Kint.T
            )
            if s.schedule_feedback:
                lo, hi = s.schedule_limits
                scale = np.clip(self.gains.design.dynamic_pressure / np.asarray(tifs.dynamic_pressure), lo, hi)
                fb = fb * np.asarray(scale)[..., None]
            # 5. command
            u = np.where(engaged[..., None], self._command(du_ff + du_gust + fb), u_pilot)
            hi_sat, lo_sat = u > self._hi, u < self._lo
            self.saturated = {c: scalar_or_array(hi_sat[..., i] | lo_sat[..., i]) for i, c in enumerate(CONTROLS)}
            u[..., _THROTTLE] = np.clip(u[..., _THROTTLE], self._lo[_THROTTLE], self._hi[_THROTTLE])
            # 6. integrators (the record reports the values this command used)
            xi_used = self._xi
            self._integrate(dt, errors, engaged, hi_sat, lo_sat, Kint)
        self._was_engaged = engaged
        self.engaged = scalar_or_array(engaged)
        self.increments = {"feedforward": du_ff, "gust": du_gust, "feedback": fb}
        src = "model_following" if np.any(engaged) else "safety_pilot"
        cmd = signals.SurfaceCommands(
            stamp=tifs.stamp,
            frame=tifs.frame,
            source=src,
            fowler_flap=math.nan,
            gear=math.nan,
            **{c: scalar_or_array(u[..., i]) for i, c in enumerate(CONTROLS)},
        )
        err = signals.FollowingErrors(
            stamp=tifs.stamp,
            frame=tifs.frame,
            **{f: scalar_or_array(errors[e]) for f, e in ERROR_FIELDS.items()},
            **{f: scalar_or_array(xi_used[..., INTEGRALS.index(i)]) for f, i in INTEGRAL_FIELDS.items()},
        )
        return cmd, err

    def _in_plant_axes(self, model: Any, tifs: Any, engaged: Any) -> Any:
        """The model record in the axes of the TIFS at engage (design notes): D is set on the first engaged frame
        and frozen; disengaged it is the identity (the errors then are the plain model-minus-TIFS differences)."""
        C_m = transforms.body_to_earth(model.phi, model.theta, model.psi)
        C_p = transforms.body_to_earth(tifs.phi, tifs.theta, tifs.psi)
        engaged = np.asarray(engaged)
        first = (engaged & ~np.asarray(self._was_engaged))[..., None, None]
        D_now = transforms.transpose(C_p) @ C_m
        held = np.eye(3) if self._axes is None else self._axes
        self._axes = np.where(first, D_now, np.where(engaged[..., None, None], held, np.eye(3)))
        D = self._axes

        def rotate(names):
            v = np.stack(np.broadcast_arrays(*(np.asarray(getattr(model, n), dtype=float) for n in names)), -1)
            w = transforms.apply(D, v)
            return {n: scalar_or_array(w[..., i]) for i, n in enumerate(names)}

        fields = {**rotate(("u", "v", "w")), **rotate(("p", "q", "r")), **rotate(("p_dot", "q_dot", "r_dot"))}
        fields.update(rotate(("n_x", "n_y", "n_z")))
        phi, theta, psi = transforms.euler_321_from_matrix(transforms.transpose(C_m @ transforms.transpose(D)))
        fields.update(phi=scalar_or_array(phi), theta=scalar_or_array(theta), psi=scalar_or_array(psi))
        return dataclasses.replace(model, **fields)

    def _command(self, du: np.ndarray) -> np.ndarray:
        """Engage position + increments; a shaped control through its shape (design notes)."""
        u = self._u_ref + du
        for c, shape in self.shapes.items():
            i = CONTROLS.index(c)
            u[..., i] = shape.position(self._u_ref[..., i], du[..., i])
        return u

    @staticmethod
    def _engaged_from(vss: Any) -> Any:
        if vss is None:
            return np.asarray(False)
        return np.asarray(vss.state) == signals.VssStatus.STATE_ENGAGED

    def _gust_part(self, gust: Any, batch: tuple[int, ...], track: Any) -> np.ndarray:
        names = self._gust.names
        zero = np.zeros(batch + (len(CONTROLS),))
        if gust is None or not names:
            return zero
        src = np.asarray(getattr(gust, "source", signals.GustEstimate.SOURCE_MEASURED))
        v = _stack({n: getattr(gust, GUST_FIELDS[n]) for n in names}, names)
        none = (src == signals.GustEstimate.SOURCE_NONE)[..., None]
        v = np.where(none, 0.0, v)
        if self.settings.gust_reference == "engage":
            if self._gust_ref is None:
                self._gust_ref = v
            self._gust_ref = np.where(track[..., None], v, self._gust_ref)
            v = v - self._gust_ref
        K = self._gust.K
        # a component whose gains are all zero is ignored even if NaN (unobservable)
        terms = np.where(K[None, :, :] != 0.0, K[None, :, :] * v.reshape(-1, 1, len(names)), 0.0).sum(axis=-1)
        terms = terms.reshape(np.shape(v)[:-1] + (len(CONTROLS),))
        return np.where(none, 0.0, terms) + zero

    def _integrate(self, dt, errors, engaged, hi_sat, lo_sat, Kint) -> None:
        e_int = _stack({n: errors[INTEGRAL_OF[n]] for n in INTEGRALS}, INTEGRALS)
        K = np.zeros((len(CONTROLS), len(INTEGRALS)))
        for j, n in enumerate(self._int.names):
            K[:, INTEGRALS.index(n)] = Kint[:, j]
        push = K[None, :, :] * e_int.reshape(-1, 1, len(INTEGRALS))  # (batch, controls, integrals)
        push = push.reshape(np.shape(e_int)[:-1] + K.shape)
        winding = ((hi_sat[..., None] & (push > 0)) | (lo_sat[..., None] & (push < 0))).any(axis=-2)
        active = engaged[..., None] & ~winding & np.isfinite(e_int)
        xi = np.where(active, self._xi + dt * e_int, self._xi)
        with np.errstate(divide="ignore"):
            bound = np.where(K != 0.0, self._authority[:, None] / np.abs(K), np.inf).min(axis=0)
        self._xi = np.clip(xi, -bound, bound)


def _theta_dot(rec: Any):
    return np.asarray(rec.q) * np.cos(rec.phi) - np.asarray(rec.r) * np.sin(rec.phi)


def _theta_dot_ref(ref: Mapping[str, Any]):
    return np.asarray(ref["q"]) * np.cos(ref["phi"]) - np.asarray(ref["r"]) * np.sin(ref["phi"])
