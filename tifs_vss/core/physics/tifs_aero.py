"""The TIFS aerodynamics and thrust of AFFDL-TR-72-39, evaluated from ``config/tifs.yaml``.

SI access to the aircraft file's fits (C_L 3.12, C_D 3.13, C_Y 3.22, C_l 4.16, C_n 4.17, C_m 4.18, thrust 3.21),
the Table 3.2 mass properties and the Section 3.2 envelope, for the blocks that need TIFS numbers directly: the
servo emulation, the safety trip, the planner. (4.18) and (3.21) are reconstructed from the OCR; (3.21) reproduces
Section 4.4.1's thrust increments at 190 kt. Functions and reconstructions: docs/physics.md.

Late import for the nodes' memory (docs/performance.md, Memory): scipy.optimize, where it is used.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

from . import limits
from .aircraft import AircraftModel, load_aircraft
from .rigid_body import air_flow

TIFS_FILE = "tifs.yaml"
VSS_CONTROLS = ("elevator", "aileron", "rudder", "throttle", "side_force_surface", "direct_lift_flap")


@functools.lru_cache(maxsize=4)
def _cached(path: str) -> AircraftModel:
    return load_aircraft(path)


def load_tifs(path: str = TIFS_FILE, *, cg=None, weight: float | None = None) -> AircraftModel:
    """The TIFS aircraft model; ``cg`` (FRD from 26.6 % MAC [m]) and ``weight`` [N] override the file."""
    ac = _cached(str(path))
    if cg is not None:
        ac = ac.with_cg(cg)
    if weight is not None:
        ac = ac.with_mass(weight / 9.80665)
    return ac


def controls(**values: float) -> dict[str, float]:
    """A complete TIFS control set [SI]: zeros (throttle at mid travel) updated with ``values``."""
    ac = load_tifs()
    out = ac.default_controls()
    unknown = set(values) - set(out)
    if unknown:
        raise KeyError(f"unknown TIFS controls {sorted(unknown)}; known: {list(out)}")
    out.update(values)
    return out


def flow(alpha=0.0, beta=0.0, tas=100.0, h_p=0.0, p=0.0, q=0.0, r=0.0, alpha_dot=0.0, beta_dot=0.0) -> dict:
    """The flow variables of the fits from SI inputs (dynamic pressure, V_e and Mach from the ISA)."""
    return air_flow(tas, h_p, alpha, beta, p, q, r, alpha_dot, beta_dot)


def coefficients(
    control_values: Mapping[str, Any] | None = None,
    *,
    thrust_n=None,
    aircraft: AircraftModel | None = None,
    **flow_values: Any,
) -> dict[str, Any]:
    """Every TIFS coefficient (C_L, C_D, C_Y, C_l, C_m, C_n about 26.6 % MAC) and thrust T [lb].

    ``control_values``: SI by control name (missing ones zero); ``flow_values``: the arguments of :func:`flow`.
    """
    ac = aircraft or load_tifs()
    ctl = ac.default_controls()
    ctl.update(control_values or {})
    env = ac.evaluate(flow(**flow_values), ctl, thrust_n)
    return {k: env[k] for k in ("C_L", "C_D", "C_Y", "C_l", "C_m", "C_n", "T", "C_L_clean")}


def thrust(throttle, tas, h_p, aircraft: AircraftModel | None = None):
    """Static thrust of eq. (3.21) [N] at throttle [rad], true airspeed [m/s] and pressure altitude [m]."""
    ac = aircraft or load_tifs()
    ctl = ac.default_controls()
    ctl["throttle"] = throttle
    return ac.thrust(ctl, tas, h_p)


def side_force_surface_stall(alpha=0.0, beta=0.0, sign: float = 1.0, aircraft: AircraftModel | None = None) -> float:
    """The side-force-surface deflection [rad] of largest (``sign`` > 0) or smallest side force, from (3.22).

    Section 3.3.3: the trim-sideslip range is "limited by side force surface stall". Scalar inputs.
    """
    ac = aircraft or load_tifs()
    lo, hi = ac.controls["side_force_surface"].travel

    def neg_cy(dy):
        return -sign * float(coefficients({"side_force_surface": dy}, alpha=alpha, beta=beta, aircraft=ac)["C_Y"])

    from scipy.optimize import minimize_scalar

    res = minimize_scalar(neg_cy, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
    return float(res.x)


def stall_lift_coefficient(delta_z, fowler_flap=0.0, elevator=0.0, aircraft: AircraftModel | None = None):
    """C_L at the stall angle of attack of (3.15) for the given flap and elevator deflections [rad]."""
    alpha = limits.stall_angle_of_attack(delta_z)
    c = {"direct_lift_flap": delta_z, "fowler_flap": fowler_flap, "elevator": elevator}
    return coefficients(c, alpha=alpha, aircraft=aircraft)["C_L"]


def min_speed_lift_coefficient(delta_z, fowler_flap=0.0, elevator=0.0, aircraft: AircraftModel | None = None):
    """Largest 1 g C_L of the operational limit V >= 1.15 V_s (Section 3.3.1): C_L,stall / 1.15^2."""
    return stall_lift_coefficient(delta_z, fowler_flap, elevator, aircraft) / limits.MIN_SPEED_OVER_STALL_SPEED**2


def envelope(state, controls_si: Mapping[str, Any], aircraft: AircraftModel | None = None) -> dict[str, Any]:
    """The Section 3.2 and 4.3.1 margins (positive inside) of a TIFS state (AircraftState or TrimResult
    outputs) with its controls [SI]; adds ``min_speed`` [1] = C_L,max(1.15 V_s) - C_L."""
    get = state.get if isinstance(state, Mapping) else lambda k: getattr(state, k)
    c = coefficients(
        controls_si,
        alpha=get("alpha"),
        beta=get("beta"),
        tas=get("airspeed"),
        h_p=get("altitude"),
        p=get("p"),
        q=get("q"),
        r=get("r"),
        aircraft=aircraft,
    )
    m = limits.envelope_margins(
        alpha=get("alpha"),
        delta_z=controls_si["direct_lift_flap"],
        lift_coefficient=c["C_L"],
        equivalent_airspeed=get("equivalent_airspeed"),
        fowler_flap=controls_si.get("fowler_flap", 0.0),
        beta=get("beta"),
        rudder=controls_si["rudder"],
        p=get("p"),
        r=get("r"),
        tas=get("airspeed"),
        dynamic_pressure=get("dynamic_pressure"),
    )
    cl_max = min_speed_lift_coefficient(
        controls_si["direct_lift_flap"], controls_si.get("fowler_flap", 0.0), controls_si["elevator"], aircraft
    )
    m["min_speed"] = cl_max - c["C_L"]
    return m
