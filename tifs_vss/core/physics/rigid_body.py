"""Rigid-body equations of motion (AFFDL-TR-72-39 Section II and eq. 4.1) and fixed-step integration.

Two equation sets, one interface (:class:`FlightDynamics`): ``full``, the nonlinear six-degree-of-freedom
body-axis equations with inertia coupling (flat non-rotating earth, state in SI, NED position, FRD inertial
velocity and rates, 3-2-1 Euler angles), and ``small_angle``, the model-computer set of Section 2.1, eqs.
(2.1) to (2.23). Gusts enter only through the total aerodynamic quantities (Section 2.1); implicit alpha-dot
and beta-dot terms are solved exactly for affine fits. Classical RK4 with controls, thrust and gust held over
the step; everything broadcasts over a leading ensemble dimension (x has shape (..., 12)). The numpy functions
here are the reference; :class:`FlightDynamics` runs the code :mod:`.codegen` generates from them
(``fast=False`` uses the reference).

Design notes (both equation sets, gusts, the implicit terms, the two implementations): docs/physics.md.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..contract.signals import AircraftState
from ..contract.units import G0
from ..contract.values import scalar_or_array
from . import atmosphere, codegen, transforms
from .aircraft import AeroResult, AircraftModel

STATE_NAMES = ("north", "east", "down", "u", "v", "w", "p", "q", "r", "phi", "theta", "psi")
SMALL_ANGLE_STATE_NAMES = ("north", "east", "down", "V", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi")
EQUATIONS = ("full", "small_angle")
_RATE_STEP = 0.01  # [rad/s] probe of the alpha-dot / beta-dot solve (exact for affine fits)


# -- gusts -----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Gust:
    """Air-mass motion, body axes (Section 2.5). Unknown components are NaN and count as zero.

    Velocity form: ``u_g, v_g, w_g`` [m/s], the air-mass velocity; it takes precedence when any is finite.
    Angle form: ``alpha_g, beta_g`` [rad], ``airspeed_g`` [m/s] added to the inertial values.
    Rotational components ``p_g, q_g, r_g`` [rad/s] add to the inertial rates in the aerodynamics.
    """

    u_g: Any = np.nan
    v_g: Any = np.nan
    w_g: Any = np.nan
    alpha_g: Any = np.nan
    beta_g: Any = np.nan
    airspeed_g: Any = np.nan
    p_g: Any = np.nan
    q_g: Any = np.nan
    r_g: Any = np.nan

    @classmethod
    def from_record(cls, rec) -> Gust | None:
        """From a GustEstimate record (None for ``None`` or SOURCE_NONE)."""
        if rec is None or getattr(rec, "source", 1) == 0:
            return None
        return cls(**{k: getattr(rec, k, np.nan) for k in cls.__dataclass_fields__})

    @property
    def velocity_form(self) -> bool:
        return any(np.any(np.isfinite(getattr(self, k))) for k in ("u_g", "v_g", "w_g"))

    def rates(self) -> np.ndarray:
        return np.stack(np.broadcast_arrays(*(_z(getattr(self, k)) for k in ("p_g", "q_g", "r_g"))), axis=-1)

    def velocity(self) -> np.ndarray:
        return np.stack(np.broadcast_arrays(*(_z(getattr(self, k)) for k in ("u_g", "v_g", "w_g"))), axis=-1)

    def angles(self) -> tuple[Any, Any, Any]:
        return _z(self.airspeed_g), _z(self.alpha_g), _z(self.beta_g)


def _z(x):
    return np.nan_to_num(np.asarray(x, dtype=float), nan=0.0)


# -- kinetics and kinematics -----------------------------------------------------------------------------


def euler_rates(phi, theta, p, q, r) -> tuple[Any, Any, Any]:
    """(phi-dot, theta-dot, psi-dot) from body rates (Figure 2.3)."""
    sp, cp, ct, tt = np.sin(phi), np.cos(phi), np.cos(theta), np.tan(theta)
    return p + tt * (q * sp + r * cp), q * cp - r * sp, (q * sp + r * cp) / ct


def body_rates_for_turn(phi, theta, turn_rate) -> np.ndarray:
    """Body rates (p, q, r) of a steady turn at heading rate ``turn_rate`` [rad/s] with phi, theta constant."""
    return np.stack(
        np.broadcast_arrays(
            -turn_rate * np.sin(theta), turn_rate * np.sin(phi) * np.cos(theta), turn_rate * np.cos(phi) * np.cos(theta)
        ),
        axis=-1,
    )


def gravity_body(phi, theta, g: float = G0) -> np.ndarray:
    """Gravity in body axes [m/s^2]."""
    return transforms.vec3(-g * np.sin(theta), g * np.sin(phi) * np.cos(theta), g * np.cos(phi) * np.cos(theta))


def angular_acceleration(omega, moment, inertia, coupling: bool = True, inertia_inv=None) -> np.ndarray:
    """omega-dot = I^-1 (M - omega x I omega) [rad/s^2]; ``coupling=False`` drops the omega x I omega terms."""
    rhs = np.asarray(moment, dtype=float)
    if coupling:
        rhs = rhs - transforms.cross(omega, omega @ inertia.T)
    inv = np.linalg.inv(inertia) if inertia_inv is None else inertia_inv
    return rhs @ inv.T


def rigid_body_derivatives(x, force, moment, mass: float, inertia, g: float = G0, inertia_inv=None) -> np.ndarray:
    """d/dt of the full state [north, east, down, u, v, w, p, q, r, phi, theta, psi].

    ``force`` and ``moment`` (..., 3): applied body-axis force [N] (aerodynamics and thrust, not gravity) and
    moment about the c.g. [N m].
    """
    x = np.asarray(x, dtype=float)
    vel = x[..., 3:6]
    omega = x[..., 6:9]
    phi, theta, psi = x[..., 9], x[..., 10], x[..., 11]
    vdot = np.asarray(force) / mass + gravity_body(phi, theta, g) - transforms.cross(omega, vel)
    wdot = angular_acceleration(omega, moment, inertia, inertia_inv=inertia_inv)
    ned = transforms.apply(transforms.body_to_earth(phi, theta, psi), vel)
    ed = euler_rates(phi, theta, omega[..., 0], omega[..., 1], omega[..., 2])
    return np.concatenate([ned, vdot, wdot, transforms.vec3(*ed)], axis=-1)


def rk4_step(f: Callable[[np.ndarray], np.ndarray], x, dt: float) -> np.ndarray:
    """One classical Runge-Kutta step of x' = f(x)."""
    k1 = f(x)
    k2 = f(x + 0.5 * dt * k1)
    k3 = f(x + 0.5 * dt * k2)
    k4 = f(x + dt * k3)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


# -- the airplane in flight ------------------------------------------------------------------------------


@dataclass
class Evaluation:
    """Everything one derivative evaluation knows, for outputs and linearization (SI arrays)."""

    xdot: np.ndarray
    flow: dict[str, Any]  # total aerodynamic quantities handed to the fits (alpha, beta, p, q, r, V, qbar, ...)
    inertial: dict[str, Any]  # V, alpha, beta (inertial), velocity, omega and V_dot, alpha_dot, beta_dot
    total_rates: dict[str, Any]  # V_dot, alpha_dot, beta_dot of the total (air-relative) quantities
    aero: Any  # AeroResult at the solved alpha-dot, beta-dot
    omega_dot: np.ndarray
    specific_force: np.ndarray  # (aero + thrust) / m [m/s^2], body axes
    raw: dict | None = None  # the AircraftState quantities, when the generated code computed them


class FlightDynamics:
    """An aircraft's equations of motion: derivatives, RK4 step and the AircraftState outputs.

    ``altitude_origin`` [m] is the pressure altitude at down = 0 (the run's origin). ``aero=False`` switches
    aerodynamics and thrust off (the torque-free rigid body of the conservation tests); ``gravity=False``
    likewise. ``fast=False`` uses the reference numpy implementation instead of the generated code (module
    doc). Mass properties, geometry and c.g. are read from the aircraft here, at construction.
    """

    def __init__(
        self,
        aircraft: AircraftModel,
        equations: str = "full",
        altitude_origin: float = 0.0,
        *,
        aero: bool = True,
        gravity: bool = True,
        g: float = G0,
        fast: bool = True,
    ):
        if equations not in EQUATIONS:
            raise ValueError(f"equations {equations!r}: expected one of {EQUATIONS}")
        self.aircraft = aircraft
        self.equations = equations
        self.altitude_origin = float(altitude_origin)
        self.aero_on = aero
        self.g = g if gravity else 0.0
        self.state_names = STATE_NAMES if equations == "full" else SMALL_ANGLE_STATE_NAMES
        self._inertia_inv = np.linalg.inv(aircraft.inertia)
        self._rate_vars = [
            n for n, u in (("alpha_dot", aircraft.uses_alpha_dot), ("beta_dot", aircraft.uses_beta_dot)) if u
        ]
        self.fast = bool(fast)
        self._compiled: codegen.Compiled | None = None
        self._control_names = tuple(aircraft.controls)
        if self.fast and aero:
            try:
                self._compiled = codegen.compile_dynamics(
                    aircraft, equations, self._rate_vars, self._inertia_inv, self.g
                )
            except NotImplementedError:
                self._compiled = None

    # -- the generated kernels --------------------------------------------------------------------------
    def _kernel_call(self, name: str, x, controls, gust, thrust, *extra) -> tuple[bool, Any] | None:
        """(scalar?, result) of the generated function ``name``, or None when the reference must run."""
        comp = self._compiled
        if comp is None:
            return None
        try:
            cs = [controls[n] for n in self._control_names]
        except KeyError:
            return None  # the reference raises its own error
        g = codegen.gust_arguments(gust)
        if x.shape == (codegen.N_STATES,) and _all_scalar(cs, thrust, g):
            try:
                out = comp.scalar[name](
                    *x.tolist(),
                    *extra,
                    *[float(c) for c in cs],
                    None if thrust is None else float(thrust),
                    *[float(v) for v in g],
                    self.altitude_origin,
                )
            except codegen.FALLBACK_ERRORS:
                return None
            return True, out
        cols = [x[..., i] for i in range(codegen.N_STATES)]
        cs = [np.asarray(c, dtype=float) if not isinstance(c, float) else c for c in cs]
        th = None if thrust is None else np.asarray(thrust, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            out = comp.vector[name](*cols, *extra, *cs, th, *g, self.altitude_origin)
        return False, out

    # -- state conversions ------------------------------------------------------------------------------
    def to_full(self, x) -> np.ndarray:
        """The full-set state (u, v, w) of a state of this dynamics."""
        x = np.asarray(x, dtype=float)
        if self.equations == "full":
            return x
        out = x.copy()
        out[..., 3:6] = transforms.velocity_from_angles(x[..., 3], x[..., 4], x[..., 5])
        return out

    def from_full(self, x) -> np.ndarray:
        """A state of this dynamics from a full-set state."""
        x = np.asarray(x, dtype=float)
        if self.equations == "full":
            return x.copy()
        out = x.copy()
        speed, alpha, beta = transforms.angles_from_velocity(x[..., 3:6])
        out[..., 3], out[..., 4], out[..., 5] = speed, alpha, beta
        return out

    # -- evaluation -------------------------------------------------------------------------------------
    def _flow(self, x, gust: Gust | None) -> tuple[dict, dict]:
        xf = self.to_full(x)
        v_i = xf[..., 3:6]
        omega = xf[..., 6:9]
        if self.equations == "small_angle":
            v_speed, a_i, b_i = x[..., 3], x[..., 4], x[..., 5]
        else:
            v_speed, a_i, b_i = transforms.angles_from_velocity(v_i)
        v_t, a_t, b_t, omega_t = v_speed, a_i, b_i, omega
        if gust is not None:
            omega_t = omega + gust.rates()
            if gust.velocity_form:
                v_t, a_t, b_t = transforms.angles_from_velocity(v_i - gust.velocity())
            else:
                dv, da, db = gust.angles()
                v_t, a_t, b_t = v_speed + dv, a_i + da, b_i + db
        h_p = self.altitude_origin - x[..., 2]
        flow = air_flow(
            v_t,
            h_p,
            a_t,
            b_t,
            omega_t[..., 0],
            omega_t[..., 1],
            omega_t[..., 2],
            np.zeros_like(a_t),
            np.zeros_like(b_t),
        )
        inertial = {"V": v_speed, "alpha": a_i, "beta": b_i, "velocity": v_i, "omega": omega}
        return flow, inertial

    def _forces(self, flow, controls, thrust):
        if self.aero_on:
            return self.aircraft.aero(flow, controls, thrust)
        zeros = np.zeros(np.shape(flow["V"]) + (3,))
        return AeroResult({}, 0.0 * flow["V"], zeros, zeros, flow["qbar"])

    def _derivatives_given(self, x, flow, inertial, res):
        """(xdot, omega_dot, body-frame d/dt of the inertial velocity, inertial (V, alpha, beta) rates)."""
        ac = self.aircraft
        phi, theta, psi = x[..., 9], x[..., 10], x[..., 11]
        omega = inertial["omega"]
        if self.equations == "full":
            xdot = rigid_body_derivatives(
                x, res.force_body, res.moment_body, ac.mass, ac.inertia, self.g, inertia_inv=self._inertia_inv
            )
            vel_dot = xdot[..., 3:6]
            return xdot, xdot[..., 6:9], vel_dot, transforms.angle_rates_from_velocity(inertial["velocity"], vel_dot)
        # small-angle set, Section 2.1
        v_i, a_i, b_i = x[..., 3], x[..., 4], x[..., 5]
        p, q, r = omega[..., 0], omega[..., 1], omega[..., 2]
        m, g = ac.mass, self.g
        qs = flow["qbar"] * ac.wing_area
        c_lift, c_drag, c_side = _wind_coefficients(res, flow)
        thrust = np.asarray(res.thrust, dtype=float)
        sin_gamma = np.sin(theta) - b_i * np.sin(phi) * np.cos(theta) - a_i * np.cos(theta) * np.cos(phi)  # (2.3)
        vdot = -g * sin_gamma - qs * c_drag / m + thrust / m  # (2.2)
        c_z = -(c_lift + c_drag * flow["alpha"])  # (2.9), (2.10)
        c_y = c_side - c_drag * flow["beta"]  # (2.19)
        adot = qs * c_z / (m * v_i) + g * np.cos(phi) * np.cos(theta) / v_i + q - p * b_i - a_i * vdot / v_i  # (2.8)
        bdot = qs * c_y / (m * v_i) + g * np.sin(phi) * np.cos(theta) / v_i - b_i * vdot / v_i - r + p * a_i  # (2.18)
        omega_dot = angular_acceleration(omega, res.moment_body, ac.inertia, False, self._inertia_inv)  # (2.13), (2.22)
        ned = transforms.apply(transforms.body_to_earth(phi, theta, psi), inertial["velocity"])
        ed = euler_rates(phi, theta, p, q, r)
        rates = np.stack(np.broadcast_arrays(vdot, adot, bdot), -1)
        xdot = np.concatenate([ned, rates, omega_dot, np.stack(np.broadcast_arrays(*ed), -1)], axis=-1)
        vel_dot = transforms.velocity_rate_from_angle_rates(v_i, a_i, b_i, vdot, adot, bdot)
        return xdot, omega_dot, vel_dot, (vdot, adot, bdot)

    @staticmethod
    def _total_rates(inertial, vel_dot, rates, gust) -> dict[str, Any]:
        """Rates of the total (air-relative) V, alpha, beta; the gust is held, so d/dt of its part is zero."""
        if gust is not None and gust.velocity_form:
            sdot, adot, bdot = transforms.angle_rates_from_velocity(inertial["velocity"] - gust.velocity(), vel_dot)
        else:
            sdot, adot, bdot = rates
        return {"V_dot": sdot, "alpha_dot": adot, "beta_dot": bdot}

    def evaluate(self, x, controls: Mapping[str, Any], gust: Gust | None = None, thrust=None) -> Evaluation:
        """One derivative evaluation with the implicit alpha-dot / beta-dot terms solved (docs/physics.md)."""
        x = np.asarray(x, dtype=float)
        fast = self._kernel_call("evaluate", x, controls, gust, thrust)
        if fast is not None:
            return _evaluation(*fast, self.aircraft.mass)
        return self._evaluate_reference(x, controls, gust, thrust)

    def _evaluate_reference(self, x, controls, gust, thrust) -> Evaluation:
        flow, inertial = self._flow(x, gust)
        res = self._forces(flow, controls, thrust)
        xdot, omega_dot, vel_dot, rates = self._derivatives_given(x, flow, inertial, res)
        total = self._total_rates(inertial, vel_dot, rates, gust)
        used = self._rate_vars if self.aero_on else []
        if used:
            # out = b + A in (affine fits): probe each input rate, solve (I - A) in = b, then combine the
            # evaluations linearly (the derivatives are affine in the forces and moments)
            b = np.stack([total[n] for n in used], axis=-1)
            cols, probes = [], []
            for n in used:
                probe = dict(flow)
                probe[n] = flow[n] + _RATE_STEP
                res_n = self._forces(probe, controls, thrust)
                out_n = self._derivatives_given(x, probe, inertial, res_n)
                tot_n = self._total_rates(inertial, out_n[2], out_n[3], gust)
                cols.append(np.stack([(tot_n[m] - total[m]) / _RATE_STEP for m in used], axis=-1))
                probes.append((res_n, out_n, tot_n))
            a = np.stack(cols, axis=-1)
            sol = np.linalg.solve(np.eye(len(used)) - a, b[..., None])[..., 0]
            flow = dict(flow)
            base = (res, (xdot, omega_dot, vel_dot, rates), total)
            combined = base
            for i, n in enumerate(used):
                flow[n] = sol[..., i]
                combined = _combine(combined, base, probes[i], sol[..., i] / _RATE_STEP)
            res, (xdot, omega_dot, vel_dot, rates), total = combined
        inertial = dict(inertial, V_dot=rates[0], alpha_dot=rates[1], beta_dot=rates[2])
        specific = np.asarray(res.force_body) / self.aircraft.mass
        return Evaluation(xdot, flow, inertial, total, res, omega_dot, specific)

    def derivatives(self, x, controls, gust: Gust | None = None, thrust=None) -> np.ndarray:
        """dx/dt at ``x`` with ``controls`` (SI, by control name), ``gust`` and ``thrust`` [N] (None: the fit)."""
        x = np.asarray(x, dtype=float)
        fast = self._kernel_call("deriv", x, controls, gust, thrust)
        if fast is not None:
            return _state_array(*fast)
        return self._evaluate_reference(x, controls, gust, thrust).xdot

    def step(self, x, dt: float, controls, gust: Gust | None = None, thrust=None) -> np.ndarray:
        """x(t + dt) by RK4, inputs held over the step."""
        x = np.asarray(x, dtype=float)
        fast = self._kernel_call("rk4", x, controls, gust, thrust, float(dt))
        if fast is not None:
            return _state_array(*fast)
        return rk4_step(lambda s: self._evaluate_reference(s, controls, gust, thrust).xdot, x, dt)

    def airspeed_altitude(self, x) -> tuple[Any, Any]:
        """(inertial speed [m/s], pressure altitude [m]) of a state: the airspeed in still air, cheaply."""
        x = np.asarray(x, dtype=float)
        if x.shape == (codegen.N_STATES,):
            if self.equations == "full":
                u, v, w = x[3:6].tolist()
                speed = math.sqrt(u * u + v * v + w * w)
            else:
                speed = float(x[3])
            return speed, self.altitude_origin - float(x[2])
        speed = transforms.angles_from_velocity(x[..., 3:6])[0] if self.equations == "full" else x[..., 3]
        return speed, self.altitude_origin - x[..., 2]

    # -- outputs ----------------------------------------------------------------------------------------
    def outputs(self, x, controls, gust: Gust | None = None, thrust=None, ev: Evaluation | None = None) -> dict:
        """Every AircraftState quantity at ``x`` (SI, floats or arrays), derivatives at the given inputs."""
        ev = ev or self.evaluate(x, controls, gust, thrust)
        if ev.raw is not None:
            return {k: scalar_or_array(v) for k, v in ev.raw.items()}
        xf = self.to_full(x)
        flow, inertial, total = ev.flow, ev.inertial, ev.total_rates
        phi, theta, psi = xf[..., 9], xf[..., 10], xf[..., 11]
        omega = xf[..., 6:9]
        v_ned = transforms.apply(transforms.body_to_earth(phi, theta, psi), xf[..., 3:6])
        n_cg = ev.specific_force / G0
        n_pilot = transforms.specific_force_at_point(n_cg, omega, ev.omega_dot, self.aircraft.pilot_from_cg)
        out = {
            "north": xf[..., 0],
            "east": xf[..., 1],
            "down": xf[..., 2],
            "altitude": flow["h_p"],
            "u": xf[..., 3],
            "v": xf[..., 4],
            "w": xf[..., 5],
            "p": omega[..., 0],
            "q": omega[..., 1],
            "r": omega[..., 2],
            "phi": phi,
            "theta": theta,
            "psi": psi,
            "p_dot": ev.omega_dot[..., 0],
            "q_dot": ev.omega_dot[..., 1],
            "r_dot": ev.omega_dot[..., 2],
            "airspeed": flow["V"],
            "alpha": flow["alpha"],
            "beta": flow["beta"],
            "airspeed_dot": total["V_dot"],
            "alpha_dot": total["alpha_dot"],
            "beta_dot": total["beta_dot"],
            "dynamic_pressure": flow["qbar"],
            "equivalent_airspeed": flow["V_e"],
            "mach": flow["mach"],
            "inertial_speed": inertial["V"],
            "alpha_inertial": inertial["alpha"],
            "beta_inertial": inertial["beta"],
            "gamma": np.arctan2(-v_ned[..., 2], np.hypot(v_ned[..., 0], v_ned[..., 1])),
            "chi": np.arctan2(v_ned[..., 1], v_ned[..., 0]),
            "n_x": n_cg[..., 0],
            "n_y": n_cg[..., 1],
            "n_z": n_cg[..., 2],
            "n_x_pilot": n_pilot[..., 0],
            "n_y_pilot": n_pilot[..., 1],
            "n_z_pilot": n_pilot[..., 2],
        }
        return {k: scalar_or_array(v) for k, v in out.items()}

    def state_record(
        self,
        x,
        controls,
        gust: Gust | None = None,
        thrust=None,
        *,
        frame: int = 0,
        stamp: float = float("nan"),
        reference: int = 2,
        frame_id: str | None = None,
        ev: Evaluation | None = None,
    ):
        """An AircraftState record of ``x`` (reference: 0 model c.g., 1 model at TIFS c.g., 2 TIFS c.g.)."""
        rec = AircraftState(
            frame=frame, stamp=stamp, reference=reference, **self.outputs(x, controls, gust, thrust, ev)
        )
        if frame_id is not None:
            rec.frame_id = frame_id
        return rec

    def state_from_record(self, rec) -> np.ndarray:
        """A state vector of this dynamics from an AircraftState (inertial quantities; altitude re-based)."""
        cols = [np.asarray(getattr(rec, k), dtype=float) for k in STATE_NAMES]
        x = np.stack(np.broadcast_arrays(*cols), axis=-1)
        x[..., 2] = self.altitude_origin - np.asarray(rec.altitude, dtype=float)
        return self.from_full(x)


def _combine(acc, base, probe, weight):
    """acc + weight (probe - base), element by element over nested results (AeroResult, tuples, dicts)."""
    if isinstance(acc, AeroResult):
        coeffs = {
            k: acc.coefficients[k] + weight * (probe.coefficients[k] - base.coefficients[k]) for k in acc.coefficients
        }
        return AeroResult(
            coeffs,
            acc.thrust + weight * (probe.thrust - base.thrust),
            acc.force_body + weight[..., None] * (probe.force_body - base.force_body),
            acc.moment_body + weight[..., None] * (probe.moment_body - base.moment_body),
            acc.qbar,
        )
    if isinstance(acc, dict):
        return {k: _combine(acc[k], base[k], probe[k], weight) for k in acc}
    if isinstance(acc, tuple):
        return tuple(_combine(a, b, p, weight) for a, b, p in zip(acc, base, probe, strict=True))
    acc, base, probe = np.asarray(acc), np.asarray(base), np.asarray(probe)
    w = np.asarray(weight)
    if acc.ndim > w.ndim:
        w = w.reshape(w.shape + (1,) * (acc.ndim - w.ndim))
    return acc + w * (probe - base)


def _wind_coefficients(res, flow):
    """(C_L, C_D, C_Y) wind axes from an AeroResult (converted exactly if the fits are body-axis)."""
    c = res.coefficients
    if "C_L" in c:
        return c["C_L"], c["C_D"], c["C_Y"]
    body = np.stack(np.broadcast_arrays(c["C_X"], c["C_Y"], c["C_Z"]), -1)
    w = transforms.apply(transforms.body_to_wind(flow["alpha"], flow["beta"]), body)
    return -w[..., 2], -w[..., 0], w[..., 1]


def _is_scalar(v) -> bool:
    return (
        type(v) is float or isinstance(v, (int, np.floating, np.integer)) or (isinstance(v, np.ndarray) and v.ndim == 0)
    )


def _all_scalar(cs, thrust, g) -> bool:
    return all(map(_is_scalar, cs)) and (thrust is None or _is_scalar(thrust)) and all(map(_is_scalar, g))


def _stack(values) -> np.ndarray:
    return np.stack(np.broadcast_arrays(*values), axis=-1)


def _state_array(scalar: bool, values) -> np.ndarray:
    return np.array(values) if scalar else _stack(values)


def _evaluation(scalar: bool, r: dict, mass: float) -> Evaluation:
    """An Evaluation from the generated ``evaluate``'s results (codegen.DynamicsSource)."""
    vec = np.array if scalar else _stack
    big_v, alpha, beta, u, v, w, p, q, r_, vdot, adot, bdot = r["inertial"]
    tv, ta, tb = r["total"]
    inertial = {
        "V": big_v,
        "alpha": alpha,
        "beta": beta,
        "velocity": vec((u, v, w)),
        "omega": vec((p, q, r_)),
        "V_dot": vdot,
        "alpha_dot": adot,
        "beta_dot": bdot,
    }
    flow = r["flow"]
    aero = AeroResult(r["coefficients"], r["thrust"], vec(r["force"]), vec(r["moment"]), flow["qbar"])
    return Evaluation(
        vec(r["xdot"]),
        flow,
        inertial,
        {"V_dot": tv, "alpha_dot": ta, "beta_dot": tb},
        aero,
        vec(r["omega_dot"]),
        vec(r["specific_force"]),
        raw=r["outputs"],
    )


def nan_state(rec):
    """A copy of an AircraftState with every float field (but the stamp) NaN: a diverged block's output."""
    changes = {
        f.name: getattr(rec, f.name) * np.nan
        for f in dataclasses.fields(rec)
        if f.name != "stamp" and isinstance(getattr(rec, f.name), (float, np.ndarray))
    }
    return dataclasses.replace(rec, **changes)


def air_flow(tas, h_p, alpha=0.0, beta=0.0, p=0.0, q=0.0, r=0.0, alpha_dot=0.0, beta_dot=0.0) -> dict[str, Any]:
    """The built-in variables of the fits from total aerodynamic quantities (SI): q-bar, V_e, Mach from the ISA."""
    atm = atmosphere.isa(h_p)
    rho = np.asarray(atm.density)
    tas = np.asarray(tas, dtype=float)
    return {
        "alpha": alpha,
        "beta": beta,
        "V": tas,
        "p": p,
        "q": q,
        "r": r,
        "alpha_dot": alpha_dot,
        "beta_dot": beta_dot,
        "qbar": 0.5 * rho * tas**2,
        "V_e": tas * np.sqrt(rho / atmosphere.RHO0),
        "mach": tas / np.asarray(atm.speed_of_sound),
        "h_p": h_p,
    }
