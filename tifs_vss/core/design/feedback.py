"""The feedback of the model-following law (report Section V, Tables 5.2 and 5.4): the closed loop of the
linearized TIFS with its actuator lags, and its design, structured (the report's gains, polished) or LQ.

Design notes (the feedback design, its cost and stopping point): docs/model_following.md.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import solve_continuous_are, solve_continuous_lyapunov
from scipy.optimize import minimize

from ..blocks import servo
from ..blocks.gain_set import (
    CONTROLS,
    DYNAMIC_ROWS,
    ERROR_SIGNAL,
    ERRORS,
    INTEGRAL_OF,
    MOTION,
    SynthesisError,
    load_gain_set,
)
from ..contract.units import DEG, FT
from ..physics import atmosphere
from ..physics.linearize import STATES, LinearModel
from .feedforward import signal_map

# -- feedback: closed loop and design -------------------------------------------------------------------------------

DEFAULT_MAX_ERROR = {  # Bryson's rule, largest acceptable error [SI]
    "V": 5.0 * FT,
    "alpha": 1.0 * DEG,
    "beta": 1.0 * DEG,
    "p": 5.0 * DEG,
    "q": 3.0 * DEG,
    "r": 3.0 * DEG,
    "phi": 2.0 * DEG,
    "theta": 1.0 * DEG,
    "int_theta": 1.0 * DEG,
    "int_beta": 1.0 * DEG,
    "int_airspeed": 25.0 * FT,  # the previous loops' integrals: their error held for 5 s
    "int_alpha": 5.0 * DEG,
    "psi": 2.0 * DEG,
    "h": 20.0 * FT,
}
DEFAULT_FEEDBACK_START = "gains/phase_i.yaml"  # the present gains of Tables 5.2 and 5.4
DEFAULT_FEEDBACK_ISLAND = "gains/landing_approach_island.yaml"  # the condition they were designed near
# Loops of the previous gains (Table 5.4, Ref. 4) the design keeps beside the present ones: the integrals of the
# angle-of-attack error to the flaps and of the speed error to the throttle. Without them the flaps and the
# throttle hold a steady error wherever the linear feedforward misses the trim of a new speed (the "improper
# flap motion ... at different flight speeds" of Section 5.2).
DEFAULT_FEEDBACK_PREVIOUS_LOOPS = (("direct_lift_flap", "int_alpha"), ("throttle", "int_airspeed"))
DEFAULT_MAX_CONTROL = {  # largest acceptable feedback increment [rad]
    "elevator": 5.0 * DEG,
    "aileron": 10.0 * DEG,
    "rudder": 5.0 * DEG,
    "throttle": 10.0 * DEG,
    "side_force_surface": 10.0 * DEG,
    "direct_lift_flap": 10.0 * DEG,
}
_STATE_ERROR = {"V": "airspeed", "alpha": "alpha", "beta": "beta", "p": "p", "q": "q", "r": "r"}
_STATE_ERROR.update({"phi": "phi", "theta": "theta", "psi": "psi"})


@dataclass
class ClosedLoop:
    """Error dynamics d/dt [e; xi] = A [e; xi] with the feedback gains (docs/model_following.md)."""

    A: np.ndarray
    states: tuple[str, ...]
    eigenvalues: np.ndarray

    @property
    def stable(self) -> bool:
        return bool(np.all(self.eigenvalues.real < 0.0))

    def modes(self) -> list[dict[str, float]]:
        """Each eigenvalue with its frequency [rad/s] and damping ratio, slowest first."""
        out = []
        for lam in sorted(self.eigenvalues, key=lambda z: abs(z)):
            wn = abs(lam)
            out.append(
                {
                    "real": float(lam.real),
                    "imag": float(lam.imag),
                    "omega_n": float(wn),
                    "zeta": float(-lam.real / wn) if wn > 0 else math.nan,
                }
            )
        return out


def _error_row(name: str, smap: Mapping[str, np.ndarray]) -> np.ndarray:
    if name in ERROR_SIGNAL:
        return smap[ERROR_SIGNAL[name]]
    raise SynthesisError(f"error {name!r}: expected one of {sorted(ERRORS)}")


ACTUATOR_STATE = "act_"  # prefix of the actuator states of a loop with lags


def actuator_lags(path: str | os.PathLike = "servos.yaml") -> dict[str, float]:
    """The surfaces' equivalent first-order lags [s] for the feedback design: 2 zeta / omega_n of each servo of
    Table 4.1 (second order, omega_n = 2 pi f_90), the throttle its thrust lag (Section 5.3: "a time lag on the
    order of one second to a throttle step command")."""
    cfg = servo.load_config(path)
    lags = {c: 2.0 * p.damping_ratio / (2.0 * math.pi * p.phase_90_frequency) for c, p in cfg.hydraulic.items()}
    lags["throttle"] = cfg.thrust_time_constant
    return {c: float(lags[c]) for c in CONTROLS if c in lags}


def _loop_matrices(
    lin: LinearModel,
    feedback: Mapping[str, Mapping[str, float]],
    controls: Sequence[str],
    smap: Mapping[str, np.ndarray],
    lags: Mapping[str, float] | None = None,
) -> tuple[np.ndarray, tuple[str, ...], np.ndarray]:
    """(A, state names, K_eff) of the error loop; u_fb = K_eff [e; xi (; delta)]. Without ``lags`` the surfaces
    follow the command at once and the e-dot terms are solved algebraically; with ``lags`` (control -> tau [s],
    every control) each surface increment delta lags its command, delta-dot = (u_fb - delta)/tau, and e-dot =
    F e - G delta is a state expression (states ``act_<control>``). Complex gains give complex matrices (the
    complex-step derivative of :func:`_lq_cost_gradient`)."""
    feedback = {c: {e: k for e, k in d.items() if k != 0.0} for c, d in feedback.items()}  # a 0 gain is no loop
    dtype = np.result_type(float, *(k for d in feedback.values() for k in d.values()))
    nd, nx = len(DYNAMIC_ROWS), len(STATES)
    integrals = sorted({e for d in feedback.values() for e in d if e in INTEGRAL_OF})
    Kz = np.zeros((len(controls), len(MOTION)), dtype)
    Kxi = np.zeros((len(controls), len(integrals)), dtype)
    for c, d in feedback.items():
        if c not in controls:
            raise SynthesisError(f"feedback to {c!r}, which is not among the controls {list(controls)}")
        i = controls.index(c)
        for e, k in d.items():
            if e in INTEGRAL_OF:
                Kxi[i, integrals.index(e)] += k
            else:
                Kz[i] += k * _error_row(e, smap)
    ri = lin.index(DYNAMIC_ROWS)
    G_d = lin.G[np.ix_(ri, lin.index(controls, "controls"))]
    F = lin.F
    K_d, K_x = Kz[:, :nd], Kz[:, nd:]
    S_xi = np.array([_error_row(INTEGRAL_OF[e], smap) for e in integrals]).reshape(len(integrals), -1)
    if lags:
        return _lagged_loop(lin, controls, integrals, K_d, K_x, Kxi, S_xi, lags, feedback)
    M = np.eye(nd) + G_d @ K_d
    A_dx = np.linalg.solve(M, F[ri, :] - G_d @ K_x)
    A_dxi = np.linalg.solve(M, -G_d @ Kxi)
    A_x = F.astype(dtype)
    A_xi = np.zeros((nx, len(integrals)), dtype)
    A_x[ri, :] = A_dx
    A_xi[ri, :] = A_dxi
    A_ix = S_xi[:, :nd] @ A_dx + S_xi[:, nd:]
    A_ii = S_xi[:, :nd] @ A_dxi
    A = np.block([[A_x, A_xi], [A_ix, A_ii]])
    K_eff = np.hstack([K_d @ A_dx + K_x, K_d @ A_dxi + Kxi])
    return _keep(A, K_eff, [*STATES, *integrals], feedback)


def _lagged_loop(lin, controls, integrals, K_d, K_x, Kxi, S_xi, lags, feedback):
    """The error loop of :func:`_loop_matrices` with first-order surface lags: states [e; xi; delta]."""
    missing = [c for c in controls if not lags.get(c, 0.0) > 0.0]
    if missing:
        raise SynthesisError(f"actuator lags must be positive for every control: {missing}")
    nd, nx, ni, nc = len(DYNAMIC_ROWS), len(STATES), len(integrals), len(controls)
    ri = lin.index(DYNAMIC_ROWS)
    F = lin.F
    G = lin.G[:, lin.index(controls, "controls")]
    F_d, G_d = F[ri, :], G[ri, :]
    lam = np.diag([1.0 / lags[c] for c in controls])
    K_e = K_d @ F_d + K_x  # u_fb = K_e e + Kxi xi - K_d G_d delta
    K_eff = np.hstack([K_e, Kxi, -K_d @ G_d])
    A = np.block(
        [
            [F.astype(K_eff.dtype), np.zeros((nx, ni)), -G],
            [S_xi[:, :nd] @ F_d + S_xi[:, nd:], np.zeros((ni, ni)), -S_xi[:, :nd] @ G_d],
            [lam @ K_e, lam @ Kxi, -lam @ (np.eye(nc) + K_d @ G_d)],
        ]
    )
    return _keep(A, K_eff, [*STATES, *integrals, *(ACTUATOR_STATE + c for c in controls)], feedback)


def _keep(A, K_eff, names, feedback):
    """Leave out psi and h unless fed back (psi has no dynamics of its own)."""
    used = {ERROR_SIGNAL.get(e, e) for d in feedback.values() for e in d}
    keep = [i for i, n in enumerate(names) if not (n in ("psi", "h") and n not in used)]
    return A[np.ix_(keep, keep)], tuple(names[i] for i in keep), K_eff[:, keep]


def closed_loop(
    lin: LinearModel,
    feedback: Mapping[str, Mapping[str, float]],
    controls: Sequence[str] = CONTROLS,
    *,
    smap: Mapping[str, np.ndarray] | None = None,
    lags: Mapping[str, float] | None = None,
) -> ClosedLoop:
    """The error dynamics with perfect feedforward, e-dot = F e - G u_fb, u_fb = K (e, e-dot, integrals); with
    ``lags`` (:func:`actuator_lags`) through first-order surface lags (:func:`_loop_matrices`).

    e is the model-minus-TIFS motion over the states of :data:`.linearize.STATES`; error signals are rows of
    :func:`signal_map` over (e-dot, e), so rate errors (airspeed_dot) and accelerometer errors (n_y) are exact
    and the algebraic e-dot terms are solved. psi and h are left out unless fed back (psi has no dynamics of
    its own; leaving h out drops the density gradient from the error dynamics)."""
    A, names, _ = _loop_matrices(lin, feedback, tuple(controls), smap or signal_map(lin), lags)
    return ClosedLoop(A, names, np.linalg.eigvals(A))


def _weight(name: str, emax: Mapping[str, float]) -> float:
    if name not in emax:
        raise SynthesisError(f"no largest acceptable error for {name!r} (max_error)")
    return emax[name]


def lq_cost(
    lin: LinearModel,
    feedback: Mapping[str, Mapping[str, float]],
    controls: Sequence[str] = CONTROLS,
    *,
    max_error: Mapping[str, float] | None = None,
    max_control: Mapping[str, float] | None = None,
    smap: Mapping[str, np.ndarray] | None = None,
    lags: Mapping[str, float] | None = None,
) -> float:
    """J = E int (x' Q x + u' R u) dt over initial errors of covariance diag(e_max^2), Q = diag(1/e_max^2),
    R = diag(1/u_max^2) (Bryson's rule); inf if the loop is not stable. With ``lags`` the surface states start
    at zero and carry no weight; u is the feedback command."""
    emax = {**DEFAULT_MAX_ERROR, **(max_error or {})}
    umax = {**DEFAULT_MAX_CONTROL, **(max_control or {})}
    loop = _lq_loop(lin, feedback, tuple(controls), emax, umax, smap or signal_map(lin), lags)
    return math.inf if loop is None else loop[0]


def _lq_loop(lin, feedback, controls, emax, umax, smap, lags=None):
    """(J, P, L, K, R) of :func:`lq_cost`, None if the loop is not stable: A' P + P A + Q + K' R K = 0 and the
    adjoint A L + L A' + W = 0, W = diag(e_max^2) (0 for the surface states), Q = diag(1/e_max^2), J = tr(P W)."""
    A, names, K = _loop_matrices(lin, feedback, controls, smap, lags)
    if np.max(np.linalg.eigvals(A).real) >= 0.0:
        return None
    error = np.array([not n.startswith(ACTUATOR_STATE) for n in names])
    w2 = np.array([_weight(n, emax) if e else 1.0 for n, e in zip(names, error, strict=True)]) ** 2
    R = np.diag([1.0 / umax[c] ** 2 for c in controls])
    P = solve_continuous_lyapunov(A.T, -(np.diag(np.where(error, 1.0 / w2, 0.0)) + K.T @ R @ K))
    W = np.where(error, w2, 0.0)
    L = solve_continuous_lyapunov(A, -np.diag(W))
    return float(np.trace(P * W)), P, L, K, R


def _lq_cost_gradient(lin, gains_of, theta, controls, emax, umax, smap, lags=None, h: float = 1e-30):
    """J(theta) and its exact gradient (Levine-Athans): dJ = 2 tr(L P dA) + 2 tr(L K' R dK), with dA and dK of
    the loop matrices by complex step (rational in the gains, so exact to rounding). (1e12, 0) if not stable.

    An exact gradient lets the optimizer reach the stationary point itself; with finite differences it stopped
    where rounding hid the slope, and that point moved with the BLAS kernels (docs/reliability_inputs.md)."""
    loop = _lq_loop(lin, gains_of(theta), controls, emax, umax, smap, lags)
    if loop is None:
        return 1e12, np.zeros(len(theta))
    J, P, L, K, R = loop
    LP, LKR = L @ P, L @ K.T @ R
    grad = np.empty(len(theta))
    for j in range(len(theta)):
        probe = np.asarray(theta, dtype=complex)
        probe[j] += 1j * h
        A_j, _, K_j = _loop_matrices(lin, gains_of(probe), controls, smap, lags)
        grad[j] = 2.0 * (np.sum(LP.T * A_j.imag) + np.sum(LKR.T * K_j.imag)) / h
    return J, grad


def _newton_polish(fun_grad, theta: np.ndarray, steps: int = 6, fd: float = 1e-5) -> tuple[np.ndarray, int]:
    """Newton steps on the exact gradient (Hessian by central differences of it) to the stationary point: the
    point then depends on the cost alone, not on where a line search stopped. Returns (theta, steps taken)."""
    n = len(theta)
    for it in range(steps):
        g = fun_grad(theta)[1]
        H = np.empty((n, n))
        for j in range(n):
            d = np.zeros(n)
            d[j] = fd
            H[:, j] = (fun_grad(theta + d)[1] - fun_grad(theta - d)[1]) / (2.0 * fd)
        step = np.linalg.solve(0.5 * (H + H.T), g)
        j, j_new = fun_grad(theta)[0], fun_grad(theta - step)[0]
        if j_new > j + 1e-10 * abs(j):
            return theta, it  # not a descent (out of the stable region, or not near a minimum): keep the point
        theta = theta - step
        if np.max(np.abs(step)) <= 1e-12 * (1.0 + np.max(np.abs(theta))):
            return theta, it + 1
    return theta, steps


def design_structured_feedback(
    lin: LinearModel,
    structure: Mapping[str, Mapping[str, float]] | None = None,
    controls: Sequence[str] = CONTROLS,
    *,
    max_error: Mapping[str, float] | None = None,
    max_control: Mapping[str, float] | None = None,
    maxiter: int = 300,
    lags: Mapping[str, float] | str | None = "servos.yaml",
) -> tuple[dict[str, dict[str, float]], dict[str, float]]:
    """Feedback gains of a fixed structure minimizing :func:`lq_cost` (LQ-optimal output feedback, Levine-Athans),
    and a report ``{"initial_cost", "cost", "iterations", "newton_steps", "gradient"}``.

    The structure -- which error feeds which surface -- is the report's: "the elevator controls primarily pitch
    attitude and rate ... Similar physical arguments for the choice of feed-back error signals to the control
    surfaces are applicable" (Section 2.3). ``structure`` maps control -> error -> starting gain [SI]; default
    :func:`default_feedback_structure` (the present gains of Tables 5.2 and 5.4 with two loops of the previous
    ones, scaled by q-bar). The loop is designed through the surfaces' lags (``lags``: a servo file for
    :func:`actuator_lags`, a mapping, or None for surfaces without lag): without them the cost cannot see that
    a 2-Hz elevator or a 1-s thrust lag make high gains oscillate, and the rate-error gains (V-dot to the
    throttle) are free to grow without bound. Gains are optimized in units of u_max/e_max from that start by
    L-BFGS-B on the exact gradient, then Newton steps to the stationary point (:func:`_newton_polish`); a start
    that is not stable is halved until it is (SynthesisError if none is)."""
    controls = tuple(controls)
    emax = {**DEFAULT_MAX_ERROR, **(max_error or {})}
    umax = {**DEFAULT_MAX_CONTROL, **(max_control or {})}
    smap = signal_map(lin)
    lags = actuator_lags(lags) if isinstance(lags, str) else lags
    if structure is None:
        structure = default_feedback_structure(lin)
    pairs = [(c, e) for c, d in structure.items() if c in controls for e, v in d.items() if v != 0.0]
    if not pairs:
        raise SynthesisError("the feedback structure is empty")
    scale = np.array([umax[c] / _error_scale(e, emax) for c, e in pairs])

    def gains(theta):
        out: dict[str, dict[str, Any]] = {}
        for (c, e), t, sc in zip(pairs, theta, scale, strict=True):
            out.setdefault(c, {})[e] = t * sc if isinstance(t, complex) else float(t * sc)
        return out

    def cost(theta):
        return _lq_cost_gradient(lin, gains, theta, controls, emax, umax, smap, lags)

    theta0 = np.array([structure[c][e] for c, e in pairs]) / scale
    for _ in range(8):
        j0 = cost(theta0)[0]
        if j0 < 1e12:
            break
        theta0 = 0.5 * theta0
    else:
        raise SynthesisError("no stable start for the structured feedback design: give a stabilizing structure")
    res = minimize(cost, theta0, jac=True, method="L-BFGS-B", options={"maxiter": maxiter})
    best, newton = _newton_polish(cost, res.x) if res.fun < j0 else (theta0, 0)
    j, g = cost(best)
    report = {"initial_cost": j0, "cost": float(j), "iterations": int(res.nit), "newton_steps": newton}
    return gains(best), {**report, "gradient": float(np.max(np.abs(g)))}


def default_feedback_structure(lin: LinearModel) -> dict[str, dict[str, float]]:
    """The start of :func:`design_structured_feedback` [SI]: the present gains of Tables 5.2 and 5.4 with the
    previous loops of :data:`DEFAULT_FEEDBACK_PREVIOUS_LOOPS` at their Table 5.4 (Ref. 4) values, all scaled by
    q-bar_island / q-bar (the surfaces' effectiveness goes as q-bar)."""
    present = load_gain_set(DEFAULT_FEEDBACK_START).values("feedback")
    previous_set = load_gain_set(DEFAULT_FEEDBACK_ISLAND)
    previous, island = previous_set.values("feedback"), previous_set.design
    for c, e in DEFAULT_FEEDBACK_PREVIOUS_LOOPS:
        present.setdefault(c, {})[e] = previous[c][e]
    q_island = 0.5 * float(atmosphere.isa(island.altitude).density) * island.airspeed**2
    q_here = 0.5 * float(atmosphere.isa(lin.x0["h"]).density) * lin.x0["V"] ** 2
    return {c: {e: v * q_island / q_here for e, v in d.items()} for c, d in present.items()}


def _error_scale(error: str, emax: Mapping[str, float]) -> float:
    base = INTEGRAL_OF.get(error)
    if base is not None:
        return emax.get(error, emax.get(ERROR_SIGNAL[base], 1.0))
    sig = ERROR_SIGNAL.get(error, error)
    if sig in emax:
        return emax[sig]
    if sig.endswith("_dot") and sig[:-4] in emax:
        return emax[sig[:-4]]  # a rate error of that size over about a second
    return 1.0


def design_feedback(
    lin: LinearModel,
    controls: Sequence[str] = CONTROLS,
    *,
    max_error: Mapping[str, float] | None = None,
    max_control: Mapping[str, float] | None = None,
    integrators: Sequence[str] = ("int_theta", "int_beta", "int_airspeed"),
) -> dict[str, dict[str, float]]:
    """Feedback gains by LQR on the error dynamics (docs/model_following.md), SI ``{control: {error: gain}}``.

    State (V, alpha, beta, p, q, r, phi, theta) errors plus the integrals ``integrators``; Q = diag(1/e_max^2),
    R = diag(1/u_max^2) (Bryson's rule, :data:`DEFAULT_MAX_ERROR`, :data:`DEFAULT_MAX_CONTROL`); u_fb = -K_lqr x
    with x-dot = F x + (-G) u_fb, so the gains are -K_lqr."""
    controls = tuple(controls)
    states = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta")
    emax = {**DEFAULT_MAX_ERROR, **(max_error or {})}
    umax = {**DEFAULT_MAX_CONTROL, **(max_control or {})}
    for e in integrators:
        if e not in INTEGRAL_OF or ERROR_SIGNAL[INTEGRAL_OF[e]] not in states:
            raise SynthesisError(f"integrator {e!r}: expected integrals of {states} ({sorted(INTEGRAL_OF)})")
    si = lin.index(states)
    F = lin.F[np.ix_(si, si)]
    G = lin.G[np.ix_(si, lin.index(controls, "controls"))]
    n, ni = len(states), len(integrators)
    A = np.zeros((n + ni, n + ni))
    A[:n, :n] = F
    for j, e in enumerate(integrators):
        A[n + j, states.index(ERROR_SIGNAL[INTEGRAL_OF[e]])] = 1.0
    B = np.vstack([-G, np.zeros((ni, len(controls)))])
    Q = np.diag([1.0 / emax[s] ** 2 for s in states] + [1.0 / emax[e] ** 2 for e in integrators])
    R = np.diag([1.0 / umax[c] ** 2 for c in controls])
    X = solve_continuous_are(A, B, Q, R)
    K = -np.linalg.solve(R, B.T @ X)  # u_fb = K [e; xi]
    names = [_STATE_ERROR[s] for s in states] + list(integrators)
    return {c: {e: float(K[i, j]) for j, e in enumerate(names)} for i, c in enumerate(controls)}
