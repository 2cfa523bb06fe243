"""Aerodynamic helpers, thin wrappers of the aircraft model with no physics of their own: wind-axis coefficients,
the pitch trim of 3.3.1, the lateral trim C_l = C_n = 0 of 3.3.3, (3.12) and (3.21) inverted, V_e from lift."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from scipy import optimize

from ..contract.units import DEG
from ..physics import tifs_aero, transforms
from ..physics.aircraft import AircraftModel
from .inputs import _RHO0


def coefficients(
    aircraft: AircraftModel,
    controls: Mapping[str, Any],
    *,
    tas,
    altitude,
    alpha=0.0,
    beta=0.0,
    p=0.0,
    q=0.0,
    r=0.0,
    thrust=None,
) -> dict[str, Any]:
    """Wind-axis C_L, C_D, C_Y (any force_axes), the fits' C_l, C_m, C_n, thrust [N], and body forces and moments
    about the c.g. [N, N m] (thrust included) of ``aircraft`` at a flow condition (SI in); unspecified controls
    default. Broadcasts over arrays (floats for scalar inputs)."""
    ctl = aircraft.default_controls()
    ctl.update(controls)
    fl = tifs_aero.flow(alpha=alpha, beta=beta, tas=tas, h_p=altitude, p=p, q=q, r=r)
    res = aircraft.aero(fl, ctl, thrust)
    qs = np.asarray(res.qbar, dtype=float) * aircraft.wing_area
    c = res.coefficients
    if "C_L" in c:
        cl, cd, cy = (np.asarray(c[k], dtype=float) for k in ("C_L", "C_D", "C_Y"))
    else:  # body-axis fits: rotate the aerodynamic force (thrust removed) to wind axes
        t = np.asarray(res.thrust, dtype=float)
        ct, st_ = math.cos(aircraft.thrust_incidence), math.sin(aircraft.thrust_incidence)
        aero_body = np.asarray(res.force_body, dtype=float) - transforms.vec3(t * ct, 0.0 * t, -t * st_)
        fw = transforms.apply(transforms.body_to_wind(alpha, beta), aero_body)
        cd, cy, cl = -fw[..., 0] / qs, fw[..., 1] / qs, -fw[..., 2] / qs
    out = {"C_L": cl, "C_D": cd, "C_Y": cy, **{k: np.asarray(c[k], dtype=float) for k in ("C_l", "C_m", "C_n")}}
    out.update(thrust=np.asarray(res.thrust, dtype=float), qbar=np.asarray(res.qbar, dtype=float), qS=qs)
    out = {k: (float(v) if np.ndim(v) == 0 else v) for k, v in out.items()}
    out["force"] = np.asarray(res.force_body, dtype=float)
    out["moment"] = np.asarray(res.moment_body, dtype=float)
    return out


def _root(fn: Callable[[float], float], lo: float, hi: float, *, x0: float | None = None, xtol=1e-12) -> float:
    """A root of ``fn`` in [lo, hi] (brentq), or by the secant method from ``x0`` if there is no sign change."""
    flo, fhi = fn(lo), fn(hi)
    if np.isfinite(flo) and np.isfinite(fhi) and flo * fhi <= 0:
        return float(optimize.brentq(fn, lo, hi, xtol=xtol))
    start = 0.5 * (lo + hi) if x0 is None else x0
    sol = optimize.root_scalar(fn, x0=start, x1=start + 0.01 * (hi - lo), method="secant", xtol=xtol)
    return float(sol.root) if sol.converged else math.nan


def pitch_trim(
    aircraft: AircraftModel,
    alpha: float,
    *,
    tas: float,
    altitude: float,
    q: float = 0.0,
    controls: Mapping[str, float] | None = None,
) -> tuple[float, float]:
    """(C_L, elevator [rad]) with the elevator trimming the pitching moment about the c.g. at ``alpha``.

    Section 3.3.1: "For trim, Table 3.1 gives C_m,m = 0 = -.31 - .013 alpha - .05 delta_e ... substituting for
    delta_e in the equation for C_L,m ... gives C_L,m,trim = 1.38 + .126 alpha". ``q`` [rad/s] adds the pitch
    rate of a pull-up (4.49).
    """
    base = dict(controls or {})

    def moment(de):
        return coefficients(aircraft, {**base, "elevator": de}, tas=tas, altitude=altitude, alpha=alpha, q=q)["moment"][
            1
        ]

    de = _root(moment, -60 * DEG, 60 * DEG, x0=0.0)
    return coefficients(aircraft, {**base, "elevator": de}, tas=tas, altitude=altitude, alpha=alpha, q=q)["C_L"], de


def lateral_trim(
    aircraft: AircraftModel,
    beta,
    *,
    alpha,
    tas: float,
    altitude: float,
    controls: Mapping[str, Any] | None = None,
    p=0.0,
    r=0.0,
) -> dict[str, Any]:
    """Aileron and rudder [rad] that zero the rolling and yawing moments about the c.g. (C_l = C_n = 0) at
    sideslip ``beta``, the other controls as given: the steady-sideslip trim of Sections 3.3.3 and 4.3.1 ("for
    trim sideslips ... C_l = C_n = 0"). Newton's method, vectorized over arrays of beta, alpha and controls.
    Returns aileron, rudder, C_Y and the largest residual moment [N m]."""
    base = dict(controls or {})
    shape = np.broadcast(np.asarray(beta), np.asarray(alpha), *(np.asarray(v) for v in base.values())).shape
    xa, xr = np.zeros(shape), np.zeros(shape)
    h = 1e-6

    def moments(a, rr):
        c = coefficients(
            aircraft, {**base, "aileron": a, "rudder": rr}, tas=tas, altitude=altitude, alpha=alpha, beta=beta, p=p, r=r
        )
        mom = np.broadcast_to(c["moment"], (*shape, 3))
        return mom[..., 0], mom[..., 2], c

    for _ in range(20):
        L, N, c = moments(xa, xr)
        La, Na, _ = moments(xa + h, xr)
        Lr, Nr, _ = moments(xa, xr + h)
        j00, j01, j10, j11 = (La - L) / h, (Lr - L) / h, (Na - N) / h, (Nr - N) / h
        det = j00 * j11 - j01 * j10
        da = -(j11 * L - j01 * N) / det
        dr = -(-j10 * L + j00 * N) / det
        xa, xr = xa + da, xr + dr
        if np.max(np.abs(da)) + np.max(np.abs(dr)) < 1e-13:
            break
    L, N, c = moments(xa, xr)
    cy = np.broadcast_to(np.asarray(c["C_Y"]), shape)
    res = float(np.max(np.abs(np.concatenate([np.ravel(L), np.ravel(N)]))))
    conv = (lambda x: float(x)) if not shape else (lambda x: np.array(x))
    return {"aileron": conv(xa), "rudder": conv(xr), "C_Y": conv(cy), "residual": res}


def dlf_for_lift(
    tifs: AircraftModel,
    lift_coefficient: float,
    *,
    alpha: float,
    tas: float,
    altitude: float,
    controls: Mapping[str, float] | None = None,
) -> float:
    """The direct-lift-flap deflection [rad] giving ``lift_coefficient`` at ``alpha`` from (3.12), the other
    controls as given (elevator 0 unless given: "C_L_delta_e can be neglected", Section 3.1). Beyond the
    stops the fit is extrapolated (up to +-80 deg) so that margins stay continuous; NaN if even that fails."""
    base = dict(controls or {})

    def err(dz):
        c = coefficients(tifs, {**base, "direct_lift_flap": dz}, tas=tas, altitude=altitude, alpha=alpha)
        return c["C_L"] - lift_coefficient

    lo, hi = -80 * DEG, 80 * DEG
    if err(lo) * err(hi) > 0:
        return math.nan
    return float(optimize.brentq(err, lo, hi, xtol=1e-12))


def throttle_for_thrust(aircraft: AircraftModel, thrust_n: float, *, tas: float, altitude: float) -> float:
    """Throttle [rad] giving ``thrust_n`` [N] from the thrust fit (3.21), extrapolated beyond the travel."""
    lo, hi = aircraft.controls["throttle"].travel
    span = hi - lo

    def err(x):
        return float(tifs_aero.thrust(x, tas, altitude, aircraft)) - thrust_n

    return _root(err, lo - span, hi + span, x0=0.5 * (lo + hi))


def eas_from_lift(aircraft: AircraftModel, lift_coefficient, *, load_factor=1.0, gamma=0.0):
    """V_e [m/s] at which ``lift_coefficient`` carries n W cos(gamma): Section 3.3.1's V_e = (295 (W/S)/C_L)^1/2."""
    cl = np.asarray(lift_coefficient, dtype=float)
    w = aircraft.weight * load_factor * math.cos(gamma)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(cl > 0, np.sqrt(2.0 * w / (_RHO0 * aircraft.wing_area * np.where(cl > 0, cl, 1.0))), np.nan)
    return float(out) if out.ndim == 0 else out
