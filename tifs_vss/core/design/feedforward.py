"""The feedforward of the model-following law from the linearized TIFS (report Sections II.3, II.4 and V): the
solution of eq. (2.34), its lumped form of Tables 5.1 and 5.3, the equations-of-motion form (5.2)-(5.4), gust
compensation (6.2)-(6.5) and the velocity-mismatch pseudo state (2.40)-(2.54).

Design notes (the motion vector, each form's equations): docs/model_following.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..blocks.gain_set import (
    CHANNEL_CONTROLS,
    CHANNEL_EQUATIONS,
    CONTROL_SYMBOLS,
    CONTROLS,
    DEFAULT_GUSTS,
    DEFAULT_SUBSTITUTIONS,
    DYNAMIC_ROWS,
    EOM_EQUATIONS,
    EOM_VARIABLES,
    MOTION,
    RATE_OF,
    SIGNALS,
    EquationsOfMotion,
    Gain,
    SynthesisError,
    eom_derivative_unit,
    motion_signals,
)
from ..contract.units import G0
from ..physics.linearize import GUSTS, STATES, LinearModel

_MOTION_STEP = {"V": 1e-3, "V_dot": 1e-3, "h": 0.5}


def trim_motion(lin: LinearModel) -> dict[str, float]:
    """The motion at the trim of ``lin``: states at their trim values, rates zero."""
    out = dict.fromkeys(MOTION, 0.0)
    out.update({k: float(lin.x0[k]) for k in STATES})
    return out


def signal_map(lin: LinearModel, names: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """d(signal)/d(z) at the trim of ``lin``: one row over :data:`MOTION` per signal (central differences of
    :func:`motion_signals`), so that the increment of each signal is S z for a small motion z."""
    z0 = trim_motion(lin)
    names = tuple(names or SIGNALS)
    cols = []
    for k in MOTION:
        h = _MOTION_STEP.get(k, 1e-6)
        zp, zm = dict(z0), dict(z0)
        zp[k] += h
        zm[k] -= h
        sp, sm = motion_signals(zp), motion_signals(zm)
        cols.append([(sp[n] - sm[n]) / (2 * h) for n in names])
    S = np.array(cols).T
    return {n: S[i] for i, n in enumerate(names)}


# -- feedforward (2.34) and its lumped form -----------------------------------------------------------------------


def default_row_weights(lin: LinearModel, rows: Sequence[str] = DYNAMIC_ROWS) -> np.ndarray:
    """Row weights of the least-squares solve: V-dot / V_trim; rad/s rows as they are; rad/s^2 rows x 1 s."""
    return np.array([1.0 / lin.x0["V"] if r == "V" else 1.0 for r in rows])


@dataclass
class FeedforwardSolution:
    """u = P z, the solution of G_p u_p = x_m-dot - F_p x_m (2.34) over ``rows``; P is (controls x MOTION).

    ``unmatched`` (rows x MOTION) is the part of (x-dot - F x) that the controls cannot produce: zero when G_p
    is square and regular. ``rank`` and ``condition`` describe W G_p.
    """

    controls: tuple[str, ...]
    rows: tuple[str, ...]
    P: np.ndarray
    G: np.ndarray
    F: np.ndarray
    weights: np.ndarray
    unmatched: np.ndarray
    rank: int
    condition: float

    def command(self, z: np.ndarray) -> np.ndarray:
        """u for a motion z (..., 16)."""
        return np.asarray(z) @ self.P.T


def _motion_selectors(rows: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """E_xdot (rows x 16) picks the rates of ``rows``; E_x (states x 16) the states."""
    E_xd = np.zeros((len(rows), len(MOTION)))
    for i, r in enumerate(rows):
        E_xd[i, MOTION.index(RATE_OF[r])] = 1.0
    E_x = np.zeros((len(STATES), len(MOTION)))
    for i, s in enumerate(STATES):
        E_x[i, MOTION.index(s)] = 1.0
    return E_xd, E_x


def feedforward_solution(
    lin: LinearModel,
    controls: Sequence[str] = CONTROLS,
    rows: Sequence[str] = DYNAMIC_ROWS,
    weights: Sequence[float] | None = None,
) -> FeedforwardSolution:
    """Eq. (2.34) by weighted least squares (docs/model_following.md)."""
    controls, rows = tuple(controls), tuple(rows)
    if tuple(lin.states) != STATES:
        raise SynthesisError(f"the linear model's states {lin.states} are not {STATES}")
    ri = lin.index(rows)
    G = lin.G[np.ix_(ri, lin.index(controls, "controls"))]
    F = lin.F[ri, :]
    w = default_row_weights(lin, rows) if weights is None else np.asarray(weights, dtype=float)
    Gw = w[:, None] * G
    pinv = np.linalg.pinv(Gw)
    E_xd, E_x = _motion_selectors(rows)
    rhs = w[:, None] * (E_xd - F @ E_x)  # W (x-dot - F x) over the motion
    P = pinv @ rhs
    unmatched = (np.eye(len(rows)) - Gw @ pinv) @ rhs / w[:, None]
    sv = np.linalg.svd(Gw, compute_uv=False)
    rank = int(np.sum(sv > 1e-10 * sv[0]))
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    return FeedforwardSolution(controls, rows, P, G, F, w, unmatched, rank, cond)


def basis(control: str, substitutions: Mapping[str, Mapping[str, str]] | None = None) -> tuple[str, ...]:
    """The 16 signals of ``control``'s lumped gains: :data:`MOTION` with the substitutions applied."""
    subs = (DEFAULT_SUBSTITUTIONS if substitutions is None else substitutions).get(control, {})
    for k, v in subs.items():
        if k not in MOTION or v not in SIGNALS:
            raise SynthesisError(f"substitution {k} -> {v} for {control}: {k} must be in MOTION, {v} a signal")
    return tuple(subs.get(k, k) for k in MOTION)


def lumped_gains(
    P: np.ndarray,
    controls: Sequence[str],
    smap: Mapping[str, np.ndarray],
    substitutions: Mapping[str, Mapping[str, str]] | None = None,
    *,
    tol: float = 1e-12,
) -> dict[str, dict[str, float]]:
    """The lumped gains of u = P z in each control's signal basis: K_c = P_c S_B^-1 (docs/model_following.md), SI.

    Gains below ``tol`` times the control's largest |P| are dropped (they are round-off)."""
    out = {}
    for i, c in enumerate(controls):
        names = basis(c, substitutions)
        S = np.array([smap[n] for n in names])
        if np.linalg.cond(S) > 1e10:
            raise SynthesisError(f"the signals {list(names)} of {c} are not independent (singular basis)")
        k = np.linalg.solve(S.T, P[i])
        scale = max(float(np.max(np.abs(P[i]))), 1e-300)
        out[c] = {n: float(v) for n, v in zip(names, k, strict=True) if abs(v) > tol * scale}
    return out


# -- equations-of-motion form ---------------------------------------------------------------------------------------


def equations_of_motion(
    lin: LinearModel,
    channel: str | None = None,
    *,
    equations: Sequence[str] | None = None,
    controls: Sequence[str] | None = None,
    density_feedforward: bool = True,
) -> EquationsOfMotion:
    """The equations-of-motion form at the trim of ``lin`` with its dimensional derivatives (docs/model_following.md).

    ``channel`` "longitudinal" is (5.2)-(5.4) with the elevator, throttle and direct-lift flaps; "lateral" the
    y-force, roll and yaw equations with aileron, rudder and side-force surfaces; None all six equations and
    controls. ``density_feedforward=False`` leaves out the h derivatives (the report did, Section 5.2)."""
    if channel is not None and channel not in CHANNEL_EQUATIONS:
        raise SynthesisError(f"channel {channel!r}: expected one of {list(CHANNEL_EQUATIONS)}")
    eqs = tuple(equations or (CHANNEL_EQUATIONS[channel] if channel else tuple(EOM_EQUATIONS)))
    ctl = tuple(controls or (CHANNEL_CONTROLS[channel] if channel else CONTROLS))
    d = lin.derivatives
    derivs: dict[str, Gain] = {}
    src = f"dimensional derivative at {lin.trim.condition.name if lin.trim else 'the trim'} (linearize)"
    for e in eqs:
        pre = EOM_EQUATIONS[e].prefix
        names = [f"{pre}_{v}" for v in EOM_VARIABLES if density_feedforward or v != "h"]
        names += [f"{pre}_{CONTROL_SYMBOLS[c]}" for c in ctl]
        for n in names:
            v = float(d.get(n, 0.0))
            if v != 0.0 and math.isfinite(v):
                derivs[n] = Gain.from_si(v, eom_derivative_unit(n), src)
    return EquationsOfMotion(eqs, ctl, derivs, float(lin.x0["V"]))


# -- gust compensation (6.3) -------------------------------------------------------------------------------------


def gust_compensation(
    lin: LinearModel,
    controls: Sequence[str] = CONTROLS,
    gusts: Sequence[str] = DEFAULT_GUSTS,
    rows: Sequence[str] = DYNAMIC_ROWS,
    weights: Sequence[float] | None = None,
) -> dict[str, dict[str, float]]:
    """u_p = -(G_p' W G_p)^-1 G_p' W J_p v_p (6.3), SI gains ``{control: {gust: value}}``."""
    for g in gusts:
        if g not in GUSTS:
            raise SynthesisError(f"gust {g!r}: expected one of {list(GUSTS)}")
    ri = lin.index(rows)
    G = lin.G[np.ix_(ri, lin.index(controls, "controls"))]
    J = lin.J[np.ix_(ri, lin.index(gusts, "gusts"))]
    w = default_row_weights(lin, rows) if weights is None else np.asarray(weights, dtype=float)
    K = -np.linalg.pinv(w[:, None] * G) @ (w[:, None] * J)
    return {c: {g: float(K[i, j]) for j, g in enumerate(gusts)} for i, c in enumerate(controls)}


# -- velocity mismatch: the pseudo state (2.40)-(2.54) --------------------------------------------------------------


def pseudo_state_matrix(lin: LinearModel, speed_ratio: float) -> np.ndarray:
    """[I + C] of (2.40)-(2.41) on the motion vector: alpha* = alpha + k (theta - alpha) (2.47) and
    alpha-dot* = alpha-dot + k (theta-dot - alpha-dot) (2.46), k = 1 - V_m/V_p, theta-dot = q cos(phi) - r sin(phi)
    linearized at the trim bank."""
    k = 1.0 - float(speed_ratio)
    T = np.eye(len(MOTION))
    ia, iad = MOTION.index("alpha"), MOTION.index("alpha_dot")
    phi0 = float(lin.x0["phi"])
    T[ia, ia] -= k
    T[ia, MOTION.index("theta")] += k
    T[iad, iad] -= k
    T[iad, MOTION.index("q")] += k * math.cos(phi0)
    T[iad, MOTION.index("r")] -= k * math.sin(phi0)
    return T


def pseudo_state_dlf(
    delta_n_z,
    delta_gamma_m,
    *,
    C_L_trim: float,
    C_z_delta_z: float,
    Z_alpha_p: float,
    Z_alpha_m: float,
    V_p: float,
    V_m: float,
    g: float = G0,
):
    """Direct-lift-flap increment of load-factor following with speed mismatch, eq. (2.54), reconstructed.

    Delta delta_z = (C_L,trim / C_z,delta_z) [Delta n_z (1 - Z_alpha,p V_p / (Z_alpha,m V_m))
                    - (1 - V_m/V_p) (Z_alpha,p V_p / g) Delta gamma_m]

    derived from (2.51) with (2.52) Delta n_z,m = (V_m/g) Z_alpha,m Delta alpha_m and (2.53) m/(q-bar S) =
    C_L,trim/g, so Z_delta_z = g C_z,delta_z / (C_L,trim V_p). Two OCR readings are corrected by the derivation:
    the report's "C_3" is the body-axis force derivative C_z,delta_z (= -C_L,delta_z, per rad), and the
    Delta gamma_m term enters with a minus sign (the OCR shows +). Delta n_z is positive down (n_z = -1 in level
    flight), gamma_m in rad, Z_alpha [1/s], V [m/s]. With V_m = V_p and Z_alpha,p = Z_alpha,m it is zero: the
    plant then needs no flap to follow.
    """
    k = 1.0 - V_m / V_p
    return (C_L_trim / C_z_delta_z) * (
        np.asarray(delta_n_z) * (1.0 - Z_alpha_p * V_p / (Z_alpha_m * V_m))
        - k * (Z_alpha_p * V_p / g) * np.asarray(delta_gamma_m)
    )
