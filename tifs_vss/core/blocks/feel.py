"""The evaluation-cockpit feel system (report Section VII, Tables 7.1 to 7.3).

"The TIFS feel system provides the desired force vs. position characteristics at the controls in the cockpit
by measuring the force applied to the control and commanding its position through its hydraulic actuator."
Each axis -- column (elevator), wheel (aileron), pedals (rudder) -- is one :class:`FeelAxis`; the
:class:`FeelSystem` block runs the three and forms the model controls. One axis, per frame: force sensor,
trim, force loop with bobweight, force gradient, the static force-feel map (breakout, hysteresis, split
hysteresis, deadband), position trim and limit, second-order dynamics, gearing, boosted-control emulation.

SI inside and out; config in the report's units. :data:`TABLE_7_1`, :data:`TABLE_7_2` and :data:`TABLE_7_3`
are the hardware's capability, enforced whatever the YAML says; parameters may be arrays along a trailing axis.
Design notes (the order of effects in full): docs/servo_feel_safety.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..contract import msgdef, units
from ..contract.config import ConfigError, Section
from ..contract.signals import CockpitControls, ModelControls
from ..contract.values import record_value
from .servo import second_order_foh, stack

AXES = ("column", "wheel", "pedals")
# model control and cockpit-record prefix of each axis
SURFACE = {"column": "elevator", "wheel": "aileron", "pedals": "rudder"}
PREFIX = {"column": "column", "wheel": "wheel", "pedals": "pedal"}

# Table 7.1, feel system characteristics: (min, max, unit) per axis. Gearing rows are "Maximum Gearing".
TABLE_7_1: dict[str, dict[str, tuple[float, float, str]]] = {
    "column": {
        "gradient": (1.0, 500.0, "lb/in"),
        "breakout": (0.0, 10.0, "lb"),
        "hysteresis": (0.0, 10.0, "lb"),
        "split_hysteresis": (0.0, 20.0, "lb"),
        "deadband": (0.0, 1.0, "in"),
        "natural_frequency": (0.0, 50.0, "rad/s"),
        "damping_ratio": (0.0, 2.0, "1"),
        "max_force": (0.0, 100.0, "lb"),
        "max_displacement": (0.0, 5.0, "in"),
        "gearing_force": (0.0, 0.5, "deg/lb"),
        "gearing_position": (0.0, 10.0, "deg/in"),
    },
    "wheel": {
        "gradient": (0.1, 10.0, "lb/deg"),
        "breakout": (0.0, 10.0, "lb"),
        "hysteresis": (0.0, 10.0, "lb"),
        "split_hysteresis": (0.0, 20.0, "lb"),
        "deadband": (0.0, 10.0, "deg"),
        "natural_frequency": (0.0, 50.0, "rad/s"),
        "damping_ratio": (0.0, 2.0, "1"),
        "max_force": (0.0, 100.0, "lb"),
        "max_displacement": (0.0, 95.0, "deg"),
        "gearing_force": (0.0, 1.0, "deg/lb"),
        "gearing_position": (0.0, 1.0, "deg/deg"),
    },
    "pedals": {
        "gradient": (4.0, 4000.0, "lb/in"),
        "breakout": (0.0, 20.0, "lb"),
        "hysteresis": (0.0, 20.0, "lb"),
        "split_hysteresis": (0.0, 40.0, "lb"),
        "deadband": (0.0, 0.5, "in"),
        "natural_frequency": (0.0, 50.0, "rad/s"),
        "damping_ratio": (0.0, 2.0, "1"),
        "max_force": (0.0, 200.0, "lb"),
        "max_displacement": (0.0, 3.5, "in"),
        "gearing_force": (0.0, 0.2, "deg/lb"),
        "gearing_position": (0.0, 20.0, "deg/in"),
    },
}
# Table 7.2, maximum trim rates, and Table 7.3, maximum proportional trim: (value, unit) per axis and injection.
TABLE_7_2 = {
    "column": {"position": (1.0, "in/s"), "force": (10.0, "lb/s"), "surface": (2.0, "deg/s")},
    "wheel": {"position": (10.0, "deg/s"), "force": (4.0, "lb/s"), "surface": (2.0, "deg/s")},
    "pedals": {"position": (0.5, "in/s"), "force": (8.0, "lb/s"), "surface": (1.0, "deg/s")},
}
TABLE_7_3 = {
    "column": {"position": (5.0, "in"), "force": (50.0, "lb"), "surface": (10.0, "deg")},
    "wheel": {"position": (50.0, "deg"), "force": (20.0, "lb"), "surface": (10.0, "deg")},
    "pedals": {"position": (2.5, "in"), "force": (40.0, "lb"), "surface": (5.0, "deg")},
}
INJECTIONS = ("position", "force", "surface")
TRIM_MODES = ("rate", "proportional")
GEARING_FROM = ("position", "force")


@dataclass(frozen=True)
class FeelAxisParams:
    """One feel axis, SI (N, m or rad, rad/s). Fields may be arrays along a trailing axis (:func:`.servo.stack`)."""

    name: Any
    gradient: Any  # K [N/m or N/rad]
    breakout: Any  # B [N]
    hysteresis: Any  # H [N], half-width of the friction band
    split_hysteresis: Any  # S [N]
    deadband: Any  # D [m or rad], half-width of the free play
    natural_frequency: Any  # omega_n [rad/s]; 0: no dynamics
    damping_ratio: Any  # zeta [1]
    max_force: Any  # [N]
    max_displacement: Any  # [m or rad]
    gearing_from_force: Any  # bool: model control from force (else from position)
    gearing: Any  # [rad/m, rad/rad or rad/N]
    bobweight_force_per_g: Any = 0.0  # W_bw [N per g of incremental load factor]
    bobweight_arm: Any = 0.0  # l_bw [m], + ahead of the model c.g.
    boost: Any = False  # bool: boosted-control emulation on
    boost_time_constant: Any = 0.0  # [s]
    boost_rate_limit: Any = math.inf  # [rad/s] of model control
    trim_proportional: Any = False  # bool: proportional trim (else rate trim)
    trim_injection: Any = 2  # index into INJECTIONS
    trim_rate: Any = 0.0  # [m/s, N/s or rad/s]
    trim_authority: Any = 0.0  # [m, N or rad]


def _static_bounds(f, k, b, h, s, d):
    """(U^-1(F), L^-1(F)): the positions between which force ``f`` holds the control (docs/servo_feel_safety.md)."""
    up = np.where(f > b + h + s, d + (f - b - h - s) / k, np.where(f > h - b, 0.0, -d + (f + b - h) / k))
    lo = np.where(f < -b - h - s, -d + (f + b + h + s) / k, np.where(f < b - h, 0.0, d + (f - b + h) / k))
    return up, lo


class FeelAxis:
    """One feel-system axis (or a bank of axes): force in, controller position and model control out.

    Order of effects: see the module docstring. ``step`` returns a dict of arrays: ``position``, ``rate``,
    ``force`` (the sensed pilot force), ``trim``, ``saturated`` and ``model_control`` [rad].
    """

    def __init__(self, params: FeelAxisParams, *, batch_shape: tuple[int, ...] = ()):
        self.params = params
        self.shape = tuple(batch_shape) + np.shape(params.gradient)
        self._cache: dict[float, tuple] = {}
        self.reset()

    def reset(self, position=0.0, trim=0.0, neutral=0.0) -> None:
        """Controller at ``position`` [m or rad] at rest, trim at ``trim``, model control ``neutral`` [rad] at
        zero displacement (the model's trim deflection, if the model computer wants absolute controls)."""
        pos = np.broadcast_to(np.asarray(position, dtype=float), self.shape)
        self.static_position = pos.copy()  # output of the static map, before position trim
        self.position = pos.copy()
        self.rate = np.zeros(self.shape)
        self.trim = np.broadcast_to(np.asarray(trim, dtype=float), self.shape).copy()
        self.neutral = np.broadcast_to(np.asarray(neutral, dtype=float), self.shape).copy()
        self._command_prev = pos.copy()
        p = self.params
        rest = np.where(p.gearing_from_force, 0.0, p.gearing * pos)
        self.boost_state = self.neutral - rest - np.where(np.asarray(p.trim_injection) == 2, self.trim, 0.0)

    def _matrices(self, h: float):
        m = self._cache.get(h)
        if m is None:
            wn = np.where(np.asarray(self.params.natural_frequency) > 0, self.params.natural_frequency, 1.0)
            m = second_order_foh(wn, self.params.damping_ratio, h)
            self._cache[h] = m
        return m

    def step(self, dt: float, force, bobweight_force=0.0, gradient_factor=1.0, trim_switch=0.0) -> dict[str, Any]:
        """One frame of ``dt`` [s]: pilot ``force`` [N], ``bobweight_force`` [N], gradient factor [1], trim
        switch [-1, 1] (NaN: released)."""
        p = self.params
        f_in = np.broadcast_to(np.asarray(force, dtype=float), self.shape)
        f_bw = np.broadcast_to(np.asarray(bobweight_force, dtype=float), self.shape)
        ok = np.isfinite(f_in) & np.isfinite(f_bw)
        f_in, f_bw = np.where(ok, f_in, 0.0), np.where(ok, f_bw, 0.0)
        # 1. force sensor
        f_p = np.clip(f_in, -p.max_force, p.max_force)
        force_sat = np.abs(f_in) > p.max_force
        # 2. trim
        sw = np.clip(np.nan_to_num(np.asarray(trim_switch, dtype=float), nan=0.0), -1.0, 1.0)
        trim = np.where(
            p.trim_proportional,
            sw * p.trim_authority,
            np.clip(self.trim + sw * p.trim_rate * dt, -p.trim_authority, p.trim_authority),
        )
        inj = np.asarray(p.trim_injection)
        # 3. force loop
        f_t = f_p + f_bw + np.where(inj == 1, trim, 0.0)
        # 4. scheduled gradient
        k = p.gradient * np.asarray(gradient_factor, dtype=float)
        # 5. static map
        up, lo = _static_bounds(f_t, k, p.breakout, p.hysteresis, p.split_hysteresis, p.deadband)
        x_s = np.clip(self.static_position, up, lo)
        # 6. position trim, displacement limit
        x_c = np.clip(x_s + np.where(inj == 0, trim, 0.0), -p.max_displacement, p.max_displacement)
        # 7. dynamics
        phi, gam, lam = self._matrices(dt)
        x0, v0, u0 = self.position, self.rate, self._command_prev
        dyn = np.asarray(p.natural_frequency) > 0
        x = np.where(dyn, phi[..., 0, 0] * x0 + phi[..., 0, 1] * v0 + gam[..., 0] * u0 + lam[..., 0] * (x_c - u0), x_c)
        v = np.where(dyn, phi[..., 1, 0] * x0 + phi[..., 1, 1] * v0 + gam[..., 1] * u0 + lam[..., 1] * (x_c - u0), 0.0)
        v = np.where(~dyn, (x_c - x0) / dt, v)
        x_lim = np.clip(x, -p.max_displacement, p.max_displacement)
        v = np.where(x_lim != x, 0.0, v)
        x = x_lim
        disp_sat = np.abs(x) >= p.max_displacement * (1.0 - 1e-9)
        # 8. gearing
        f_eff = np.sign(f_t) * np.maximum(np.abs(f_t) - p.breakout, 0.0)
        cockpit = np.where(p.gearing_from_force, f_eff, x)
        delta = self.neutral - p.gearing * cockpit - np.where(inj == 2, trim, 0.0)
        # 9. boosted-control emulation
        tau = np.asarray(p.boost_time_constant, dtype=float)
        lag = np.where(tau > 0, 1.0 - np.exp(-dt / np.where(tau > 0, tau, 1.0)), 1.0)
        rate_cap = np.asarray(p.boost_rate_limit, dtype=float) * dt
        boosted = self.boost_state + np.clip((delta - self.boost_state) * lag, -rate_cap, rate_cap)
        delta = np.where(p.boost, boosted, delta)
        # commit the state where the input was good
        self.static_position = np.where(ok, x_s, self.static_position)
        self.position = np.where(ok, x, self.position)
        self.rate = np.where(ok, v, self.rate)
        self.trim = np.where(ok, trim, self.trim)
        self._command_prev = np.where(ok, x_c, self._command_prev)
        self.boost_state = np.where(ok, delta, self.boost_state)
        nan = np.nan
        return {
            "position": np.where(ok, x, nan),
            "rate": np.where(ok, v, nan),
            "force": np.where(ok, f_p, nan),
            "trim": self.trim.copy(),
            "saturated": force_sat | disp_sat,
            "model_control": np.where(ok, delta, nan),
        }


# ---------------------------------------------------------------------------------------------------------
# Configuration
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GradientSchedule:
    """Force-gradient factor as a piecewise-linear function of a model-state field (AircraftState)."""

    signal: str  # AircraftState field of the model, e.g. "dynamic_pressure"
    breakpoints: np.ndarray  # [SI unit of the field], increasing
    factors: np.ndarray  # [1]

    def factor(self, value):
        return np.interp(value, self.breakpoints, self.factors)


@dataclass(frozen=True)
class FeelConfig:
    axes: dict[str, FeelAxisParams]
    schedules: dict[str, GradientSchedule | None]
    file: str = "<config>"


def _table_quantity(sec: Section, axis: str, name: str, dimension: str, key: str | None = None) -> float:
    lo, hi, unit = TABLE_7_1[axis][name]
    return sec.si(key or name, dimension, bounds=(lo, hi), bounds_unit=unit)


def _axis_dims(axis: str) -> dict[str, str]:
    angular = axis == "wheel"
    return {
        "gradient": "force_per_angle" if angular else "force_gradient",
        "breakout": "force",
        "hysteresis": "force",
        "split_hysteresis": "force",
        "deadband": "angle" if angular else "length",
        "natural_frequency": "angular_rate",
        "damping_ratio": "dimensionless",
        "max_force": "force",
        "max_displacement": "angle" if angular else "length",
        "gearing_force": "gearing_force",
        "gearing_position": "gearing_angle" if angular else "gearing_position",
    }


def _trim_dims(axis: str, injection: str) -> tuple[str, str]:
    if injection == "force":
        return "rate_of_force", "force"
    if injection == "surface" or axis == "wheel":
        return "angular_rate", "angle"
    return "rate_of_length", "length"


def _read_axis(sec: Section, axis: str) -> tuple[FeelAxisParams, GradientSchedule | None]:
    dims = _axis_dims(axis)
    v = {n: _table_quantity(sec, axis, n, dims[n]) for n in list(dims)[:9]}
    for n in ("gradient", "max_force", "max_displacement"):
        if v[n] <= 0.0:
            raise sec.error(n, v[n], "a positive value (Table 7.1)")
    g = sec.section("gearing")
    source = g.choice("from", GEARING_FROM)
    gearing = {
        "force": _table_quantity(g, axis, "gearing_force", dims["gearing_force"], "force"),
        "position": _table_quantity(g, axis, "gearing_position", dims["gearing_position"], "position"),
    }
    kw: dict[str, Any] = {"gearing_from_force": source == "force", "gearing": gearing[source]}
    if sec.has("bobweight"):
        b = sec.section("bobweight")
        if axis != "column":
            raise sec.error("bobweight", "...", "a bobweight on the column only (normal and pitch acceleration)")
        kw["bobweight_force_per_g"] = b.si("force_per_g", "force")
        kw["bobweight_arm"] = b.si("arm", "length")
    if sec.has("boost"):
        b = sec.section("boost")
        kw["boost"] = b.flag("enabled")
        kw["boost_time_constant"] = b.si("time_constant", "time", bounds=(0.0, None))
        kw["boost_rate_limit"] = b.si("rate_limit", "angular_rate", bounds=(0.0, None))
        if kw["boost"] and kw["boost_rate_limit"] <= 0.0:
            raise b.error("rate_limit", kw["boost_rate_limit"], "a positive rate when the boost is enabled")
    t = sec.section("trim")
    mode, injection = t.choice("mode", TRIM_MODES), t.choice("injection", INJECTIONS)
    rate_dim, auth_dim = _trim_dims(axis, injection)
    rmax, runit = TABLE_7_2[axis][injection]
    amax, aunit = TABLE_7_3[axis][injection]
    kw["trim_proportional"] = mode == "proportional"
    kw["trim_injection"] = INJECTIONS.index(injection)
    kw["trim_rate"] = t.si("rate", rate_dim, bounds=(0.0, rmax), bounds_unit=runit)
    kw["trim_authority"] = t.si("authority", auth_dim, bounds=(0.0, amax), bounds_unit=aunit)
    schedule = None
    if sec.has("gradient_schedule") and sec.raw("gradient_schedule", required=False) is not None:
        schedule = _read_schedule(sec.section("gradient_schedule"), axis, v["gradient"])
    else:
        sec.skip("gradient_schedule")
    return FeelAxisParams(name=axis, **v, **kw), schedule


def _read_schedule(s: Section, axis: str, gradient: float) -> GradientSchedule:
    fields = {f.name: f for f in msgdef.load("AircraftState").fields}
    signal = s.text("signal")
    if signal not in fields or fields[signal].type != "float64":
        known = sorted(n for n, f in fields.items() if f.type == "float64")
        raise s.error("signal", signal, f"a float field of the model state (AircraftState): {known}")
    unit = fields[signal].unit or "1"
    try:
        dim = units.dimension(unit)
    except KeyError:
        raise s.error("signal", signal, "a model-state field with a known unit") from None
    bps = np.array(s.array("breakpoints", dim))
    factors = np.array(s.array("factors", "dimensionless", length=len(bps)))
    if len(bps) < 1 or np.any(np.diff(bps) <= 0.0):
        raise s.error("breakpoints", bps.tolist(), "strictly increasing breakpoints")
    lo, hi, gunit = TABLE_7_1[axis]["gradient"]
    g = units.from_si(gradient * factors, gunit)
    if np.any(g < lo - 1e-9) or np.any(g > hi + 1e-9) or np.any(factors <= 0):
        raise s.error(
            "factors", factors.tolist(), f"factors keeping the gradient in [{lo:g}, {hi:g}] {gunit} (Table 7.1)"
        )
    return GradientSchedule(signal, bps, factors)


def load_config(path: str | Path = "feel.yaml") -> FeelConfig:
    """Read ``config/feel.yaml``; a value outside Table 7.1 (or 7.2, 7.3) raises a one-line ConfigError."""
    sec = Section.open(path)
    sec.skip("notes")
    axes, schedules = {}, {}
    for axis in AXES:
        axes[axis], schedules[axis] = _read_axis(sec.section(axis), axis)
    sec.finish()
    return FeelConfig(axes, schedules, sec.file)


# ---------------------------------------------------------------------------------------------------------
# The block
# ---------------------------------------------------------------------------------------------------------
class FeelSystem:
    """The feel system of the evaluation cockpit: ``PilotForces`` in, ``CockpitControls`` and ``ModelControls`` out.

    ``step(dt, pilot, model_state)`` uses the model's state of frame k-1 (docs/architecture.md step 2) for
    the bobweight and the gradient schedules; ``None`` (the first frame, or no model) means no bobweight and
    the last schedule factors. The throttle lever passes through (NaN holds the last value).
    """

    def __init__(self, config: FeelConfig | str | Path | None = None, *, batch_shape: tuple[int, ...] = ()):
        self.config = config if isinstance(config, FeelConfig) else load_config(config or "feel.yaml")
        self.batch_shape = tuple(batch_shape)
        self.bank = FeelAxis(stack([self.config.axes[a] for a in AXES]), batch_shape=self.batch_shape)
        self.reset()

    def reset(
        self,
        *,
        positions: Mapping[str, Any] | None = None,
        trim: Mapping[str, Any] | None = None,
        neutral: Any = None,
        throttle_lever=math.nan,
    ) -> None:
        """Controls at ``positions`` (axis -> value, default neutral), trims at ``trim`` (axis -> value, in
        the unit of the axis' trim injection), model controls at ``neutral`` for zero displacement (a
        ModelControls record or a mapping elevator/aileron/rudder -> rad), the throttle lever [rad]."""

        def per_axis(m, key_of):
            vals = [0.0 if m is None else _lookup(m, key_of(a)) for a in AXES]
            return np.stack([np.broadcast_to(np.asarray(v, float), self.batch_shape) for v in vals], axis=-1)

        self.bank.reset(per_axis(positions, str), per_axis(trim, str), per_axis(neutral, SURFACE.get))
        self.throttle_lever = np.broadcast_to(np.asarray(throttle_lever, dtype=float), self.batch_shape).copy()
        self.factors = np.ones(self.batch_shape + (len(AXES),))

    def _model_inputs(self, model_state) -> tuple[np.ndarray, np.ndarray]:
        col = self.config.axes["column"]
        bob = np.zeros(self.batch_shape + (len(AXES),))
        if model_state is not None:
            dn = -np.asarray(model_state.n_z, dtype=float) - 1.0
            qdot = np.asarray(model_state.q_dot, dtype=float)
            bob[..., 0] = -col.bobweight_force_per_g * (dn + col.bobweight_arm * qdot / units.G0)
            for i, a in enumerate(AXES):
                sched = self.config.schedules[a]
                if sched is not None:
                    value = np.asarray(getattr(model_state, sched.signal), dtype=float)
                    self.factors[..., i] = np.where(np.isfinite(value), sched.factor(value), self.factors[..., i])
        return bob, self.factors

    def step(self, dt: float, pilot, model_state=None) -> tuple[Any, Any]:
        """One frame: ``pilot`` is the PilotForces record of frame k, ``model_state`` the model's
        AircraftState of frame k-1 (or None). Returns (CockpitControls, ModelControls) of frame k."""
        if not dt > 0.0:
            raise ValueError(f"dt must be positive, got {dt!r}")
        forces = np.stack(
            [np.broadcast_to(np.asarray(getattr(pilot, f"{PREFIX[a]}_force"), float), self.batch_shape) for a in AXES],
            axis=-1,
        )
        switches = np.stack(
            [
                np.broadcast_to(np.asarray(getattr(pilot, n), float), self.batch_shape)
                for n in ("pitch_trim", "roll_trim", "yaw_trim")
            ],
            axis=-1,
        )
        bob, factors = self._model_inputs(model_state)
        out = self.bank.step(dt, forces, bob, factors, switches)
        lever = np.asarray(pilot.throttle_lever, dtype=float)
        self.throttle_lever = np.where(np.isfinite(lever), lever, self.throttle_lever)
        cockpit = CockpitControls(frame=pilot.frame, stamp=pilot.stamp)
        model = ModelControls(frame=pilot.frame, stamp=pilot.stamp, source="feel_system")
        for i, a in enumerate(AXES):
            pre = PREFIX[a]
            setattr(cockpit, f"{pre}_position", record_value(out["position"][..., i]))
            setattr(cockpit, f"{pre}_rate", record_value(out["rate"][..., i]))
            setattr(cockpit, f"{pre}_force", record_value(out["force"][..., i]))
            setattr(cockpit, f"{pre}_trim", record_value(out["trim"][..., i]))
            setattr(cockpit, f"{pre}_saturated", record_value(out["saturated"][..., i]))
            setattr(model, SURFACE[a], record_value(out["model_control"][..., i]))
        cockpit.throttle_lever = record_value(self.throttle_lever)
        model.throttle = record_value(self.throttle_lever)
        return cockpit, model


def _lookup(m, key):
    if isinstance(m, Mapping):
        return m.get(key, 0.0)
    v = getattr(m, key, 0.0)
    return 0.0 if v is None or (isinstance(v, float) and math.isnan(v)) else v


__all__ = [
    "AXES",
    "TABLE_7_1",
    "TABLE_7_2",
    "TABLE_7_3",
    "ConfigError",
    "FeelAxis",
    "FeelAxisParams",
    "FeelConfig",
    "FeelSystem",
    "GradientSchedule",
    "load_config",
]
