"""Data-reduction functions (tifs_vss/core/data/analysis.py) against closed forms and the report's worked example.

Section VIII names the programs (least squares, harmonic analysis, natural frequency and damping of lightly
damped modes and the maximum-slope method for heavily damped ones); Section VI the power spectra; Section
4.4.4 the exceedance analysis with Rice's equation (4.28) to (4.35) and its worked example for the DLF rate.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate
from scipy import signal as sps

from tifs_vss.core.data import analysis as an

FS = 100.0


def test_psd_of_white_noise_integrates_to_its_variance():
    rng = np.random.default_rng([1, 0])
    sigma = 0.7
    x = sigma * rng.standard_normal(2**16)
    sp = an.psd(x, FS, nperseg=1024)
    assert sp.variance() == pytest.approx(sigma**2, rel=0.03)
    # one-sided density of white noise: 2 sigma^2 / fs
    assert np.median(sp.pxx[5:-5]) == pytest.approx(2 * sigma**2 / FS, rel=0.05)
    assert sp.averages > 100


def test_psd_of_a_sinusoid_holds_its_power_at_its_frequency():
    t = np.arange(0, 60, 1 / FS)
    amp, f0 = 1.5, 2.5
    sp = an.psd(amp * np.sin(2 * math.pi * f0 * t), FS, segment=10.0)
    band = np.abs(sp.f - f0) < 0.5
    assert np.trapezoid(sp.pxx[band], sp.f[band]) == pytest.approx(amp**2 / 2, rel=0.01)
    assert sp.f[np.argmax(sp.pxx)] == pytest.approx(f0, abs=0.1)


def test_transfer_function_of_a_known_filter():
    """H1 of white noise through a first-order lag equals the digital filter's response."""
    rng = np.random.default_rng([2, 0])
    u = rng.standard_normal(2**15)
    b, a = sps.bilinear([2 * math.pi * 1.0], [1, 2 * math.pi * 1.0], FS)  # 1 Hz lag
    y = sps.lfilter(b, a, u)
    fr = an.transfer_function(u, y, FS, nperseg=1024)
    _, h = sps.freqz(b, a, worN=fr.f, fs=FS)
    band = (fr.f > 0.1) & (fr.f < 10)
    assert np.allclose(np.abs(fr.h[band]), np.abs(h[band]), rtol=0.05)
    assert np.allclose(fr.phase_deg[band], np.degrees(np.angle(h[band])), atol=3.0)
    assert np.min(fr.coherence[band]) > 0.95


def test_spectra_broadcast_over_an_ensemble():
    rng = np.random.default_rng([3, 0])
    x = rng.standard_normal((3, 4096))
    sp = an.psd(x, FS, nperseg=256)
    for i in range(3):
        assert np.allclose(sp.pxx[i], an.psd(x[i], FS, nperseg=256).pxx)
    assert an.rms(x).shape == (3,)


@pytest.mark.parametrize("zeta", [0.5, 0.7, 0.8, 1.0, 1.5, 2.0])
def test_maximum_slope_point_closed_form(zeta):
    """The inflection of the unit step response: omega_n t_m = phi, slope = omega_n exp(-zeta phi),
    y(t_m) = 1 - 2 zeta exp(-zeta phi), checked against the response sampled finely."""
    wn = 3.0
    t = np.linspace(0, 6, 600_001)
    y = an.second_order_step(t, wn, zeta)
    dy = np.gradient(y, t)
    i = int(np.argmax(dy))
    phi, slope, frac = an.max_slope_point(zeta)
    assert t[i] * wn == pytest.approx(phi, abs=1e-4)
    assert dy[i] / wn == pytest.approx(slope, rel=1e-6)
    assert y[i] == pytest.approx(frac, abs=1e-5)


@pytest.mark.parametrize("zeta", [0.5, 0.7, 0.8, 1.0, 1.4, 2.0])
@pytest.mark.parametrize("omega_n", [1.5, 4.0])
def test_maximum_slope_method_recovers_a_heavily_damped_mode(zeta, omega_n):
    t = np.arange(0, 30, 1 / FS)  # long enough to settle: the final value comes from the record's end
    x = -3.0 + 2.0 * an.second_order_step(t - 1.0, omega_n, zeta)  # offset and scaled, as recorded
    m = an.maximum_slope(t, x, step_time=1.0)
    assert m.zeta == pytest.approx(zeta, rel=0.01)
    assert m.omega_n == pytest.approx(omega_n, rel=0.01)
    assert m.detail["zeta_from_fraction"] == pytest.approx(zeta, rel=0.01)  # the onset-free estimate agrees
    onset = m.detail["onset_check"]
    assert onset["measured"] == pytest.approx(onset["predicted"], rel=0.02)


def test_maximum_slope_with_measurement_noise():
    """Sensor noise of 0.3 % of the step, ten seeds: unbiased (mean within 2 %), scatter about 3 %."""
    t = np.arange(0, 10, 1 / FS)
    zetas, omegas = [], []
    for seed in range(10):
        noise = 0.003 * np.random.default_rng([4, seed]).standard_normal(t.size)
        m = an.maximum_slope(t, an.second_order_step(t - 1.0, 2.5, 0.8) + noise, smooth=41, step_time=1.0)
        zetas.append(m.zeta)
        omegas.append(m.omega_n)
    assert np.mean(zetas) == pytest.approx(0.8, rel=0.02) and np.mean(omegas) == pytest.approx(2.5, rel=0.02)
    assert np.max(np.abs(np.array(zetas) / 0.8 - 1)) < 0.12 and np.max(np.abs(np.array(omegas) / 2.5 - 1)) < 0.12


@pytest.mark.parametrize("zeta", [0.02, 0.05, 0.1, 0.2, 0.3])
def test_log_decrement_recovers_a_lightly_damped_mode(zeta):
    wn = 1.8
    t = np.arange(0, 25, 1 / FS)
    wd = wn * math.sqrt(1 - zeta**2)
    x = 0.4 + 1.3 * np.exp(-zeta * wn * t) * np.cos(wd * t + 0.7)  # baseline need not be known
    m = an.log_decrement(t, x)
    assert m.zeta == pytest.approx(zeta, rel=2e-3)
    assert m.omega_n == pytest.approx(wn, rel=1e-3)
    assert m.omega_d == pytest.approx(wd, rel=1e-3)


def test_log_decrement_with_noise_and_bad_records():
    rng = np.random.default_rng([5, 0])
    t = np.arange(0, 20, 1 / FS)
    x = np.exp(-0.1 * 2.0 * t) * np.sin(2.0 * math.sqrt(0.99) * t) + 0.002 * rng.standard_normal(t.size)
    m = an.log_decrement(t, x)
    assert m.zeta == pytest.approx(0.1, rel=0.05) and m.omega_n == pytest.approx(2.0, rel=0.01)
    with pytest.raises(ValueError, match="extremes"):
        an.log_decrement(t, 1 - np.exp(-t))
    with pytest.raises(ValueError, match="constant"):
        an.log_decrement(t, np.ones_like(t))
    with pytest.raises(ValueError, match="finite"):
        an.log_decrement(t, np.where(t > 3, np.nan, 1.0))


def test_maximum_slope_rejects_bad_records():
    t = np.arange(0, 5, 1 / FS)
    with pytest.raises(ValueError, match="no step"):
        an.maximum_slope(t, np.ones_like(t))
    with pytest.raises(ValueError, match="edge"):
        an.maximum_slope(t, t)  # a ramp: steepest everywhere, at the edge
    with pytest.raises(ValueError, match="NaN"):
        an.maximum_slope(t, np.full_like(t, np.nan))


def test_least_squares_identifies_derivatives():
    """q_dot = M_alpha alpha + M_q q + M_de de: exact without noise, within its standard errors with."""
    rng = np.random.default_rng([6, 0])
    n = 2000
    alpha, q, de = rng.standard_normal((3, n))
    truth = {"alpha": -4.2, "q": -1.8, "de": -6.5}
    y = truth["alpha"] * alpha + truth["q"] * q + truth["de"] * de + 0.05
    fit = an.least_squares({"alpha": alpha, "q": q, "de": de}, y)
    for k, v in truth.items():
        assert fit.as_dict()[k][0] == pytest.approx(v, abs=1e-10)
    assert fit.as_dict()["bias"][0] == pytest.approx(0.05, abs=1e-10) and fit.r_squared == pytest.approx(1.0)
    noisy = an.least_squares({"alpha": alpha, "q": q, "de": de}, y + 0.2 * rng.standard_normal(n))
    for k, v in truth.items():
        c, se = noisy.as_dict()[k]
        assert abs(c - v) < 4 * se and se == pytest.approx(0.2 / math.sqrt(n), rel=0.15)
    with pytest.raises(ValueError, match="usable"):
        an.least_squares({"a": [1.0, np.nan]}, [1.0, 2.0])


def test_harmonic_analysis_gives_the_fourier_coefficients():
    t = np.arange(0, 7.3, 1 / FS)  # not a whole number of cycles
    h = an.harmonic(t, 0.5 + 2.0 * np.cos(2 * math.pi * 0.8 * t + 0.6) + 0.3 * np.sin(2 * math.pi * 3.1 * t), 0.8)
    assert (h.amplitude, h.phase, h.mean) == pytest.approx((2.0, 0.6, 0.5), abs=0.02)
    tau = 0.12
    gain, phase = an.harmonic_response(
        t, np.sin(2 * math.pi * 0.8 * t), 0.9 * np.sin(2 * math.pi * 0.8 * (t - tau)), 0.8
    )
    assert gain == pytest.approx(0.9, rel=1e-6) and phase == pytest.approx(-360 * 0.8 * tau, abs=1e-4)
    with pytest.raises(ValueError, match="cycles"):
        an.harmonic(t[:20], t[:20], 0.1)


def test_time_delay_and_following_statistics():
    t = np.arange(0, 20, 1 / FS)
    model = np.sin(2 * math.pi * 0.4 * t) + 0.5 * np.sin(2 * math.pi * 1.3 * t)
    for tau in (0.0, 0.083, 0.25):  # sub-sample by a parabola: within a fifth of a sample
        tifs = np.interp(t - tau, t, model)
        assert an.time_delay(model, tifs, FS) == pytest.approx(tau, abs=0.2 / FS)
    step = np.where(t > 5, 1.0, 0.0)  # a step, as in Figure 5.1: differences make the correlation sharp
    assert an.time_delay(step, np.interp(t - 0.08, t, step), FS) == pytest.approx(0.08, abs=2e-3)
    st = an.following_error(model, 0.9 * model, FS)
    assert st.rms == pytest.approx(0.1 * np.sqrt(np.mean(model**2)), rel=1e-9)
    assert st.peak == pytest.approx(0.1 * np.max(np.abs(model)), rel=1e-9)
    assert st.correlation == pytest.approx(1.0) and st.delay == pytest.approx(0.0, abs=1e-6)
    assert st.relative_rms == pytest.approx(0.1 * np.sqrt(np.mean(model**2)) / np.std(model), rel=1e-9)


# -- Section 4.4.4: exceedances and Rice's equation ------------------------------------------------------


def test_rice_worked_example_of_section_4_4_4():
    """Report: N0 = 1.65, sigma = 1.50 sigma_wg = 12.0 deg/s for sigma_wg = 8 ft/s; 2N(60) = .0125e-3 /s,
    "a system limit encountered every 22.2 hours"; 40 deg/s "every 76. seconds". Our evaluations of the
    report's own numbers: 1.23e-5 /s (1.6 % from .0125e-3, the report rounds), 22.5 h (1.4 %), 78.4 s (3.1 %:
    the report's 76 s implies sigma 12.05)."""
    n0, sigma = 1.65, 1.50 * 8.0
    rate60 = 2 * an.rice_rate(60.0, sigma, n0)
    assert rate60 == pytest.approx(0.0125e-3, rel=0.02)
    assert 1 / rate60 / 3600 == pytest.approx(22.2, rel=0.02)
    assert 1 / (2 * an.rice_rate(40.0, sigma, n0)) == pytest.approx(76.0, rel=0.035)


def test_rice_parameters_of_the_dlf_gust_alleviation_example():
    """Eqs. (4.29)-(4.30) with the DLF rate transfer function (4.34) and the gust spectrum (4.35), at
    V_e = 200 kt, 10,000 ft (V = 393 ft/s true), L = 1000 ft, C_L_alpha/C_L_delta = 5.22, omega_n = 10 rad/s,
    zeta = .7: the report's TIFS Memo 130 values N0 = 1.65 and sigma = 1.50 sigma_wg, within 1 %."""
    sigma_ratio = (1 - 6.8756e-6 * 10_000) ** 4.2559  # ISA density ratio at 10,000 ft
    v = 200 * 1.68781 / math.sqrt(sigma_ratio)  # [ft/s]
    L, ratio, wn, z = 1000.0, 5.22, 10.0, 0.7
    k = 57.3 * ratio / v  # deg of DLF per ft/s of gust, eq. (4.32)

    def h2(w):
        return (wn**2 * k * w) ** 2 / ((wn**2 - w**2) ** 2 + (2 * z * wn * w) ** 2)

    def phi_wg(w):  # eq. (4.35), sigma_wg = 1
        return L / (2 * math.pi * v) * (1 + 3 * (L / v) ** 2 * w**2) / (1 + (L / v) ** 2 * w**2) ** 2

    assert 2 * integrate.quad(phi_wg, 0, np.inf)[0] == pytest.approx(1.0, rel=1e-6)  # (4.35) has unit variance
    w = np.concatenate([np.linspace(0, 200, 400_001), np.geomspace(200.001, 1e5, 20_000)])
    sigma, n0 = an.rice_parameters(w, h2(w) * phi_wg(w))
    assert sigma == pytest.approx(1.50, rel=0.01)
    assert n0 == pytest.approx(1.65, rel=0.01)


def test_level_crossings_of_a_gaussian_process_follow_rice():
    """Counted up-crossings of a long band-limited Gaussian record against N0 exp(-a^2/2 sigma^2) from its PSD."""
    rng = np.random.default_rng([7, 0])
    b, a = sps.butter(4, 2.0, fs=FS)
    x = sps.lfilter(b, a, rng.standard_normal(400_000))[1000:]
    ex = an.exceedances(x, FS, levels=np.array([0.0, 1.0, 2.0]) * np.std(x))
    expected = ex.rice * ex.duration
    assert ex.counted[0] == pytest.approx(expected[0], rel=0.03)  # zero crossings: 2 N0 T
    assert ex.counted[1] == pytest.approx(expected[1], rel=0.05)
    assert ex.counted[2] == pytest.approx(expected[2], rel=0.12)  # fewer events, more scatter
    assert list(an.level_crossings(np.array([0, 2, 0, 2, 1, 3.0]), [1.0, 2.5])) == [2, 1]


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="NaN"):
        an.psd(np.array([1.0, np.nan] * 20), FS)
    with pytest.raises(ValueError, match="short"):
        an.psd(np.ones(4), FS)
    with pytest.raises(ValueError, match="rate"):
        an.psd(np.ones(100), 0.0)
    t, x = an.finite_span(np.arange(10.0), np.array([1, 2, np.nan, 4, 5, 6, 7, np.nan, 9, 10.0]))
    assert list(x) == [4, 5, 6, 7] and list(t) == [3, 4, 5, 6]


def test_a_delay_at_the_search_limit_is_none():
    """A response 1 s behind its input searched within +-0.5 s: the correlation still rises at the limit, so
    there is no peak inside it: NaN, not the limit; searched within +-1.5 s the 1 s is found."""
    t = np.arange(0, 10, 1 / FS)
    x, y = (np.exp(-(((t - c) / 0.4) ** 2)) for c in (4.0, 5.0))
    assert np.isnan(an.time_delay(x, y, FS, max_delay=0.5))
    assert an.time_delay(x, y, FS, max_delay=1.5) == pytest.approx(1.0, abs=0.2 / FS)
