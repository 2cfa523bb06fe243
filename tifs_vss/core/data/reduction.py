"""What a reduced number may claim (report Section VIII data reduction, Section VI spectra): when a signal is
numerically zero, the chi-square confidence band of a Welch spectrum, band powers of two records compared, and
where a recorded following error drifts towards its configured limit. Pure numpy and scipy."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from .analysis import Spectrum

EPS = float(np.finfo(float).eps)
CONFIDENCE = 0.90  # two-sided level of every band and ratio interval printed
# An analyst's attention level, an order of magnitude short of a trip: the lockstep Figure 5.1 flight peaks at 1
# to 5 % of each limit of config/safety.yaml, the sample bag whose alpha drifts away (TIFS 4.0 deg against the
# model's 3.3) at 20 %; a tenth lies a factor of two from either.
DRIFT_FRACTION = 0.1
DRIFT_SMOOTH = 1.0  # [s] moving mean of the error: a drift is what remains once gust-band motion averages out
# Hann window: equivalent noise bandwidth 1.5 bins, so M adjacent bins carry about M / 1.5 independent estimates
HANN_ENBW_BINS = 1.5


def roundoff_floor(scale: float, samples: int) -> float:
    """The largest rounding a record of ``samples`` frames can carry at magnitude ``scale``: ``n eps scale``.

    A value computed by a recursion over n frames (an integration of the equations of motion) accumulates at
    most about one rounding of its operands' magnitude per frame; a motion smaller than this cannot be told
    from rounding. ``scale`` is the largest magnitude the same physical quantity reaches in the record (the
    trim attitudes for angles, the largest rate for rates), not the signal's own: a channel that never moved
    (the lateral model in an elevator step, 1e-31 deg/s) has no scale of its own."""
    return max(int(samples), 1) * EPS * float(scale)


def numerically_zero(x, scale: float) -> bool:
    """True when the motion of ``x`` (RMS about its mean) is below :func:`roundoff_floor` at ``scale``."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return True
    motion = float(np.std(x))
    return not motion > roundoff_floor(max(scale, float(np.max(np.abs(x)))), x.size)


def psd_band(sp: Spectrum, level: float = CONFIDENCE) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper ``level`` confidence limits of a Welch PSD: ``2K pxx / chi2(2K)`` for K averages
    (Bendat and Piersol; 50 % overlapped Hann segments are slightly correlated, so the band is a little narrow)."""
    dof = 2 * sp.averages
    lo = sp.pxx * dof / stats.chi2.ppf(0.5 + level / 2, dof)
    hi = sp.pxx * dof / stats.chi2.ppf(0.5 - level / 2, dof)
    return lo, hi


@dataclass(frozen=True)
class BandPower:
    """Power of a spectrum between ``f_lo`` and ``f_hi`` [Hz]: ``power`` [unit^2], ``dof`` chi-square degrees."""

    f_lo: float
    f_hi: float
    power: float
    dof: float


def band_power(sp: Spectrum, f_lo: float, f_hi: float) -> BandPower | None:
    """Integral of the PSD over a band (None when the band holds no bin). Degrees of freedom: 2K per
    independent bin, with ``M / HANN_ENBW_BINS`` independent bins in M."""
    band = (sp.f >= f_lo) & (sp.f <= f_hi)
    m = int(band.sum())
    if m < 1:
        return None
    df = float(sp.f[1] - sp.f[0])
    dof = 2.0 * sp.averages * max(m / HANN_ENBW_BINS, 1.0)
    return BandPower(f_lo, f_hi, float(np.sum(sp.pxx[band]) * df), dof)


@dataclass(frozen=True)
class BandRatio:
    """``power`` of record a over record b in a band, with its ``level`` interval (F distribution)."""

    ratio: float
    low: float
    high: float

    @property
    def higher(self) -> bool:
        return self.low > 1.0

    @property
    def lower(self) -> bool:
        return self.high < 1.0


def band_ratio(a: BandPower, b: BandPower, level: float = CONFIDENCE) -> BandRatio:
    """Ratio of two band powers; each is chi-square with its dof, so their ratio over the true one is F."""
    r = a.power / b.power if b.power > 0 else math.inf
    f_hi = stats.f.ppf(0.5 + level / 2, a.dof, b.dof)
    f_lo = stats.f.ppf(0.5 - level / 2, a.dof, b.dof)
    return BandRatio(r, r / f_hi, r / f_lo)


@dataclass(frozen=True)
class Drift:
    """A following error held beyond ``DRIFT_FRACTION`` of its limit: from ``t_from`` [s], largest ``peak``
    (signed, model minus TIFS, signal unit) at ``t_peak`` from the crossing on; ``rising`` when its moving mean
    still grows at the end of the record."""

    name: str
    limit: float
    t_from: float
    t_peak: float
    peak: float
    rising: bool

    @property
    def fraction(self) -> float:
        return abs(self.peak) / self.limit


def drift(name: str, t, e, limit: float, fs: float) -> Drift | None:
    """Where the centred moving mean (``DRIFT_SMOOTH``) of a recorded error ``e`` exceeds ``DRIFT_FRACTION`` of
    ``limit`` (config/safety.yaml following-error limits), or None when it never does. The drift starts where
    that mean was last within a tenth of the crossing level before it crossed; the peak is the recorded error."""
    t, e = np.asarray(t, dtype=float), np.asarray(e, dtype=float)
    ok = np.isfinite(e)
    t, e = t[ok], e[ok]
    n = max(1, int(round(DRIFT_SMOOTH * fs)))
    if not limit > 0 or e.size < n:
        return None
    slow = np.convolve(e, np.ones(n) / n, mode="valid")  # centred on sample i + half: no edge is invented
    half = (n - 1) // 2
    level = DRIFT_FRACTION * limit
    over = np.abs(slow) > level
    if not over.any():
        return None
    i0 = int(np.argmax(over))
    quiet = np.flatnonzero(np.abs(slow[: i0 + 1]) <= 0.1 * level)
    start = half + (int(quiet[-1]) if quiet.size else 0)
    ip = half + i0 + int(np.argmax(np.abs(e[half + i0 :])))
    rising = bool(ip >= e.size - n and abs(slow[-1]) > abs(slow[max(0, slow.size - n)]))
    return Drift(name, float(limit), float(t[start]), float(t[ip]), float(e[ip]), rising)


def time_at(flags, dt: float) -> float:
    """Time [s] a boolean series is true, each sample standing for one frame of ``dt``."""
    return float(np.count_nonzero(np.asarray(flags, dtype=bool))) * dt
