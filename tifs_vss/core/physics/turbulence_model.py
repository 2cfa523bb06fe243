"""Atmospheric turbulence as a random process: MIL-F-8785C intensities and scale lengths, the Dryden and von
Karman forming filters as one linear system, their spectra, the gust kinematics, and the Rice statistics of
Section 4.4.4 (AFFDL-TR-72-39 Sections 2.5, 4.4.4, eqs. 4.28 to 4.37, and 6.1 to 6.4; MIL-F-8785B/C 3.7).

Gusts are air-mass velocities in body axes FRD (``alpha_g = -w_g / V``, eq. 4.32). The blocks that fly it:
:mod:`..blocks.turbulence`. Design notes: docs/turbulence_and_gust_estimation.md.

Late import for the nodes' memory (docs/performance.md, Memory): scipy.integrate, where it is used.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from scipy import linalg

from ..contract import signals, units
from ..contract.values import scalar_or_array

COMPONENTS = ("u", "v", "w", "p", "q", "r")
MODELS = ("dryden", "von_karman")
SEVERITIES = ("light", "moderate", "severe")

# MIL-F-8785C: light, moderate and severe turbulence are the 1e-2, 1e-3 and 1e-5 probability-of-exceedance
# curves of Fig. 7 (medium/high altitude) and the 15, 30 and 45 kt wind at 20 ft of Fig. 11 (low altitude).
SEVERITY_PROBABILITY = {"light": 1e-2, "moderate": 1e-3, "severe": 1e-5}
SEVERITY_W20_KT = {"light": 15.0, "moderate": 30.0, "severe": 45.0}

# MIL-F-8785C Fig. 7: rms turbulence sigma [ft/s] against altitude [ft], by probability of exceedance.
_POE_ALTITUDE_FT = np.array([500, 1750, 3750, 7500, 15000, 25000, 35000, 45000, 55000, 65000, 75000, 80000.0])
_POE_SIGMA_FPS = {
    2e-1: (3.2, 2.2, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    1e-1: (4.2, 3.6, 3.3, 1.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    1e-2: (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    1e-3: (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),
    1e-4: (11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1),
    1e-5: (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
    1e-6: (18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2),
}
PROBABILITIES = tuple(sorted(_POE_SIGMA_FPS))

# Campbell's rational approximations of the von Karman forming filters, in tau = L/V (MIL-F-8785C's L).
_VK_U_NUM = (0.25, 1.0)
_VK_U_DEN = (0.1987, 1.357, 1.0)
_VK_W_NUM = (0.3398, 2.7478, 1.0)
_VK_W_DEN = (0.1539, 1.9754, 2.9958, 1.0)

MIN_AIRSPEED = 1.0  # [m/s] below this the frozen-turbulence filters are meaningless; outputs are NaN


# -- intensities and scale lengths ---------------------------------------------------------------------


@dataclass(frozen=True)
class TurbulenceSpec:
    """Intensities [m/s], scale lengths [m] and wing span [m] of one turbulence condition (MIL-F-8785C 3.7.2).

    Fields may be numpy arrays (one condition per ensemble member).
    """

    sigma_u: Any
    sigma_v: Any
    sigma_w: Any
    L_u: Any
    L_v: Any
    L_w: Any
    wingspan: Any
    model: str = "dryden"

    def __post_init__(self):
        if self.model not in MODELS:
            raise ValueError(f"turbulence model {self.model!r}: expected one of {list(MODELS)}")
        for name in ("sigma_u", "sigma_v", "sigma_w"):
            if np.any(~(np.asarray(getattr(self, name), dtype=float) >= 0.0)):
                raise ValueError(f"{name} = {getattr(self, name)!r}: expected a finite value >= 0 m/s")
        for name in ("L_u", "L_v", "L_w", "wingspan"):
            if np.any(~(np.asarray(getattr(self, name), dtype=float) > 0.0)):
                raise ValueError(f"{name} = {getattr(self, name)!r}: expected a finite value > 0 m")

    @classmethod
    def isotropic(cls, sigma: float, scale_length: float, wingspan: float, model: str = "dryden") -> TurbulenceSpec:
        """sigma_u = sigma_v = sigma_w = ``sigma`` [m/s], L_u = L_v = L_w = ``scale_length`` [m] (e.g. 4.35)."""
        return cls(sigma, sigma, sigma, scale_length, scale_length, scale_length, wingspan, model)

    def spec(self, altitude: Any = None) -> TurbulenceSpec:
        """A fixed condition does not depend on altitude."""
        return self

    def params(self) -> tuple:
        return (self.sigma_u, self.sigma_v, self.sigma_w, self.L_u, self.L_v, self.L_w, self.wingspan)


def medium_high_altitude_sigma(altitude: Any, probability: float) -> Any:
    """MIL-F-8785C Fig. 7: rms intensity [m/s] at ``altitude`` [m] for a probability of exceedance (1e-2 light,
    1e-3 moderate, 1e-5 severe). Linear between the tabulated altitudes, held beyond them."""
    if probability not in _POE_SIGMA_FPS:
        raise ValueError(f"probability of exceedance {probability!r}: expected one of {list(PROBABILITIES)}")
    h_ft = np.asarray(altitude, dtype=float) / units.FT
    sigma = np.interp(h_ft, _POE_ALTITUDE_FT, _POE_SIGMA_FPS[probability]) * units.FT
    return scalar_or_array(np.where(np.isfinite(h_ft), sigma, np.nan))


@dataclass(frozen=True)
class MilF8785C:
    """Turbulence intensities and scale lengths from height and severity, MIL-F-8785C 3.7.2.

    * low altitude (h <= 1000 ft above ground): L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2,
      sigma_w = 0.1 W_20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4 (h in ft, clipped at 10 ft;
      W_20 the wind at 20 ft: 15, 30 and 45 kt for light, moderate and severe, Fig. 11);
    * medium/high altitude (h >= 2000 ft): isotropic, sigma from Fig. 7 at the severity's probability of
      exceedance, L = 1750 ft (Dryden) or 2500 ft (von Karman);
    * between 1000 and 2000 ft each value is interpolated linearly between its values at 1000 and 2000 ft.

    MIL-F-8785B's medium/high-altitude Dryden model (isotropic, L = 1750 ft) is the same; its low-altitude
    model is not implemented here. ``probability`` and ``w20`` [m/s] override the severity's values.
    Altitude passed to :meth:`spec` is pressure altitude [m]; height above ground is that minus
    ``ground_elevation`` [m].
    """

    severity: str = "moderate"
    model: str = "dryden"
    wingspan: float = 105.3 * units.FT
    ground_elevation: float = 0.0
    probability: float | None = None
    w20: float | None = None

    def __post_init__(self):
        if self.severity not in SEVERITIES:
            raise ValueError(f"severity {self.severity!r}: expected one of {list(SEVERITIES)}")
        if self.model not in MODELS:
            raise ValueError(f"turbulence model {self.model!r}: expected one of {list(MODELS)}")
        if self.probability is not None and self.probability not in _POE_SIGMA_FPS:
            raise ValueError(f"probability {self.probability!r}: expected one of {list(PROBABILITIES)}")

    def spec(self, altitude: Any) -> TurbulenceSpec:
        """Intensities and scale lengths at pressure altitude ``altitude`` [m]."""
        if altitude is None:
            raise ValueError("MIL-F-8785C intensities and scale lengths need the altitude")
        probability = self.probability if self.probability is not None else SEVERITY_PROBABILITY[self.severity]
        w20 = self.w20 if self.w20 is not None else SEVERITY_W20_KT[self.severity] * units.KT
        h = np.maximum((np.asarray(altitude, dtype=float) - self.ground_elevation) / units.FT, 10.0)
        l_high = 1750.0 if self.model == "dryden" else 2500.0

        def low(h_ft):
            k = 0.177 + 0.000823 * h_ft
            sigma_w = 0.1 * w20 / units.FT
            return sigma_w / k**0.4, sigma_w, h_ft / k**1.2, h_ft

        def high(h_ft):
            sigma = medium_high_altitude_sigma(h_ft * units.FT, probability) / units.FT
            return sigma, sigma, l_high, l_high

        lo, hi = low(np.minimum(h, 1000.0)), high(np.maximum(h, 2000.0))
        t = np.clip((h - 1000.0) / 1000.0, 0.0, 1.0)
        s_uv, s_w, l_uv, l_w = (scalar_or_array((1.0 - t) * a + t * b) for a, b in zip(lo, hi, strict=True))
        ft = units.FT
        return TurbulenceSpec(s_uv * ft, s_uv * ft, s_w * ft, l_uv * ft, l_uv * ft, l_w * ft, self.wingspan, self.model)


class IntensityModel(Protocol):
    def spec(self, altitude: Any) -> TurbulenceSpec: ...


# -- gust records and kinematics -------------------------------------------------------------------------


@dataclass(frozen=True)
class GustSample:
    """Turbulence at the c.g.: air-mass velocity [m/s] and rate increments [rad/s], body axes FRD."""

    u_g: Any
    v_g: Any
    w_g: Any
    p_g: Any
    q_g: Any
    r_g: Any

    def as_array(self) -> np.ndarray:
        """Shape (..., 6) in COMPONENTS order."""
        return np.stack(np.broadcast_arrays(*(np.asarray(getattr(self, f"{c}_g"), float) for c in COMPONENTS)), -1)

    @classmethod
    def from_array(cls, x: np.ndarray) -> GustSample:
        return cls(*(scalar_or_array(x[..., i]) for i in range(6)))

    @classmethod
    def zeros(cls, shape: tuple = ()) -> GustSample:
        return cls.from_array(np.zeros((*shape, 6)))

    def __add__(self, other: GustSample) -> GustSample:
        return GustSample.from_array(self.as_array() + other.as_array())


def air_angles(u: Any, v: Any, w: Any) -> tuple[Any, Any, Any]:
    """Speed [m/s], angle of attack and sideslip [rad] of a body-axis velocity (Fig. 2.2).

    alpha = atan2(w, u), beta = asin(v / V): u = V cos(alpha) cos(beta), v = V sin(beta), w = V sin(alpha) cos(beta).
    """
    u, v, w = (np.asarray(x, dtype=float) for x in (u, v, w))
    speed = np.sqrt(u * u + v * v + w * w)
    with np.errstate(invalid="ignore", divide="ignore"):
        beta = np.arcsin(np.clip(v / speed, -1.0, 1.0))
    return (
        scalar_or_array(speed),
        scalar_or_array(np.arctan2(w, u)),
        scalar_or_array(np.where(speed > 0.0, beta, np.nan)),
    )


def body_velocity(speed: Any, alpha: Any, beta: Any) -> tuple[Any, Any, Any]:
    """Inverse of :func:`air_angles`: (u, v, w) [m/s] from speed, alpha and beta."""
    speed, alpha, beta = (np.asarray(x, dtype=float) for x in (speed, alpha, beta))
    cb = np.cos(beta)
    return (
        scalar_or_array(speed * np.cos(alpha) * cb),
        scalar_or_array(speed * np.sin(beta)),
        scalar_or_array(speed * np.sin(alpha) * cb),
    )


def gust_angles(v_inertial: Sequence[Any], v_air: Sequence[Any]) -> tuple[Any, Any, Any]:
    """alpha_g, beta_g [rad] and airspeed_g [m/s] between the inertial and the air-relative body velocity.

    Exact: alpha_g = alpha_T - alpha_I, beta_g = beta_T - beta_I, V_g = V_T - V_I (Section 2.1 notation).
    """
    v_i, a_i, b_i = air_angles(*v_inertial)
    v_t, a_t, b_t = air_angles(*v_air)
    return (
        scalar_or_array(np.asarray(a_t) - a_i),
        scalar_or_array(np.asarray(b_t) - b_i),
        scalar_or_array(np.asarray(v_t) - v_i),
    )


def wind_at(gust: Any, r: Sequence[float]) -> tuple[Any, Any, Any]:
    """Air-mass velocity [m/s] at body position ``r`` [m] (from the c.g., FRD) in the linear gust field of
    ``gust`` (a GustSample or GustEstimate): ``W(r) = W_cg - omega_g x r`` (docs/turbulence_and_gust_estimation.md)."""
    rx, ry, rz = (float(c) for c in r)
    p, q, rr = (np.asarray(getattr(gust, k), dtype=float) for k in ("p_g", "q_g", "r_g"))
    u, v, w = (np.asarray(getattr(gust, k), dtype=float) for k in ("u_g", "v_g", "w_g"))
    return (
        scalar_or_array(u - (q * rz - rr * ry)),
        scalar_or_array(v - (rr * rx - p * rz)),
        scalar_or_array(w - (p * ry - q * rx)),
    )


def gust_record(
    sample: GustSample,
    airspeed: Any,
    *,
    inertial_velocity: Sequence[Any] | None = None,
    source: int | None = None,
    frame: int = 0,
    stamp: float = math.nan,
) -> Any:
    """The GustEstimate record of a turbulence sample.

    ``alpha_g, beta_g, airspeed_g`` are exact for the given inertial body velocity (u, v, w) [m/s]; without
    one the aircraft is taken to fly at ``airspeed`` [m/s] along its x axis (alpha_I = beta_I = 0).
    """
    if inertial_velocity is None:
        airspeed = np.asarray(airspeed, dtype=float)
        inertial_velocity = (airspeed, np.zeros_like(airspeed), np.zeros_like(airspeed))
    v_i = tuple(np.asarray(x, dtype=float) for x in inertial_velocity)
    v_t = (v_i[0] - sample.u_g, v_i[1] - sample.v_g, v_i[2] - sample.w_g)
    alpha_g, beta_g, airspeed_g = gust_angles(v_i, v_t)
    return signals.GustEstimate(
        stamp=stamp,
        frame=frame,
        source=signals.GustEstimate.SOURCE_CANNED if source is None else source,
        alpha_g=alpha_g,
        beta_g=beta_g,
        airspeed_g=airspeed_g,
        **{f"{c}_g": getattr(sample, f"{c}_g") for c in COMPONENTS},
    )


# -- forming filters as one linear system ----------------------------------------------------------------


def _tf_coefficients(component: str, spec: TurbulenceSpec, airspeed: Any) -> tuple[list, list]:
    """Numerator and denominator (highest power of s first) of one component's forming filter.

    For q and r this is the whole filter from the w (or v) noise: (s/V)/(1 + tau s) times H_w (or -H_v).
    """
    V = np.asarray(airspeed, dtype=float)
    if component in ("q", "r"):
        base = "w" if component == "q" else "v"
        num, den = _tf_coefficients(base, spec, V)
        tau = (4.0 if component == "q" else 3.0) * np.asarray(spec.wingspan) / (math.pi * V)
        sign = 1.0 if component == "q" else -1.0
        return _polymul(num, [sign / V, 0.0 * V]), _polymul(den, [tau, 1.0 + 0.0 * V])
    if component == "p":
        b, lw, sw = np.asarray(spec.wingspan), np.asarray(spec.L_w), np.asarray(spec.sigma_w)
        phi0_one_sided = sw**2 / (V * lw) * 0.8 * (math.pi * lw / (4.0 * b)) ** (1.0 / 3.0)
        return [np.sqrt(math.pi * phi0_one_sided)], [4.0 * b / (math.pi * V), 1.0 + 0.0 * V]
    sigma = np.asarray(getattr(spec, f"sigma_{component}"), dtype=float)
    L = np.asarray(getattr(spec, f"L_{component}"), dtype=float)
    tau = L / V
    if component == "u":
        gain = sigma * np.sqrt(2.0 * L / V)
        if spec.model == "dryden":
            return [gain], [tau, 1.0 + 0.0 * tau]
        return _scaled(_VK_U_NUM, tau, gain), _scaled(_VK_U_DEN, tau, 1.0)
    gain = sigma * np.sqrt(L / V)
    if spec.model == "dryden":
        return [gain * math.sqrt(3.0) * tau, gain + 0.0 * tau], [tau**2, 2.0 * tau, 1.0 + 0.0 * tau]
    return _scaled(_VK_W_NUM, tau, gain), _scaled(_VK_W_DEN, tau, 1.0)


def forming_filter(component: str, spec: TurbulenceSpec, airspeed: float) -> tuple[np.ndarray, np.ndarray]:
    """Transfer function (num, den), highest power of s first, from unit white noise to one gust component.

    Its two-sided PSD is |H(i omega)|^2 / (2 pi) (:func:`psd` with ``form="filter"``). Scalar parameters only.
    """
    _check_component(component)
    num, den = _tf_coefficients(component, spec, airspeed)
    return np.array([float(c) for c in num]), np.array([float(c) for c in den])


def _scaled(coeffs: Sequence[float], tau: np.ndarray, gain: Any) -> list:
    n = len(coeffs) - 1
    return [gain * c * tau ** (n - i) for i, c in enumerate(coeffs)]


def _polymul(a: list, b: list) -> list:
    out = [0.0] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] = out[i + j] + x * y
    return out


def _ocf(num: list, den: list) -> tuple[np.ndarray, np.ndarray]:
    """Observer canonical form (A, B) of num/den; the output is the first state. Batched over leading dims."""
    n = len(den) - 1
    if len(num) > n:
        raise ValueError("forming filter must be strictly proper")
    shape = np.broadcast(*(np.asarray(c) for c in (*num, *den))).shape
    lead = np.asarray(den[0], dtype=float)
    a = [np.broadcast_to(np.asarray(c, dtype=float) / lead, shape) for c in den[1:]]
    b = [np.broadcast_to(np.asarray(c, dtype=float) / lead, shape) for c in [0.0] * (n - len(num)) + list(num)]
    A = np.zeros((*shape, n, n))
    B = np.zeros((*shape, n))
    for i in range(n):
        A[..., i, 0] = -a[i]
        if i + 1 < n:
            A[..., i, i + 1] = 1.0
        B[..., i] = b[i]
    return A, B


def _with_rate_state(A: np.ndarray, B: np.ndarray, gain: np.ndarray, tau: np.ndarray):
    """Append x' = -x/tau + gain/tau * dy/dt to a system whose output y is its first state."""
    n = A.shape[-1]
    shape = np.broadcast_shapes(A.shape[:-2], np.shape(gain), np.shape(tau))
    A2 = np.zeros((*shape, n + 1, n + 1))
    B2 = np.zeros((*shape, n + 1))
    A2[..., :n, :n] = A
    B2[..., :n] = B
    g = (np.asarray(gain) / np.asarray(tau))[..., None]
    A2[..., n, :n] = g * A[..., 0, :]
    A2[..., n, n] = -1.0 / np.asarray(tau)
    B2[..., n] = (np.asarray(gain) / np.asarray(tau)) * B[..., 0]
    return A2, B2


@dataclass(frozen=True)
class GustSystem:
    """All six components as one continuous system x' = A x + B n, y = C x, n four unit white noises (u, v, w, p).

    ``A`` (..., ns, ns), ``B`` (..., ns, 4), ``C`` (6, ns) in COMPONENTS order; outputs are states.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray


def gust_system(spec: TurbulenceSpec, airspeed: Any) -> GustSystem:
    """The forming filters of ``spec`` at true airspeed ``airspeed`` [m/s] as one linear system."""
    V = np.asarray(airspeed, dtype=float)
    b = np.asarray(spec.wingspan, dtype=float)
    blocks = []  # (A, B) per noise input
    outputs = []  # (component, state index within its block)
    A_u, B_u = _ocf(*_tf_coefficients("u", spec, V))
    blocks.append((A_u, B_u))
    outputs.append([("u", 0)])
    A_v, B_v = _ocf(*_tf_coefficients("v", spec, V))
    A_v, B_v = _with_rate_state(A_v, B_v, -1.0 / V, 3.0 * b / (math.pi * V))
    blocks.append((A_v, B_v))
    outputs.append([("v", 0), ("r", A_v.shape[-1] - 1)])
    A_w, B_w = _ocf(*_tf_coefficients("w", spec, V))
    A_w, B_w = _with_rate_state(A_w, B_w, 1.0 / V, 4.0 * b / (math.pi * V))
    blocks.append((A_w, B_w))
    outputs.append([("w", 0), ("q", A_w.shape[-1] - 1)])
    A_p, B_p = _ocf(*_tf_coefficients("p", spec, V))
    blocks.append((A_p, B_p))
    outputs.append([("p", 0)])

    sizes = [blk[0].shape[-1] for blk in blocks]
    ns = sum(sizes)
    shape = np.broadcast_shapes(*(blk[0].shape[:-2] for blk in blocks))
    A = np.zeros((*shape, ns, ns))
    B = np.zeros((*shape, ns, len(blocks)))
    C = np.zeros((len(COMPONENTS), ns))
    k = 0
    for j, ((Ab, Bb), outs, size) in enumerate(zip(blocks, outputs, sizes, strict=True)):
        A[..., k : k + size, k : k + size] = Ab
        B[..., k : k + size, j] = Bb
        for comp, idx in outs:
            C[COMPONENTS.index(comp), k + idx] = 1.0
        k += size
    return GustSystem(A, B, C)


def discretize(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretization of x' = A x + B n (unit white noise): x_{k+1} = Phi x_k + w_k, w_k ~ N(0, Q).

    Van Loan (1978): expm([[-A, B B'], [0, A']] dt) = [[., G12], [0, G22]], Phi = G22', Q = Phi G12. Batched.
    """
    n = A.shape[-1]
    shape = A.shape[:-2]
    M = np.zeros((*shape, 2 * n, 2 * n))
    M[..., :n, :n] = -A
    M[..., :n, n:] = B @ np.swapaxes(B, -1, -2)
    M[..., n:, n:] = np.swapaxes(A, -1, -2)
    E = linalg.expm(M * dt)
    Phi = np.swapaxes(E[..., n:, n:], -1, -2)
    Q = Phi @ E[..., :n, n:]
    return Phi, 0.5 * (Q + np.swapaxes(Q, -1, -2))


def stationary_covariance(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """P with A P + P A' + B B' = 0 (the stationary state covariance), batched over leading dimensions."""
    P = np.empty(A.shape)
    for idx in np.ndindex(A.shape[:-2]):
        Q = B[idx] @ B[idx].T
        P[idx] = linalg.solve_continuous_lyapunov(A[idx], -Q)
    return 0.5 * (P + np.swapaxes(P, -1, -2))


def sqrtm_psd(Q: np.ndarray) -> np.ndarray:
    """The symmetric square root S = U sqrt(Lambda) U' of a symmetric positive semi-definite Q (S S' = Q;
    eigen-decomposition: robust when Q is nearly singular, as the noise covariance of a fast frame rate is).
    The symmetric root is unique; U sqrt(Lambda) alone is not (the eigenvectors' signs are LAPACK's choice), and
    it made the turbulence of a seed depend on the CPU's BLAS kernels."""
    lam, U = np.linalg.eigh(Q)
    return (U * np.sqrt(np.clip(lam, 0.0, None))[..., None, :]) @ np.swapaxes(U, -1, -2)


# -- analytic spectra --------------------------------------------------------------------------------------


def psd(component: str, omega: Any, spec: TurbulenceSpec, airspeed: float, *, form: str = "spectrum") -> np.ndarray:
    """Two-sided PSD Phi(omega) [unit^2 / (rad/s)] of a gust component, as (4.35): integral over all omega = sigma^2.

    ``form="spectrum"``: the MIL-F-8785C formula (von Karman exact, irrational); ``form="filter"``: the
    spectrum of the forming filter this module generates with (identical for Dryden; Campbell's
    approximation for von Karman). Units: m^2/s^2 per rad/s for u, v, w; rad^2/s^2 per rad/s for p, q, r.
    """
    _check_component(component)
    w = np.asarray(omega, dtype=float)
    V = float(airspeed)
    if form == "filter":
        num, den = forming_filter(component, spec, V)
        s = 1j * w
        return np.abs(np.polyval(num, s) / np.polyval(den, s)) ** 2 / (2.0 * math.pi)
    if form != "spectrum":
        raise ValueError(f"form {form!r}: expected 'spectrum' or 'filter'")
    b = float(spec.wingspan)
    if component == "q":
        return (w / V) ** 2 / (1.0 + (4.0 * b * w / (math.pi * V)) ** 2) * psd("w", w, spec, V)
    if component == "r":
        return (w / V) ** 2 / (1.0 + (3.0 * b * w / (math.pi * V)) ** 2) * psd("v", w, spec, V)
    if component == "p":
        lw, sw = float(spec.L_w), float(spec.sigma_w)
        one_sided = sw**2 / (V * lw) * 0.8 * (math.pi * lw / (4.0 * b)) ** (1.0 / 3.0)
        return 0.5 * one_sided / (1.0 + (4.0 * b * w / (math.pi * V)) ** 2)
    sigma = float(getattr(spec, f"sigma_{component}"))
    L = float(getattr(spec, f"L_{component}"))
    x = L * w / V
    if component == "u":
        if spec.model == "dryden":
            return sigma**2 * L / (math.pi * V) / (1.0 + x**2)
        return sigma**2 * L / (math.pi * V) / (1.0 + (1.339 * x) ** 2) ** (5.0 / 6.0)
    if spec.model == "dryden":
        return sigma**2 * L / (2.0 * math.pi * V) * (1.0 + 3.0 * x**2) / (1.0 + x**2) ** 2
    y = (1.339 * x) ** 2
    return sigma**2 * L / (2.0 * math.pi * V) * (1.0 + 8.0 / 3.0 * y) / (1.0 + y) ** (11.0 / 6.0)


def one_sided_hz(two_sided_psd: Any) -> Any:
    """Convert a two-sided PSD per rad/s (as :func:`psd`) at omega = 2 pi f to the one-sided PSD per Hz at f,
    the convention of scipy.signal.welch and of the report's flight-test spectra (Figs. 6.2 to 6.12)."""
    return 4.0 * math.pi * np.asarray(two_sided_psd)


def sampled_psd(component: str, f: Any, spec: TurbulenceSpec, airspeed: float, dt: float) -> np.ndarray:
    """One-sided PSD [unit^2/Hz] of the component sampled every ``dt`` [s], exact (the aliased continuous
    spectrum), from the exactly discretized forming filters: 2 dt c (zI - Phi)^-1 Q (zI - Phi)^-H c'."""
    _check_component(component)
    sys = gust_system(spec, airspeed)
    Phi, Q = discretize(sys.A, sys.B, dt)
    c = sys.C[COMPONENTS.index(component)]
    z = np.exp(2j * math.pi * np.atleast_1d(np.asarray(f, dtype=float)) * dt)
    eye = np.eye(Phi.shape[-1])
    out = np.empty(z.shape)
    for i, zi in enumerate(z):
        h = np.linalg.solve((zi * eye - Phi).T, c)  # h' = c (zI - Phi)^-1
        out[i] = 2.0 * dt * float(np.real(h @ Q @ np.conj(h)))
    return out.reshape(np.shape(f)) if np.ndim(f) else out[0]


def autocovariance(component: str, lag: Any, spec: TurbulenceSpec, airspeed: float) -> np.ndarray:
    """R(tau) = E[y(t) y(t + tau)] of a component (continuous, exact): c expm(A |tau|) P c'."""
    _check_component(component)
    sys = gust_system(spec, airspeed)
    P = stationary_covariance(sys.A, sys.B)
    c = sys.C[COMPONENTS.index(component)]
    lags = np.atleast_1d(np.abs(np.asarray(lag, dtype=float)))
    out = np.array([c @ linalg.expm(sys.A * t) @ P @ c for t in lags])
    return out.reshape(np.shape(lag)) if np.ndim(lag) else out[0]


# -- Rice's equation (4.28 to 4.31) -----------------------------------------------------------------------


@dataclass(frozen=True)
class RiceStatistics:
    """Rms ``sigma`` of a Gaussian response s, rms of its rate, and N_0 of Rice's equation (4.28, 4.29)."""

    sigma: float
    sigma_rate: float

    @property
    def n0(self) -> float:
        """(4.29): N_0 = [integral omega^2 Phi_s]^(1/2) / (2 pi sigma_s) = sigma_sdot / (2 pi sigma_s) [1/s]."""
        return self.sigma_rate / (2.0 * math.pi * self.sigma)

    def exceedance_rate(self, level: Any, *, both_signs: bool = True) -> Any:
        """(4.28): expected crossings of ``level`` per second with positive slope, N_0 exp(-level^2 / 2 sigma^2);
        ``both_signs`` counts |s| > level (the report's 2N(60))."""
        n = self.n0 * np.exp(-(np.asarray(level, dtype=float) ** 2) / (2.0 * self.sigma**2))
        return scalar_or_array(2.0 * n if both_signs else n)

    def mean_time_between(self, level: Any, *, both_signs: bool = True) -> Any:
        """Average time [s] between exceedances of ``level``."""
        return scalar_or_array(1.0 / np.asarray(self.exceedance_rate(level, both_signs=both_signs)))


def white_noise_statistics(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> RiceStatistics:
    """Rms of y = C x and of dy/dt for x' = A x + B n driven by unit white noise, exactly (Lyapunov).

    sigma_y^2 = C P C' is (4.30) and sigma_ydot^2 = C A P A' C' is the integral of (4.29) (finite only when
    C B = 0, i.e. the response has relative degree 2 or more). This is what the tables of integrals of the
    report's Reference 17 (Appendix E) evaluate for factorable spectra.
    """
    A, B, C = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, B, C))
    if B.shape[0] != A.shape[0]:
        B = B.T
    if np.any(np.linalg.eigvals(A).real >= 0.0):
        raise ValueError("the response is not stationary: A has eigenvalues with non-negative real part")
    P = linalg.solve_continuous_lyapunov(A, -B @ B.T)
    var = float((C @ P @ C.T).squeeze())
    if np.max(np.abs(C @ B)) > 1e-12 * max(1.0, np.max(np.abs(C)) * np.max(np.abs(B))):
        rate = math.inf
    else:
        rate = math.sqrt(max(float((C @ A @ P @ A.T @ C.T).squeeze()), 0.0))
    return RiceStatistics(math.sqrt(max(var, 0.0)), rate)


def transfer_function_statistics(num: Sequence[float], den: Sequence[float]) -> RiceStatistics:
    """:func:`white_noise_statistics` of num(s)/den(s) driven by unit white noise (two-sided PSD 1/(2 pi))."""
    num = np.trim_zeros(np.atleast_1d(np.asarray(num, dtype=float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(den, dtype=float)), "f")
    A, B = _ocf(list(num), list(den))
    C = np.zeros((1, A.shape[-1]))
    C[0, 0] = 1.0
    return white_noise_statistics(A, B[:, None], C)


def gust_response_statistics(
    num: Sequence[float], den: Sequence[float], spec: TurbulenceSpec, airspeed: float, component: str = "w"
) -> RiceStatistics:
    """Rice statistics of s = [num/den](s) * (gust component) in the turbulence ``spec`` (4.31)."""
    f_num, f_den = forming_filter(component, spec, airspeed)
    return transfer_function_statistics(np.polymul(num, f_num), np.polymul(den, f_den))


def spectral_moment(psd_function, order: int = 0, *, scale: float = 1.0) -> float:
    """integral_{-inf}^{inf} omega^order Phi(omega) d omega of an even two-sided PSD, by quadrature (for spectra
    with no rational factorization, e.g. von Karman). ``scale`` [rad/s] is where the spectrum bends; the
    integral runs over scale x 1e-9 ... scale x 1e9 in log omega, decade by decade (what lies beyond is
    below 1e-6 of the total for any spectrum falling at least as omega^-(order + 5/3))."""

    def f(t):
        w = math.exp(t)
        return w ** (order + 1) * float(psd_function(w))

    edges = math.log(scale) + math.log(10.0) * np.arange(-9, 10)
    from scipy import integrate

    total = sum(integrate.quad(f, a, b, limit=200)[0] for a, b in zip(edges[:-1], edges[1:], strict=True))
    return 2.0 * total


def dlf_gust_alleviation_rate_tf(
    cl_alpha_over_cl_delta: float, airspeed: float, omega_n: float, zeta: float
) -> tuple[np.ndarray, np.ndarray]:
    """(4.32)-(4.34): direct-lift-flap rate per vertical gust, delta_z_dot / w_g [rad/s per m/s].

    (4.32) C_L_alpha (-w_g/V) + C_L_delta_z delta_zc = 0 cancels the gust lift; (4.33) is the DLF servo
    omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2); so delta_z_dot/w_g = omega_n^2 (C_L_alpha/C_L_delta_z) / V
    s / (s^2 + 2 zeta omega_n s + omega_n^2). The report's 57.3 converts to degrees; with the ratio of two
    per-degree derivatives and SI here it disappears. (OCR garbled (4.33) and (4.34); rebuilt from (4.32).)
    """
    k = omega_n**2 * cl_alpha_over_cl_delta / airspeed
    return np.array([k, 0.0]), np.array([1.0, 2.0 * zeta * omega_n, omega_n**2])


def dlf_gust_simulation_rate_tf(
    cl_alpha_model_over_cl_delta: float, wing_loading_ratio: float, airspeed: float, omega_n: float, zeta: float
) -> tuple[np.ndarray, np.ndarray]:
    """(4.36)-(4.37): DLF rate per model vertical gust for velocity-matched gust simulation [rad/s per m/s].

    (4.36) C_L_alpha_m (-w_gm/V) + ((W/S)_m/(W/S)) C_L_delta_z delta_zc = 0, so the gain of (4.34) becomes
    omega_n^2 (C_L_alpha_m / C_L_delta_z) ((W/S)/(W/S)_m) / V. ``wing_loading_ratio`` = (W/S) / (W/S)_m.
    """
    return dlf_gust_alleviation_rate_tf(cl_alpha_model_over_cl_delta * wing_loading_ratio, airspeed, omega_n, zeta)


# -- the streaming generator -------------------------------------------------------------------------------
# -- small helpers -----------------------------------------------------------------------------------------


def _check_component(component: str) -> None:
    if component not in COMPONENTS:
        raise ValueError(f"gust component {component!r}: expected one of {list(COMPONENTS)}")
