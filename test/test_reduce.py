"""``tifs reduce``: a synthetic flight with known modes, delay and gust alleviation is reduced to a report
whose numbers are the known ones ("Reduction of a synthetic second-order response recovers its known
frequency and damping"), laid out as Figures 5.1-5.7 and 6.2-6.12, readable without explanation.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from data_synthetic import (
    ALPHA_OMEGA_N,
    ALPHA_ZETA,
    DR_OMEGA_N,
    DR_ZETA,
    TIFS_DELAY,
    TIFS_GAIN,
    SyntheticFlight,
    write_bag,
)

from tifs_vss import cli
from tifs_vss.core.contract.config import config_dir
from tifs_vss.core.data import analysis
from tifs_vss.core.sim import batch
from tifs_vss.reduction import report as reduce

pytestmark = pytest.mark.slow
ALLEVIATION = 0.8  # the on flight's TIFS gust response is (1 - 0.8) of the off flight's: 0.04 of its power
CUSTOM = {"tifs.scenario": "automatic elevator step, rudder doublet", "tifs.flight_condition": "135 KIAS, 10,000 ft"}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    d = tmp_path_factory.mktemp("reduce")
    off = write_bag(
        d / "alleviation_off", SyntheticFlight(20.0, alleviation=0.0), custom={**CUSTOM, "tifs.gust_alleviation": "off"}
    )
    on = write_bag(
        d / "alleviation_on",
        SyntheticFlight(20.0, alleviation=ALLEVIATION),
        custom={**CUSTOM, "tifs.gust_alleviation": "on"},
    )
    index = reduce.reduce([off, on], d / "report", progress=False)
    return index, json.loads((d / "report" / "report.json").read_text())


def test_report_files_exist(report):
    index, rep = report
    out = index.parent
    assert index.exists() and (out / "report.json").exists()
    for fig in rep["figures"]:
        assert (out / fig["png"]).stat().st_size > 10_000 and (out / fig["csv"]).exists()
    names = {f["name"] for f in rep["figures"]}
    assert {"alleviation_off__alleviation_off_longitudinal", "alleviation_on__alleviation_on_lateral"} <= names
    assert {"psd_6_2", "psd_6_3", "psd_6_8", "psd_6_12", "exceedances"} <= names


def test_known_modes_are_recovered(report):
    """Maximum slope on the alpha step response, logarithmic decrement on the Dutch roll."""
    _, rep = report
    modes = rep["bags"][0]["modes"]
    steps = [m for m in modes if m["method"] == "maximum slope"]
    assert len(steps) == 2  # the step at 1 s and the return at 5 s
    for m in steps:
        assert m["model_tcg"]["zeta"] == pytest.approx(ALPHA_ZETA, rel=0.02)
        assert m["model_tcg"]["omega_n"] == pytest.approx(ALPHA_OMEGA_N, rel=0.02)
    dutch = {m["response"]: m for m in modes if m["method"] == "logarithmic decrement"}
    for resp, who in (("beta", "model_tcg"), ("r", "model_tcg"), ("r", "tifs")):  # a pure delay: the same mode
        assert dutch[resp][who]["zeta"] == pytest.approx(DR_ZETA, rel=0.02)
        assert dutch[resp][who]["omega_n"] == pytest.approx(DR_OMEGA_N, rel=0.01)
    # the TIFS sideslip carries the gust: its result is either right or refused, never a wrong number
    tifs_beta = dutch["beta"]["tifs"]
    assert "error" in tifs_beta or tifs_beta["zeta"] == pytest.approx(DR_ZETA, rel=0.1)


def test_following_statistics_find_the_known_delay(report):
    _, rep = report
    rows = {r["channel"]: r for r in rep["bags"][0]["following"]}
    for ch in ("p", "phi", "r", "q", "theta"):
        assert rows[ch]["delay_s"] == pytest.approx(TIFS_DELAY, abs=0.005), ch
        assert rows[ch]["correlation"] > 0.97
    assert rows["q"]["unit"] == "deg/s" and rows["n_z_pilot"]["unit"] == "g"


def test_spectra_show_the_alleviation(report):
    """Fig. 6.3 comparison: TIFS n_z,p with the alleviation on lies below off, and where the gust response
    dominates (above 5 Hz the elevator step's response has died out) its power is (1 - 0.8)^2 = 0.04 of the off
    flight's; the gust input (6.2) is the same in both."""
    index, _ = report
    with open(index.parent / "data" / "psd_6_3.csv") as fh:
        rows = list(csv.reader(fh))
    head, data = rows[0], np.array([[float(x) if x else np.nan for x in r] for r in rows[1:]])
    f = data[:, 0]
    off = data[:, next(i for i, h in enumerate(head) if "PSD" in h and "off" in h)]
    on = data[:, next(i for i, h in enumerate(head) if "PSD" in h and "(alleviation on)" in h)]
    band = (f > 0.2) & (f < 2.0)
    assert np.all(on[band] < off[band])
    gust = (f > 5.0) & (f < 20.0)
    ratio = np.trapezoid(on[gust], f[gust]) / np.trapezoid(off[gust], f[gust])
    assert ratio == pytest.approx((1 - ALLEVIATION) ** 2, rel=0.05)
    assert np.all(np.abs(on[gust] / off[gust] / (1 - ALLEVIATION) ** 2 - 1) < 0.1)
    assert all("[" in h and "]" in h for h in head)  # every column states its unit
    with open(index.parent / "data" / "psd_6_2.csv") as fh:
        rows = list(csv.reader(fh))
    head, data = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    psd = [i for i, h in enumerate(head) if h.startswith("PSD")]
    assert len(psd) == 2 and np.allclose(data[:, psd[0]], data[:, psd[1]], rtol=1e-9)  # the same alpha_g input


def test_report_reads_without_explanation(report):
    index, rep = report
    html = index.read_text()
    for text in (
        CUSTOM["tifs.scenario"],
        CUSTOM["tifs.flight_condition"],
        "alleviation on",
        "Fig. 6.3",
        "Figs. 5.1–5.7",
        "maximum slope",
        "logarithmic decrement",
        "Rice",
        "deg/s",
        "TIFS delay [ms]",
    ):
        assert text in html, text
    b = rep["bags"][0]
    assert b["flight_condition"]["text"] == "135 KIAS, 10,000 ft" and b["engaged_s"] is not None
    fits = {(r["equation"], r["who"]): r for r in b["fits"]}
    assert fits[("pitch", "model")]["r_squared"] > 0.9
    harm = {h["channel"]: h for h in b["harmonics"]}
    for ch in ("p", "phi", "r"):  # no gust in these: the TIFS is the model delayed and scaled
        h = harm[ch]
        assert h["frequency_hz"] == pytest.approx(DR_OMEGA_N * np.sqrt(1 - DR_ZETA**2) / (2 * np.pi), rel=0.05)
        assert h["gain"] == pytest.approx(TIFS_GAIN, rel=0.03)
        assert h["phase_deg"] == pytest.approx(-360 * h["frequency_hz"] * TIFS_DELAY, abs=1.5)
    ex = {r["signal"]: r for r in b["exceedances"]}
    assert ex["tifs.n_z_pilot"]["counted"][0] > 0 and len(ex["tifs.n_z_pilot"]["rice_per_s"]) == 6


def _elevator_step_delays(tmp_path, **f90: float) -> dict[str, float]:
    """The TIFS delays behind the model [ms] that ``tifs reduce`` reports for the shipped elevator step (Figure 5.1),
    flown by the batch simulator (frame for frame the lockstep rig), with the servos' 90-deg frequencies of
    Table 4.1 replaced by ``f90`` [Hz] per channel."""
    text = (config_dir() / "servos.yaml").read_text()
    for channel, f in f90.items():
        i = text.index("phase_90_frequency: {value: ", text.index(f"\n  {channel}:\n"))
        text = text[:i] + f"phase_90_frequency: {{value: {f}" + text[text.index(",", i) :]
    path = tmp_path / ("servos_" + "_".join(f"{c}{f:g}" for c, f in f90.items()) + ".yaml")
    path.write_text(text)
    r = batch.run_scenario("elevator_step", batch.Settings(servo_config=str(path)), keep_records=False)
    out = {}
    for ch in ("q", "theta", "n_z_pilot", "airspeed_dot"):
        m, x = (r.signals[f"{who}.{ch}"][r.following] for who in ("model_tcg", "tifs"))
        out[ch] = 1000 * analysis.time_delay(m - m[0], x - x[0], 1 / r.dt)
        if ch == "q":  # TIFS/model frequency response of the step (its differences are pulses: no leakage)
            h = np.fft.rfft(np.diff(x)) / np.fft.rfft(np.diff(m))
            w = 2 * np.pi * np.fft.rfftfreq(m.size - 1, r.dt)
            band = w <= 10.5
            phase = np.degrees(np.unwrap(np.angle(h[band])))
            out["q_phase_5"], out["q_phase_10"] = (float(np.interp(x, w[band], phase)) for x in (5.0, 10.0))
    return out


def test_the_pitch_rate_delay_is_the_elevator_servo(tmp_path):
    """docs/data.md: the TIFS pitch rate of the Figure 5.1 step trails the model's by 90 ms in the reduction, and
    that is Table 4.1's 2-Hz elevator servo (second order, zeta .7: equivalent delay 2 zeta/omega_n = 111 ms at low
    frequency, impulse-response peak at 89 ms), not the frame protocol: with a 40-Hz elevator servo the same flight
    shows 5 ms, below one frame. The pitch attitude is not delayed at all. The normal load factor's 57 ms is the
    elevator's too (n_z at the pilot carries q-dot), then the DLF servo (4.1 Hz) and its rate limit."""
    nominal = _elevator_step_delays(tmp_path)
    fast = _elevator_step_delays(tmp_path, elevator=40.0)
    print(f"\nTIFS delay behind the model [ms], Table 4.1 servos: {nominal}; 40-Hz elevator: {fast}")
    zeta, omega = 0.7, 2 * np.pi * 2.0
    wd = omega * np.sqrt(1 - zeta**2)
    peak = 1000 * np.arctan2(wd, zeta * omega) / wd  # the servo's impulse response peaks here
    assert peak == pytest.approx(88.6, abs=0.05) and 1000 * 2 * zeta / omega == pytest.approx(111.4, abs=0.05)
    assert nominal["q"] == pytest.approx(90.3, abs=0.5)  # lockstep: deterministic
    assert abs(nominal["theta"]) < 1.0 and abs(fast["theta"]) < 1.0
    assert fast["q"] < 10.0  # under one frame: no frame of the protocol lies on the pitch path
    assert nominal["n_z_pilot"] == pytest.approx(57.2, abs=0.5) and fast["n_z_pilot"] < 25.0
    # in frequency: within 8 deg of the model up to 5 rad/s, then the servo (12.6 rad/s) lags it; with a 40-Hz
    # elevator within 4 deg up to 10 rad/s
    assert nominal["q_phase_5"] == pytest.approx(-7.8, abs=0.3) and nominal["q_phase_10"] < -60.0
    assert fast["q_phase_10"] > -5.0


def test_truncated_bag_is_reduced_with_its_problem_stated(tmp_path):
    path = write_bag(tmp_path / "cut", SyntheticFlight(8.0), custom=CUSTOM)
    mcap = next(path.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: int(0.6 * len(data))])
    assert cli.main(["reduce", str(path), "-o", str(tmp_path / "rep"), "--quiet"]) == 0
    html = (tmp_path / "rep" / "index.html").read_text()
    assert "truncated" in html
    rep = json.loads((tmp_path / "rep" / "report.json").read_text())
    assert rep["bags"][0]["problems"] and rep["bags"][0]["following"]


def test_reduce_command_line_errors(tmp_path, capsys):
    assert cli.main(["reduce", str(tmp_path / "missing")]) == 2
    assert "no such bag" in capsys.readouterr().err
