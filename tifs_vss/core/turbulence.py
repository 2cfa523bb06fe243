"""Canned and natural-atmosphere turbulence, and the Rice/PSD integrals of Section 4.4.4.

Report AFFDL-TR-72-39, Sections 2.5, 4.4.4 (eqs. 4.28 to 4.37, the Dryden spectrum 4.35) and 6.1 to 6.4;
MIL-F-8785B(ASG) (the report's Reference 18) and MIL-F-8785C, paragraph 3.7.

Dryden and von Karman (Campbell's rational filters) forming filters for u, v, w, p, q and r, frozen
turbulence (Taylor), run as one linear system discretized exactly at the frame interval (Van Loan's method)
from the stationary distribution; it broadcasts over an ensemble. Sign conventions: ``u_g, v_g, w_g`` are the
air-mass velocity in body axes FRD [m/s] (a positive ``w_g`` is a downdraft, ``alpha_g = -w_g / V`` as in
(4.32)); the angle and rate gusts are increments of the air-relative values.

Design notes (conventions, spectra, forming filters, streaming generation): docs/turbulence_and_gust_estimation.md.

Late import, for the nodes' memory (docs/performance.md: about 20 MB a node): scipy.integrate, where it is used.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np
from scipy import linalg

from . import signals, streams, units
from .config import ConfigError, Section, load_yaml, resolve

COMPONENTS = ("u", "v", "w", "p", "q", "r")
MODELS = ("dryden", "von_karman")
SEVERITIES = ("light", "moderate", "severe")

# Random-stream ids of the blocks in this module, for numpy.random.default_rng([scenario_seed, block_id]).
BLOCK_ID_NATURAL_TURBULENCE = 41
BLOCK_ID_CANNED_TURBULENCE = 42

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

_MIN_AIRSPEED = 1.0  # [m/s] below this the frozen-turbulence filters are meaningless; outputs are NaN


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
    return _scalar(np.where(np.isfinite(h_ft), sigma, np.nan))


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
        s_uv, s_w, l_uv, l_w = (_scalar((1.0 - t) * a + t * b) for a, b in zip(lo, hi, strict=True))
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
        return cls(*(_scalar(x[..., i]) for i in range(6)))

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
    return _scalar(speed), _scalar(np.arctan2(w, u)), _scalar(np.where(speed > 0.0, beta, np.nan))


def body_velocity(speed: Any, alpha: Any, beta: Any) -> tuple[Any, Any, Any]:
    """Inverse of :func:`air_angles`: (u, v, w) [m/s] from speed, alpha and beta."""
    speed, alpha, beta = (np.asarray(x, dtype=float) for x in (speed, alpha, beta))
    cb = np.cos(beta)
    return _scalar(speed * np.cos(alpha) * cb), _scalar(speed * np.sin(beta)), _scalar(speed * np.sin(alpha) * cb)


def gust_angles(v_inertial: Sequence[Any], v_air: Sequence[Any]) -> tuple[Any, Any, Any]:
    """alpha_g, beta_g [rad] and airspeed_g [m/s] between the inertial and the air-relative body velocity.

    Exact: alpha_g = alpha_T - alpha_I, beta_g = beta_T - beta_I, V_g = V_T - V_I (Section 2.1 notation).
    """
    v_i, a_i, b_i = air_angles(*v_inertial)
    v_t, a_t, b_t = air_angles(*v_air)
    return _scalar(np.asarray(a_t) - a_i), _scalar(np.asarray(b_t) - b_i), _scalar(np.asarray(v_t) - v_i)


def wind_at(gust: Any, r: Sequence[float]) -> tuple[Any, Any, Any]:
    """Air-mass velocity [m/s] at body position ``r`` [m] (from the c.g., FRD) in the linear gust field of
    ``gust`` (a GustSample or GustEstimate): ``W(r) = W_cg - omega_g x r`` (module docstring)."""
    rx, ry, rz = (float(c) for c in r)
    p, q, rr = (np.asarray(getattr(gust, k), dtype=float) for k in ("p_g", "q_g", "r_g"))
    u, v, w = (np.asarray(getattr(gust, k), dtype=float) for k in ("u_g", "v_g", "w_g"))
    return _scalar(u - (q * rz - rr * ry)), _scalar(v - (rr * rx - p * rz)), _scalar(w - (p * ry - q * rx))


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


def _sqrtm_psd(Q: np.ndarray) -> np.ndarray:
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
        return _scalar(2.0 * n if both_signs else n)

    def mean_time_between(self, level: Any, *, both_signs: bool = True) -> Any:
        """Average time [s] between exceedances of ``level``."""
        return _scalar(1.0 / np.asarray(self.exceedance_rate(level, both_signs=both_signs)))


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


class TurbulenceGenerator:
    """Continuous turbulence at the frame rate, reproducible from a seed, vectorized over an ensemble.

    ``intensity`` is a :class:`TurbulenceSpec` (fixed) or a :class:`MilF8785C` (from altitude). Order of
    effects in :meth:`step`: (1) intensities and scale lengths at the altitude; (2) the filters are retuned
    (rediscretized) when airspeed, intensity or scale length has moved by more than ``retune_rtol`` since the
    last tuning, or dt changed (the state is kept, and the outputs are states, so they stay continuous); (3)
    x_{k+1} = Phi x_k + S n_k with ``4 + ...`` fresh standard normals per member; (4) outputs y = C x.
    The first :meth:`step` after :meth:`reset` returns the initial state, drawn from the stationary
    distribution at that step's condition (``start="stationary"``) or zero (``start="zero"``).
    Members whose airspeed is not finite or below 1 m/s get NaN outputs and keep their state.
    """

    def __init__(
        self,
        intensity: IntensityModel,
        *,
        seed: Any = 0,
        rng: np.random.Generator | None = None,
        ensemble: int | None = None,
        start: str = "stationary",
        retune_rtol: float = 0.005,
    ):
        if start not in ("stationary", "zero"):
            raise ValueError(f"start {start!r}: expected 'stationary' or 'zero'")
        self.intensity = intensity
        self._seed = seed
        self._rng_given = rng
        self.shape: tuple = () if ensemble is None else (int(ensemble),)
        self.start = start
        self.retune_rtol = float(retune_rtol)
        self.reset()

    def reset(self, seed: Any = None) -> None:
        """Restart the random stream (from ``seed`` if given) and draw a fresh initial state at the next step."""
        if seed is not None:
            self._seed, self._rng_given = seed, None
        self.rng = self._rng_given if self._rng_given is not None else streams.generator(self._seed)
        self._x: np.ndarray | None = None
        self._tuned: tuple | None = None
        self._Phi = self._S = self._C = None
        self.retunes = 0

    def _tune(self, spec: TurbulenceSpec, V: np.ndarray, dt: float) -> None:
        """The discrete filters at airspeed V and the spec's intensities, retuned when one of them moved by
        more than ``retune_rtol``. In an ensemble each member is retuned on its own moves alone, so a member's
        turbulence is that of its single run whatever the other members fly (a tripped member slowing down
        must not retune the others)."""
        if self._tuned is not None and self._tuned[0] == dt:
            if spec is self._tuned[1] and np.array_equal(V, self._tuned[2]):
                return  # the common case: nothing moved
            new = (V, *spec.params())
            moved = self._moved(new, self._tuned[3:])
            if not np.any(moved):
                return
            if self._Phi.ndim > 2 and np.ndim(moved) > 0 and not np.all(moved):
                self._retune_members(spec, V, dt, moved)
                return
        key = (dt, spec, V.copy(), V.copy(), *(np.array(p, dtype=float) for p in spec.params()))
        sys = gust_system(spec, V)
        self._sys = sys
        self._Phi, Q = discretize(sys.A, sys.B, dt)
        self._S = _sqrtm_psd(Q)
        self._C = sys.C
        self._tuned = key
        self.retunes += 1

    def _moved(self, new: tuple, old: tuple) -> Any:
        """Per member (or for the whole run): a value moved beyond ``retune_rtol`` since it was tuned."""
        moved = np.zeros(self.shape, dtype=bool)
        for a, b in zip(new, old, strict=True):
            d = np.abs(np.asarray(a, dtype=float) - b) > self.retune_rtol * np.abs(b)
            moved = moved | np.broadcast_to(d, np.broadcast_shapes(d.shape, self.shape))
        return moved

    def _retune_members(self, spec: TurbulenceSpec, V: np.ndarray, dt: float, moved: np.ndarray) -> None:
        """Retune only the ``moved`` members (their filters at their own V and intensities)."""
        sel = np.broadcast_to(moved, self.shape)
        fields = ("sigma_u", "sigma_v", "sigma_w", "L_u", "L_v", "L_w", "wingspan")
        part = {f: np.broadcast_to(np.asarray(getattr(spec, f), dtype=float), self.shape)[sel] for f in fields}
        sub = gust_system(replace(spec, **part), np.broadcast_to(V, self.shape)[sel])
        Phi, Q = discretize(sub.A, sub.B, dt)
        self._Phi, self._S = self._Phi.copy(), self._S.copy()
        self._Phi[sel], self._S[sel] = Phi, _sqrtm_psd(Q)
        tuned_V = np.where(sel, V, self._tuned[3])
        params = tuple(
            np.where(sel, np.asarray(p, dtype=float), old)
            for p, old in zip(spec.params(), self._tuned[4:], strict=True)
        )
        self._tuned = (dt, spec, V.copy(), tuned_V, *params)
        self.retunes += 1

    def step(self, dt: float, airspeed: Any, altitude: Any = None) -> GustSample:
        """Turbulence at this frame for true airspeed [m/s] and pressure altitude [m], then advance by dt [s]."""
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt = {dt!r}: expected a finite time step > 0 s")
        V = np.asarray(airspeed, dtype=float)
        if np.broadcast_shapes(V.shape, self.shape) != self.shape:
            raise ValueError(f"airspeed of shape {V.shape} does not fit an ensemble of shape {self.shape}")
        valid = np.isfinite(V) & (V >= _MIN_AIRSPEED)
        V_safe = np.where(valid, V, 100.0)  # the filters of a bad member are tuned anywhere; its output is NaN
        valid = np.broadcast_to(valid, self.shape)
        spec = self.intensity.spec(altitude)
        self._tune(spec, V_safe, float(dt))
        ns = self._C.shape[1]
        if self._x is None:
            if self.start == "stationary":
                L = _sqrtm_psd(stationary_covariance(self._sys.A, self._sys.B))
                self._x = np.einsum("...ij,...j->...i", L, self.rng.standard_normal((*self.shape, ns)))
            else:
                self._x = np.zeros((*self.shape, ns))
        y = self._x @ self._C.T
        noise = self.rng.standard_normal((*self.shape, ns))
        if self._Phi.ndim == 2:  # one condition for the whole ensemble
            x_next = self._x @ self._Phi.T + noise @ self._S.T
        else:
            x_next = np.einsum("...ij,...j->...i", self._Phi, self._x) + np.einsum("...ij,...j->...i", self._S, noise)
        self._x = np.where(valid[..., None], x_next, self._x)
        return GustSample.from_array(np.where(valid[..., None], y, np.nan))


# -- discrete gusts (1 - cosine) ---------------------------------------------------------------------------


@dataclass(frozen=True)
class DiscreteGust:
    """A 1 - cosine discrete gust (MIL-F-8785C 3.7.3): air-mass velocity along one body axis.

    The gust rises as (v_m/2)(1 - cos(pi x/d_m)) over the gradient distance ``length`` d_m [m], holds v_m for
    ``hold`` [m] (0: the full 1 - cosine gust of length 2 d_m; inf: a ramp that stays), and falls back the
    same way; x is the distance flown [m] since ``start`` [s]. ``amplitude`` v_m [m/s]. Its rate gusts follow
    from the frozen field: q_g = dw_g/dx, r_g = -dv_g/dx (no spanwise averaging: a discrete gust is a front
    across the whole span).
    """

    component: str
    amplitude: float
    length: float
    start: float = 0.0
    hold: float = 0.0

    def __post_init__(self):
        if self.component not in ("u", "v", "w"):
            raise ValueError(f"discrete gust component {self.component!r}: expected one of ['u', 'v', 'w']")
        if not (self.length > 0.0 and math.isfinite(self.length)):
            raise ValueError(f"discrete gust length {self.length!r}: expected a finite value > 0 m")
        if not (self.hold >= 0.0) or not math.isfinite(self.amplitude):
            raise ValueError("discrete gust hold must be >= 0 m and the amplitude finite")

    def profile(self, x: Any) -> tuple[Any, Any]:
        """Velocity [m/s] and its distance gradient [1/s] at distance ``x`` [m] into the gust."""
        x = np.asarray(x, dtype=float)
        d, vm, hold = self.length, self.amplitude, self.hold
        k = math.pi / d
        rising = (x >= 0.0) & (x < d)
        held = (x >= d) & (x <= d + hold)
        xf = np.where(math.isinf(hold), -1.0, x - d - hold)  # distance into the fall (never, for a ramp)
        falling = (xf > 0.0) & (xf < d)
        v = np.where(rising, 0.5 * vm * (1.0 - np.cos(k * x)), 0.0)
        v = np.where(held, vm, v)
        v = np.where(falling, 0.5 * vm * (1.0 + np.cos(k * xf)), v)
        g = np.where(rising, 0.5 * vm * k * np.sin(k * x), 0.0)
        g = np.where(falling, -0.5 * vm * k * np.sin(k * xf), g)
        return _scalar(v), _scalar(g)


# -- the output filter of Sections 6.3 and 6.4 -------------------------------------------------------------


class FirstOrderLag:
    """First-order filter y/x = 1/(tau s + 1) with corner 1/(2 pi tau) [Hz] (Sections 6.3, 6.4).

    Discretized exactly for an input that is linear between samples (first-order hold):
    y_k = a y_{k-1} + (1 - a) x_{k-1} + (x_k - x_{k-1}) (1 - tau (1 - a)/dt), a = exp(-dt/tau); no added delay.
    The first step after :meth:`reset` starts in steady state at its input (or at the reset value).
    Broadcasts over arrays. ``tau`` may be changed per step (the estimator's speed-dependent lags).
    """

    def __init__(self, *, corner_hz: float | None = None, tau: float | None = None):
        if (corner_hz is None) == (tau is None):
            raise ValueError("give exactly one of corner_hz or tau")
        tau = 1.0 / (2.0 * math.pi * corner_hz) if corner_hz is not None else tau
        if not (tau > 0.0 and math.isfinite(tau)):
            raise ValueError(f"time constant {tau!r}: expected a finite value > 0 s")
        self.tau = float(tau)
        self.reset()

    @property
    def corner_hz(self) -> float:
        return 1.0 / (2.0 * math.pi * self.tau)

    def reset(self, value: Any = None) -> None:
        self._x = self._y = None if value is None else np.asarray(value, dtype=float)

    def step(self, dt: float, x: Any, tau: Any = None) -> Any:
        """Output at this sample for input ``x``; a non-finite input (or tau) gives NaN there and leaves the
        filter's state as it was, so one bad frame does not poison the filter."""
        x = np.asarray(x, dtype=float)
        if self._y is None:
            self._x = self._y = x.copy()
            return _scalar(x)
        tau = self.tau if tau is None else np.asarray(tau, dtype=float)
        with np.errstate(invalid="ignore", over="ignore"):
            a = np.exp(-dt / tau)
            b0 = 1.0 - tau * (1.0 - a) / dt
            y = a * self._y + (1.0 - a) * self._x + (x - self._x) * b0
        y = np.where(np.isfinite(self._y), y, x)  # an element never yet valid starts at its input
        good = np.isfinite(x) & np.isfinite(tau)
        self._y = np.where(good, y, self._y)
        self._x = np.where(good, x, self._x)
        return _scalar(np.where(good, y, np.nan))


# -- the configured block: canned or natural turbulence ----------------------------------------------------


@dataclass(frozen=True)
class TurbulenceSettings:
    """One turbulence source as configured (config/turbulence.yaml, section ``canned`` or ``natural``)."""

    enabled: bool
    model: str  # dryden | von_karman | none (discrete gusts only)
    intensity: Any  # TurbulenceSpec or MilF8785C, or None when model == "none"
    components: tuple[str, ...] = COMPONENTS
    output_filter_hz: float | None = None
    discrete_gusts: tuple[DiscreteGust, ...] = ()


def _merge(base: Any, override: Any) -> Any:
    if isinstance(base, dict) and isinstance(override, dict):
        out = dict(base)
        for k, v in override.items():
            out[k] = _merge(base.get(k), v) if k in base else v
        return out
    return override


SOURCES = ("canned", "natural")  # the sources of config/turbulence.yaml: the taped gusts and the natural air


def load_settings(
    path: str = "turbulence.yaml", section: str = "canned", overrides: dict | None = None
) -> TurbulenceSettings:
    """Read one source's settings (``canned`` or ``natural``), with ``overrides`` (a mapping in the file's
    layout, e.g. a scenario's ``gust.turbulence``) merged over the file. A bad value raises ConfigError
    naming file, key, value and range."""
    file = resolve(path)
    data = load_yaml(file)
    if overrides:
        if not isinstance(overrides, dict):
            raise ConfigError(file, "<overrides>", overrides, "a mapping of turbulence settings")
        data = _merge(data, overrides)
    top = Section(data, file)
    ground = top.section("aircraft").si("ground_elevation", "length")
    names = [n for n in top.keys() if n != "aircraft"]
    strays = [n for n in names if n not in SOURCES]
    if strays:  # a misspelt source would otherwise be skipped as "the other source", never read
        raise top.error(strays[0], data[strays[0]], f"no such key (known here: {['aircraft', *SOURCES]})")
    if section not in names:
        raise ConfigError(top.file, section, "<missing>", f"one of the sections {names}")
    for other in names:
        if other != section:
            top.skip(other)
    s = top.section(section)
    enabled = s.flag("enabled")
    wingspan = s.si("wingspan", "length", bounds=(1.0, 200.0), bounds_unit="m")
    model = s.choice("model", (*MODELS, "none"))
    intensity = None
    if model != "none":
        kind = s.choice("intensity", (*SEVERITIES, "given"))
        if kind == "given":
            sigma = s.si("sigma", "speed", bounds=(0.0, None))
            scale = s.si("scale_length", "length", bounds=(1.0, None), bounds_unit="m")
            intensity = TurbulenceSpec.isotropic(sigma, scale, wingspan, model)
        else:
            s.skip("sigma", "scale_length")
            intensity = MilF8785C(kind, model, wingspan, ground)
    else:
        s.skip("intensity", "sigma", "scale_length")
    components = s.raw("components", default=list(COMPONENTS))
    if isinstance(components, dict):
        components = components.get("value")
    if not isinstance(components, list) or not set(components) <= set(COMPONENTS):
        raise s.error("components", components, f"a list of components from {list(COMPONENTS)}")
    filt = s.section("output_filter")
    corner = filt.si("corner", "frequency", bounds=(0.01, 1000.0), bounds_unit="Hz")
    corner = corner if filt.flag("enabled") else None
    gusts = []
    raw = s.raw("discrete_gusts", default=[])
    if not isinstance(raw, list):
        raise s.error("discrete_gusts", raw, "a list of gusts")
    for i, item in enumerate(raw):
        g = Section(item, top.file, s.key(f"discrete_gusts[{i}]"))
        gusts.append(
            DiscreteGust(
                component=g.choice("component", ("u", "v", "w")),
                amplitude=g.si("amplitude", "speed"),
                length=g.si("length", "length", bounds=(0.1, None), bounds_unit="m"),
                start=g.si("start", "time", bounds=(0.0, None)),
                hold=g.si("hold", "length", required=False, default=0.0, default_unit="m", bounds=(0.0, None)),
            )
        )
        g.finish()
    top.finish()
    return TurbulenceSettings(enabled, model, intensity, tuple(components), corner, tuple(gusts))


class TurbulenceSource:
    """Canned turbulence for the model (the report's taped gust, Section 2.5) or the natural atmosphere the
    airframe flies through: continuous turbulence plus discrete gusts, an optional first-order output filter
    (1.6 Hz with the MIL spectra, Section 6.4), as GustEstimate records.

    Order of effects in :meth:`step`: (1) continuous turbulence (:class:`TurbulenceGenerator`); (2) plus the
    discrete gusts at the distance flown since each one's start; (3) components not configured are zeroed;
    (4) output filter on the six components; (5) alpha_g, beta_g, airspeed_g from the airspeed (and the
    inertial velocity, if given). Disabled: zero gust, source NONE (smooth air). Time is counted from reset.
    """

    def __init__(self, settings: TurbulenceSettings, *, seed: Any = 0, ensemble: int | None = None):
        self.settings = settings
        self.shape: tuple = () if ensemble is None else (int(ensemble),)
        self.generator = (
            TurbulenceGenerator(settings.intensity, seed=seed, ensemble=ensemble) if settings.model != "none" else None
        )
        self.filter = FirstOrderLag(corner_hz=settings.output_filter_hz) if settings.output_filter_hz else None
        self._mask = np.array([c in settings.components for c in COMPONENTS], dtype=float)
        self.reset()

    @classmethod
    def from_config(
        cls,
        section: str = "canned",
        path: str = "turbulence.yaml",
        *,
        overrides: dict | None = None,
        seed: Any = 0,
        ensemble: int | None = None,
    ) -> TurbulenceSource:
        """The configured source; ``seed`` as for numpy.random.default_rng (e.g. [scenario_seed, block_id])."""
        return cls(load_settings(path, section, overrides), seed=seed, ensemble=ensemble)

    def reset(self, seed: Any = None) -> None:
        if self.generator is not None:
            self.generator.reset(seed)
        if self.filter is not None:
            self.filter.reset()
        self.time = 0.0
        self._distance = [np.zeros(self.shape) for _ in self.settings.discrete_gusts]

    def sample(self, dt: float, airspeed: Any, altitude: Any = None) -> GustSample:
        """Steps (1) to (4): the gust field at the c.g. this frame, then advance by ``dt`` [s]."""
        if self.generator is not None:
            y = self.generator.step(dt, airspeed, altitude).as_array()
        else:
            y = np.zeros((*self.shape, 6))
        V = np.broadcast_to(np.asarray(airspeed, dtype=float), self.shape)
        for i, gust in enumerate(self.settings.discrete_gusts):
            v, grad = gust.profile(self._distance[i])
            j = COMPONENTS.index(gust.component)
            y[..., j] += v
            if gust.component == "w":
                y[..., COMPONENTS.index("q")] += grad
            elif gust.component == "v":
                y[..., COMPONENTS.index("r")] -= grad
            if self.time + 0.5 * dt >= gust.start:
                self._distance[i] = self._distance[i] + V * dt
        self.time += dt
        y = y * self._mask
        if self.filter is not None:
            y = self.filter.step(dt, y)
        return GustSample.from_array(np.asarray(y))

    def step(
        self,
        dt: float,
        airspeed: Any,
        altitude: Any = None,
        *,
        inertial_velocity: Sequence[Any] | None = None,
        frame: int = 0,
        stamp: float = math.nan,
    ) -> Any:
        """The GustEstimate record of this frame (source CANNED, or NONE when disabled)."""
        if not self.settings.enabled:
            self.time += dt
            return zero_gust_record(self.shape, frame=frame, stamp=stamp)
        sample = self.sample(dt, airspeed, altitude)
        return gust_record(sample, airspeed, inertial_velocity=inertial_velocity, frame=frame, stamp=stamp)


def zero_gust_record(shape: tuple = (), *, frame: int = 0, stamp: float = math.nan) -> Any:
    """Smooth air: a GustEstimate with every component zero and source NONE."""
    zero = _scalar(np.zeros(shape))
    fields = ("alpha_g", "beta_g", "airspeed_g", *(f"{c}_g" for c in COMPONENTS))
    return signals.GustEstimate(
        stamp=stamp, frame=frame, source=signals.GustEstimate.SOURCE_NONE, **dict.fromkeys(fields, zero)
    )


# -- small helpers -----------------------------------------------------------------------------------------


def _check_component(component: str) -> None:
    if component not in COMPONENTS:
        raise ValueError(f"gust component {component!r}: expected one of {list(COMPONENTS)}")


def _scalar(x: Any) -> Any:
    return float(x) if np.ndim(x) == 0 else x
