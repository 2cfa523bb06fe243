"""Data reduction of flight records (report Section VIII, Section VI, Section 4.4.4): pure numpy and scipy.

The programs of the report's data system: Welch spectra and frequency responses, log decrement and maximum slope,
least squares, harmonic analysis, following-error statistics and time delay, and exceedance counts against Rice
(eqs. 4.28 to 4.30). Times in s, frequencies in Hz; along the last axis, so they broadcast over an ensemble; bad
input raises ValueError with the reason. Design notes and checks: docs/data.md.

Late imports for the nodes' start-up: scipy.signal, scipy.optimize and scipy.stats, in the functions that use them.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from ..contract.values import record_value

# -- spectra --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Spectrum:
    """One-sided power spectral density: ``pxx`` [unit^2/Hz] at ``f`` [Hz] (Welch, ``averages`` segments)."""

    f: np.ndarray
    pxx: np.ndarray
    fs: float
    nperseg: int
    averages: int

    def variance(self) -> np.ndarray:
        """Integral of the PSD, the signal's variance [unit^2] (Parseval)."""
        return np.trapezoid(self.pxx, self.f, axis=-1)


def _check(x: np.ndarray, fs: float, what: str = "signal") -> None:
    if not fs > 0:
        raise ValueError(f"sample rate {fs}: expected a positive rate [Hz]")
    if x.shape[-1] < 8:
        raise ValueError(f"{what}: {x.shape[-1]} samples is too short")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{what}: contains NaN or infinite samples (use finite_span first)")


def _nperseg(n: int, fs: float, segment: float | None, nperseg: int | None) -> int:
    if nperseg is None:
        nperseg = (
            int(round(segment * fs)) if segment is not None else max(16, min(n, int(2 ** np.floor(np.log2(n / 4)))))
        )
    return int(min(max(8, nperseg), n))


def psd(
    x,
    fs: float,
    *,
    segment: float | None = None,
    nperseg: int | None = None,
    overlap: float = 0.5,
    window: str = "hann",
    detrend: str = "linear",
) -> Spectrum:
    """Welch power spectral density of ``x`` (last axis) sampled at ``fs`` [Hz].

    ``segment`` [s] or ``nperseg`` sets the resolution (default: a power of two, a quarter of the record,
    so about 7 averages with 50 % overlap). Linear detrending per segment, Hann window, density scaling.
    """
    from scipy import signal as sps

    x = np.asarray(x, dtype=float)
    _check(x, fs)
    n = _nperseg(x.shape[-1], fs, segment, nperseg)
    noverlap = int(overlap * n)
    f, pxx = sps.welch(x, fs=fs, window=window, nperseg=n, noverlap=noverlap, detrend=detrend, axis=-1)
    averages = 1 + (x.shape[-1] - n) // max(1, n - noverlap)
    return Spectrum(f, pxx, float(fs), n, int(averages))


def cross_spectrum(x, y, fs: float, **kw) -> tuple[np.ndarray, np.ndarray]:
    """Welch cross spectral density ``P_xy`` [unit_x unit_y / Hz] (same options as :func:`psd`)."""
    from scipy import signal as sps

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    _check(x, fs, "x")
    _check(y, fs, "y")
    n = _nperseg(x.shape[-1], fs, kw.get("segment"), kw.get("nperseg"))
    f, pxy = sps.csd(
        x,
        y,
        fs=fs,
        window=kw.get("window", "hann"),
        nperseg=n,
        noverlap=int(kw.get("overlap", 0.5) * n),
        detrend=kw.get("detrend", "linear"),
        axis=-1,
    )
    return f, pxy


@dataclass(frozen=True)
class FrequencyResponse:
    """Estimated frequency response ``h`` = output/input at ``f`` [Hz], with the coherence [1]."""

    f: np.ndarray
    h: np.ndarray
    coherence: np.ndarray

    @property
    def gain_db(self) -> np.ndarray:
        return 20 * np.log10(np.abs(self.h))

    @property
    def phase_deg(self) -> np.ndarray:
        return np.degrees(np.angle(self.h))


def transfer_function(u, y, fs: float, **kw) -> FrequencyResponse:
    """H1 estimate ``H = P_uy / P_uu`` from input ``u`` to output ``y``, and the magnitude-squared coherence."""
    f, puy = cross_spectrum(u, y, fs, **kw)
    _, puu = cross_spectrum(u, u, fs, **kw)
    _, pyy = cross_spectrum(y, y, fs, **kw)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = puy / puu.real
        coh = np.abs(puy) ** 2 / (puu.real * pyy.real)
    return FrequencyResponse(f, h, coh)


def finite_span(t, x) -> tuple[np.ndarray, np.ndarray]:
    """The longest run of finite samples of ``x`` (and its times): spectra need gap-free records."""
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    ok = np.isfinite(x) & np.isfinite(t)
    if ok.all():
        return t, x
    best, start, best_span = (0, 0), None, 0
    for i, good in enumerate(np.append(ok, False)):
        if good and start is None:
            start = i
        elif not good and start is not None:
            if i - start > best_span:
                best, best_span = (start, i), i - start
            start = None
    return t[best[0] : best[1]], x[best[0] : best[1]]


# -- second-order modes -------------------------------------------------------------------------------


@dataclass(frozen=True)
class ModeEstimate:
    """Natural frequency ``omega_n`` [rad/s] and damping ratio ``zeta`` [1] of a second-order mode."""

    method: str
    omega_n: float
    zeta: float
    detail: dict

    @property
    def frequency(self) -> float:
        """Natural frequency [Hz]."""
        return self.omega_n / (2 * math.pi)

    @property
    def omega_d(self) -> float:
        """Damped frequency [rad/s] (0 when not oscillatory)."""
        return self.omega_n * math.sqrt(max(0.0, 1 - self.zeta**2))


def second_order_step(t, omega_n: float, zeta: float) -> np.ndarray:
    """Unit step response of ``omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2)`` at ``t`` [s] (0 before 0)."""
    t = np.asarray(t, dtype=float)
    tp = np.maximum(t, 0.0)
    if zeta < 1:
        s = math.sqrt(1 - zeta**2)
        y = 1 - np.exp(-zeta * omega_n * tp) * (np.cos(omega_n * s * tp) + zeta / s * np.sin(omega_n * s * tp))
    elif zeta == 1:
        y = 1 - np.exp(-omega_n * tp) * (1 + omega_n * tp)
    else:
        s = math.sqrt(zeta**2 - 1)
        r1, r2 = omega_n * (zeta - s), omega_n * (zeta + s)
        y = 1 - (r2 * np.exp(-r1 * tp) - r1 * np.exp(-r2 * tp)) / (r2 - r1)
    return np.where(t >= 0, y, 0.0)


def _phi(zeta: float) -> float:
    """omega_n * t_max_slope of the unit step response: arccos(zeta)/sqrt(1-zeta^2), its limit 1 at zeta = 1,
    and arccosh(zeta)/sqrt(zeta^2-1) above (the same analytic function)."""
    if abs(zeta - 1) < 1e-9:
        return 1.0
    if zeta < 1:
        return math.acos(zeta) / math.sqrt(1 - zeta**2)
    return math.acosh(zeta) / math.sqrt(zeta**2 - 1)


def max_slope_point(zeta: float) -> tuple[float, float, float]:
    """Closed form of the maximum-slope (inflection) point of the unit step response of a second-order
    system: ``(omega_n t_m, slope / omega_n, y(t_m))`` = ``(phi, exp(-zeta phi), 1 - 2 zeta exp(-zeta phi))``.

    Derivation (both damping ranges): y' = omega_n exp(-zeta omega_n t) sin(omega_d t)/sqrt(1-zeta^2) is
    largest where y'' = 0, i.e. cos(omega_d t_m) = zeta; substituting gives the three expressions, which hold
    unchanged for zeta >= 1 with the hyperbolic functions.
    """
    p = _phi(zeta)
    e = math.exp(-zeta * p)
    return p, e, 1 - 2 * zeta * e


def tangent_lag_ratio(zeta: float) -> float:
    """``(t_a - t_step) / T_g`` of the unit step response: the tangent at the maximum slope meets the initial
    level ``t_a - t_step`` after the step (the apparent dead time) and rises from the initial to the final
    level in ``T_g = 1 / slope``; their ratio ``exp(-zeta phi) (phi + 2 zeta) - 1`` depends on the damping
    alone (0.571 at zeta = 0, 0.104 at zeta = 1, 0 as zeta -> inf)."""
    p, e, _ = max_slope_point(zeta)
    return e * (p + 2 * zeta) - 1


def maximum_slope(
    t, x, *, initial: float | None = None, final: float | None = None, step_time: float | None = None, smooth: int = 7
) -> ModeEstimate:
    """Natural frequency and damping of a heavily damped mode from its step response: the maximum-slope method.

    The report names the method (Section VIII) without defining it; its Reference 22 (the CAL user's manual
    for digital data analysis) is not available. It is built here on the tangent at the point of maximum
    slope (the inflection) of the step response of ``omega_n^2/(s^2 + 2 zeta omega_n s + omega_n^2)``, the
    classical inflection-tangent construction of process identification (Oldenbourg and Sartorius), with the
    closed forms of :func:`max_slope_point` derived from the standard second-order step response (e.g. Ogata,
    *Modern Control Engineering*, Section 5-3). The maximum slope ``S = omega_n exp(-zeta phi)`` per unit step
    gives ``omega_n`` once ``zeta`` is known, and ``zeta`` comes from a second measurement:

    - with ``step_time`` (an automatic step, whose onset is known): the tangent's apparent dead time over its
      rise time, :func:`tangent_lag_ratio`. The tangent line is well conditioned: noise that moves the
      located inflection along the flat top of the slope barely moves the line;
    - without: the fraction of the step reached at the inflection, ``y_m = 1 - 2 zeta exp(-zeta phi)``
      (1 at zeta = 0, 0.264 at zeta = 1, 0 as zeta -> inf), which needs a clean record.

    ``initial``/``final`` default to the first sample and the mean of the last tenth of the record, which
    must have settled (``detail['tail_scatter']``: its scatter as a fraction of the step). The slope is taken
    from a Savitzky-Golay smoothed record (``smooth`` samples, cubic). Most accurate for 0.5 <= zeta <= 2;
    below, use :func:`log_decrement`.
    """
    from scipy import optimize
    from scipy import signal as sps

    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    if t.shape != x.shape or t.size < 10:
        raise ValueError("maximum slope: need at least 10 samples of a step response")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise ValueError("maximum slope: the record contains NaN")
    x0 = float(x[0]) if initial is None else float(initial)
    tail = max(3, t.size // 10)
    xf = float(np.mean(x[-tail:])) if final is None else float(final)
    step = xf - x0
    if abs(step) < 1e-12 * max(1.0, abs(x0)):
        raise ValueError("maximum slope: no step in the record (initial and final values equal)")
    y = (x - x0) / step
    n = smooth if smooth % 2 else smooth + 1
    ys = sps.savgol_filter(y, n, 3) if n >= 5 and y.size > n else y
    dy = np.gradient(ys, t)
    i = int(np.argmax(dy))
    if i == 0 or i == y.size - 1:
        raise ValueError("maximum slope: the steepest point is at the record's edge; include the whole rise")
    noise = float(np.std(y - ys))
    t_m, slope = _steepest_point(t, dy, i, noise)
    y_m = float(np.interp(t_m, t, ys))
    if not 0 < y_m < 1:
        raise ValueError(f"maximum slope: fraction of the step at the steepest point {y_m:.3f} outside (0, 1)")
    zeta_fraction = optimize.brentq(lambda z: max_slope_point(z)[2] - y_m, 1e-6, 200.0, xtol=1e-12)
    detail = {
        "t_max_slope": float(t_m),
        "slope_per_step": float(slope),
        "fraction_at_max_slope": y_m,
        "zeta_from_fraction": float(zeta_fraction),
        "initial": x0,
        "final": xf,
        "tail_scatter": float(np.std(x[-tail:]) / abs(step)),
        "noise": noise,
    }
    zeta = zeta_fraction
    if step_time is not None:
        t_a = t_m - y_m / slope  # where the tangent leaves the initial level
        ratio = (t_a - step_time) * slope
        detail["apparent_dead_time"] = float(t_a - step_time)
        if not 0 < ratio < tangent_lag_ratio(0.0):
            raise ValueError(f"maximum slope: tangent dead time / rise time {ratio:.3f} is not a second-order step")
        zeta = optimize.brentq(lambda z: tangent_lag_ratio(z) - ratio, 1e-6, 200.0, xtol=1e-12)
        detail["zeta_from_tangent"] = float(zeta)
    p, e, _ = max_slope_point(zeta)
    omega_n = slope / e
    if step_time is not None:
        detail["onset_check"] = {"measured": float(t_m - step_time), "predicted": p / omega_n}
    return ModeEstimate("maximum slope", float(omega_n), float(zeta), detail)


def _steepest_point(t: np.ndarray, dy: np.ndarray, i: int, noise: float) -> tuple[float, float]:
    """Time and value of the maximum slope near sample ``i``: a parabola through three samples on a clean record,
    a quadratic fit to the top of the slope (>= 90 % of the peak) on a noisy one."""
    if noise < 1e-4:  # a clean record: the parabola through the three samples at the peak of the slope
        d0, d1, d2 = dy[i - 1], dy[i], dy[i + 1]
        denom = d0 - 2 * d1 + d2
        frac = float(np.clip(0.5 * (d0 - d2) / denom, -0.5, 0.5)) if denom != 0 else 0.0
        t_m = t[i] + frac * float(t[i + 1] - t[i])
        slope = d1 - 0.25 * (d0 - d2) * frac
    else:  # noise: the maximum of noisy samples is biased high; fit the top (>= 90 % of the peak) instead
        lo, hi = i, i
        while lo > 0 and dy[lo - 1] >= 0.9 * dy[i]:
            lo -= 1
        while hi < dy.size - 1 and dy[hi + 1] >= 0.9 * dy[i]:
            hi += 1
        lo, hi = min(lo, i - 1), max(hi, i + 1)
        c2, c1, c0 = np.polyfit(t[lo : hi + 1] - t[i], dy[lo : hi + 1], 2)
        shift = float(np.clip(-c1 / (2 * c2), t[lo] - t[i], t[hi] - t[i])) if c2 < 0 else 0.0
        t_m = t[i] + shift
        slope = c0 + c1 * shift + c2 * shift**2
    return t_m, slope


def _extremes(t: np.ndarray, x: np.ndarray, prominence: float) -> tuple[np.ndarray, np.ndarray]:
    """Alternating local maxima and minima, refined by a parabola through three samples."""
    from scipy import signal as sps

    hi, _ = sps.find_peaks(x, prominence=prominence)
    lo, _ = sps.find_peaks(-x, prominence=prominence)
    idx = np.sort(np.concatenate([hi, lo]))
    kind = np.isin(idx, hi)
    keep = [0] if idx.size else []
    for j in range(1, idx.size):  # enforce alternation: keep the larger of two same-kind neighbours
        if kind[j] != kind[keep[-1]]:
            keep.append(j)
        elif (x[idx[j]] > x[idx[keep[-1]]]) == kind[j]:
            keep[-1] = j
    idx = idx[keep]
    dt = np.median(np.diff(t))
    ts, xs = [], []
    for i in idx:
        if 0 < i < x.size - 1:
            a, b, c = x[i - 1], x[i], x[i + 1]
            den = a - 2 * b + c
            frac = 0.5 * (a - c) / den if den != 0 else 0.0
            ts.append(t[i] + frac * dt)
            xs.append(b - 0.25 * (a - c) * frac)
    return np.asarray(ts), np.asarray(xs)


def log_decrement(t, x, *, min_extremes: int = 3, prominence: float = 0.02) -> ModeEstimate:
    """Natural frequency and damping of a free, lightly damped oscillation by the logarithmic decrement.

    The peak-to-peak amplitudes between successive extremes of ``B + A exp(-sigma t) cos(omega_d t + p)``
    fall by ``exp(-sigma T_d / 2)`` per half period whatever the baseline ``B``, so a straight-line fit of
    their logarithm against time gives ``sigma = zeta omega_n``, and the extremes' spacing gives
    ``T_d = 2 pi / omega_d``; then ``omega_n = sqrt(omega_d^2 + sigma^2)``, ``zeta = sigma / omega_n``.
    Using every half cycle (not one ratio) averages out noise. ``prominence`` is a fraction of the
    record's range below which wiggles are not extremes.
    """
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    if t.shape != x.shape or t.size < 10 or not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise ValueError("log decrement: need a finite record of at least 10 samples")
    span = float(np.ptp(x))
    if span == 0:
        raise ValueError("log decrement: the record is constant")
    te, xe = _extremes(t, x, prominence * span)
    if te.size < min_extremes:
        raise ValueError(f"log decrement: {te.size} extremes found, need {min_extremes} (not oscillatory?)")
    spacing = np.diff(te)
    irregular = float(np.std(spacing) / np.mean(spacing))
    if irregular > 0.2:  # a free oscillation has evenly spaced extremes; turbulence or a forced input has not
        raise ValueError(
            f"log decrement: extremes unevenly spaced ({100 * irregular:.0f} % scatter); not a free "
            "oscillation (turbulence or an input in the window?)"
        )
    p2p = np.abs(np.diff(xe))
    tm = 0.5 * (te[1:] + te[:-1])
    half = np.polyfit(np.arange(te.size), te, 1)[0]
    if p2p.size >= 2:
        slope = np.polyfit(tm, np.log(p2p), 1)[0]
    else:
        raise ValueError("log decrement: need two half cycles")
    sigma = -float(slope)
    omega_d = math.pi / float(half)
    omega_n = math.sqrt(omega_d**2 + sigma**2)
    zeta = sigma / omega_n
    delta = sigma * 2 * half  # log decrement per full cycle
    return ModeEstimate(
        "logarithmic decrement",
        omega_n,
        zeta,
        {
            "spacing_scatter": irregular,
            "extremes": int(te.size),
            "cycles": (te.size - 1) / 2,
            "period": 2 * float(half),
            "decrement_per_cycle": float(delta),
            "t_extremes": te.tolist(),
        },
    )


# -- least squares and harmonic analysis --------------------------------------------------------------


@dataclass(frozen=True)
class LeastSquaresFit:
    """Linear least-squares fit ``y = X c``: coefficients, their standard errors, R^2, residual RMS."""

    names: tuple[str, ...]
    coefficients: np.ndarray
    std_errors: np.ndarray
    r_squared: float
    residual_rms: float
    n: int

    def as_dict(self) -> dict[str, tuple[float, float]]:
        return {n: (float(c), float(s)) for n, c, s in zip(self.names, self.coefficients, self.std_errors, strict=True)}


def least_squares(regressors, y, names=None, *, intercept: bool = True) -> LeastSquaresFit:
    """Fit ``y = sum_i c_i x_i (+ c_0)`` by least squares (e.g. ``q_dot = M_alpha alpha + M_q q + M_de de``).

    ``regressors``: a mapping name -> samples, or an array (n_samples, n_regressors) with ``names``. Rows with
    any non-finite value are dropped. Standard errors from the residual variance and (X^T X)^-1.
    """
    if isinstance(regressors, dict):
        names = list(regressors)
        X = np.column_stack([np.asarray(regressors[k], dtype=float) for k in names])
    else:
        X = np.asarray(regressors, dtype=float)
        X = X[:, None] if X.ndim == 1 else X
        names = list(names) if names is not None else [f"x{i}" for i in range(X.shape[1])]
    y = np.asarray(y, dtype=float)
    if intercept:
        X = np.column_stack([X, np.ones(len(y))])
        names = [*names, "bias"]
    ok = np.all(np.isfinite(X), axis=1) & np.isfinite(y)
    X, y = X[ok], y[ok]
    n, p = X.shape
    if n <= p:
        raise ValueError(f"least squares: {n} usable samples for {p} unknowns")
    c, *_ = np.linalg.lstsq(X, y, rcond=None)
    resid = y - X @ c
    dof = n - p
    s2 = float(resid @ resid) / dof
    try:
        cov = s2 * np.linalg.inv(X.T @ X)
        se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    except np.linalg.LinAlgError:
        se = np.full(p, np.nan)
    sst = float(np.sum((y - y.mean()) ** 2))
    r2 = 1 - float(resid @ resid) / sst if sst > 0 else 1.0
    return LeastSquaresFit(tuple(names), c, se, r2, math.sqrt(float(resid @ resid) / n), n)


@dataclass(frozen=True)
class Harmonic:
    """``x(t) ~ mean + a cos(w t) + b sin(w t) = mean + amplitude cos(w t + phase)`` at ``frequency`` [Hz]."""

    frequency: float
    mean: float
    a: float
    b: float
    cycles: float

    @property
    def amplitude(self) -> float:
        return math.hypot(self.a, self.b)

    @property
    def phase(self) -> float:
        """[rad]"""
        return math.atan2(-self.b, self.a)


def harmonic(t, x, frequency: float) -> Harmonic:
    """Fourier coefficients of ``x`` at ``frequency`` [Hz], by least squares on ``1, cos, sin`` (equal to the
    classical ``(2/T) integral x cos`` over whole cycles, and unbiased over a fraction of one)."""
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    ok = np.isfinite(t) & np.isfinite(x)
    t, x = t[ok], x[ok]
    if not frequency > 0:
        raise ValueError(f"harmonic analysis: frequency {frequency}: expected a positive frequency [Hz]")
    cycles = frequency * (t[-1] - t[0]) if t.size else 0.0
    if t.size < 4 or cycles < 0.5:
        raise ValueError(f"harmonic analysis: {cycles:.2f} cycles of {frequency} Hz in the record; need at least 0.5")
    w = 2 * math.pi * frequency
    X = np.column_stack([np.ones_like(t), np.cos(w * t), np.sin(w * t)])
    (m, a, b), *_ = np.linalg.lstsq(X, x, rcond=None)
    return Harmonic(float(frequency), float(m), float(a), float(b), float(cycles))


def harmonic_response(t, u, y, frequency: float) -> tuple[float, float]:
    """``(gain, phase [deg])`` of ``y`` relative to ``u`` at ``frequency``, from their harmonics.
    Phase in (-180, 180]."""
    hu, hy = harmonic(t, u, frequency), harmonic(t, y, frequency)
    if hu.amplitude == 0:
        raise ValueError("harmonic response: no input at that frequency")
    phase = math.degrees(hy.phase - hu.phase)
    phase = (phase + 180.0) % 360.0 - 180.0
    return hy.amplitude / hu.amplitude, (180.0 if phase == -180.0 else phase)


# -- model-following statistics -----------------------------------------------------------------------


@dataclass(frozen=True)
class FollowingStats:
    """Following of ``model`` by ``tifs``: error e = model - TIFS (eq. 5.1 sign) statistics [signal unit]."""

    rms: float
    peak: float
    mean: float
    correlation: float  # Pearson correlation of model and TIFS [1]
    delay: float  # TIFS behind the model [s], by cross-correlation
    model_rms: float  # RMS of the model's deviation from its mean, for scale
    n: int

    @property
    def relative_rms(self) -> float:
        """Error RMS as a fraction of the model's motion [1]."""
        return self.rms / self.model_rms if self.model_rms > 0 else math.nan


def time_delay(x, y, fs: float, max_delay: float = 1.0, *, differences: bool = True) -> float:
    """Delay [s] of ``y`` behind ``x`` (``y(t) ~ x(t - tau)``, tau > 0 when y lags), from the peak of the
    cross-correlation within ``+-max_delay``, refined by a parabola; NaN when the largest correlation lies at
    the search limit (no peak within it).

    With ``differences`` (default) the signals are first differenced: flight records are steps and ramps,
    whose correlation peak is broad and biased; their differences are pulses, and the delay is unchanged.
    """
    from scipy import signal as sps

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    _check(x, fs, "x")
    _check(y, fs, "y")
    if differences:
        x, y = np.diff(x), np.diff(y)
    x, y = x - x.mean(), y - y.mean()
    if not (np.any(x) and np.any(y)):
        return math.nan
    c = sps.correlate(y, x, mode="full", method="fft")
    lags = sps.correlation_lags(y.size, x.size, mode="full")
    window = np.abs(lags) <= int(max_delay * fs)
    c, lags = c[window], lags[window]
    i = int(np.argmax(c))
    if i in (0, c.size - 1):  # largest at the search limit: no peak inside it, no delay found
        return math.nan
    frac = 0.0
    if 0 < i < c.size - 1:
        den = c[i - 1] - 2 * c[i] + c[i + 1]
        frac = 0.5 * (c[i - 1] - c[i + 1]) / den if den != 0 else 0.0
    return float((lags[i] + frac) / fs)


def following_error(model, tifs, fs: float, *, max_delay: float = 1.0) -> FollowingStats:
    """RMS, peak and mean of ``model - tifs``, their correlation, and the TIFS's delay behind the model."""
    model, tifs = np.asarray(model, dtype=float), np.asarray(tifs, dtype=float)
    ok = np.isfinite(model) & np.isfinite(tifs)
    model, tifs = model[ok], tifs[ok]
    if model.size < 8:
        raise ValueError("following error: fewer than 8 common finite samples")
    e = model - tifs
    sm, st = np.std(model), np.std(tifs)
    corr = float(np.corrcoef(model, tifs)[0, 1]) if sm > 0 and st > 0 else math.nan
    return FollowingStats(
        rms=float(np.sqrt(np.mean(e**2))),
        peak=float(np.max(np.abs(e))),
        mean=float(np.mean(e)),
        correlation=corr,
        delay=time_delay(model, tifs, fs, max_delay),
        model_rms=float(sm),
        n=int(model.size),
    )


def law_engaged(engaged) -> np.ndarray:
    """The frames the control law flew engaged, from the per-frame ``vss.state == ENGAGED`` flags (frames
    along axis 0, members after): frame k counts when frame k-1 was ENGAGED, since the model computer and the
    law read the engage state of the previous frame (docs/architecture.md). On the engage frame itself the
    command is still the safety pilot's and the errors are zero by construction, so it is not counted."""
    e = np.asarray(engaged, dtype=bool)
    return np.concatenate([np.zeros_like(e[:1]), e[:-1]], axis=0)


def engaged_error_statistics(errors: dict, engaged) -> dict:
    """RMS and peak |e| of each following-error series over the frames the law flew engaged.

    ``errors`` maps a name to its series (frames along axis 0, as ``engaged``); a non-finite sample (a lost
    message) is left out. Returns ``{name: {"rms", "peak"}, "_frames": {"following": n}}``; an ensemble gives
    arrays over the members, a member that never engaged NaN. The one definition of the following-error
    summary that ``tifs sim`` and ``tifs rig`` print."""
    mask = law_engaged(engaged)
    out: dict = {}
    for name, series in errors.items():
        e = np.where(mask, np.asarray(series, dtype=float), np.nan)
        e = np.where(np.isfinite(e), e, np.nan)
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a member with no engaged frame: NaN, quietly
            rms_ = np.sqrt(np.nanmean(e**2, axis=0))
            peak = np.nanmax(np.abs(e), axis=0)
        out[name] = {"rms": record_value(rms_), "peak": record_value(peak)}
    out["_frames"] = {"following": record_value(mask.sum(axis=0))}
    return out


def rms(x, axis: int = -1) -> np.ndarray:
    """Root mean square along ``axis`` (ensemble-friendly)."""
    x = np.asarray(x, dtype=float)
    return np.sqrt(np.mean(x**2, axis=axis))


# -- exceedances (Section 4.4.4, Rice's equation) -----------------------------------------------------


def level_crossings(x, levels) -> np.ndarray:
    """Counts of up-crossings (positive slope) of each level by ``x`` (last axis)."""
    x = np.asarray(x, dtype=float)
    lv = np.asarray(levels, dtype=float)
    a, b = x[..., :-1, None], x[..., 1:, None]
    return np.sum((a < lv) & (b >= lv), axis=-2)


def poisson_interval(k: int, exposure: float, confidence: float = 0.95) -> tuple[float, float]:
    """Exact (Garwood) confidence interval of a Poisson rate from ``k`` events in ``exposure`` seconds [1/s]."""
    from scipy import stats

    a = 1.0 - confidence
    lo = 0.0 if k == 0 else stats.chi2.ppf(a / 2, 2 * k) / 2
    hi = stats.chi2.ppf(1 - a / 2, 2 * k + 2) / 2
    return float(lo / exposure), float(hi / exposure)


def rice_rate(level, sigma: float, n0: float) -> np.ndarray:
    """Expected up-crossings per second of ``level`` by a zero-mean Gaussian process, eq. (4.28):
    ``N = N0 exp(-level^2 / (2 sigma^2))`` [1/s]."""
    return n0 * np.exp(-(np.asarray(level, dtype=float) ** 2) / (2 * sigma**2))


def rice_parameters(omega, phi) -> tuple[float, float]:
    """``(sigma, N0)`` of eqs. (4.29) and (4.30) from a two-sided spectrum ``phi(omega)`` tabulated on
    ``omega >= 0`` [rad/s] (the negative half by symmetry): ``sigma^2 = int phi d omega`` and
    ``N0 = (1 / (2 pi sigma)) (int omega^2 phi d omega)^(1/2)``, both integrals over (-inf, inf)."""
    omega, phi = np.asarray(omega, dtype=float), np.asarray(phi, dtype=float)
    m0 = 2 * np.trapezoid(phi, omega)
    m2 = 2 * np.trapezoid(omega**2 * phi, omega)
    sigma = math.sqrt(m0)
    return sigma, math.sqrt(m2) / (2 * math.pi * sigma)


def rice_parameters_from_psd(spectrum: Spectrum) -> tuple[float, float]:
    """``(sigma, N0)`` from a one-sided PSD in Hz: ``sigma^2 = int G df``, ``N0 = sqrt(int f^2 G df / int G df)``,
    the same quantities as eqs. (4.29)-(4.30) with omega = 2 pi f."""
    m0 = float(np.trapezoid(spectrum.pxx, spectrum.f))
    m2 = float(np.trapezoid(spectrum.f**2 * spectrum.pxx, spectrum.f))
    if not m0 > 0:
        raise ValueError("Rice parameters: the spectrum is zero")
    return math.sqrt(m0), math.sqrt(m2 / m0)


@dataclass(frozen=True)
class Exceedances:
    """Exceedance counts of ``|x - mean|`` over levels, against Rice's prediction from the record's own PSD."""

    levels: np.ndarray
    counted: np.ndarray  # up-crossings of +level plus down-crossings of -level
    duration: float  # [s]
    sigma: float
    n0: float  # [1/s]

    @property
    def rate(self) -> np.ndarray:
        """Counted exceedances per second [1/s]."""
        return self.counted / self.duration

    @property
    def rice(self) -> np.ndarray:
        """Rice's expected exceedances per second of |x| (2N, as for |delta_dot| in Section 4.4.4) [1/s]."""
        return 2 * rice_rate(self.levels, self.sigma, self.n0)


def exceedances(x, fs: float, levels=None) -> Exceedances:
    """Counts of ``|x - mean| > level`` crossings and Rice's 2N(level) from the record's PSD (Section 4.4.4).
    ``levels`` default to 0.5, 1, 1.5, 2, 2.5 and 3 standard deviations."""
    x = np.asarray(x, dtype=float)
    _check(x, fs)
    x = x - x.mean()
    spec = psd(x, fs)
    sigma, n0 = rice_parameters_from_psd(spec)
    lv = np.asarray(levels if levels is not None else sigma * np.array([0.5, 1, 1.5, 2, 2.5, 3]), dtype=float)
    counted = level_crossings(x, lv) + level_crossings(-x, lv)
    return Exceedances(lv, counted, x.size / fs, sigma, n0)
