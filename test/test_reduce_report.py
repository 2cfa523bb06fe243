"""``tifs reduce`` read by an analyst, on real bags: the shipped lockstep rig flight of Figure 5.1
(``bags/elevator_step_rig``), the Figure 6.3 alleviation pair (``bags/turbulence_alleviation_*_sim``) and a batch
flight whose elevator sits on a travel stop. Only meaningful figures are printed (a dash and the reason
otherwise), findings are in words at the top, every Welch PSD carries its chi-square band and its number of
averages, and the surfaces stand beside the responses."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from tifs_vss.core.contract.config import config_dir
from tifs_vss.core.data import reduction
from tifs_vss.core.sim import batch
from tifs_vss.io.bag import batch_run
from tifs_vss.reduction import report as reduce

pytestmark = pytest.mark.slow
BAGS = Path(__file__).resolve().parents[1] / "bags"


def _reduce(tmp_path_factory, name: str, *bags: Path):
    out = tmp_path_factory.mktemp(name) / "report"
    index = reduce.reduce(list(bags), out, progress=False)
    return index, json.loads((out / "report.json").read_text())


@pytest.fixture(scope="module")
def step(tmp_path_factory):
    return _reduce(tmp_path_factory, "step", BAGS / "elevator_step_rig")


@pytest.fixture(scope="module")
def alleviation(tmp_path_factory):
    pair = (BAGS / "turbulence_alleviation_off_sim", BAGS / "turbulence_alleviation_on_sim")
    return _reduce(tmp_path_factory, "alleviation", *pair)


def _findings(rep: dict, level: str | None = None) -> list[str]:
    return [f["text"] for f in rep["findings"] if level is None or f["level"] == level]


def test_figure_5_1_alpha_drift_is_found_against_the_safety_limits(step):
    """The rig's Figure 5.1 flight: after about 7 s the TIFS alpha runs away from the model's (4.0 deg against 3.3
    at the end); the recorded e_alpha passes a tenth of its 3 deg limit of config/safety.yaml, and says so first."""
    index, rep = step
    drift = {r["error"]: r for r in rep["bags"][0]["drift"]}
    d = drift["e_alpha"]["drift"]
    assert d is not None and 7.0 <= d["t_from_s"] <= 8.5 and d["rising"]
    assert d["tifs"] == pytest.approx(3.95, abs=0.05) and d["model"] == pytest.approx(3.34, abs=0.05)
    assert drift["e_alpha"]["limit"] == pytest.approx(3.0) and 0.1 < drift["e_alpha"]["fraction"] < 0.3
    assert drift["e_q"]["drift"] is None  # the pitch rate follows
    first = rep["findings"][0]
    assert first["level"] == "warn" and first["text"].startswith("this flight: α: the TIFS and the model drift apart")
    assert "TIFS Δα 3.95 deg against the model's 3.34 deg" in first["text"]
    html = index.read_text()
    assert html.index("Findings") < html.index("Flights") and "drift apart" in html


def test_a_model_that_did_not_move_gives_dashes_with_the_reason(step):
    """The lateral model of an elevator step is numerically zero (1e-31 deg/s): no RMS ratio, correlation, delay
    or harmonic gain is printed for it, and no number of the order of 1e+27 appears anywhere in the page."""
    index, rep = step
    rows = {r["channel"]: r for r in rep["bags"][0]["following"]}
    for ch in ("p", "phi", "beta", "r", "n_y_pilot"):
        assert rows[ch]["model_still"] and not rows[ch]["tifs_still"], ch
    for ch in ("q", "theta", "alpha", "n_z_pilot", "airspeed_dot"):
        assert not rows[ch]["model_still"], ch
    harmonics = {h["channel"]: h for h in rep["bags"][0]["harmonics"]}
    assert "still" in harmonics["p"] and harmonics["q"]["gain"] == pytest.approx(1.0, abs=0.05)
    html = index.read_text()
    assert "– (the model did not move)" in html
    # neither ratios of the order of 1e+27 nor rounding of the order of 1e-31
    silly = [m for m in re.findall(r"\de([+-]\d+)", html) if int(m) > 8 or int(m) < -14]
    assert not silly, silly
    assert any("the model did not move in p, φ, β, r, n_y,p" in t for t in _findings(rep))


def test_smooth_air_gust_spectra_are_not_drawn(step):
    """Figure 6.2's gust angle of attack in smooth air is rounding (1e-16 deg): not drawn, its reason given."""
    index, rep = step
    spectra = {s["title"].split(":")[0]: s for s in rep["spectra"]}
    gust = spectra["Fig. 6.2, 6.7"]
    assert "png" not in gust and "numerically zero" in gust["curves"][0]["omitted"]
    assert not (index.parent / "psd_6_2.png").exists()
    assert any("Gust angle of attack" in t and "numerically zero" in t for t in _findings(rep))


def test_figure_6_3_alleviation_raises_n_z_where_people_feel_vertical_vibration(alleviation):
    """The alleviation pair: the same gusts (Figure 6.2 told apart in no band), and with alleviation on the n_z,p
    power is lower below 1 Hz and 2 to 3 times higher in 3-8 Hz (ISO 2631-1), beyond its 90 % interval."""
    _, rep = alleviation
    texts = _findings(rep)
    gust = next(t for t in texts if t.startswith("Fig. 6.2, 6.7"))
    assert "no band's power told apart" in gust
    nz = next(f for f in rep["findings"] if f["text"].startswith("Fig. 6.3"))
    assert nz["level"] == "warn" and "(alleviation on) against" in nz["text"]
    m = re.search(r"3–8 Hz, where people feel vertical vibration most \(ISO 2631-1\): ([\d.]+) x, higher", nz["text"])
    assert m and 1.5 < float(m.group(1)) < 3.5, nz["text"]
    assert re.search(r"0\.1–1 Hz: [\d.]+ x, lower", nz["text"])


def test_every_welch_psd_has_its_chi_square_band_and_averages(alleviation):
    """Each drawn spectrum's CSV holds the PSD and its 90 % limits 2K P / chi2(2K); K is in the report and the page."""
    index, rep = alleviation
    out = index.parent
    html = index.read_text()
    assert "χ² with 2K degrees of freedom" in html
    for sp in (s for s in rep["spectra"] if "csv" in s):
        with open(out / sp["csv"]) as fh:
            rows = list(csv.reader(fh))
        head = rows[0]
        cells = np.array([[float(x) if x else np.nan for x in r] for r in rows[1:]])
        for c in (c for c in sp["curves"] if "averages" in c):
            k = c["averages"]
            assert k >= 5 and f"<td>{k}</td>" in html  # the table of section 3 prints K
            name = f"{c['signal']} {c['label']} ["
            p, lo, hi = (cells[:, head.index(next(h for h in head if h.startswith(f"{kind} {name}")))]
                         for kind in ("PSD", "90 % low", "90 % high"))  # fmt: skip
            ok = np.isfinite(p) & (p > 0)
            assert np.allclose(lo[ok] / p[ok], 2 * k / stats.chi2.ppf(0.95, 2 * k), rtol=1e-5)
            assert np.allclose(hi[ok] / p[ok], 2 * k / stats.chi2.ppf(0.05, 2 * k), rtol=1e-5)


def test_a_surface_on_its_travel_stop_is_flagged_as_saturation(tmp_path):
    """The Figure 5.1 step flown by the batch simulator with the elevator's down stop moved to 5 deg (Table 4.1:
    +12 deg), below its trim: the report counts the time at the stop, draws it, and says errors there are
    saturation, not gain."""
    text = (config_dir() / "servos.yaml").read_text()
    i = text.index("travel_max: {value: ", text.index("\n  elevator:\n"))
    text = text[:i] + "travel_max: {value: 5.0" + text[text.index(",", i) :]
    servos = tmp_path / "servos_elevator_stop.yaml"
    servos.write_text(text)
    r = batch.run_scenario("elevator_step", batch.Settings(servo_config=str(servos), duration=6.0))
    path = batch_run.write_bag(r, tmp_path / "elevator_stop")
    index = reduce.reduce([path], tmp_path / "report", progress=False)
    rep = json.loads((tmp_path / "report" / "report.json").read_text())
    elevator = next(s for s in rep["bags"][0]["surfaces"] if s["surface"] == "elevator")
    assert elevator["travel_deg"][1] == pytest.approx(5.0) and elevator["at_travel_stop_s"] > 1.0
    warn = next(t for t in _findings(rep, "warn") if "surfaces at a limit" in t)
    assert "elevator at a travel stop" in warn and "saturation, not gain" in warn
    csv_head = (tmp_path / "report" / "data").glob("*_longitudinal.csv")
    head = next(csv_head).read_text().splitlines()[0]
    assert "servo.elevator.position [deg]" in head and "error alpha, model - TIFS [deg]" in head
    assert "travel stop" in index.read_text()


def test_numerically_zero_is_rounding_at_the_flights_scale():
    """n eps S: the lateral model of an elevator step (1e-31 at an attitude scale of 0.2 rad, 1000 frames) is
    rounding; a real motion of a thousandth of a degree is not, nor is a signal far above its own scale's floor."""
    rng = np.random.default_rng(3)
    assert reduction.numerically_zero(1e-31 * rng.standard_normal(1000), 0.2)
    assert not reduction.numerically_zero(np.radians(1e-3) * rng.standard_normal(1000), 0.2)
    assert reduction.numerically_zero(0.2 + 1e-17 * rng.standard_normal(1000), 0.0)  # a constant trim
    assert reduction.roundoff_floor(0.2, 1000) == pytest.approx(1000 * np.finfo(float).eps * 0.2)


def test_band_ratio_interval_holds_the_true_ratio_of_white_noise():
    """Two seeded white records with a power ratio of 2.25: the F interval of their band powers contains it, and
    the same record against itself is told apart in no band."""
    from tifs_vss.core.data import analysis

    rng = np.random.default_rng(11)
    a, b = 1.5 * rng.standard_normal(4096), rng.standard_normal(4096)
    pa, pb = (reduction.band_power(analysis.psd(x, 100.0), 3.0, 8.0) for x in (a, b))
    r = reduction.band_ratio(pa, pb)
    assert r.low < 2.25 < r.high and r.higher
    same = reduction.band_ratio(pa, pa)
    assert not (same.higher or same.lower)
