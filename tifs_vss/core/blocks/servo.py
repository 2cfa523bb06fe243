"""Emulation of the TIFS control-surface servos and the engage-enable heartbeat (Table 4.1, Sections 4.3.2, VIII).

Two actuator elements, in the JSBSim FGActuator style (``reset``, ``step``, documented order of effects,
failure hooks, saturation flags), and the :class:`ServoEmulator` block that drives the eight channels of
``ServoStates`` from the VSS surface commands or, when the engage-enable heartbeat is not fresh, from the
safety pilot's controls. :class:`HydraulicServo` (elevator, aileron, rudder, side-force surface, direct-lift
flap): command and failures, travel limits, the hinge-moment deflection limit (:mod:`.hinge_moments`), a
load-dependent rate limit, second-order dynamics with valve saturation (omega_n = 2 pi f_90, Table 4.1), stops
and blow-back. :class:`DriveServo` (throttle, Fowler flap, gear): a rate-limited position drive.

Parameters are scalars or arrays along a trailing channel axis (a bank); state broadcasts over an ensemble.
Design notes (the order of effects in full): docs/servo_feel_safety.md.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from scipy.linalg import expm

from ..contract import signals
from ..contract.config import Section
from ..contract.signals import ServoState, ServoStates
from ..contract.values import record_value
from ..physics import hinge_moments
from ..physics.aircraft import load_aircraft

FAILURE_NONE = ServoState.FAILURE_NONE
FAILURE_STUCK = ServoState.FAILURE_STUCK
FAILURE_HARDOVER = ServoState.FAILURE_HARDOVER
FAILURE_FLOAT = ServoState.FAILURE_FLOAT
FAILURE_HYDRAULICS = ServoState.FAILURE_HYDRAULICS
FAILURE_SLOW = ServoState.FAILURE_SLOW
FAILURE_CODES = (FAILURE_NONE, FAILURE_STUCK, FAILURE_HARDOVER, FAILURE_FLOAT, FAILURE_HYDRAULICS, FAILURE_SLOW)

HYDRAULIC_CHANNELS = ("elevator", "aileron", "rudder", "side_force_surface", "direct_lift_flap")
DRIVE_CHANNELS = ("throttle", "fowler_flap", "gear")
CHANNELS = signals.SERVO_CHANNELS

_EPS = 1e-12
_FULL = np.float64(1.0)  # supply pressure fraction with the hydraulics intact


# ---------------------------------------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class HydraulicParams:
    """One hydraulic servo (Table 4.1), SI. Fields may be arrays along a trailing channel axis (see :func:`stack`)."""

    name: Any
    travel_min: Any  # [rad]
    travel_max: Any  # [rad]
    surface_design_hinge_moment: Any  # [N m]
    design_servo_hinge_moment: Any  # [N m]
    hinge_moment_limit: Any  # [N m], relief valve
    rate_no_load: Any  # [rad/s]
    rate_design_load: Any  # [rad/s]
    phase_90_frequency: Any  # [Hz]
    damping_ratio: Any  # [1]
    slow_factor: Any  # [1]
    hydraulic_bleed_time: Any  # [s]

    @property
    def omega_n(self):
        """Natural frequency [rad/s]: the second-order phase is -90 deg at omega_n (Table 4.1 f_90)."""
        return 2.0 * np.pi * np.asarray(self.phase_90_frequency, dtype=float)

    @functools.cached_property
    def stall_hinge_moment(self):
        """Load at which the valve flow, hence the rate, falls to zero at full supply pressure [N m]."""
        ratio = np.asarray(self.rate_design_load, float) / np.asarray(self.rate_no_load, float)
        return np.asarray(self.design_servo_hinge_moment, float) / (1.0 - ratio**2)

    def rate_limit(self, opposing_hinge_moment, pressure=1.0):
        """Surface rate limit [rad/s] against an opposing hinge moment [N m] at supply-pressure fraction [1]."""
        load = np.maximum(opposing_hinge_moment, 0.0) / self.stall_hinge_moment
        return self.rate_no_load * np.sqrt(np.clip(pressure - load, 0.0, 1.0))


@dataclass(frozen=True)
class DriveParams:
    """One rate-limited drive (throttle lever, Fowler flap, gear), SI; fields may be channel arrays."""

    name: Any
    travel_min: Any  # [rad] or [1]
    travel_max: Any
    rate_limit: Any  # [rad/s] or [1/s]
    slow_factor: Any


def stack(items: Sequence[Any]):
    """Parameters of several actuators as one: every field an array along a trailing channel axis."""
    cls = type(items[0])
    return cls(**{f.name: np.array([getattr(i, f.name) for i in items]) for f in fields(cls)})


@dataclass(frozen=True)
class ServoConfig:
    """Everything in ``config/servos.yaml``, SI."""

    hydraulic: dict[str, HydraulicParams]
    drive: dict[str, DriveParams]
    heartbeat_timeout_frames: int
    substeps: int
    thrust_time_constant: float  # [s]
    file: str = "<config>"

    def travel(self, channel: str) -> tuple[float, float]:
        """(min, max) travel of a channel [rad, or 1 for the gear]."""
        p = self.hydraulic.get(channel) or self.drive[channel]
        return float(p.travel_min), float(p.travel_max)


_HYDRAULIC_KEYS = {
    "travel_min": "angle",
    "travel_max": "angle",
    "surface_design_hinge_moment": "moment",
    "design_servo_hinge_moment": "moment",
    "hinge_moment_limit": "moment",
    "rate_no_load": "angular_rate",
    "rate_design_load": "angular_rate",
    "phase_90_frequency": "frequency",
    "damping_ratio": "dimensionless",
    "slow_factor": "dimensionless",
    "hydraulic_bleed_time": "time",
}


def load_config(path: str | Path = "servos.yaml") -> ServoConfig:
    """Read and check ``config/servos.yaml`` (one-line :class:`ConfigError` on any problem)."""
    sec = Section.open(path)
    hyd: dict[str, HydraulicParams] = {}
    hsec = sec.section("hydraulic")
    for name in HYDRAULIC_CHANNELS:
        s = hsec.section(name)
        vals = {k: s.si(k, dim) for k, dim in _HYDRAULIC_KEYS.items()}
        for k in [k for k in s.keys() if k.startswith("relief_valve_setting")]:
            s.si(k, "pressure")  # documented, checked, not used by the model
        if vals["travel_min"] >= vals["travel_max"]:
            raise s.error("travel_min", vals["travel_min"], "travel_min < travel_max")
        if vals["rate_design_load"] >= vals["rate_no_load"]:
            raise s.error(
                "rate_design_load", vals["rate_design_load"], "a rate below rate_no_load (rate falls with load)"
            )
        hyd[name] = HydraulicParams(name=name, **vals)
    unknown = [k for k in hsec.keys() if k not in HYDRAULIC_CHANNELS]
    if unknown:
        raise hsec.error(unknown[0], "...", f"one of {list(HYDRAULIC_CHANNELS)}")
    drv: dict[str, DriveParams] = {}
    dsec = sec.section("drive")
    for name in DRIVE_CHANNELS:
        s = dsec.section(name)
        pos_dim, rate_dim = ("dimensionless", "inverse_time") if name == "gear" else ("angle", "angular_rate")
        lo, hi = s.si("travel_min", pos_dim), s.si("travel_max", pos_dim)
        if lo >= hi:
            raise s.error("travel_min", lo, "travel_min < travel_max")
        if s.has("clutch_torque"):
            s.si("clutch_torque", "moment")
        drv[name] = DriveParams(name, lo, hi, s.si("rate_limit", rate_dim), s.si("slow_factor", "dimensionless"))
    unknown = [k for k in dsec.keys() if k not in DRIVE_CHANNELS]
    if unknown:
        raise dsec.error(unknown[0], "...", f"one of {list(DRIVE_CHANNELS)}")
    cfg = ServoConfig(
        hydraulic=hyd,
        drive=drv,
        heartbeat_timeout_frames=sec.integer("heartbeat_timeout_frames", bounds=(1, None)),
        substeps=sec.integer("substeps", bounds=(1, 1000)),
        thrust_time_constant=sec.si("thrust_time_constant", "time", bounds=(0.0, None)),
        file=sec.file,
    )
    sec.finish()
    return cfg


def second_order_foh(omega_n, zeta, h: float):
    """Exact discretization of ``omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2)`` over a step ``h`` [s] with
    the input ramping linearly from ``u0`` to ``u1`` (a triangle hold: no added phase lag).

    Returns ``(phi, gamma, lam)`` with ``[x, v](h) = phi [x, v](0) + gamma u0 + lam (u1 - u0)``; shapes
    ``S + (2, 2)``, ``S + (2,)``, ``S + (2,)`` for parameters of broadcast shape ``S``.
    """
    wn, z = np.broadcast_arrays(np.asarray(omega_n, dtype=float), np.asarray(zeta, dtype=float))
    phi, gam, lam = np.empty(wn.shape + (2, 2)), np.empty(wn.shape + (2,)), np.empty(wn.shape + (2,))
    for i in np.ndindex(wn.shape):
        w, d = wn[i], z[i]
        a = np.array([[0.0, 1.0, 0.0, 0.0], [-(w**2), -2.0 * d * w, w**2, 0.0], [0, 0, 0, 1.0], [0, 0, 0, 0]])
        e = expm(a * h)
        phi[i], gam[i], lam[i] = e[:2, :2], e[:2, 2], e[:2, 3] / h
    return phi, gam, lam


# ---------------------------------------------------------------------------------------------------------
# Elements
# ---------------------------------------------------------------------------------------------------------
def _as(x, shape):
    a = np.asarray(x, dtype=float)
    return a if a.shape == shape else np.broadcast_to(a, shape)


class _FailureHooks:
    """Failure code per actuator (and per ensemble member), as in JSBSim's SetFailStuck/Hardover/Zero."""

    shape: tuple[int, ...]
    channels: tuple[str, ...]

    def _init_failures(self):
        self.failure = np.zeros(self.shape, dtype=np.uint8)
        self.hardover_direction = np.ones(self.shape)
        self.stuck_position = np.zeros(self.shape)

    def _index(self, channel, members):
        idx: tuple = () if members is None else (members,) if not isinstance(members, tuple) else members
        if self.channels:
            if channel is None:
                raise ValueError("name the channel of a bank: one of " + ", ".join(self.channels))
            idx = (*idx, *([slice(None)] * (len(self.shape) - 1 - len(idx))), self.channels.index(channel))
        return idx

    def set_failure(self, code: int, *, channel: str | None = None, direction: float = 1.0, members=None) -> None:
        """Inject a failure (``FAILURE_*``): on ``channel`` of a bank, on all members or an index of the ensemble.

        ``direction`` (+1 or -1) is the side of a hardover. STUCK freezes the surface where it is now.
        """
        if code not in FAILURE_CODES:
            raise ValueError(f"unknown failure code {code!r} (expected one of {FAILURE_CODES})")
        idx = self._index(channel, members)
        self.failure[idx] = code
        self.hardover_direction[idx] = 1.0 if direction >= 0 else -1.0
        self.stuck_position[idx] = self.position[idx]

    def clear_failure(self, *, channel: str | None = None, members=None) -> None:
        """Remove an injected failure (hydraulic pressure is restored at once)."""
        self.failure[self._index(channel, members)] = FAILURE_NONE


class HydraulicServo(_FailureHooks):
    """Electrohydraulic surface servo with hinge-moment-dependent rate and deflection limits (Table 4.1).

    See the module docstring for the order of effects. ``params`` and ``hinge`` are one surface's or a
    bank's (:func:`stack`, :func:`.hinge_moments.stack`); ``batch_shape`` is the ensemble shape.
    """

    def __init__(
        self,
        params: HydraulicParams,
        hinge: hinge_moments.HingeMomentModel,
        *,
        batch_shape: tuple[int, ...] = (),
        substeps: int = 1,
    ):
        self.params = params
        self.hinge = hinge
        self.channels = tuple(np.atleast_1d(params.name)) if np.ndim(params.name) else ()
        self.shape = tuple(batch_shape) + np.shape(params.travel_min)
        self.substeps = int(substeps)
        wn = params.omega_n
        zeta = np.asarray(params.damping_ratio, float)
        self._omega_a = wn / (2.0 * zeta)  # valve gain: rate command per position error [1/s]
        self._tau_v = 1.0 / (2.0 * zeta * wn)  # surface-rate lag behind the valve [s]
        self._cache: dict[float, tuple] = {}
        self._init_failures()
        self.reset(0.0)

    # -- state -------------------------------------------------------------------------------------------
    def reset(self, position, trim_reference=None) -> None:
        """Surfaces at ``position`` [rad] at rest; the trim tab trims to ``trim_reference`` (default: there)."""
        p = self.params
        self.position = np.clip(_as(position, self.shape), p.travel_min, p.travel_max)
        self.rate = np.zeros(self.shape)
        self._u_prev = self.position.copy()
        self._cmd_prev = self.position.copy()
        self.trim_reference = (
            self.position.copy() if trim_reference is None else np.array(_as(trim_reference, self.shape))
        )
        self.pressure = _FULL
        self._q = np.zeros(self.shape)
        self._alpha = np.zeros(self.shape)
        self.air_data_faults = 0

    def retrim(self, reference=None, *, channel: str | None = None) -> None:
        """Move the trim tab so the zero-hinge-moment position is ``reference`` [rad] (default: the current
        position), as the safety pilots do "to keep hinge moments low" (Section VIII)."""
        idx = self._index(channel, None) if self.channels else ()
        self.trim_reference[idx] = self.position[idx] if reference is None else reference

    # -- discretization ----------------------------------------------------------------------------------
    def _matrices(self, h: float):
        """Exact step of the unsaturated servo over ``h`` [s], cached per step size."""
        m = self._cache.get(h)
        if m is None:
            phi, gam, lam = second_order_foh(self.params.omega_n, self.params.damping_ratio, h)
            m = (
                [phi[..., 0, 0], phi[..., 0, 1], phi[..., 1, 0], phi[..., 1, 1]],
                [gam[..., 0], gam[..., 1]],
                [lam[..., 0], lam[..., 1]],
                np.exp(-h / self._tau_v),
            )
            self._cache[h] = m
        return m

    # -- one frame ---------------------------------------------------------------------------------------
    def step(self, dt: float, command, qbar, alpha) -> dict[str, np.ndarray]:
        """Advance one frame of ``dt`` [s] toward ``command`` [rad] at ``qbar`` [Pa] and ``alpha`` [rad].

        A non-finite q-bar or alpha holds the last finite value (counted in ``air_data_faults``), so the
        servo keeps working while the safety trip acts on the bad air data.
        """
        p, hm = self.params, self.hinge
        lo, hi = p.travel_min, p.travel_max
        cmd = _as(command, self.shape)
        finite = np.isfinite(cmd)
        if not finite.all():
            cmd = np.where(finite, cmd, self._cmd_prev)
        self._cmd_prev = cmd
        self._hold_air_data(qbar, alpha)
        q, a = self._q, self._alpha
        code = self.failure
        failed = bool(code.any())
        x, v = self.position, self.rate
        k, d0 = hm.stiffness(q, a), hm.zero_moment_position(a, self.trim_reference)

        # 1. failure overrides of the command
        u = cmd
        if failed:
            u = np.where(code == FAILURE_HARDOVER, np.where(self.hardover_direction > 0, hi, lo), u)
            u = np.where(code == FAILURE_FLOAT, np.where(q > 0.0, d0, x), u)
            self.pressure = np.where(
                code == FAILURE_HYDRAULICS, np.maximum(self.pressure - dt / p.hydraulic_bleed_time, 0.0), 1.0
            )
        elif self.pressure is not _FULL:
            self.pressure = _FULL
        # 2. travel limits
        u_t = np.clip(u, lo, hi)
        # 3. hinge-moment deflection limit (relief valve): |k (u - d0)| <= H_limit
        with np.errstate(divide="ignore", invalid="ignore"):
            half = p.hinge_moment_limit * self.pressure / k
        if failed:
            half = np.where(np.isnan(half), np.inf, half)  # no pressure and no air load: nothing moves it
        hm_lo, hm_hi = d0 - half, d0 + half
        u_h = np.clip(u_t, hm_lo, hm_hi)
        hm_sat = u_h != u_t
        # 4. load-dependent rate limit against the load opposing the motion
        opposing = np.sign(u_h - x) * k * (x - d0)
        r = p.rate_limit(opposing, self.pressure)
        if failed:
            r = r * np.where(code == FAILURE_SLOW, p.slow_factor, 1.0)
        # 5. valve-saturated second-order dynamics, exact per regime
        x, v, rate_sat = self._dynamics(dt, u_h, x, v, r)
        stuck = None
        if failed:
            stuck = code == FAILURE_STUCK
            x = np.where(stuck, self.stuck_position, x)
            v = np.where(stuck, 0.0, v)
        # 6. travel stops, and blow-back by the air load past a hinge-moment limit that moved inside
        x, v, at_hi, at_lo = self._stops(dt, x, v, (hm_lo, hm_hi), stuck)
        self.position, self.rate = x, v
        # 7. outputs
        pos_sat = (u != u_t) | at_hi | at_lo
        if stuck is not None:
            rate_sat, hm_sat = rate_sat & ~stuck, hm_sat & ~stuck
        return {
            "command": cmd,
            "position": x,
            "rate": v,
            "hinge_moment": -k * (x - d0),
            "position_saturated": pos_sat,
            "rate_saturated": rate_sat,
            "hinge_moment_saturated": hm_sat,
            "failure": code.copy(),
        }

    def _hold_air_data(self, qbar, alpha) -> None:
        """q-bar [Pa] and alpha [rad] of this frame; a non-finite value holds the last finite one."""
        q_in, a_in = _as(qbar, self.shape), _as(alpha, self.shape)
        good = np.isfinite(q_in) & np.isfinite(a_in)
        if good.all():
            self._q, self._alpha = np.maximum(q_in, 0.0), a_in
        else:
            self.air_data_faults += 1
            self._q = np.where(good, np.maximum(q_in, 0.0), self._q)
            self._alpha = np.where(good, a_in, self._alpha)

    def _dynamics(self, dt: float, u_h, x, v, r):
        """The valve-saturated second-order servo over ``dt`` in substeps, the command ramped from the last
        frame's: linear where the valve is not saturated, rate ``r`` where it is. Returns (x, v, rate_sat)."""
        n = self.substeps
        h = dt / n
        phi, gam, lam, ev = self._matrices(h)
        u0 = self._u_prev
        rate_sat = None
        for i in range(n):
            ua = u0 + (u_h - u0) * (i / n) if i else u0
            ub = u0 + (u_h - u0) * ((i + 1) / n) if i + 1 < n else u_h
            valve = self._omega_a * (ub - x)
            sat = np.abs(valve) > r
            rate_sat = sat if rate_sat is None else rate_sat | sat
            du = ub - ua
            x_new = phi[0] * x + phi[1] * v + gam[0] * ua + lam[0] * du
            v_new = phi[2] * x + phi[3] * v + gam[1] * ua + lam[1] * du
            if sat.any():
                vs = np.copysign(r, valve)
                x_new = np.where(sat, x + vs * h + (v - vs) * self._tau_v * (1.0 - ev), x_new)
                v_new = np.where(sat, vs + (v - vs) * ev, v_new)
            x, v = x_new, v_new
        self._u_prev = u_h
        return x, v, rate_sat

    def _stops(self, dt: float, x, v, hm_limits, stuck):
        """Travel stops, then blow-back by the air load to a hinge-moment limit that moved inside the position
        (a stuck servo stays). Returns (x, v, at the upper stop, at the lower stop)."""
        p = self.params
        lo, hi = p.travel_min, p.travel_max
        hm_lo, hm_hi = hm_limits
        x_stop = np.clip(x, lo, hi)
        at_hi, at_lo = x_stop >= hi, x_stop <= lo
        v = np.where((at_hi & (v > 0.0)) | (at_lo & (v < 0.0)), 0.0, v)
        x = x_stop
        target = np.clip(x, hm_lo, hm_hi)
        gap = target - x
        blown = np.abs(gap) > _EPS
        if stuck is not None:
            blown &= ~stuck
        if blown.any():
            blow = np.clip(gap, -p.rate_no_load * dt, p.rate_no_load * dt)
            x = np.where(blown, x + blow, x)
            v = np.where(blown, blow / dt, v)
        return x, v, at_hi, at_lo

    def deflection_limits(self):
        """(lower, upper) position the surface can reach now [rad]: travel and hinge-moment limits together."""
        lo, hi = self.hinge.deflection_limits(
            self._q, self._alpha, self.params.hinge_moment_limit * self.pressure, self.trim_reference
        )
        return np.maximum(lo, self.params.travel_min), np.minimum(hi, self.params.travel_max)


class DriveServo(_FailureHooks):
    """Rate-limited position drive (throttle lever, Fowler flap, gear). Order of effects: command (non-finite
    holds; HARDOVER -> stop; FLOAT, HYDRAULICS, STUCK hold the position: no air load moves these), travel
    limits, rate limit (``slow_factor`` under SLOW), outputs. No hinge-moment model: ``hinge_moment`` is NaN."""

    def __init__(self, params: DriveParams, *, batch_shape: tuple[int, ...] = ()):
        self.params = params
        self.channels = tuple(np.atleast_1d(params.name)) if np.ndim(params.name) else ()
        self.shape = tuple(batch_shape) + np.shape(params.travel_min)
        self._init_failures()
        self.reset(params.travel_min)

    def reset(self, position) -> None:
        p = self.params
        pos = _as(position, self.shape)
        self.position = np.clip(np.where(np.isfinite(pos), pos, p.travel_min), p.travel_min, p.travel_max)
        self.rate = np.zeros(self.shape)
        self._cmd_prev = self.position.copy()

    def step(self, dt: float, command) -> dict[str, np.ndarray]:
        p = self.params
        cmd = _as(command, self.shape)
        cmd = np.where(np.isfinite(cmd), cmd, self._cmd_prev)
        self._cmd_prev = cmd
        code = self.failure
        x = self.position
        u = np.where(code == FAILURE_HARDOVER, np.where(self.hardover_direction > 0, p.travel_max, p.travel_min), cmd)
        hold = (code == FAILURE_STUCK) | (code == FAILURE_FLOAT) | (code == FAILURE_HYDRAULICS)
        u = np.where(hold, x, u)
        u_t = np.clip(u, p.travel_min, p.travel_max)
        r = p.rate_limit * np.where(code == FAILURE_SLOW, p.slow_factor, 1.0)
        step = u_t - x
        limited = np.clip(step, -r * dt, r * dt)
        x_new = x + limited
        self.rate = limited / dt
        self.position = x_new
        return {
            "command": cmd,
            "position": x_new,
            "rate": self.rate,
            "hinge_moment": np.full(self.shape, np.nan),
            "position_saturated": (u < p.travel_min - _EPS) | (u > p.travel_max + _EPS),
            "rate_saturated": np.abs(step) > r * dt + _EPS,
            "hinge_moment_saturated": np.zeros(self.shape, dtype=bool),
            "failure": code.copy(),
        }


# ---------------------------------------------------------------------------------------------------------
# The block
# ---------------------------------------------------------------------------------------------------------
ThrustFunction = Callable[[Any, Any, Any], Any]  # (throttle [rad], true airspeed [m/s], pressure altitude [m]) -> N


def tifs_thrust(aircraft_file: str | Path = "tifs.yaml") -> ThrustFunction:
    """The TIFS thrust function (eq. 3.21) of the physics core's aircraft file, as a ThrustFunction."""
    aircraft = load_aircraft(aircraft_file)
    rest = aircraft.default_controls()

    def thrust(throttle, tas, h_p):
        return aircraft.thrust({**rest, "throttle": throttle}, tas, h_p)

    return thrust


def _default_thrust() -> ThrustFunction:
    return tifs_thrust()


_HYD_INDEX = [CHANNELS.index(c) for c in HYDRAULIC_CHANNELS]
_DRIVE_INDEX = [CHANNELS.index(c) for c in DRIVE_CHANNELS]


def _gather(record, batch_shape) -> np.ndarray:
    """The eight channel values of a SurfaceCommands record (NaN if the record is missing), channel axis last."""
    if record is None:
        return np.full(batch_shape + (len(CHANNELS),), np.nan)
    values = [getattr(record, c) for c in CHANNELS]
    if not batch_shape:
        return np.array(values, dtype=float)
    return np.stack([np.broadcast_to(np.asarray(v, dtype=float), batch_shape) for v in values], axis=-1)


def _get(record, name, default=math.nan):
    return default if record is None else getattr(record, name, default)


class ServoEmulator:
    """All eight servo channels of the TIFS, obeying the VSS only while the engage-enable heartbeat is fresh.

    Order of effects per frame (``step``):

    1. **Heartbeat.** The heartbeat is fresh when its ``sequence`` changed within the last
       ``heartbeat_timeout_frames`` frames (a missing record counts as unchanged). The servos obey the VSS
       (``vss_engaged``) when it is fresh, says ``engage`` and the emulator is armed. A heartbeat that goes
       stale while engaged disarms the emulator until a fresh heartbeat says ``engage = false``: a frozen
       safety monitor that wakes up cannot re-engage the surfaces by itself.
    2. **Source per channel.** Engaged: the VSS command; a NaN ("no command on this channel", e.g. the Fowler
       flap and gear) takes the safety pilot's position. Disengaged: the safety pilot's position. A NaN
       there too holds the channel's last command. Surfaces move to the new source under their own rate
       limits: the disengage transient is bounded by the servo dynamics.
    3. **Actuators**: the hydraulic bank (Table 4.1 surfaces, hinge moments from ``qbar`` and ``alpha``) and the
       drive bank (throttle lever, Fowler flap, gear).
    4. **Thrust**: the lever position through a first-order lag (``thrust_time_constant``, Section 5.3) into the
       thrust function (eq. 3.21) at ``airspeed`` and ``altitude``.

    ``thrust`` is a callable ``(throttle [rad], true airspeed [m/s], pressure altitude [m]) -> thrust [N]``;
    by default :func:`tifs_thrust` (the ``thrust`` of ``config/tifs.yaml``, eq. 3.21); without it
    ``thrust`` is NaN. ``batch_shape`` is the ensemble shape.
    """

    def __init__(
        self,
        config: ServoConfig | str | Path | None = None,
        *,
        thrust: ThrustFunction | None = None,
        batch_shape: tuple[int, ...] = (),
    ):
        self.config = config if isinstance(config, ServoConfig) else load_config(config or "servos.yaml")
        self.batch_shape = tuple(batch_shape)
        self.thrust_function = thrust if thrust is not None else _default_thrust()
        cfg = self.config
        self.hydraulic = HydraulicServo(
            stack([cfg.hydraulic[c] for c in HYDRAULIC_CHANNELS]),
            hinge_moments.stack([hinge_moments.model(c) for c in HYDRAULIC_CHANNELS]),
            batch_shape=self.batch_shape,
            substeps=cfg.substeps,
        )
        self.drive = DriveServo(stack([cfg.drive[c] for c in DRIVE_CHANNELS]), batch_shape=self.batch_shape)
        self.reset()

    # -- state -------------------------------------------------------------------------------------------
    def reset(
        self, positions: Any = None, *, trim_reference: Mapping[str, Any] | None = None, throttle_lagged=None
    ) -> None:
        """Surfaces at ``positions`` (a SurfaceCommands record or a mapping channel -> value; missing channels
        at zero, the throttle at idle, clipped to travel), at rest, disengaged, thrust lag settled."""

        def pos(c, default):
            v = positions.get(c, default) if isinstance(positions, Mapping) else _get(positions, c, default)
            v = np.asarray(v, dtype=float)
            return np.where(np.isfinite(v), v, default)

        hyd = np.stack([np.broadcast_to(pos(c, 0.0), self.batch_shape) for c in HYDRAULIC_CHANNELS], axis=-1)
        trim = None
        if trim_reference is not None:
            trim = hyd.copy()
            for i, c in enumerate(HYDRAULIC_CHANNELS):
                if c in trim_reference:
                    trim[..., i] = trim_reference[c]
        self.hydraulic.reset(hyd, trim)
        lows = {c: float(self.config.drive[c].travel_min) for c in DRIVE_CHANNELS}
        drv = np.stack([np.broadcast_to(pos(c, lows[c]), self.batch_shape) for c in DRIVE_CHANNELS], axis=-1)
        self.drive.reset(drv)
        lever = self.drive.position[..., 0]
        self.throttle_lagged = (
            lever.copy() if throttle_lagged is None else np.array(_as(throttle_lagged, self.batch_shape))
        )
        self.last_sequence = None
        self.frames_since_advance = np.full(self.batch_shape, 10**9, dtype=np.int64)
        self.latest_engage = np.zeros(self.batch_shape, dtype=bool)
        self.rearm_required = np.zeros(self.batch_shape, dtype=bool)
        self.vss_engaged = np.zeros(self.batch_shape, dtype=bool)

    def set_failure(self, channel: str, code: int, *, direction: float = 1.0, members=None) -> None:
        """Inject a ``FAILURE_*`` on a channel (all ensemble members, or ``members``)."""
        self._element(channel).set_failure(code, channel=channel, direction=direction, members=members)

    def clear_failure(self, channel: str, *, members=None) -> None:
        self._element(channel).clear_failure(channel=channel, members=members)

    def retrim(self, channel: str = "elevator", reference=None) -> None:
        """Retrim a tabbed surface (the elevator) at ``reference`` [rad] or where it is (Section VIII)."""
        if channel not in HYDRAULIC_CHANNELS:
            raise ValueError(f"{channel!r} has no trim tab (hydraulic channels: {HYDRAULIC_CHANNELS})")
        self.hydraulic.retrim(reference, channel=channel)

    def _element(self, channel: str):
        if channel in HYDRAULIC_CHANNELS:
            return self.hydraulic
        if channel in DRIVE_CHANNELS:
            return self.drive
        raise ValueError(f"unknown servo channel {channel!r} (one of {CHANNELS})")

    def deflection_limits(self, channel: str):
        """(lower, upper) reachable position of a hydraulic channel now [rad] (travel and hinge moment)."""
        i = HYDRAULIC_CHANNELS.index(channel)
        lo, hi = self.hydraulic.deflection_limits()
        return lo[..., i], hi[..., i]

    # -- heartbeat ---------------------------------------------------------------------------------------
    def _heartbeat(self, enable) -> np.ndarray:
        if enable is not None:
            seq = np.broadcast_to(np.asarray(enable.sequence), self.batch_shape)
            advanced = np.ones(self.batch_shape, bool) if self.last_sequence is None else seq != self.last_sequence
            self.last_sequence = seq.copy()
            self.frames_since_advance = np.where(advanced, 0, self.frames_since_advance + 1)
            self.latest_engage = np.where(
                advanced, np.broadcast_to(np.asarray(enable.engage, bool), self.batch_shape), self.latest_engage
            )
        else:
            self.frames_since_advance = self.frames_since_advance + 1
        fresh = self.frames_since_advance < self.config.heartbeat_timeout_frames
        self.rearm_required = (self.rearm_required | (self.vss_engaged & ~fresh)) & ~(fresh & ~self.latest_engage)
        self.vss_engaged = fresh & self.latest_engage & ~self.rearm_required
        return fresh

    def miss_heartbeats(self, frames: int) -> None:
        """Count ``frames`` frames this emulator never computed (it was frozen, or jumped to the graph's frame)
        as frames without a heartbeat, so a thawed emulator reverts at once instead of obeying stale commands
        for ``heartbeat_timeout_frames`` more frames (Section VIII: a lost heartbeat disengages)."""
        self.frames_since_advance = self.frames_since_advance + int(frames)

    # -- one frame ---------------------------------------------------------------------------------------
    def step(
        self,
        dt: float,
        cmd,
        enable,
        safety_pilot,
        qbar,
        alpha,
        *,
        airspeed=math.nan,
        altitude=math.nan,
        frame: int | None = None,
        stamp: float | None = None,
    ) -> ServoStates:
        """One frame: ``cmd`` and ``safety_pilot`` are SurfaceCommands records (``cmd`` may be None when
        missing), ``enable`` the EngageEnable heartbeat of this frame (None when missing), ``qbar`` [Pa] and
        ``alpha`` [rad] for the hinge moments, ``airspeed`` [m/s] and ``altitude`` [m] for the thrust.
        Returns the ServoStates record of this frame (frame and stamp from the arguments, else from
        ``safety_pilot``)."""
        if not dt > 0.0:
            raise ValueError(f"dt must be positive, got {dt!r}")
        fresh = self._heartbeat(enable)
        engaged = self.vss_engaged
        vss, sp = _gather(cmd, self.batch_shape), _gather(safety_pilot, self.batch_shape)
        u = np.where(engaged[..., None] & np.isfinite(vss), vss, sp)
        q = np.asarray(qbar, dtype=float)[..., None]
        a = np.asarray(alpha, dtype=float)[..., None]
        h = self.hydraulic.step(dt, u[..., _HYD_INDEX], q, a)
        d = self.drive.step(dt, u[..., _DRIVE_INDEX])
        tau = self.config.thrust_time_constant
        lever = d["position"][..., 0]
        self.throttle_lagged = lever + (self.throttle_lagged - lever) * (math.exp(-dt / tau) if tau > 0 else 0.0)
        thrust = (
            np.asarray(self.thrust_function(self.throttle_lagged, airspeed, altitude), dtype=float)
            if self.thrust_function is not None
            else np.full(self.batch_shape, np.nan)
        )
        if frame is None:
            frame = _get(cmd, "frame", 0) if safety_pilot is None else safety_pilot.frame
        if stamp is None:
            stamp = _get(cmd, "stamp") if safety_pilot is None else safety_pilot.stamp
        out = ServoStates(frame=frame, stamp=stamp)
        scalar = not self.batch_shape
        for bank, names in ((h, HYDRAULIC_CHANNELS), (d, DRIVE_CHANNELS)):
            cols = {k: (v.tolist() if scalar else np.moveaxis(v, -1, 0).copy()) for k, v in bank.items()}
            for i, c in enumerate(names):
                setattr(out, c, ServoState(**{k: col[i] for k, col in cols.items()}))
        out.vss_engaged = record_value(engaged)
        out.heartbeat_fresh = record_value(fresh)
        out.thrust = record_value(thrust)
        return out
