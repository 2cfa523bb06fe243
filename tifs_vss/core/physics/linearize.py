"""Numerical linearization about a trim: the state, control and gust matrices F, G, J of eqs. (2.34) and (6.1),
x-dot = F x + G u + J v, and the report's dimensional stability and control derivatives (Z_alpha, M_q, ...).

Central differences of the full nonlinear equations (or the small-angle set, if the trim used it), with the
implicit alpha-dot terms solved; states, controls and gusts in SI, the longitudinal and lateral sets as the
report's control laws use them. Design notes (states, controls, gusts, the derivatives' definitions): docs/physics.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import transforms
from .rigid_body import Gust, air_flow
from .trim import TrimResult

STATES = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi", "h")
LONGITUDINAL = ("V", "alpha", "q", "theta")
LATERAL = ("beta", "p", "r", "phi")
GUSTS = ("V_g", "alpha_g", "beta_g", "p_g", "q_g", "r_g")
_GUST_FIELDS = {"V_g": "airspeed_g", "alpha_g": "alpha_g", "beta_g": "beta_g", "p_g": "p_g", "q_g": "q_g", "r_g": "r_g"}
DERIVATIVE_VARIABLES = ("V", "alpha", "alpha_dot", "beta", "beta_dot", "p", "q", "r", "h")

# central-difference steps
_STEP = {"V": 1e-3, "h": 0.5, "alpha": 1e-6, "beta": 1e-6, "p": 1e-6, "q": 1e-6, "r": 1e-6}
_STEP.update({"phi": 1e-6, "theta": 1e-6, "psi": 1e-6, "alpha_dot": 1e-6, "beta_dot": 1e-6})
_STEP.update({"V_g": 1e-3, "alpha_g": 1e-6, "beta_g": 1e-6, "p_g": 1e-6, "q_g": 1e-6, "r_g": 1e-6})
_CONTROL_STEP = 1e-6  # [rad] (or [1])
_THRUST_STEP = 1.0  # [N]


@dataclass
class LinearModel:
    """x-dot = F x + G u + J v about a trim (perturbation variables, SI). See docs/physics.md."""

    F: np.ndarray
    G: np.ndarray
    J: np.ndarray
    states: tuple[str, ...]
    controls: tuple[str, ...]
    gusts: tuple[str, ...]
    x0: dict[str, float]  # trim values of the states
    u0: dict[str, float]  # trim values of the controls (and thrust)
    derivatives: dict[str, float] = field(default_factory=dict)
    trim: TrimResult | None = field(default=None, repr=False)

    def index(self, names: Sequence[str], of: str = "states") -> list[int]:
        pool = getattr(self, of)
        missing = [n for n in names if n not in pool]
        if missing:
            raise KeyError(f"{missing} not among the {of} {list(pool)}")
        return [pool.index(n) for n in names]

    def subsystem(
        self,
        states: Sequence[str],
        controls: Sequence[str] | None = None,
        gusts: Sequence[str] | None = None,
    ) -> LinearModel:
        """The rows and columns of ``states`` (and the chosen controls and gusts): the coupling to the other
        states is dropped, as in the report's separate longitudinal and lateral sets."""
        controls = tuple(controls) if controls is not None else self.controls
        gusts = tuple(gusts) if gusts is not None else self.gusts
        i = self.index(states)
        j = self.index(controls, "controls")
        k = self.index(gusts, "gusts")
        return LinearModel(
            F=self.F[np.ix_(i, i)],
            G=self.G[np.ix_(i, j)],
            J=self.J[np.ix_(i, k)],
            states=tuple(states),
            controls=controls,
            gusts=gusts,
            x0={n: self.x0[n] for n in states},
            u0={n: self.u0[n] for n in controls},
            derivatives=self.derivatives,
            trim=self.trim,
        )

    def longitudinal(self, controls: Sequence[str] | None = None) -> LinearModel:
        """(V, alpha, q, theta) with elevator, throttle, direct-lift flap (those the aircraft has) by default."""
        if controls is None:
            controls = [c for c in ("elevator", "throttle", "direct_lift_flap", "thrust") if c in self.controls]
        return self.subsystem(LONGITUDINAL, controls, ("V_g", "alpha_g", "q_g"))

    def lateral(self, controls: Sequence[str] | None = None) -> LinearModel:
        """(beta, p, r, phi) with aileron, rudder, side-force surface (those the aircraft has) by default."""
        if controls is None:
            controls = [c for c in ("aileron", "rudder", "side_force_surface") if c in self.controls]
        return self.subsystem(LATERAL, controls, ("beta_g", "p_g", "r_g"))

    def eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.F)

    def to_dict(self) -> dict[str, Any]:
        return {
            "states": list(self.states),
            "controls": list(self.controls),
            "gusts": list(self.gusts),
            "F": self.F.tolist(),
            "G": self.G.tolist(),
            "J": self.J.tolist(),
            "x0": self.x0,
            "u0": self.u0,
            "derivatives": self.derivatives,
        }


def _full_state(dyn, s: dict[str, float]) -> np.ndarray:
    vel = transforms.velocity_from_angles(s["V"], s["alpha"], s["beta"])
    x = np.concatenate(
        [[0.0, 0.0, dyn.altitude_origin - s["h"]], vel, [s["p"], s["q"], s["r"], s["phi"], s["theta"], s["psi"]]]
    )
    return dyn.from_full(x)


def _reduced_derivative(dyn, s: dict[str, float], controls, gust, thrust) -> np.ndarray:
    """d/dt of the STATES vector from the nonlinear equations."""
    x = _full_state(dyn, s)
    xd = dyn.derivatives(x, controls, gust, thrust)
    if dyn.equations == "full":
        vel = transforms.velocity_from_angles(s["V"], s["alpha"], s["beta"])
        vdot, adot, bdot = transforms.angle_rates_from_velocity(vel, xd[3:6])
    else:
        vdot, adot, bdot = xd[3], xd[4], xd[5]
    return np.array([vdot, adot, bdot, xd[6], xd[7], xd[8], xd[9], xd[10], xd[11], -xd[2]], dtype=float)


def linearize(trim_result: TrimResult) -> LinearModel:
    """F, G, J and the dimensional derivatives about a trim (docs/physics.md)."""
    tr = trim_result
    dyn = tr.dynamics
    o = tr.outputs
    s0 = {
        "V": o["inertial_speed"],
        "alpha": o["alpha_inertial"],
        "beta": o["beta_inertial"],
        "p": o["p"],
        "q": o["q"],
        "r": o["r"],
        "phi": o["phi"],
        "theta": o["theta"],
        "psi": o["psi"],
        "h": o["altitude"],
    }
    u0 = dict(tr.controls)
    control_names = (*tr.aircraft.control_names, "thrust")

    def f(s=None, controls=None, gust=None, thrust=None):
        return _reduced_derivative(dyn, s or s0, controls or u0, gust, thrust)

    n = len(STATES)
    F = np.zeros((n, n))
    for j, name in enumerate(STATES):
        h = _STEP[name]
        sp, sm = dict(s0), dict(s0)
        sp[name] += h
        sm[name] -= h
        F[:, j] = (f(sp) - f(sm)) / (2 * h)
    G = np.zeros((n, len(control_names)))
    for j, name in enumerate(control_names):
        if name == "thrust":
            G[:, j] = (f(thrust=tr.thrust + _THRUST_STEP) - f(thrust=tr.thrust - _THRUST_STEP)) / (2 * _THRUST_STEP)
            continue
        up, um = dict(u0), dict(u0)
        up[name] += _CONTROL_STEP
        um[name] -= _CONTROL_STEP
        G[:, j] = (f(controls=up) - f(controls=um)) / (2 * _CONTROL_STEP)
    J = np.zeros((n, len(GUSTS)))
    for j, name in enumerate(GUSTS):
        h = _STEP[name]
        gp = Gust(**{_GUST_FIELDS[name]: h})
        gm = Gust(**{_GUST_FIELDS[name]: -h})
        J[:, j] = (f(gust=gp) - f(gust=gm)) / (2 * h)
    return LinearModel(
        F=F,
        G=G,
        J=J,
        states=STATES,
        controls=control_names,
        gusts=GUSTS,
        x0=s0,
        u0={**u0, "thrust": tr.thrust},
        derivatives=dimensional_derivatives(tr),
        trim=tr,
    )


def _wind_forces_moments(tr: TrimResult, flow: dict, controls, thrust):
    res = tr.aircraft.aero(flow, controls, thrust)
    fw = transforms.apply(transforms.body_to_wind(flow["alpha"], flow["beta"]), res.force_body)
    return np.concatenate([fw, res.moment_body])


def dimensional_derivatives(tr: TrimResult) -> dict[str, float]:
    """The report's dimensional derivatives at a trim (docs/physics.md), SI units, plus the trim values used."""
    ac = tr.aircraft
    dyn = tr.dynamics
    x = dyn.from_full(tr.x)
    ev = dyn.evaluate(x, tr.controls)
    flow0 = {k: (float(v) if np.ndim(v) == 0 else v) for k, v in ev.flow.items()}
    speed = flow0["V"]
    m = ac.mass
    ixx, iyy, izz = ac.inertia[0, 0], ac.inertia[1, 1], ac.inertia[2, 2]
    ixz = -ac.inertia[0, 2]
    det = ixx * izz - ixz**2

    def with_flow(name, value):
        fl = dict(flow0)
        if name in ("V", "h"):
            v = value if name == "V" else speed
            h = value if name == "h" else flow0["h_p"]
            fl.update({k: fl_v for k, fl_v in air_flow(v, h).items() if k in ("V", "h_p", "qbar", "V_e", "mach")})
        else:
            fl[name] = value
        return fl

    out: dict[str, float] = {}

    def record(var, d):
        # d = d/dx of (X_W, Y_W, Z_W, L, M, N)
        out[f"D_{var}"] = float(-d[0] / m)
        out[f"Y_{var}"] = float(d[1] / (m * speed))
        out[f"Z_{var}"] = float(d[2] / (m * speed))
        out[f"L_{var}"] = float(d[3] / ixx)
        out[f"M_{var}"] = float(d[4] / iyy)
        out[f"N_{var}"] = float(d[5] / izz)
        out[f"Lp_{var}"] = float((izz * d[3] + ixz * d[5]) / det)  # L'_x
        out[f"Np_{var}"] = float((ixx * d[5] + ixz * d[3]) / det)  # N'_x

    base_key = {"h": "h_p"}
    for var in DERIVATIVE_VARIABLES:
        h = _STEP[var]
        v0 = flow0[base_key.get(var, var)]
        d = (
            _wind_forces_moments(tr, with_flow(var, v0 + h), tr.controls, None)
            - _wind_forces_moments(tr, with_flow(var, v0 - h), tr.controls, None)
        ) / (2 * h)
        record(var, d)
    for cname, spec in ac.controls.items():
        up, um = dict(tr.controls), dict(tr.controls)
        up[cname] += _CONTROL_STEP
        um[cname] -= _CONTROL_STEP
        d = (_wind_forces_moments(tr, flow0, up, None) - _wind_forces_moments(tr, flow0, um, None)) / (
            2 * _CONTROL_STEP
        )
        record(spec.symbol, d)
    d = (
        _wind_forces_moments(tr, flow0, tr.controls, tr.thrust + _THRUST_STEP)
        - _wind_forces_moments(tr, flow0, tr.controls, tr.thrust - _THRUST_STEP)
    ) / (2 * _THRUST_STEP)
    record("T", d)
    out.update(
        trim_V=float(speed),
        trim_alpha=float(flow0["alpha"]),
        trim_qbar=float(flow0["qbar"]),
        trim_thrust=float(tr.thrust),
        mass=float(m),
    )
    return out
