"""The gust estimator of the TIFS (report Section 6.1, Fig. 6.1): gust = compensated vane minus inertial.

The vane and pitot signals are compensated for position error and angular rates (the exact inverse of the
vane kinematics of core/blocks/sensors.py), the inertial angles come from the TIFS state's inertial velocity, and
alpha_g, beta_g, V_g and (u_g, v_g, w_g) are their differences, with no small-angle assumption. q_g and r_g
come from the frozen-field hypothesis or are NaN; p_g is NaN. Every output passes a first-order lag (6.4 Hz
by default, Section 6.3). The modes (Section 2.5) choose alleviation and the model's gust input.

Design notes (the compensation equations, observability, filter, modes): docs/turbulence_and_gust_estimation.md.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..contract import signals, units
from ..contract.config import Section
from ..contract.values import scalar_or_array
from ..physics.turbulence_model import COMPONENTS, air_angles
from .sensors import SensorSettings, Vane, cross, load_sensor_settings
from .turbulence import FirstOrderLag

MODES = ("alleviate_only", "alleviate_measured_to_model", "alleviate_canned_to_model", "smooth_air")
MODEL_GUST_SOURCE = {
    "alleviate_only": "none",
    "alleviate_measured_to_model": "measured",
    "alleviate_canned_to_model": "canned",
    "smooth_air": "none",
}
ALLEVIATION = {"alleviate_only": True, "alleviate_measured_to_model": True, "alleviate_canned_to_model": True}
RATE_GUST_METHODS = ("frozen_field", "unobservable")
GUST_FIELDS = ("alpha_g", "beta_g", "airspeed_g", *(f"{c}_g" for c in COMPONENTS))


def mode_for(model_source: str, *, alleviate: bool = True) -> str:
    """The mode that feeds the model ``model_source`` (measured | canned | none), e.g. from a scenario."""
    if not alleviate:
        if model_source != "none":
            raise ValueError(f"model gust source {model_source!r} without alleviation is not a mode of Section 2.5")
        return "smooth_air"
    for mode, src in MODEL_GUST_SOURCE.items():
        if src == model_source and mode != "smooth_air":
            return mode
    raise ValueError(f"model gust source {model_source!r}: expected one of ['measured', 'canned', 'none']")


@dataclass(frozen=True)
class GustEstimatorSettings:
    """config/gust_estimator.yaml, with the vane geometry of config/sensors.yaml (one source of truth)."""

    alpha_vane: Vane
    beta_vane: Vane
    pitot_position: tuple[float, float, float]
    mode: str = "alleviate_only"
    filter_hz: float | None = 6.4
    rate_gusts: str = "frozen_field"
    wingspan: float = 105.3 * units.FT

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"gust estimator mode {self.mode!r}: expected one of {list(MODES)}")
        if self.rate_gusts not in RATE_GUST_METHODS:
            raise ValueError(f"rate_gusts {self.rate_gusts!r}: expected one of {list(RATE_GUST_METHODS)}")

    @classmethod
    def from_sensors(cls, sensors: SensorSettings, **kw: Any) -> GustEstimatorSettings:
        return cls(sensors.alpha_vane, sensors.beta_vane, sensors.pitot_position, **kw)


def load_gust_estimator_settings(
    path: str = "gust_estimator.yaml", sensors: str = "sensors.yaml"
) -> GustEstimatorSettings:
    """Read the estimator's config and the vane geometry; a bad value raises a one-line ConfigError."""
    top = Section.open(path)
    mode = top.choice("mode", MODES)
    filt = top.section("filter")
    corner = filt.si("corner", "frequency", bounds=(0.01, 1000.0), bounds_unit="Hz")
    corner = corner if filt.flag("enabled") else None
    rates = top.section("rate_gusts")
    method = rates.choice("method", RATE_GUST_METHODS)
    span = rates.si("wingspan", "length", bounds=(1.0, 200.0), bounds_unit="m")
    top.finish()
    return GustEstimatorSettings.from_sensors(
        load_sensor_settings(sensors), mode=mode, filter_hz=corner, rate_gusts=method, wingspan=span
    )


class GustEstimator:
    """``step(dt, tifs: AircraftState, air: AirData) -> GustEstimate`` (docs/architecture.md, step 3).

    Order of effects: (1) remove the vanes' local-flow calibration; (2) solve the vane and pitot kinematics
    for the air-relative velocity at the c.g. with the gyro rates (docs/turbulence_and_gust_estimation.md);
    (3) inertial angles and speed from (u, v, w); (4) gust = total minus inertial, air-mass velocity = V_I - V_T;
    (5) q_g, r_g by the frozen-field method (or NaN), p_g NaN; (6) first-order output filter. A non-finite input gives
    NaN in the components it feeds, and ``valid`` is False for that frame; nothing raises.
    """

    def __init__(self, settings: GustEstimatorSettings):
        self.settings = settings
        s = settings
        self._filter = FirstOrderLag(corner_hz=s.filter_hz) if s.filter_hz else None
        self._lag_q = FirstOrderLag(tau=1.0)
        self._lag_r = FirstOrderLag(tau=1.0)
        rate_ok = s.rate_gusts == "frozen_field"
        self.observable = frozenset(f for f in GUST_FIELDS if f != "p_g" and (rate_ok or f not in ("q_g", "r_g")))
        self.reset()

    @classmethod
    def from_config(cls, path: str = "gust_estimator.yaml", sensors: str = "sensors.yaml") -> GustEstimator:
        return cls(load_gust_estimator_settings(path, sensors))

    @property
    def mode(self) -> str:
        return self.settings.mode

    def reset(self) -> None:
        for f in (self._filter, self._lag_q, self._lag_r):
            if f is not None:
                f.reset()
        self.valid = True

    def air_velocity(self, tifs: Any, air: Any) -> tuple[Any, Any, Any]:
        """Steps (1) and (2): the air-relative velocity (u_T, v_T, w_T) [m/s] at the c.g., body axes."""
        s = self.settings
        omega = (tifs.p, tifs.q, tifs.r)
        tan_a = np.tan((np.asarray(air.alpha_vane, float) - s.alpha_vane.bias) / s.alpha_vane.gain)
        tan_b = np.tan((np.asarray(air.beta_vane, float) - s.beta_vane.bias) / s.beta_vane.gain)
        ca = cross(omega, s.alpha_vane.position)
        cb = cross(omega, s.beta_vane.position)
        cp = cross(omega, s.pitot_position)
        # pitot components as k_i U + m_i
        k = (np.ones_like(tan_a), tan_b, tan_a)
        m = (cp[0], tan_b * cb[0] - cb[1] + cp[1], tan_a * ca[0] - ca[2] + cp[2])
        kk = sum(x * x for x in k)
        km = sum(x * y for x, y in zip(k, m, strict=True))
        mm = sum(y * y for y in m)
        vp = np.asarray(air.true_airspeed, float)
        disc = km * km - kk * (mm - vp * vp)
        U = (-km + np.sqrt(np.where(disc >= 0.0, disc, np.nan))) / kk
        w_t = tan_a * (U + ca[0]) - ca[2]
        v_t = tan_b * (U + cb[0]) - cb[1]
        return U, v_t, w_t

    def step(self, dt: float, tifs: Any, air: Any) -> Any:
        """The measured gust of this frame (source MEASURED), filtered."""
        s = self.settings
        with np.errstate(invalid="ignore", divide="ignore"):
            v_air = self.air_velocity(tifs, air)
            v_i = tuple(np.asarray(getattr(tifs, c), float) for c in ("u", "v", "w"))
            speed_t, alpha_t, beta_t = air_angles(*v_air)
            speed_i, alpha_i, beta_i = air_angles(*v_i)
            wind = tuple(a - b for a, b in zip(v_i, v_air, strict=True))
            out = {
                "alpha_g": np.asarray(alpha_t) - alpha_i,
                "beta_g": np.asarray(beta_t) - beta_i,
                "airspeed_g": np.asarray(speed_t) - speed_i,
                "u_g": wind[0],
                "v_g": wind[1],
                "w_g": wind[2],
            }
            nan = np.full(np.shape(out["alpha_g"]), np.nan)
            out["p_g"] = nan
            if s.rate_gusts == "frozen_field":
                V = np.asarray(speed_t)
                tau_q = 4.0 * s.wingspan / (math.pi * V)
                tau_r = 3.0 * s.wingspan / (math.pi * V)
                # (s/V)/(1 + tau s) = (1 - 1/(1 + tau s)) / (V tau): no explicit differentiation
                out["q_g"] = (wind[2] - self._lag_q.step(dt, wind[2], tau=tau_q)) / (V * tau_q)
                out["r_g"] = -(wind[1] - self._lag_r.step(dt, wind[1], tau=tau_r)) / (V * tau_r)
            else:
                out["q_g"] = out["r_g"] = nan
            raw = np.stack(np.broadcast_arrays(*(np.asarray(out[f], float) for f in GUST_FIELDS)), axis=-1)
            self.valid = bool(np.all(np.isfinite(raw[..., [GUST_FIELDS.index(f) for f in self.observable]])))
            filtered = self._filter.step(dt, raw) if self._filter is not None else raw
        values = {f: scalar_or_array(np.asarray(filtered)[..., i]) for i, f in enumerate(GUST_FIELDS)}
        return signals.GustEstimate(
            stamp=tifs.stamp, frame=tifs.frame, source=signals.GustEstimate.SOURCE_MEASURED, **values
        )


# -- what the model and the alleviation receive ------------------------------------------------------------


@dataclass(frozen=True)
class GustInputs:
    """The gust the gust-compensation gains act on (``alleviation``) and the model computer's gust input."""

    alleviation: Any
    model: Any


def _zero_like(record: Any) -> Any:
    shape = np.shape(record.alpha_g)
    zero = 0.0 if shape == () else np.zeros(shape)
    return signals.GustEstimate(
        stamp=record.stamp,
        frame=record.frame,
        source=signals.GustEstimate.SOURCE_NONE,
        **dict.fromkeys(GUST_FIELDS, zero),
    )


def _unobservable_to_zero(record: Any, observable: frozenset | None) -> Any:
    """A component the sensors cannot observe contributes nothing; NaN in an observable one stays NaN
    (a failed vane must reach the safety trip, not vanish)."""
    if observable is None:
        return record
    changes = {}
    for f in GUST_FIELDS:
        if f not in observable:
            value = getattr(record, f)
            changes[f] = (
                np.where(np.isnan(value), 0.0, value) if np.ndim(value) else (0.0 if math.isnan(value) else value)
            )
    return dataclasses.replace(record, **changes)


def select_gust_inputs(
    mode: str, measured: Any, canned: Any = None, *, observable: frozenset | None = None
) -> GustInputs:
    """Route the measured and canned gust per the experimenter's mode (table in docs/turbulence_and_gust_estimation.md).

    ``observable``: the estimator's :attr:`GustEstimator.observable`; unobservable components of the measured
    gust become zero. ``canned`` is required in ``alleviate_canned_to_model``.
    """
    if mode not in MODES:
        raise ValueError(f"gust mode {mode!r}: expected one of {list(MODES)}")
    measured_in = _unobservable_to_zero(measured, observable)
    alleviation = measured_in if ALLEVIATION.get(mode, False) else _zero_like(measured)
    source = MODEL_GUST_SOURCE[mode]
    if source == "measured":
        model = measured_in
    elif source == "canned":
        if canned is None:
            raise ValueError(f"mode {mode!r} needs the canned gust record")
        model = canned
    else:
        model = _zero_like(measured)
    return GustInputs(alleviation, model)


def model_gust_input(mode: str, measured: Any, canned: Any = None, *, observable: frozenset | None = None) -> Any:
    """The model computer's gust input in ``mode`` (the patch panel's model_gust, Section 2.5)."""
    return select_gust_inputs(mode, measured, canned, observable=observable).model
