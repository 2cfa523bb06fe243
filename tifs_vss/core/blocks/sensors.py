"""The TIFS air-data sensors as the airframe produces them: flow vanes on the nose boom and the pitot-static
system with its air-data computer (report Sections 2.5, 5.3, 6.1; the atmosphere is core/physics/atmosphere.py).

Vane angles from the exact rigid-body flow at the probe, v_probe = V_T + omega_T x r, with a local-flow
calibration (Section 6.1's "position error"); pitot and static pressures of the local flow, and the air-data
computer's inversion to h_p, q_c, Mach, CAS, IAS, TAS and EAS. Everything broadcasts over an ensemble.
Design notes (the kinematics, equations (1) to (3), the pressures): docs/turbulence_and_gust_estimation.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import linalg

from ..contract import signals
from ..contract.config import Section
from ..contract.values import scalar_or_array
from ..physics import atmosphere
from ..physics.turbulence_model import body_velocity
from . import streams
from .streams import MemberSeeds

BLOCK_ID_AIR_DATA = 43  # random-stream id, numpy.random.default_rng([scenario_seed, block_id])
CHANNELS = ("alpha_vane", "beta_vane", "static_pressure", "total_pressure")


# -- settings ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Vane:
    """A flow vane: position [m] from the c.g. (body FRD), local-flow calibration and rms white noise [rad]."""

    position: tuple[float, float, float]
    gain: float = 1.0
    bias: float = 0.0
    noise: float = 0.0

    def __post_init__(self):
        if len(self.position) != 3 or not all(math.isfinite(c) for c in self.position):
            raise ValueError(f"vane position {self.position!r}: expected three finite coordinates [m]")
        if not (self.gain > 0.0 and math.isfinite(self.gain)):
            raise ValueError(f"vane gain {self.gain!r}: expected a finite value > 0")


@dataclass(frozen=True)
class SensorSettings:
    """The air-data sensor set (config/sensors.yaml). SI units."""

    alpha_vane: Vane
    beta_vane: Vane
    pitot_position: tuple[float, float, float]
    vane_dynamics: bool = False
    vane_natural_frequency: float = 2.0 * math.pi * 12.0  # [rad/s]
    vane_damping: float = 0.3
    static_position_error: float = 0.0  # k = (p_s,measured - p_s) / q_c
    position_error_correction: bool = True
    static_pressure_noise: float = 0.0  # [Pa] rms
    total_pressure_noise: float = 0.0  # [Pa] rms
    source: dict = field(default_factory=dict, compare=False)


def _position(sec: Section, name: str) -> tuple[float, float, float]:
    p = sec.section(name)
    return tuple(p.si(axis, "length") for axis in ("x", "y", "z"))


def _vane(sec: Section) -> Vane:
    return Vane(
        position=_position(sec, "position"),
        gain=sec.number("gain", bounds=(0.1, 10.0)),
        bias=sec.si("bias", "angle"),
        noise=sec.si("noise", "angle", bounds=(0.0, None)),
    )


def load_sensor_settings(path: str = "sensors.yaml") -> SensorSettings:
    """Read config/sensors.yaml; a bad value raises ConfigError naming file, key, value and range."""
    top = Section.open(path)
    alpha = _vane(top.section("alpha_vane"))
    beta = _vane(top.section("beta_vane"))
    dyn = top.section("vane_dynamics")
    ps = top.section("pitot_static")
    settings = SensorSettings(
        alpha_vane=alpha,
        beta_vane=beta,
        vane_dynamics=dyn.flag("enabled"),
        vane_natural_frequency=2.0 * math.pi * dyn.si("natural_frequency", "frequency", bounds=(0.1, None)),
        vane_damping=dyn.number("damping", bounds=(0.01, 5.0)),
        pitot_position=_position(ps, "pitot_position"),
        static_position_error=ps.number("static_position_error", bounds=(-0.5, 0.5)),
        position_error_correction=ps.flag("position_error_correction"),
        static_pressure_noise=ps.si("static_pressure_noise", "pressure", bounds=(0.0, None)),
        total_pressure_noise=ps.si("total_pressure_noise", "pressure", bounds=(0.0, None)),
        source={"file": str(top.file)},
    )
    top.finish()
    return settings


# -- kinematics --------------------------------------------------------------------------------------------


def cross(omega: Sequence[Any], r: Sequence[float]) -> tuple[Any, Any, Any]:
    """omega x r, componentwise (omega components may be ensemble arrays)."""
    p, q, rr = (np.asarray(c, dtype=float) for c in omega)
    x, y, z = (float(c) for c in r)
    return q * z - rr * y, rr * x - p * z, p * y - q * x


def probe_velocity(v_air: Sequence[Any], omega_air: Sequence[Any], r: Sequence[float]) -> tuple[Any, Any, Any]:
    """Eq. (2): air-relative velocity [m/s] of a probe at body position ``r`` [m]: V_T + omega_T x r."""
    c = cross(omega_air, r)
    return tuple(np.asarray(v, dtype=float) + ci for v, ci in zip(v_air, c, strict=True))


def vane_angles(u: Any, v: Any, w: Any) -> tuple[Any, Any]:
    """Eq. (3): flow angles [rad] an alpha vane (hinge along y) and a beta vane (hinge along z) align with."""
    u, v, w = (np.asarray(x, dtype=float) for x in (u, v, w))
    return np.arctan2(w, u), np.arctan2(v, u)


class SecondOrderLag:
    """omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2), exact for an input held over each step (ZOH).

    The output at step k is the response at t_k to the inputs held over the previous steps; the first step
    after :meth:`reset` starts at rest at its input.
    """

    def __init__(self, omega_n: float, zeta: float):
        if not (omega_n > 0.0 and zeta > 0.0):
            raise ValueError(f"second-order lag: omega_n = {omega_n!r} rad/s and zeta = {zeta!r} must be > 0")
        self.omega_n, self.zeta = float(omega_n), float(zeta)
        self._dt = None
        self.reset()

    def reset(self) -> None:
        self._x = None

    def _discretize(self, dt: float) -> None:
        wn, z = self.omega_n, self.zeta
        M = np.zeros((3, 3))
        M[:2, :2] = [[0.0, 1.0], [-(wn**2), -2.0 * z * wn]]
        M[1, 2] = wn**2
        E = linalg.expm(M * dt)
        self._Phi, self._Gamma, self._dt = E[:2, :2], E[:2, 2], dt

    def step(self, dt: float, u: Any) -> Any:
        u = np.asarray(u, dtype=float)
        if self._dt != dt:
            self._discretize(dt)
        if self._x is None:
            self._x = np.stack([u, np.zeros_like(u)], axis=-1)
        y = self._x[..., 0].copy()
        self._x = self._x @ self._Phi.T + u[..., None] * self._Gamma
        return y


# -- the sensor block --------------------------------------------------------------------------------------


class AirDataSensors:
    """Vanes and pitot-static system of the TIFS: ``step(dt, true_state, gust=None) -> AirData``.

    Order of effects (equations of docs/turbulence_and_gust_estimation.md): (1) local air velocity at each
    probe, eq. (2) with the true gust's rate terms (or eq. (1) with ``wind_at``); (2) vane angles, eq. (3);
    (3) local-flow calibration (gain, bias); (4) vane dynamics (second order, if enabled); (5) vane noise; (6)
    stuck failures hold the last output; (7) true pressures at the probes, static position error, pressure
    noise, stuck failures; (8) the air-data computer. Noise is off by default and seeded
    (``default_rng([seed, BLOCK_ID_AIR_DATA])``). Non-finite inputs give NaN outputs, never an exception.
    """

    def __init__(self, settings: SensorSettings, *, seed: Any = 0, ensemble: int | None = None):
        self.settings = settings
        self.shape: tuple = () if ensemble is None else (int(ensemble),)
        self._seed = seed
        s = settings
        self._dyn = (
            [SecondOrderLag(s.vane_natural_frequency, s.vane_damping) for _ in range(2)] if s.vane_dynamics else None
        )
        self._stuck: set[str] = set()
        self.reset()

    @classmethod
    def from_config(cls, path: str = "sensors.yaml", *, seed: Any = 0, ensemble: int | None = None) -> AirDataSensors:
        return cls(load_sensor_settings(path), seed=seed, ensemble=ensemble)

    def reset(self) -> None:
        seed = self._seed if isinstance(self._seed, (list, tuple, MemberSeeds)) else [self._seed, BLOCK_ID_AIR_DATA]
        self.rng = streams.generator(seed)
        if self._dyn:
            for f in self._dyn:
                f.reset()
        self._last: dict[str, Any] = {}

    def fail_stuck(self, channel: str, stuck: bool = True) -> None:
        """Freeze a channel (one of CHANNELS) at its last output, or release it."""
        if channel not in CHANNELS:
            raise ValueError(f"sensor channel {channel!r}: expected one of {list(CHANNELS)}")
        (self._stuck.add if stuck else self._stuck.discard)(channel)

    def _hold(self, name: str, value: Any) -> Any:
        if name in self._stuck and name in self._last:
            return self._last[name]
        self._last[name] = value
        return value

    def _noise(self, rms: float) -> Any:
        return rms * self.rng.standard_normal(self.shape) if rms > 0.0 else 0.0

    def probe_velocities(
        self, true_state: Any, gust: Any = None, wind_at: Callable[[Sequence[float]], Sequence[Any]] | None = None
    ) -> dict[str, tuple]:
        """Step (1): air-relative velocity [m/s] at the alpha vane, beta vane and pitot probe, body axes."""
        s = self.settings
        probes = {"alpha_vane": s.alpha_vane.position, "beta_vane": s.beta_vane.position, "pitot": s.pitot_position}
        omega_i = (true_state.p, true_state.q, true_state.r)
        if wind_at is not None:
            v_i = (true_state.u, true_state.v, true_state.w)
            out = {}
            for name, r in probes.items():
                rot = cross(omega_i, r)
                wind = wind_at(r)
                out[name] = tuple(
                    np.asarray(a, float) + b - np.asarray(c, float) for a, b, c in zip(v_i, rot, wind, strict=True)
                )
            return out
        v_air = body_velocity(true_state.airspeed, true_state.alpha, true_state.beta)
        if gust is not None:
            omega = (omega_i[0] + gust.p_g, omega_i[1] + gust.q_g, omega_i[2] + gust.r_g)
        else:
            omega = omega_i
        return {name: probe_velocity(v_air, omega, r) for name, r in probes.items()}

    def step(
        self,
        dt: float,
        true_state: Any,
        gust: Any = None,
        wind_at: Callable[[Sequence[float]], Sequence[Any]] | None = None,
    ) -> Any:
        """The AirData record of frame ``true_state.frame``.

        ``true_state`` is the airframe's true AircraftState (airspeed, alpha, beta gust included; inertial
        u, v, w, p, q, r); ``gust`` the true gust (a GustEstimate or GustSample; its p_g, q_g, r_g enter eq. 2;
        None: no rate gusts); ``wind_at(r)`` an optional air-mass velocity field at body position r [m].
        """
        s = self.settings
        with np.errstate(invalid="ignore", divide="ignore"):
            v = self.probe_velocities(true_state, gust, wind_at)
            a_loc, _ = vane_angles(*v["alpha_vane"])
            _, b_loc = vane_angles(*v["beta_vane"])
            alpha = s.alpha_vane.gain * a_loc + s.alpha_vane.bias
            beta = s.beta_vane.gain * b_loc + s.beta_vane.bias
            if self._dyn:
                alpha = self._dyn[0].step(dt, alpha)
                beta = self._dyn[1].step(dt, beta)
            alpha = self._hold("alpha_vane", alpha + self._noise(s.alpha_vane.noise))
            beta = self._hold("beta_vane", beta + self._noise(s.beta_vane.noise))

            h = np.asarray(true_state.altitude, dtype=float)
            atm = atmosphere.isa(h)
            up, vp, wp = v["pitot"]
            speed = np.sqrt(up * up + vp * vp + wp * wp)
            p = np.asarray(atm.pressure)
            qc = p * np.asarray(atmosphere.impact_pressure_ratio(speed / np.asarray(atm.speed_of_sound)))
            k = s.static_position_error
            ps = self._hold("static_pressure", p + k * qc + self._noise(s.static_pressure_noise))
            pt = self._hold("total_pressure", p + qc + self._noise(s.total_pressure_noise))
            air = air_data_computer(ps, pt, atm.temperature, k if s.position_error_correction else 0.0)
        return signals.AirData(
            stamp=true_state.stamp,
            frame=true_state.frame,
            alpha_vane=scalar_or_array(alpha),
            beta_vane=scalar_or_array(beta),
            **air,
        )


def air_data_computer(static_pressure: Any, total_pressure: Any, static_temperature: Any, k: float = 0.0) -> dict:
    """Air data from the measured pressures [Pa] and static temperature [K] (step 8 of AirDataSensors).

    ``k`` is the static position error the computer corrects for: p = (p_s - k p_t) / (1 - k). Keys are the
    AirData fields except the vanes.
    """
    ps = np.asarray(static_pressure, dtype=float)
    pt = np.asarray(total_pressure, dtype=float)
    T = np.asarray(static_temperature, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = (ps - k * pt) / (1.0 - k)
        qc_raw = pt - ps
        qc = pt - p
        mach = np.asarray(atmosphere.mach_from_impact_pressure_ratio(qc / p))
        tas = mach * np.sqrt(atmosphere.GAMMA * atmosphere.R_AIR * T)
        rho = p / (atmosphere.R_AIR * T)
        bad = ~(np.isfinite(qc) & (qc >= 0.0) & (p > 0.0))
        ias = np.asarray(atmosphere.cas_from_impact_pressure(np.where(qc_raw >= 0.0, qc_raw, np.nan)))
        cas = np.asarray(atmosphere.cas_from_impact_pressure(np.where(bad, np.nan, qc)))
        out = {
            "static_pressure": ps,
            "total_pressure": pt,
            "impact_pressure": qc_raw,
            "static_temperature": T + 0.0 * ps,
            "pressure_altitude": np.asarray(atmosphere.pressure_altitude(p)),
            "indicated_airspeed": ias,
            "calibrated_airspeed": cas,
            "equivalent_airspeed": np.where(bad, np.nan, tas * np.sqrt(rho / atmosphere.RHO0)),
            "true_airspeed": np.where(bad, np.nan, tas),
            "mach": np.where(bad, np.nan, mach),
        }
    return {key: scalar_or_array(val) for key, val in out.items()}
