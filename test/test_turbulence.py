"""Canned turbulence, its analytic spectra and the Rice integrals (tifs_vss/core/blocks/turbulence.py).

Report AFFDL-TR-72-39 Section 4.4.4 (eqs. 4.28 to 4.37, the Dryden spectrum 4.35), Sections 6.3 and 6.4;
MIL-F-8785C 3.7. Each check is against a closed form or a number printed in the report.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import signal, stats

from tifs_vss.core.blocks import turbulence as tb
from tifs_vss.core.contract import signals, units
from tifs_vss.core.contract.config import ConfigError, Section
from tifs_vss.core.physics import atmosphere, turbulence_model

FT, KT, DEG = units.FT, units.KT, units.DEG
SPAN_TIFS = 105.3 * FT  # Table 3.2
V = 100.0  # [m/s]
DRYDEN = turbulence_model.TurbulenceSpec.isotropic(2.0, 300.0, SPAN_TIFS)
VON_KARMAN = turbulence_model.TurbulenceSpec.isotropic(2.0, 300.0, SPAN_TIFS, model="von_karman")


# -- the spectra ------------------------------------------------------------------------------------------


def test_dryden_4_35_integrates_to_sigma_squared():
    """(4.35) is two-sided: its integral over all omega is sigma_w^2 (and likewise for u and v)."""
    for c in ("u", "v", "w"):
        total = turbulence_model.spectral_moment(
            lambda w, c=c: turbulence_model.psd(c, w, DRYDEN, V), 0, scale=V / 300.0
        )
        assert total == pytest.approx(4.0, rel=1e-7), c


def test_4_35_as_printed():
    """The vertical spectrum is (4.35) verbatim: L/(2 pi V) (1 + 3 L^2 w^2/V^2) / (1 + L^2 w^2/V^2)^2 sigma^2."""
    L, sigma = 1000.0 * FT, 8.0 * FT
    spec = turbulence_model.TurbulenceSpec.isotropic(sigma, L, SPAN_TIFS)
    w = np.logspace(-3, 2, 50)
    printed = L / (2 * math.pi * V) * (1 + 3 * L**2 / V**2 * w**2) / (1 + L**2 / V**2 * w**2) ** 2 * sigma**2
    np.testing.assert_allclose(turbulence_model.psd("w", w, spec, V), printed, rtol=1e-13)


@pytest.mark.parametrize("component", turbulence_model.COMPONENTS)
def test_dryden_forming_filters_are_the_mil_spectra(component):
    """|H(i w)|^2 / (2 pi) of each Dryden forming filter is the MIL-F-8785C spectrum, to rounding."""
    w = np.logspace(-4, 3, 200)
    np.testing.assert_allclose(
        turbulence_model.psd(component, w, DRYDEN, V, form="filter"),
        turbulence_model.psd(component, w, DRYDEN, V),
        rtol=1e-10,
    )


def test_von_karman_rational_approximation():
    """Campbell's filters follow the exact von Karman spectra (MIL-F-8785C) within 5 % for L Omega <= 10.

    They are rational (order 2 for u, 3 for v and w), so above that they roll off as Omega^-2 instead of
    Omega^-5/3: the filters' variance is 3 % short of sigma^2, the power of that tail (checked below)."""
    L = 300.0
    w = np.linspace(1e-6, 10.0 * V / L, 4001)
    worst = {}
    for c in ("u", "v", "w", "q", "r"):
        ratio = turbulence_model.psd(c, w, VON_KARMAN, V, form="filter") / turbulence_model.psd(c, w, VON_KARMAN, V)
        worst[c] = float(np.max(np.abs(ratio - 1.0)))
        assert worst[c] < 0.05, (c, worst[c])
    print("von Karman rational approximation, max |ratio - 1| for L Omega <= 10:", worst)
    for c in ("u", "w"):
        var_filter = turbulence_model.autocovariance(c, 0.0, VON_KARMAN, V)
        var_exact = turbulence_model.spectral_moment(
            lambda w, c=c: turbulence_model.psd(c, w, VON_KARMAN, V), 0, scale=V / L
        )
        assert var_exact == pytest.approx(4.0, rel=1e-4), c
        print(f"  {c}: variance of the rational filter / sigma^2 = {var_filter / 4.0:.4f}")
        assert 0.96 < var_filter / 4.0 < 0.98, c
    np.testing.assert_allclose(
        turbulence_model.psd("p", w, VON_KARMAN, V, form="filter"),
        turbulence_model.psd("p", w, VON_KARMAN, V),
        rtol=1e-12,
    )


def test_dryden_autocovariances_closed_form():
    """R_u = sigma^2 exp(-V tau/L); R_w = sigma^2 (1 - V tau/(2L)) exp(-V tau/L) (Dryden)."""
    tau = np.array([0.0, 0.5, 1.0, 3.0, 10.0])
    x = V * tau / 300.0
    np.testing.assert_allclose(
        turbulence_model.autocovariance("u", tau, DRYDEN, V), 4.0 * np.exp(-x), rtol=1e-10, atol=1e-14
    )
    np.testing.assert_allclose(
        turbulence_model.autocovariance("w", tau, DRYDEN, V), 4.0 * (1 - x / 2) * np.exp(-x), rtol=1e-9, atol=1e-12
    )


@pytest.mark.parametrize("component", turbulence_model.COMPONENTS)
def test_sampled_spectrum_is_the_aliased_continuous_one(component):
    """Exact discretization: the spectrum of the frame-rate samples is sum_k Phi(omega + 2 pi k / dt), so the
    samples carry exactly the continuous process's second-order statistics at any frame rate."""
    dt = 0.01
    f = np.array([0.003, 0.05, 0.5, 5.0, 25.0, 49.0])
    k = np.arange(1, 40001)[:, None]
    fs = 1.0 / dt
    aliased = turbulence_model.one_sided_hz(
        turbulence_model.psd(component, 2 * np.pi * f, DRYDEN, V)
        + np.sum(turbulence_model.psd(component, 2 * np.pi * (f + k * fs), DRYDEN, V), axis=0)
        + np.sum(turbulence_model.psd(component, 2 * np.pi * (k * fs - f), DRYDEN, V), axis=0)
    )
    # the omega^-2 tail beyond k = 40000 is below 2e-5 of the total at every f above
    np.testing.assert_allclose(turbulence_model.sampled_psd(component, f, DRYDEN, V, dt), aliased, rtol=5e-5)


# -- the generator against the spectra: Welch --------------------------------------------------------------


def _expected_welch(component, spec, airspeed, dt, window):
    """E[Welch estimate] of the sampled process, exactly: 2/(fs sum w^2) sum_m R[m] r_w[m] e^{-i 2 pi f m / fs},
    with R[m] = c Phi^m P c' the autocovariance of the exactly discretized filters and r_w the window's own
    autocorrelation (the leakage of the window, included rather than neglected)."""
    sys = turbulence_model.gust_system(spec, airspeed)
    Phi, _ = turbulence_model.discretize(sys.A, sys.B, dt)
    P = turbulence_model.stationary_covariance(sys.A, sys.B)
    c = sys.C[turbulence_model.COMPONENTS.index(component)]
    M = len(window)
    R = np.empty(M)
    X = P.copy()
    for m in range(M):
        R[m] = c @ X @ c
        X = Phi @ X
    r_w = np.array([np.dot(window[: M - m], window[m:]) for m in range(M)])
    lags = np.arange(-(M - 1), M)
    rr = np.concatenate([(R * r_w)[1:][::-1], R * r_w])
    fj = np.fft.rfftfreq(M, d=dt)
    expected = np.real(np.exp(-2j * np.pi * np.outer(fj, lags) * dt) @ rr)
    return fj, 2.0 * dt * expected / np.sum(window**2)


def _band_tolerance(window, n_segments_per_member, n_members, band):
    """Relative rms of a band average of Welch/E[Welch]: one periodogram bin has relative variance 1; K
    overlapping segments bring it to (1 + 2 rho_1 (1 - 1/K1)) / K (Welch 1967, rho_1 the squared window
    overlap correlation); the m bins of a band are correlated through the window's spectrum w^2."""
    M = len(window)
    D = M // 2
    rho1 = (np.dot(window[:-D], window[D:]) / np.sum(window**2)) ** 2
    k1 = n_segments_per_member
    c_overlap = 1 + 2 * rho1 * (1 - 1 / k1)
    W2 = np.abs(np.fft.fft(window**2)) / np.sum(window**2)
    c_bins = 1 + 2 * sum((1 - ell / band) * W2[ell] ** 2 for ell in range(1, band))
    return math.sqrt(c_overlap * c_bins / (k1 * n_members * band))


@pytest.mark.parametrize("spec", [DRYDEN, VON_KARMAN], ids=["dryden", "von_karman"])
def test_generated_spectra_match_the_analytic_psds_welch(spec):
    """Streaming generation at 100 Hz, 32 members x 16384 frames, Welch (Hann, 2048, 50 %) against the
    analytic spectrum of each of the six components.

    Tolerance: bins are averaged in bands of 32; each band's ratio Welch/expected has relative rms sigma_b
    (about 1.2 %, from the chi-square spread of 480 Hann segments and the bins' correlation, see
    _band_tolerance); the band must fall inside the chi-square interval with nu = 2/sigma_b^2 degrees of
    freedom at a family-wise false-alarm probability of 1e-4 (Bonferroni over all bands and components),
    about +-6 %. The expected value includes the window's leakage exactly (_expected_welch), and
    test_sampled_spectrum_is_the_aliased_continuous_one ties it to the continuous spectra (4.35) and MIL-F-8785C.
    """
    dt, n_members, n_frames, nperseg = 0.01, 32, 16384, 2048
    gen = tb.TurbulenceGenerator(spec, seed=[2026, tb.BLOCK_ID_CANNED_TURBULENCE], ensemble=n_members)
    y = np.empty((n_frames, n_members, 6))
    for k in range(n_frames):
        y[k] = gen.step(dt, V).as_array()
    window = signal.get_window("hann", nperseg)
    band = 32
    k1 = (n_frames - nperseg) // (nperseg // 2) + 1
    sigma_b = _band_tolerance(window, k1, n_members, band)
    n_bands = (nperseg // 2 - 1) // band
    alpha = 1e-4 / (n_bands * 6)
    nu = 2.0 / sigma_b**2
    lo, hi = stats.chi2.ppf(alpha / 2, nu) / nu, stats.chi2.ppf(1 - alpha / 2, nu) / nu
    report = []
    for i, comp in enumerate(turbulence_model.COMPONENTS):
        f, pxx = signal.welch(y[:, :, i].T, fs=1 / dt, window=window, noverlap=nperseg // 2, detrend=False)
        pxx = pxx.mean(axis=0)
        fj, expected = _expected_welch(comp, spec, V, dt, window)
        np.testing.assert_allclose(f, fj)
        ratio = pxx[1 : 1 + n_bands * band] / expected[1 : 1 + n_bands * band]
        bands = ratio.reshape(n_bands, band).mean(axis=1)
        report.append((comp, bands.min(), bands.max()))
        assert np.all((bands > lo) & (bands < hi)), (comp, bands, lo, hi)
        # and the total variance against sigma^2 from the spectrum
        assert y[:, :, i].var() == pytest.approx(turbulence_model.autocovariance(comp, 0.0, spec, V), rel=0.15)
    print(f"\n{spec.model}: band ratios must lie in [{lo:.4f}, {hi:.4f}] (sigma_band = {sigma_b:.4f})")
    for comp, a, b in report:
        print(f"  {comp}: band ratio Welch / analytic in [{a:.4f}, {b:.4f}]")


# -- MIL-F-8785C intensities and scale lengths -------------------------------------------------------------


def test_mil_f_8785c_low_altitude():
    """h = 500 ft, moderate: sigma_w = 0.1 W20 = 3 kt, sigma_u = sigma_w/(0.177 + 0.000823 h)^0.4,
    L_w = h, L_u = h/(0.177 + 0.000823 h)^1.2 (MIL-F-8785C 3.7.2.3)."""
    s = turbulence_model.MilF8785C("moderate").spec(500 * FT)
    k = 0.177 + 0.000823 * 500
    assert s.sigma_w == pytest.approx(3.0 * KT)
    assert s.sigma_u == pytest.approx(3.0 * KT / k**0.4) and s.sigma_v == s.sigma_u
    assert s.L_w == pytest.approx(500 * FT) and s.L_u == pytest.approx(500 * FT / k**1.2)
    assert turbulence_model.MilF8785C("severe").spec(500 * FT).sigma_w == pytest.approx(4.5 * KT)
    assert turbulence_model.MilF8785C("light").spec(0.0).L_w == pytest.approx(10 * FT)  # clipped at 10 ft


def test_mil_f_8785c_medium_high_altitude_and_blend():
    """10,000 ft moderate: Fig. 7 (1e-3) between 7500 ft (10.1 ft/s) and 15,000 ft (8.0): 9.4 ft/s, L = 1750 ft
    Dryden, 2500 ft von Karman; 1500 ft is halfway between the 1000 ft and 2000 ft values."""
    s = turbulence_model.MilF8785C("moderate").spec(10000 * FT)
    assert s.sigma_w == pytest.approx(9.4 * FT) and s.sigma_u == s.sigma_w
    assert s.L_w == pytest.approx(1750 * FT)
    assert turbulence_model.MilF8785C("moderate", "von_karman").spec(10000 * FT).L_u == pytest.approx(2500 * FT)
    lo, hi, mid = (turbulence_model.MilF8785C("moderate").spec(h * FT) for h in (1000, 2000, 1500))
    assert mid.sigma_u == pytest.approx(0.5 * (lo.sigma_u + hi.sigma_u))
    assert mid.L_w == pytest.approx(0.5 * (1000 + 1750) * FT)
    assert hi.sigma_w == pytest.approx((9.6 + 250 / 2000 * 1.0) * FT)  # Fig. 7 between 1750 and 3750 ft
    arr = turbulence_model.MilF8785C("severe").spec(np.array([100.0, 3000.0]))
    assert arr.sigma_w.shape == (2,)


def test_spec_rejects_bad_values():
    with pytest.raises(ValueError, match="sigma_w"):
        turbulence_model.TurbulenceSpec(1, 1, -1, 1, 1, 1, 1)
    with pytest.raises(ValueError, match="model"):
        turbulence_model.MilF8785C("moderate", "kolmogorov")
    with pytest.raises(ValueError, match="severity"):
        turbulence_model.MilF8785C("horrible")


# -- Rice's equation: the TIFS Memo 130 example of Section 4.4.4 -------------------------------------------


def test_rice_closed_form_second_order():
    """Unit white noise through w_n^2/(s^2 + 2 zeta w_n s + w_n^2): sigma^2 = w_n/(4 zeta), sigma_dot^2 =
    w_n^3/(4 zeta), so N_0 = w_n/(2 pi): the zero-crossing rate of a second-order response."""
    wn, z = 7.0, 0.3
    st = turbulence_model.transfer_function_statistics([wn**2], [1, 2 * z * wn, wn**2])
    assert st.sigma**2 == pytest.approx(wn / (4 * z))
    assert st.sigma_rate**2 == pytest.approx(wn**3 / (4 * z))
    assert st.n0 == pytest.approx(wn / (2 * math.pi))
    assert math.isinf(turbulence_model.transfer_function_statistics([1.0], [1.0, 2.0]).sigma_rate)  # white-noise rate


def test_rice_memo_130_example():
    """Section 4.4.4: V_e = 200 kt at 10,000 ft, L = 1000 ft, C_L_alpha/C_L_delta_z = 5.22, w_n = 10 rad/s,
    zeta = .7: N_0 = 1.65, sigma_delta_dot = 1.50 sigma_wg (deg/s per ft/s); with sigma_wg = 8 ft/s,
    2N(60) = .0125e-3 /s (every 22.2 h) and the 40 deg/s limit every 76 s.

    Reconstructed from the garbled OCR: (4.29) N_0 = [int w^2 Phi dw]^(1/2) / (2 pi sigma); (4.31) Phi_sdot
    = |sdot/w_g|^2 Phi_wg; (4.34) delta_z_dot/w_g = w_n^2 (57.3 C_L_alpha/(V C_L_delta_z)) s / (s^2 + 2 zeta
    w_n s + w_n^2). V is the true airspeed (232.7 kt): with V_e instead, sigma would be 1.63 sigma_wg.

    Tolerances: the report prints sigma_delta_dot/sigma_wg = 1.50 and N_0 = 1.65 to three figures (half a
    unit: 0.33 % and 0.3 %), from a hand evaluation with tables; we allow 1 %. The exceedance rates are
    exp(-(level/sigma)^2/2): at 60 deg/s the exponent is 12.5, so a 0.5 % change of sigma (the rounding of
    1.50) moves N by 2 x 12.5 x 0.5 % = 12.5 %; with N_0's 1 % the allowance for N is 13.5 % at 60 deg/s and
    2 x 5.6 x 0.5 % + 1 % = 6.6 % at 40 deg/s. The report's own .0125e-3 is itself 1.6 % above its printed
    formula 2(1.65) exp(-(60/(sqrt 2 12.0))^2) = 1.230e-5.
    """
    h = 10000.0 * FT
    v_true = atmosphere.tas_from_eas(200.0 * KT, h)
    spec = turbulence_model.TurbulenceSpec.isotropic(1.0, 1000.0 * FT, SPAN_TIFS)  # per unit sigma_wg [m/s]
    num, den = turbulence_model.dlf_gust_alleviation_rate_tf(5.22, v_true, 10.0, 0.7)
    st = turbulence_model.gust_response_statistics(num, den, spec, v_true, "w")
    ratio = st.sigma / DEG * FT  # deg/s per ft/s
    sigma_rate = turbulence_model.RiceStatistics(st.sigma * 8.0 * FT, st.sigma_rate * 8.0 * FT)  # sigma_wg = 8 ft/s
    n60 = sigma_rate.exceedance_rate(60 * DEG)
    n40 = sigma_rate.exceedance_rate(40 * DEG)
    printed_formula = 2 * 1.65 * math.exp(-((60 / (math.sqrt(2) * 12.0)) ** 2))

    # quadrature of (4.29)/(4.30) with the PSD (4.31) built from (4.34) and (4.35), against the Lyapunov form
    def phi(w):
        s = 1j * w
        return np.abs(np.polyval(num, s) / np.polyval(den, s)) ** 2 * turbulence_model.psd("w", w, spec, v_true)

    var_q = turbulence_model.spectral_moment(phi, 0, scale=10.0)
    m2_q = turbulence_model.spectral_moment(phi, 2, scale=10.0)
    assert math.sqrt(var_q) == pytest.approx(st.sigma, rel=1e-6)
    assert math.sqrt(m2_q) / (2 * math.pi * math.sqrt(var_q)) == pytest.approx(st.n0, rel=1e-6)

    rows = [
        ("true airspeed V [kt]", 232.7, v_true / KT, 0.001),
        ("sigma_delta_dot / sigma_wg [deg/s per ft/s]", 1.50, ratio, 0.01),
        ("N_0 [1/s]", 1.65, st.n0, 0.01),
        ("sigma_delta_dot at sigma_wg = 8 ft/s [deg/s]", 12.0, sigma_rate.sigma / DEG, 0.01),
        ("2N(60) [1/s] (report formula with its rounded numbers)", 0.0125e-3, printed_formula, 0.02),
        ("2N(60) [1/s]", 0.0125e-3, n60, 0.135),
        ("time between 60 deg/s exceedances [h]", 22.2, 1 / n60 / 3600, 0.135),
        ("time between 40 deg/s exceedances [s]", 76.0, 1 / n40, 0.066),
    ]
    print("\nSection 4.4.4, TIFS Memo 130 (DLF rate in turbulence, gust alleviation):")
    print(f"  {'quantity':56s} {'report':>11s} {'computed':>11s} {'tol':>6s}")
    for name, published, computed, tol in rows:
        print(f"  {name:56s} {published:11.4g} {computed:11.4g} {tol:6.1%}")
    for name, published, computed, tol in rows:
        assert computed == pytest.approx(published, rel=tol), name


def test_gust_simulation_tf_4_37():
    """(4.37) is (4.34) with C_L_alpha_m and the wing-loading ratio (W/S)/(W/S)_m (from 4.36)."""
    a = turbulence_model.dlf_gust_simulation_rate_tf(4.0, 56.5 / 179.0, 120.0, 10.0, 0.7)
    b = turbulence_model.dlf_gust_alleviation_rate_tf(4.0 * 56.5 / 179.0, 120.0, 10.0, 0.7)
    np.testing.assert_allclose(a[0], b[0]) and np.testing.assert_allclose(a[1], b[1])
    assert a[0][0] == pytest.approx(100.0 * 4.0 * 56.5 / 179.0 / 120.0)


# -- discrete gusts, the output filter, records ------------------------------------------------------------


def test_one_minus_cosine_gust():
    """MIL-F-8785C 3.7.3: v = v_m/2 (1 - cos(pi x/d_m)) up to x = d_m, then back down; dv/dx its gradient."""
    g = tb.DiscreteGust("w", amplitude=5.0, length=100.0)
    x = np.array([-1.0, 0.0, 25.0, 50.0, 100.0, 150.0, 200.0, 201.0])
    v, grad = g.profile(x)
    np.testing.assert_allclose(v, [0, 0, 2.5 * (1 - math.cos(math.pi / 4)), 2.5, 5.0, 2.5, 0, 0], atol=1e-12)
    np.testing.assert_allclose(grad[3], 2.5 * math.pi / 100.0)
    ramp = tb.DiscreteGust("u", amplitude=-3.0, length=50.0, hold=math.inf)
    assert ramp.profile(1e6)[0] == -3.0


def test_discrete_gust_in_the_source_and_its_pitch_rate():
    """A w gust in the source: w_g follows the profile of the distance flown, q_g = dw_g/dx (frozen field)."""
    settings = tb.TurbulenceSettings(
        enabled=True, model="none", intensity=None, discrete_gusts=(tb.DiscreteGust("w", 4.0, 60.0, start=0.5),)
    )
    src = tb.TurbulenceSource(settings)
    dt, recs = 0.01, []
    for _ in range(200):
        recs.append(src.step(dt, V))
    k = 80  # t = 0.80 s: 0.30 s into the gust, x = 30 m
    v, grad = settings.discrete_gusts[0].profile(V * (k * dt - 0.5))
    assert recs[k].w_g == pytest.approx(v, abs=1e-9) and recs[k].q_g == pytest.approx(grad, abs=1e-9)
    assert recs[k].alpha_g == pytest.approx(math.atan2(-v, V))
    assert recs[10].w_g == 0.0


def test_first_order_lag_exact_for_piecewise_linear_input():
    """y' = (x - y)/tau driven by a ramp x = t from rest: y = t - tau (1 - exp(-t/tau)), exactly at the samples."""
    lag = tb.FirstOrderLag(corner_hz=6.4)
    tau, dt = 1 / (2 * math.pi * 6.4), 0.01
    lag.reset(0.0)
    t = np.arange(1, 101) * dt
    y = np.array([lag.step(dt, tk) for tk in t])
    np.testing.assert_allclose(y, t - tau * (1 - np.exp(-t / tau)), rtol=1e-12, atol=1e-15)
    assert tb.FirstOrderLag(corner_hz=1.6).corner_hz == pytest.approx(1.6)


def test_first_order_lag_survives_a_bad_sample():
    lag = tb.FirstOrderLag(tau=0.1)
    assert lag.step(0.01, 2.0) == 2.0  # starts in steady state
    assert math.isnan(lag.step(0.01, math.nan))
    assert lag.step(0.01, 2.0) == pytest.approx(2.0)  # the NaN did not poison the state


def test_gust_record_angles_exact():
    s = turbulence_model.GustSample(3.0, -4.0, 5.0, 0.01, 0.02, 0.03)
    rec = turbulence_model.gust_record(s, 100.0, frame=7, stamp=0.07)
    assert isinstance(rec, signals.GustEstimate) and rec.source == signals.GustEstimate.SOURCE_CANNED
    vt = np.array([97.0, 4.0, -5.0])
    assert rec.alpha_g == pytest.approx(math.atan2(-5.0, 97.0))
    assert rec.beta_g == pytest.approx(math.asin(4.0 / np.linalg.norm(vt)))
    assert rec.airspeed_g == pytest.approx(np.linalg.norm(vt) - 100.0)
    assert (rec.frame, rec.stamp, rec.q_g) == (7, 0.07, 0.02)


def test_wind_at_is_the_linear_field_of_the_rate_gusts():
    """W(r) = W_cg - omega_g x r: q_g = dw/dx, r_g = -dv/dx, p_g = -dw/dy (total = inertial + gust rates)."""
    s = turbulence_model.GustSample(0.0, 0.0, 0.0, 0.1, 0.2, 0.3)
    assert turbulence_model.wind_at(s, (10.0, 0, 0))[2] == pytest.approx(0.2 * 10.0)
    assert turbulence_model.wind_at(s, (10.0, 0, 0))[1] == pytest.approx(-0.3 * 10.0)
    assert turbulence_model.wind_at(s, (0, 5.0, 0))[2] == pytest.approx(-0.1 * 5.0)


# -- the streaming generator -------------------------------------------------------------------------------


def test_generator_is_reproducible_and_vectorized():
    a = tb.TurbulenceGenerator(DRYDEN, seed=[7, 41], ensemble=4)
    b = tb.TurbulenceGenerator(DRYDEN, seed=[7, 41], ensemble=4)
    ya = np.array([a.step(0.01, V).as_array() for _ in range(50)])
    yb = np.array([b.step(0.01, V).as_array() for _ in range(50)])
    assert ya.shape == (50, 4, 6) and np.array_equal(ya, yb)
    a.reset()
    assert np.array_equal(a.step(0.01, V).as_array(), ya[0])
    c = tb.TurbulenceGenerator(DRYDEN, seed=[8, 41], ensemble=4)
    assert not np.array_equal(c.step(0.01, V).as_array(), ya[0])


def test_generator_bad_airspeed_gives_nan_not_a_crash():
    g = tb.TurbulenceGenerator(DRYDEN, seed=1, ensemble=3)
    y = g.step(0.01, np.array([V, math.nan, 0.0])).as_array()
    assert np.all(np.isfinite(y[0])) and np.all(np.isnan(y[1:]))
    with pytest.raises(ValueError, match="dt"):
        g.step(0.0, V)


def test_retuning_keeps_the_outputs_continuous():
    """A 20 % airspeed change retunes the filters; the outputs are states, so they do not jump: the rms
    one-frame change at the retune is that of an ordinary frame (times sqrt(1.2) for the faster filters)."""
    g = tb.TurbulenceGenerator(DRYDEN, seed=3, ensemble=400)
    y = np.array([g.step(0.01, V).as_array() for _ in range(20)])
    y_new = g.step(0.01, 1.2 * V).as_array()
    assert g.retunes == 2
    ordinary = np.sqrt(np.mean(np.diff(y, axis=0) ** 2, axis=(0, 1)))
    at_retune = np.sqrt(np.mean((y_new - y[-1]) ** 2, axis=0))
    assert np.all(at_retune / ordinary < 1.5), at_retune / ordinary


def test_mil_generator_follows_altitude():
    g = tb.TurbulenceGenerator(turbulence_model.MilF8785C("moderate"), seed=1, ensemble=400)
    y = np.array([g.step(0.05, V, 10000 * FT).as_array() for _ in range(100)])
    assert y[:, :, 2].std() == pytest.approx(9.4 * FT, rel=0.1)  # stationary start, 400 members


# -- the configured source ---------------------------------------------------------------------------------


def test_source_from_config_and_overrides():
    src = tb.TurbulenceSource.from_config("canned", seed=[1, tb.BLOCK_ID_CANNED_TURBULENCE])
    assert src.settings.output_filter_hz == pytest.approx(1.6)  # Section 6.4
    rec = src.step(0.01, V, 1000.0, frame=3, stamp=0.03)
    assert rec.source == signals.GustEstimate.SOURCE_CANNED and rec.frame == 3
    nat = tb.TurbulenceSource.from_config("natural")
    assert not nat.settings.enabled
    smooth = nat.step(0.01, V, 1000.0)
    assert smooth.source == signals.GustEstimate.SOURCE_NONE and smooth.w_g == 0.0
    memo = tb.load_settings(section="canned", overrides={"canned": {"intensity": "given"}})
    assert memo.intensity.sigma_w == pytest.approx(8.0 * FT) and memo.intensity.L_w == pytest.approx(1000 * FT)
    gust = {"component": "w", "amplitude": {"value": 10, "unit": "ft/s"}, "length": {"value": 300, "unit": "ft"}}
    gust["start"] = {"value": 5, "unit": "s"}
    one = tb.load_settings(section="canned", overrides={"canned": {"model": "none", "discrete_gusts": [gust]}})
    assert one.discrete_gusts == (tb.DiscreteGust("w", 10 * FT, 300 * FT, start=5.0),) and one.intensity is None


@pytest.mark.parametrize(
    "override, expected",
    [
        ({"canned": {"model": "kolmogorov"}}, "canned.model"),
        ({"canned": {"output_filter": {"corner": {"value": 500, "unit": "Hz"}}}}, "canned.output_filter.corner"),
        ({"canned": {"components": ["u", "x"]}}, "canned.components"),
        ({"canned": {"typo": 1}}, "canned.typo"),
        ({"canned": {"discrete_gusts": [{"component": "w", "amplitude": {"value": 3, "unit": "ft/s"}}]}}, "length"),
    ],
)
def test_bad_turbulence_config_is_a_one_line_error(override, expected):
    with pytest.raises(ConfigError) as e:
        tb.load_settings(section="canned", overrides=override)
    assert expected in str(e.value) and "turbulence.yaml" in str(e.value) and "\n" not in str(e.value)


def test_wingspans_agree_with_the_aircraft_files(repo_root: Path):
    """One source of truth: the natural atmosphere's span is the TIFS's (Table 3.2, config/tifs.yaml)."""
    assert tb.load_settings(section="natural").intensity.wingspan == pytest.approx(SPAN_TIFS)
    tifs = repo_root / "config" / "tifs.yaml"
    if not tifs.exists():
        pytest.skip("config/tifs.yaml not present")
    span = Section.open(tifs).section("geometry").si("span", "length")
    assert tb.load_settings(section="natural").intensity.wingspan == pytest.approx(span)
