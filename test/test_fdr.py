"""Flight-data-recorder mode (tifs_vss/core/data/fdr.py) against report Section VIII and closed forms.

Section VIII: "Up to 58 channels ... at speeds of 50 or 100 samples of each channel per second ... a 10-bit
binary number plus a sign bit. The resulting recording system accuracy is approximately 2/10% or better.
Each channel is filtered to avoid aliasing errors. The filter cutoff frequency changes automatically with
the system record speed."
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from tifs_vss.core.contract import patch_panel
from tifs_vss.core.contract.config import ConfigError, config_dir
from tifs_vss.core.data import fdr


def _config(tmp_path, **changes):
    data = yaml.safe_load((config_dir() / "fdr.yaml").read_text())
    for key, value in changes.items():
        data[key] = value
    path = tmp_path / "fdr.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_default_channel_table_is_section_viii():
    cfg = fdr.load_config()
    assert len(cfg.channels) == fdr.MAX_CHANNELS == 58
    assert cfg.sample_rate == 100.0 and cfg.quantize
    panel = patch_panel.default()
    assert all(c.name in panel.signals and c.full_scale > 0 for c in cfg.channels)
    # the model-following pairs of Figures 5.1 to 5.7 are all there
    for f in ("q", "theta", "alpha", "n_z_pilot", "airspeed_dot", "p", "phi", "beta", "r", "n_y_pilot"):
        assert f"model_tcg.{f}" in cfg.names and f"tifs.{f}" in cfg.names
    assert cfg.channels[cfg.names.index("tifs.q")].full_scale == pytest.approx(math.radians(20.0))


def test_cutoff_follows_the_record_speed(tmp_path):
    fast = fdr.load_config()
    slow = fdr.load_config(_config(tmp_path, sample_rate={"value": 50, "unit": "Hz"}))
    assert (fast.cutoff, slow.cutoff) == (25.0, 12.5)
    assert fdr.FlightDataRecorder(slow, 100.0).filter.cutoff == 12.5


@pytest.mark.parametrize(
    "changes, key",
    [
        ({"sample_rate": {"value": 60, "unit": "Hz"}}, "sample_rate"),
        ({"channels": [{"signal": "tifs.q", "full_scale": {"value": 1, "unit": "deg/s"}}] * 2}, "channels[1].signal"),
        ({"channels": [{"signal": "tifs.nothing", "full_scale": {"value": 1, "unit": "deg"}}]}, "channels[0].signal"),
        ({"channels": [{"signal": "tifs.q", "full_scale": {"value": 1, "unit": "deg"}}]}, "channels[0].full_scale"),
        ({"channels": [{"signal": "tifs.q", "full_scale": {"value": -1, "unit": "deg/s"}}]}, "channels[0].full_scale"),
        ("59 valid channels: one more than Section VIII's 58", "channels"),
    ],
)
def test_bad_channel_tables_stop_with_one_line(tmp_path, changes, key):
    if isinstance(changes, str):
        panel = patch_panel.default()
        names = [n for n, s in panel.signals.items() if s.unit == "1"][:59]
        changes = {"channels": [{"signal": n, "full_scale": {"value": 1, "unit": "1"}} for n in names]}
    with pytest.raises(ConfigError) as err:
        fdr.load_config(_config(tmp_path, **changes))
    assert err.value.key == key and "\n" not in str(err.value)


def test_quantization_is_ten_bits_plus_sign():
    fs = 2.0
    x = np.linspace(-1.2 * fs, 1.2 * fs, 100_001)
    q, sat = fdr.quantize(x, fs)
    lsb = fs / 1023
    inside = np.abs(x) <= fs
    assert np.max(np.abs(q[inside] - x[inside])) <= lsb / 2 + 1e-12
    assert np.all(sat == ~inside)
    assert np.max(np.abs(q)) == pytest.approx(fs)
    assert len(np.unique(q[inside])) == 2 * 1023 + 1  # sign and 1023 magnitudes
    w = fdr.words(x, fs)
    assert w.min() == -1023 and w.max() == 1023
    # Section VIII: "accuracy approximately 2/10% or better": one step is 0.098 % of full scale
    assert 100 * lsb / fs == pytest.approx(0.0978, abs=1e-4) and 100 * lsb / fs <= 0.2
    q, sat = fdr.quantize(np.array([np.nan]), fs)
    assert np.isnan(q[0]) and not sat[0]


def _gain_through(filt: fdr.AntiAliasFilter, f: float, seconds: float = 6.0) -> float:
    t = np.arange(int(seconds * filt.frame_rate)) / filt.frame_rate
    filt.reset(0.0)
    y = np.array([filt.step(math.sin(2 * math.pi * f * ti))[0] for ti in t])
    tail = y[len(y) // 2 :]
    return float(np.sqrt(2 * np.mean(tail**2)))


@pytest.mark.parametrize("rate", [50.0, 100.0])
def test_anti_alias_filter_is_the_digital_butterworth(rate):
    """|H| = 1/sqrt(1 + (tan(pi f/fs)/tan(pi fc/fs))^(2n)): -3 dB at the cutoff, unity at DC."""
    frame_rate, order = 400.0, 2
    fc = 0.25 * rate
    filt = fdr.AntiAliasFilter(fc, frame_rate, order)

    def closed(f):
        return 1 / math.sqrt(
            1 + (math.tan(math.pi * f / frame_rate) / math.tan(math.pi * fc / frame_rate)) ** (2 * order)
        )

    for f in (0.3 * fc, fc, 0.5 * rate, 0.9 * rate):  # pass band, cutoff, the sample Nyquist, an alias source
        assert filt.magnitude(f)[0] == pytest.approx(closed(f), rel=1e-9)
        assert _gain_through(filt, f) == pytest.approx(closed(f), rel=0.02)
    assert filt.magnitude(fc)[0] == pytest.approx(1 / math.sqrt(2), rel=1e-9)
    filt.reset(0.0)
    out = [filt.step(1.0)[0] for _ in range(int(2 * frame_rate))]
    assert out[-1] == pytest.approx(1.0, abs=1e-9)


def test_sampling_at_50_and_100_per_second(tmp_path):
    for rate, decimation in ((100, 1), (50, 2)):
        cfg = fdr.load_config(_config(tmp_path, sample_rate={"value": rate, "unit": "Hz"}))
        rec = fdr.FlightDataRecorder(cfg, frame_rate=100.0)
        rec.reset(np.zeros(58))
        samples = [s for k in range(200) if (s := rec.step(k, np.zeros(58))) is not None]
        assert rec.decimation == decimation and len(samples) == 200 // decimation
        assert [s.frame for s in samples[:3]] == [0, decimation, 2 * decimation]
    cfg = fdr.load_config()
    with pytest.raises(ConfigError, match="divisor"):
        fdr.FlightDataRecorder(cfg, frame_rate=150.0)


def test_recorded_values_and_saturation_counts():
    cfg = fdr.load_config()
    rec = fdr.FlightDataRecorder(cfg, 100.0)
    x = 0.5 * cfg.full_scales
    x[0] = 3 * cfg.full_scales[0]  # beyond full scale
    rec.reset(x)
    for k in range(50):
        s = rec.step(k, x)
    assert s.values[0] == pytest.approx(cfg.full_scales[0])
    assert np.allclose(s.values[1:], x[1:], atol=cfg.full_scales[1:] / 2046 + 1e-15)
    assert rec.saturation_counts[0] == 50 and rec.saturation_counts[1:].sum() == 0


def test_nan_never_poisons_a_channel():
    filt = fdr.AntiAliasFilter(25.0, 100.0, 2, shape=(2,))
    filt.reset([1.0, 1.0])
    y = filt.step([np.nan, 1.0])
    assert np.isnan(y[0]) and y[1] == pytest.approx(1.0)
    y = filt.step([2.0, 1.0])
    assert y[0] == pytest.approx(2.0) and np.all(np.isfinite(y))  # restarted in steady state at 2.0


def test_ensemble_broadcasts_like_single_runs():
    cfg = fdr.load_config()
    rng = np.random.default_rng([3, 1])
    runs = rng.standard_normal((3, 40, 58)) * cfg.full_scales
    ens = fdr.FlightDataRecorder(cfg, 100.0, ensemble_shape=(3,))
    ens.reset(runs[:, 0])
    singles = [fdr.FlightDataRecorder(cfg, 100.0) for _ in range(3)]
    for i, s in enumerate(singles):
        s.reset(runs[i, 0])
    for k in range(40):
        out = ens.step(k, runs[:, k])
        for i, s in enumerate(singles):
            assert np.array_equal(out.values[i], s.step(k, runs[i, k]).values)


def test_frame_assembler_orders_frames_and_holds_late_sources():
    a = fdr.FrameAssembler(["x", "y"], {"tifs": ["x"], "err": ["y"]}, max_lag=2)
    assert a.add("err", 0, {"y": 10.0}) == []
    ((k, v),) = a.add("tifs", 0, {"x": 1.0})
    assert k == 0 and list(v) == [1.0, 10.0]
    assert a.add("tifs", 1, {"x": 2.0}) == []
    assert a.add("tifs", 2, {"x": 3.0}) == []
    out = a.add("tifs", 4, {"x": 5.0})  # "err" is more than 2 frames behind: frame 1 goes with its last y
    assert [k for k, _ in out] == [1] and list(out[0][1]) == [2.0, 10.0] and a.incomplete == 1
    assert a.add("tifs", 0, {"x": 9.0}) == [] and a.stale == 1
    assert [k for k, _ in a.flush()] == [2, 4]
