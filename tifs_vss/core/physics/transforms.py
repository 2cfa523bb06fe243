"""Axis transformations of AFFDL-TR-72-39: the [alpha], [beta], [mu] ... matrices, wind-axis Euler angles
(3.31 to 3.36), model-to-TIFS-c.g. transforms (4.10 to 4.15) and point accelerations (4.5).

Each matrix transforms vector components into axes rotated by its angle (report nomenclature); earth (NED) to
body is [phi][theta][psi]. Vectors are the last axis, matrices (..., 3, 3), so everything broadcasts; rad, SI.
Model and TIFS body axes are parallel (Section 4.1). Conventions: docs/physics.md.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..contract.units import G0
from ..contract.values import scalar_or_array
from . import codegen_expr
from .atmosphere import RHO0


def _is_scalar(x) -> bool:
    return isinstance(x, float) or (isinstance(x, np.ndarray) and x.ndim == 0) or isinstance(x, (int, np.number))


def _stack_matrix(rows) -> np.ndarray:
    if all(_is_scalar(e) for r in rows for e in r):
        return np.array(rows, dtype=float)  # one matrix: no broadcasting machinery
    shape = np.broadcast_shapes(*(np.shape(e) for r in rows for e in r))
    out = np.empty(shape + (3, 3))
    for i, r in enumerate(rows):
        for j, e in enumerate(r):
            out[..., i, j] = e
    return out


def cross(a, b) -> np.ndarray:
    """a x b over the last axis (a faster np.cross for 3-vectors)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape == (3,) and b.shape == (3,):
        (a0, a1, a2), (b0, b1, b2) = a.tolist(), b.tolist()
        return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    shape = np.broadcast_shapes(a0.shape, b0.shape)
    out = np.empty(shape + (3,))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def vec3(x, y, z) -> np.ndarray:
    """Stack three broadcastable components into (..., 3)."""
    if isinstance(x, float) and isinstance(y, float) and isinstance(z, float):
        return np.array([x, y, z])
    shape = np.broadcast_shapes(np.shape(x), np.shape(y), np.shape(z))
    out = np.empty(shape + (3,))
    out[..., 0], out[..., 1], out[..., 2] = x, y, z
    return out


def rot_x(angle) -> np.ndarray:
    """[mu]-type matrix: components in axes rotated by ``angle`` about x [rad]."""
    if _is_scalar(angle):
        c, s = math.cos(angle), math.sin(angle)
        return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return _stack_matrix([[one, zero, zero], [zero, c, s], [zero, -s, c]])


def rot_y(angle) -> np.ndarray:
    """[alpha]-type matrix (about y) [rad]."""
    if _is_scalar(angle):
        c, s = math.cos(angle), math.sin(angle)
        return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return _stack_matrix([[c, zero, -s], [zero, one, zero], [s, zero, c]])


def rot_z(angle) -> np.ndarray:
    """[beta]-type matrix (about z) [rad]."""
    if _is_scalar(angle):
        c, s = math.cos(angle), math.sin(angle)
        return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return _stack_matrix([[c, s, zero], [-s, c, zero], [zero, zero, one]])


alpha_matrix = theta_matrix = gamma_matrix = rot_y
beta_matrix = psi_matrix = chi_matrix = rot_z
mu_matrix = phi_matrix = rot_x


def transpose(m) -> np.ndarray:
    """The transpose [ ]' of a stack of matrices."""
    return np.swapaxes(m, -1, -2)


def apply(m, v) -> np.ndarray:
    """Matrix (..., 3, 3) times vector (..., 3)."""
    if isinstance(m, np.ndarray) and isinstance(v, np.ndarray) and m.shape == (3, 3) and v.shape == (3,):
        (m0, m1, m2), (v0, v1, v2) = m.tolist(), v.tolist()
        # the order of einsum's sum here ((0 + 2) + 1), so both give the same bits
        return np.array(
            [
                (m0[0] * v0 + m0[2] * v2) + m0[1] * v1,
                (m1[0] * v0 + m1[2] * v2) + m1[1] * v1,
                (m2[0] * v0 + m2[2] * v2) + m2[1] * v1,
            ]
        )
    return np.einsum("...ij,...j->...i", m, v)


def earth_to_body(phi, theta, psi) -> np.ndarray:
    """[phi][theta][psi]: NED components to body FRD components (3-2-1 Euler angles)."""
    sf, cf, st, ct, ss, cs = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta), np.sin(psi), np.cos(psi)
    return _stack_matrix(
        [
            [ct * cs, ct * ss, -st],
            [sf * st * cs - cf * ss, sf * st * ss + cf * cs, sf * ct],
            [cf * st * cs + sf * ss, cf * st * ss - sf * cs, cf * ct],
        ]
    )


def body_to_earth(phi, theta, psi) -> np.ndarray:
    """Body FRD components to NED components."""
    return transpose(earth_to_body(phi, theta, psi))


def wind_to_body(alpha, beta) -> np.ndarray:
    """[L_W->B] = [alpha][beta]' (eq. 4.8)."""
    return rot_y(alpha) @ transpose(rot_z(beta))


def body_to_wind(alpha, beta) -> np.ndarray:
    """[L_W->B]' = [beta][alpha]'."""
    return transpose(wind_to_body(alpha, beta))


def earth_to_wind(mu, gamma, chi) -> np.ndarray:
    """[mu][gamma][chi] (eq. 3.31)."""
    return rot_x(mu) @ rot_y(gamma) @ rot_z(chi)


def euler_321_from_matrix(m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(roll, pitch, yaw) of a [x][y][z] product such as [phi][theta][psi] or [mu][gamma][chi]."""
    m = np.asarray(m)
    pitch = -np.arcsin(np.clip(m[..., 0, 2], -1.0, 1.0))
    roll = np.arctan2(m[..., 1, 2], m[..., 2, 2])
    yaw = np.arctan2(m[..., 0, 1], m[..., 0, 0])
    return roll, pitch, yaw


def wind_euler_angles(phi, theta, psi, alpha, beta) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Wind-axis Euler angles (mu, gamma, chi) of Figure 3.1: [mu][gamma][chi] = [beta][alpha]'[phi][theta][psi]."""
    return euler_321_from_matrix(body_to_wind(alpha, beta) @ earth_to_body(phi, theta, psi))


def flight_path_angle(phi, theta, alpha, beta) -> np.ndarray:
    """Exact sin(gamma) of eq. (3.33), returned as gamma [rad]."""
    s = (
        np.cos(alpha) * np.cos(beta) * np.sin(theta)
        - np.sin(beta) * np.sin(phi) * np.cos(theta)
        - np.sin(alpha) * np.cos(beta) * np.cos(phi) * np.cos(theta)
    )
    return np.arcsin(np.clip(s, -1.0, 1.0))


def small_angle_flight_path(theta, alpha, psi, beta) -> tuple[Any, Any]:
    """(gamma, chi) = (theta - alpha, psi + beta): eqs. (3.1) and (3.2)."""
    return np.asarray(theta) - np.asarray(alpha), np.asarray(psi) + np.asarray(beta)


def banked_flight_path(phi, theta, psi, alpha, beta) -> tuple[Any, Any]:
    """(gamma, chi) of eqs. (4.40) and (4.41): small alpha, beta, theta, gamma; any phi and psi."""
    gamma = theta - beta * np.sin(phi) - alpha * np.cos(phi)
    chi = psi + beta * np.cos(phi) - alpha * np.sin(phi)
    return gamma, chi


# -- velocities, angles and their rates ------------------------------------------------------------------


def velocity_from_angles(speed, alpha, beta) -> np.ndarray:
    """Body components (u, v, w) = V (cos a cos b, sin b, sin a cos b) (Figure 2.2)."""
    if isinstance(speed, float) and isinstance(alpha, float) and isinstance(beta, float):
        ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
        speed = float(speed)
        return np.array([speed * ca * cb, speed * sb, speed * sa * cb])
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    return np.stack(np.broadcast_arrays(speed * ca * cb, speed * sb, speed * sa * cb), axis=-1)


def angles_from_velocity(v) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(V, alpha, beta) of a body-axis velocity (..., 3), exactly."""
    v = np.asarray(v, dtype=float)
    if v.shape == (3,):
        try:
            return tuple(map(np.float64, _angles(*v.tolist(), _SCALAR_MATH)))
        except ZeroDivisionError:
            pass  # numpy's NaN below
    u, vv, w = v[..., 0], v[..., 1], v[..., 2]
    speed = np.sqrt(u * u + vv * vv + w * w)
    with np.errstate(invalid="ignore", divide="ignore"):
        beta = np.arcsin(np.clip(vv / speed, -1.0, 1.0))
    return speed, np.arctan2(w, u), beta


def velocity_rate_from_angle_rates(speed, alpha, beta, speed_dot, alpha_dot, beta_dot) -> np.ndarray:
    """Body-frame derivative of (u, v, w) from (V, alpha, beta) and their rates."""
    if all(isinstance(x, float) for x in (speed, alpha, beta, speed_dot, alpha_dot, beta_dot)):
        speed, alpha, beta, speed_dot, alpha_dot, beta_dot = map(
            float, (speed, alpha, beta, speed_dot, alpha_dot, beta_dot)
        )
        ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
        return np.array(
            [
                speed_dot * ca * cb - speed * sa * cb * alpha_dot - speed * ca * sb * beta_dot,
                speed_dot * sb + speed * cb * beta_dot,
                speed_dot * sa * cb + speed * ca * cb * alpha_dot - speed * sa * sb * beta_dot,
            ]
        )
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    du = speed_dot * ca * cb - speed * sa * cb * alpha_dot - speed * ca * sb * beta_dot
    dv = speed_dot * sb + speed * cb * beta_dot
    dw = speed_dot * sa * cb + speed * ca * cb * alpha_dot - speed * sa * sb * beta_dot
    return np.stack(np.broadcast_arrays(du, dv, dw), axis=-1)


def angle_rates_from_velocity(v, v_dot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(V-dot, alpha-dot, beta-dot) from body velocity and its body-frame derivative (..., 3)."""
    v = np.asarray(v, dtype=float)
    vd = np.asarray(v_dot, dtype=float)
    if v.shape == (3,) and vd.shape == (3,):
        (u, vv, w), (ud, vvd, wd) = v.tolist(), vd.tolist()
        try:
            speed = math.sqrt(u * u + vv * vv + w * w)
            speed_dot = (u * ud + vv * vvd + w * wd) / speed
            alpha_dot = (u * wd - w * ud) / (u * u + w * w)
            beta_dot = (speed * vvd - vv * speed_dot) / (speed * math.sqrt(u * u + w * w))
            return np.float64(speed_dot), np.float64(alpha_dot), np.float64(beta_dot)
        except ZeroDivisionError:
            pass  # numpy's NaN below
    u, vv, w = v[..., 0], v[..., 1], v[..., 2]
    ud, vvd, wd = vd[..., 0], vd[..., 1], vd[..., 2]
    speed = np.sqrt(u * u + vv * vv + w * w)
    with np.errstate(invalid="ignore", divide="ignore"):
        speed_dot = (u * ud + vv * vvd + w * wd) / speed
        alpha_dot = (u * wd - w * ud) / (u * u + w * w)
        beta_dot = (speed * vvd - vv * speed_dot) / (speed * np.sqrt(u * u + w * w))
    return speed_dot, alpha_dot, beta_dot


def velocity_at_point(v_ref, omega, r) -> np.ndarray:
    """Eq. (4.10): velocity of a point at ``r`` from the reference, v + omega x r (body axes)."""
    return np.asarray(v_ref) + cross(omega, r)


def specific_force_at_point(n_ref, omega, omega_dot, r, g: float = G0) -> np.ndarray:
    """Eq. (4.5): accelerometer signals [g0] at ``r`` [m] from those at the reference point.

    n_point = n_ref + (omega_dot x r + omega x (omega x r)) / g, body axes (rates in rad/s, rad/s^2).
    """
    omega = np.asarray(omega, dtype=float)
    r = np.asarray(r, dtype=float)
    return np.asarray(n_ref) + (cross(omega_dot, r) + cross(omega, cross(omega, r))) / g


def small_angle_angles_at_point(speed, alpha, beta, p, q, r, r_bar) -> tuple[Any, Any]:
    """Eqs. (4.13) to (4.15): (alpha, beta) at ``r_bar`` (x-bar, y-bar, z-bar) with small angles (y-bar = 0).

    alpha = (V alpha_m - q x) / (V + q z);  beta = (V beta_m + r x - p z) / (V + q z).
    """
    x, z = r_bar[0], r_bar[2]
    den = speed + q * z
    return (speed * alpha - q * x) / den, (speed * beta + r * x - p * z) / den


def small_angle_wind_product(alpha, beta, alpha_m, beta_m) -> np.ndarray:
    """[L_W->B]'[L_W->B]_m with small angles, eq. (4.11)."""
    da, db = np.asarray(alpha) - alpha_m, np.asarray(beta) - beta_m
    one, zero = np.ones_like(da), np.zeros_like(da)
    return _stack_matrix([[one, db, da], [-db, one, zero], [-da, zero, one]])


def small_angle_body_to_wind(alpha, beta) -> np.ndarray:
    """[L_W->B]' with small angles, eq. (4.12)."""
    a, b = np.asarray(alpha, dtype=float), np.asarray(beta, dtype=float)
    one, zero = np.ones_like(a + b), np.zeros_like(a + b)
    return _stack_matrix([[one, b + zero, a + zero], [-b + zero, one, zero], [-a + zero, zero, one]])


# -- the model at the TIFS c.g. --------------------------------------------------------------------------


def model_to_tifs_cg(model_state, r_bar, *, exact: bool = True, reference: int | None = None):
    """The model's motion at the TIFS c.g.: an AircraftState record (floats or ensemble arrays) at ``r_bar`` [m].

    ``r_bar`` is the TIFS c.g. in the model body axes (axes parallel). Angular rates, attitudes and angular
    accelerations are unchanged; velocities follow (4.10) (inertial, and total with the air mass uniform over
    the offset), the angles (4.13) to (4.15) (``exact=False``) or their exact form, the accelerometer signals
    (4.5), and the position moves by r_bar in earth axes. Air data (q-bar, V_e, Mach) are recomputed at the new
    airspeed and altitude. Returns a new record of the same type with ``reference`` set (default
    REFERENCE_MODEL_AT_TIFS_CG).

    Written out component by component (the functions above, expanded), so that one airplane's record of
    floats is transformed with the math module (no numpy on 0-d values) and an ensemble's with numpy ufuncs;
    the two give the same numbers.
    """
    s = model_state
    r_bar = np.asarray(r_bar, dtype=float)
    ref = getattr(type(s), "REFERENCE_MODEL_AT_TIFS_CG", 1) if reference is None else reference
    if all(isinstance(getattr(s, k), (float, np.floating)) for k in _POINT_FIELDS):
        try:
            changes = _at_point(s, r_bar.tolist(), exact, _SCALAR_MATH)
        except (ArithmeticError, ValueError):
            changes = None  # a zero speed: numpy's NaN below
        if changes is not None:
            return dataclasses.replace(s, reference=int(ref), **{k: float(v) for k, v in changes.items()})
    with np.errstate(invalid="ignore", divide="ignore"):
        changes = _at_point(s, r_bar.tolist(), exact, _VECTOR_MATH)
    return dataclasses.replace(s, reference=int(ref), **{k: scalar_or_array(v) for k, v in changes.items()})


_POINT_FIELDS = (
    "u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "p_dot", "q_dot", "r_dot", "airspeed", "alpha", "beta",
    "airspeed_dot", "alpha_dot", "beta_dot", "inertial_speed", "alpha_inertial", "beta_inertial", "n_x", "n_y",
    "n_z", "north", "east", "down", "altitude",
)  # fmt: skip


class _Math:
    """The functions :func:`_at_point` uses, from the math module (floats) or numpy (arrays)."""

    def __init__(self, lib, clip1, isa):
        self.sin, self.cos, self.sqrt, self.hypot = lib.sin, lib.cos, lib.sqrt, lib.hypot
        self.atan2 = getattr(lib, "atan2", None) or lib.arctan2
        self.asin = getattr(lib, "asin", None) or lib.arcsin
        self.clip1, self.isa = clip1, isa


_SCALAR_MATH = _Math(math, codegen_expr.clip1_scalar, codegen_expr.isa_scalar)
_VECTOR_MATH = _Math(np, codegen_expr.clip1_vector, codegen_expr.isa_vector)


def _angles(u, v, w, m: _Math):
    """angles_from_velocity, by components: (V, alpha, beta)."""
    speed = m.sqrt(u * u + v * v + w * w)
    return speed, m.atan2(w, u), m.asin(m.clip1(v / speed))


def _at_point(s, r_bar, exact: bool, m: _Math) -> dict[str, Any]:
    """The changed fields of model_to_tifs_cg (module functions expanded by component)."""
    x, y, z = r_bar
    p, q, r = s.p, s.q, s.r
    pd, qd, rd = s.p_dot, s.q_dot, s.r_dot
    wx, wy, wz = q * z - r * y, r * x - p * z, p * y - q * x  # omega x r_bar
    u, v, w = s.u + wx, s.v + wy, s.w + wz  # (4.10), inertial
    speed, alpha, beta = s.airspeed, s.alpha, s.beta
    ca, sa, cb, sb = m.cos(alpha), m.sin(alpha), m.cos(beta), m.sin(beta)
    ut, vt, wt = speed * ca * cb + wx, speed * sb + wy, speed * sa * cb + wz  # (4.10), total
    sd, ad, bd = s.airspeed_dot, s.alpha_dot, s.beta_dot
    dut = sd * ca * cb - speed * sa * cb * ad - speed * ca * sb * bd + (qd * z - rd * y)
    dvt = sd * sb + speed * cb * bd + (rd * x - pd * z)
    dwt = sd * sa * cb + speed * ca * cb * ad - speed * sa * sb * bd + (pd * y - qd * x)
    airspeed, alpha_t, beta_t = _angles(ut, vt, wt, m)
    inertial_speed, alpha_i, beta_i = _angles(u, v, w, m)
    if not exact:  # (4.13) to (4.15)
        den = speed + q * z
        alpha_t, beta_t = (speed * alpha - q * x) / den, (speed * beta + r * x - p * z) / den
        den_i = s.inertial_speed + q * z
        alpha_i = (s.inertial_speed * s.alpha_inertial - q * x) / den_i
        beta_i = (s.inertial_speed * s.beta_inertial + r * x - p * z) / den_i
    # angle_rates_from_velocity of the total velocity
    spd = m.sqrt(ut * ut + vt * vt + wt * wt)
    airspeed_dot = (ut * dut + vt * dvt + wt * dwt) / spd
    alpha_dot = (ut * dwt - wt * dut) / (ut * ut + wt * wt)
    beta_dot = (spd * dvt - vt * airspeed_dot) / (spd * m.sqrt(ut * ut + wt * wt))
    # body to earth: the transpose of earth_to_body
    sf, cf, st, ct, ss, cs = m.sin(s.phi), m.cos(s.phi), m.sin(s.theta), m.cos(s.theta), m.sin(s.psi), m.cos(s.psi)
    e00, e01, e02 = ct * cs, ct * ss, -st
    e10, e11, e12 = sf * st * cs - cf * ss, sf * st * ss + cf * cs, sf * ct
    e20, e21, e22 = cf * st * cs + sf * ss, cf * st * ss - sf * cs, cf * ct
    off_n, off_e, off_d = e00 * x + e10 * y + e20 * z, e01 * x + e11 * y + e21 * z, e02 * x + e12 * y + e22 * z
    vn, ve, vd = e00 * u + e10 * v + e20 * w, e01 * u + e11 * v + e21 * w, e02 * u + e12 * v + e22 * w
    # (4.5): n + (omega_dot x r + omega x (omega x r)) / g
    n_x = s.n_x + ((qd * z - rd * y) + (q * wz - r * wy)) / G0
    n_y = s.n_y + ((rd * x - pd * z) + (r * wx - p * wz)) / G0
    n_z = s.n_z + ((pd * y - qd * x) + (p * wy - q * wx)) / G0
    altitude = s.altitude - off_d
    rho, a = m.isa(altitude)
    return {
        "north": s.north + off_n,
        "east": s.east + off_e,
        "down": s.down + off_d,
        "altitude": altitude,
        "u": u,
        "v": v,
        "w": w,
        "airspeed": airspeed,
        "alpha": alpha_t,
        "beta": beta_t,
        "airspeed_dot": airspeed_dot,
        "alpha_dot": alpha_dot,
        "beta_dot": beta_dot,
        "dynamic_pressure": 0.5 * rho * airspeed**2,
        "equivalent_airspeed": airspeed * m.sqrt(rho / RHO0),
        "mach": airspeed / a,
        "inertial_speed": inertial_speed,
        "alpha_inertial": alpha_i,
        "beta_inertial": beta_i,
        "gamma": m.atan2(-vd, m.hypot(vn, ve)),
        "chi": m.atan2(ve, vn),
        "n_x": n_x,
        "n_y": n_y,
        "n_z": n_z,
    }
