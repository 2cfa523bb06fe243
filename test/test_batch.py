"""core/sim/batch.py: the closed loop of every VSS block in the frame order of docs/architecture.md.

What is checked, and against what:

* **Every shipped scenario** (the inputs of Figures 5.1 to 5.7, Section 5.3) flies engaged from its engage frame
  to the end without a false trip, with following errors inside the bound below.
* **Bound on the following errors.** The report calls the following of Figures 5.1 to 5.7 "quite good" but
  gives no numbers (the traces are figures). We require, for q, theta, alpha, n_z, p, phi, beta and r,
  ``peak <= 0.5 model_peak + 0.1 trip_limit`` and ``rms <= 0.25 model_peak + 0.05 trip_limit``: at no instant
  is the TIFS off by more than half of the model's own excursion (the response stays recognizably the
  model's), and a small motion never comes within a factor of ten of the safety trip's following-error
  threshold (config/safety.yaml, ``following_error.limits``: 5 deg/s, 3 deg, 3 deg, 0.3 g, 10 deg/s, 5 deg,
  3 deg, 5 deg/s).
* **The two rudder doublets fly through natural turbulence**: light air as shipped (sigma 1 ft/s), inside the
  bound like the rest. In moderate turbulence (MIL-F-8785C at 10,000 ft: sigma_w about 9 ft/s, alpha_g about
  1.9 deg rms at 135 KIAS) the alpha_g alleviation of Table 5.3 (delta_z/alpha_g about -8 deg/deg; ours -11.6)
  asks the direct-lift flaps, trimmed at 17 deg (Section 5.3), for more than the 35 deg of the operational limit
  (3.14): a genuine limit, which the safety trip must trip on. The test flies them in moderate turbulence and
  checks that any trip is such a genuine command-envelope exceedance (value beyond limit, after the engage
  transient), and that the same scenario in smooth air flies without any trip inside the bound.
* **Longitudinal following, Figure 5.1** (the flights whose inputs are all longitudinal: elevator step and
  doublet, throttle step): every matched signal, q, theta, alpha and n_z, within 10 % rms and 25 % peak of the
  model's own peak excursion; the elevator step held for 60 s stays engaged inside the same ratios. One known
  exception: the elevator doublet's n_z peak, the Table 4.1 elevator and flap servos' lag behind the model's
  q-dot at the TIFS c.g. (50 ft ahead of the model's); with those two servos at 40 Hz it is inside.
* **Turbulence of Section 4.4.4** (TIFS Memo 130: sigma_w = 8 ft/s, L = 1000 ft): Rice's equation (4.28) on the
  report's own numbers -- Table 5.3's Phase I flap gust gain, the 17 deg trim of Section 5.3 and the 35 deg of
  (3.14), the (4.35) spectrum, the Memo's DLF servo (4.33) and the 6.4-Hz gust filter of Section 6.3 -- puts the
  flaps at their limit every 11 s on average, and every 13 s on the 9-deg flaps of the Section 3.3 approach: the
  1972 TIFS could not have flown Figures 5.5 and 5.6, or that approach, in that air with the alleviation on.
  Flown in it, any trip must be a genuine one (a command-envelope or following-error limit, after the engage
  transient); the shipped flights use air they can fly (docs/batch.md, "Turbulence").
* **Determinism**: the same seed gives bitwise the same histories (turbulence on); another seed does not.
* **Dump and injected limit exceedance** trip within one frame (the frame they act on), the servos disengage in
  that same frame, the surfaces return to the safety pilot's positions under their Table 4.1 rate limits with
  the second-order overshoot of the servo at most (zeta = 0.7: 4.6 %), and the model computer tracks the TIFS.
* **TIFS-identity model** (config/models/tifs_identity.yaml): in trimmed flight the chain is exact (1e-9); after
  an input the only difference between model and TIFS is the servo dynamics, so the rate errors stay below the
  servo's equivalent delay 2 zeta / omega_n (Table 4.1 f_90) times the model's peak acceleration, and the
  attitude errors below that delay times the model's peak rate.
* **Ensembles**: vectorized members without randomness equal the single run (1e-9), a member that trips alone
  leaves the others untouched, and the processes mode reproduces single runs bitwise.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest

from tifs_vss.core.blocks import safety_config, servo
from tifs_vss.core.contract import signals
from tifs_vss.core.contract.config import ConfigError, config_dir
from tifs_vss.core.contract.units import DEG, FT, KT
from tifs_vss.core.physics import atmosphere
from tifs_vss.core.sim import batch, factory, scenario

VSS = signals.VssStatus
QUANTITIES = ("q", "theta", "alpha", "n_z", "p", "phi", "beta", "r")
SCENARIOS = scenario.names()
TURBULENT = [n for n in SCENARIOS if scenario.load(n).gust.natural_turbulence]
SMOOTH = [n for n in SCENARIOS if n not in TURBULENT]
TRIP_LIMITS = safety_config.load_config("safety.yaml").following_error["limits"]  # SI
DISPLAY = {q: (u, f) for _e, q, u, f in batch.SUMMARY_QUANTITIES}
SERVOS = servo.load_config("servos.yaml")
LONGITUDINAL_CHANNELS = {"auto.elevator", "auto.throttle", "pilot.column_force", "pilot.throttle"}
COMMAND_ENVELOPE = {  # the safety trip's command checks (Table 4.1, eqs. 3.14 to 3.19)
    "cmd.elevator",
    "cmd.aileron",
    "cmd.rudder",
    "cmd.throttle",
    "cmd.side_force_surface",
    "cmd.direct_lift_flap",
    "limits.stall",
    "limits.buffet",
    "limits.aft_fuselage",
}


def _fly(job: tuple[str, tuple]) -> batch.Result:
    name, settings = job
    return batch.run_scenario(name, batch.Settings(**dict(settings)), keep_records=False)


@functools.cache
def flown(name: str, **settings) -> batch.Result:
    return _fly((name, tuple(sorted(settings.items()))))


@pytest.fixture(scope="module")
def shipped() -> dict[str, batch.Result]:
    """Every shipped scenario flown in full, on both cores (single runs in worker processes)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("fork")) as pool:
        return dict(zip(SCENARIOS, pool.map(_fly, [(n, ()) for n in SCENARIOS]), strict=True))


def bound(summary: dict, q: str, turbulent: bool = False) -> tuple[float, float]:
    """(peak bound, rms bound) in display units (module doc). In turbulence the error also holds the part of the
    gust response the alleviation leaves (Figures 6.3 and 6.5: alleviated only up to about 2 and 0.5 Hz), so
    the small-motion floor is doubled there."""
    unit, factor = DISPLAY[q]
    floor = TRIP_LIMITS[f"e_{q}"] * factor * (2.0 if turbulent else 1.0)
    m = summary[q]["model_peak"]
    return 0.5 * m + 0.1 * floor, 0.25 * m + 0.05 * floor


# Measured beyond the bound, with the reason (docs/batch.md, "Turbulence"): the approach flies sigma_w 6 ft/s with
# the measured gust fed to the model; the TIFS's own gust response is alleviated only partly (alpha_g up to about
# 2 Hz, Figures 6.3 and 6.5; p_g unobservable with one vane pair), so its n_z, p and r errors are of the order of
# the model's own gust response. Pinned at the measured peak errors (display units): a change is a finding.
KNOWN_BEYOND = {"landing_approach": {"n_z": 0.2734, "p": 2.6676, "r": 1.6829}}


def assert_following(result: batch.Result) -> dict:
    s = result.following_summary()
    known = KNOWN_BEYOND.get(result.scenario.name, {})
    lines = [f"{'':6s} {'rms':>9s} {'peak':>9s} {'model':>9s} {'bound':>9s}"]
    bad = []
    for q in QUANTITIES:
        v = s[q]
        peak_max, rms_max = bound(s, q, result.scenario.gust.natural_turbulence)
        lines.append(f"{q:6s} {v['rms']:9.4f} {v['peak']:9.4f} {v['model_peak']:9.4f} {peak_max:9.4f} {v['unit']}")
        inside = v["peak"] <= peak_max and v["rms"] <= rms_max
        if q in known and not inside:  # in smooth air the same flight is inside
            assert v["peak"] == pytest.approx(known[q], rel=1e-3), f"{q}: {v['peak']:.4f} (pinned {known[q]})"
        elif not inside:
            bad.append(q)
    print(f"\n{result.scenario.name}: following errors over {s['_frames']['following']} frames")
    print("\n".join(lines))
    assert not bad, f"{result.scenario.name}: following errors beyond the bound in {bad}"
    return s


def assert_engaged_to_the_end(result: batch.Result) -> None:
    sc = result.scenario
    state = result.signals["vss.state"]
    assert not result.trips, f"{sc.name}: false trip {result.trips[0].message}"
    assert state[sc.engage_frame] == VSS.STATE_ENGAGED and state[sc.engage_frame - 1] == VSS.STATE_DISENGAGED
    assert np.all(state[sc.engage_frame :] == VSS.STATE_ENGAGED)
    # the model computer and the controller see vss[k-1]: they engage one frame later (docs/architecture.md)
    assert result.first_following_frame == sc.engage_frame + 1
    assert np.all(result.signals["servo.vss_engaged"][sc.engage_frame :])


# -- every shipped scenario --------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIOS)
def test_shipped_scenario_flies_engaged_without_trip_inside_the_bound(name, shipped):
    result = shipped[name]
    assert result.n_frames == result.scenario.n_frames
    assert_engaged_to_the_end(result)
    s = assert_following(result)
    # the scenario's input moved the model: there was something to follow
    assert max(s[q]["model_peak"] / (TRIP_LIMITS[f"e_{q}"] * DISPLAY[q][1]) for q in QUANTITIES) > 0.02


# -- longitudinal following (Figure 5.1) -----------------------------------------------------------------------
LONGITUDINAL = [n for n in SCENARIOS if all(i.channel in LONGITUDINAL_CHANNELS for i in scenario.load(n).inputs)]
MATCHED = ("q", "theta", "alpha", "n_z")
RMS_RATIO, PEAK_RATIO = 0.10, 0.25  # of the model's own peak excursion
SERVO_LIMITED = {("elevator_doublet", "n_z", "peak")}  # test_the_doublet_n_z_peak_is_the_servos


def _ratios(result: batch.Result) -> dict[str, tuple[float, float]]:
    s = result.following_summary()
    return {q: (s[q]["rms"] / s[q]["model_peak"], s[q]["peak"] / s[q]["model_peak"]) for q in MATCHED}


def _assert_ratios(name: str, ratios: dict, known=frozenset()) -> None:
    print(f"\n{name}: rms / peak error over the model's peak excursion")
    for q, (rms, peak) in ratios.items():
        print(f"  {q:6s} {rms:6.1%} {peak:6.1%}")
        if (name, q, "rms") not in known:
            assert rms <= RMS_RATIO, (name, q, rms)
        if (name, q, "peak") not in known:
            assert peak <= PEAK_RATIO, (name, q, peak)


@pytest.mark.slow
@pytest.mark.parametrize("name", LONGITUDINAL)
def test_longitudinal_flights_follow_every_matched_signal(name, shipped):
    assert set(LONGITUDINAL) >= {"elevator_step", "elevator_doublet", "throttle_step"}
    _assert_ratios(name, _ratios(shipped[name]), SERVO_LIMITED)


@pytest.mark.slow
def test_the_elevator_step_held_for_60_s_stays_engaged_and_follows():
    """The step of Figure 5.1 held for a minute: the bomber slows 13 m/s through its phugoid and the flaps travel
    from 17 deg to near 0 deg and back; engaged to the end, alpha (and q, theta, n_z) inside the same ratios."""
    result = flown("elevator_step", duration=60.0)
    assert_engaged_to_the_end(result)
    assert result.n_frames == 6000
    _assert_ratios("elevator_step, 60 s", _ratios(result))


@pytest.mark.slow
def test_the_doublet_n_z_peak_is_the_servos(tmp_path):
    """The elevator doublet's n_z peak error (about half the model's 0.026 g) is where the model's n_z at the TIFS
    c.g. -- mostly q-dot times the 50 ft between the c.g.s -- jumps with the pilot's force reversal, and the TIFS
    must make it with lift its flaps' 4.1-Hz servo gives 54 ms late, while cancelling the lift of an elevator whose
    2-Hz servo is 111 ms late (Table 4.1). The same flight with those two servos at 40 Hz is inside every ratio."""
    table = _ratios(shipped_one("elevator_doublet"))
    assert table["n_z"][1] > PEAK_RATIO  # the known exception is still there
    text = (config_dir() / "servos.yaml").read_text()
    fast = text.replace("phase_90_frequency: {value: 2.0, unit: Hz", "phase_90_frequency: {value: 40.0, unit: Hz", 1)
    fast = fast.replace("phase_90_frequency: {value: 4.1, unit: Hz", "phase_90_frequency: {value: 40.0, unit: Hz", 1)
    assert fast.count("value: 40.0, unit: Hz") == 2
    f = tmp_path / "servos_fast.yaml"
    f.write_text(fast)
    _assert_ratios(
        "elevator_doublet, elevator and flap servos at 40 Hz", _ratios(flown("elevator_doublet", servo_config=str(f)))
    )


def shipped_one(name: str) -> batch.Result:
    return flown(name)


# -- turbulence: Section 4.4.4's intensity ---------------------------------------------------------------------
SECTION_4_4_4 = {"intensity": {"value": "given"}, "sigma": {"value": 8.0, "unit": "ft/s"},
                 "scale_length": {"value": 1000.0, "unit": "ft"}}  # fmt: skip
FOLLOWING_LIMITS = {f"err.{e}" for e in TRIP_LIMITS}


def _flap_limit_rice(gain: float, airspeed: float, margin_deg: float, sigma_ft: float = 8.0):
    """Rice (4.28) for the flaps alleviating alpha_g = -w_g/V with gust gain ``gain`` [deg/deg], through the 6.4-Hz
    gust filter (Section 6.3) and the Memo 130 DLF servo (4.33: omega_n 10 rad/s, zeta .7), in the Dryden (4.35)
    turbulence of sigma_w, L = 1000 ft: the mean time [s] between crossings of ``margin_deg`` towards the limit."""
    from tifs_vss.core.physics import turbulence_model

    wn, zeta, tau = 10.0, 0.7, 1.0 / (2.0 * math.pi * 6.4)
    spec = turbulence_model.TurbulenceSpec.isotropic(sigma_ft * FT, 1000.0 * FT, 105.3 * FT)
    stats = turbulence_model.gust_response_statistics(
        [gain / airspeed * wn**2], np.polymul([tau, 1.0], [1.0, 2 * zeta * wn, wn**2]), spec, airspeed
    )
    return stats.mean_time_between(margin_deg * DEG, both_signs=False), stats


def test_the_1972_tifs_could_not_alleviate_section_4_4_4_turbulence_at_these_conditions():
    """From the report's numbers only. At Section 5.3 (135 KIAS, 10,000 ft: 264.5 ft/s TAS) with Table 5.3's
    Phase I gust gain -7.26 deg/deg, the flaps trimmed at 17 deg have 18 deg to the (3.14) limit; in Section
    4.4.4's sigma_w = 8 ft/s (alpha_g 1.73 deg rms) their command is 12.4 deg rms and crosses the limit every 11 s
    (Rice): a 15-s doublet would dump three times in four. On the Section 3.3 approach (190 KEAS at sea level,
    320.7 ft/s, flaps at the 9 deg of Section 4.4.1, the (3.12) slope there giving 11.5 deg/deg): every 13 s.
    Full alleviation with the (3.12) flap reaches 35 deg at a down-gust of 1.64 deg at Section 5.3 (2.30 deg on
    the approach), 0.95 (1.6) of the gust's rms. In 2 ft/s (3 ft/s on the approach) the same reckoning gives
    hours: the air the shipped flights fly."""
    v53 = float(atmosphere.tas_from(135 * KT, "ias", 10000 * FT))
    v33 = float(atmosphere.tas_from(190 * KT, "eas", 0.0))
    assert v53 / FT == pytest.approx(264.5, abs=0.1) and v33 / FT == pytest.approx(320.7, abs=0.1)
    z9 = (9.0 + 3.5) / 30.0
    gain_33 = 0.105 / (0.34 / 30.0 * (1.0 + 0.2 * (0.1 - z9 * z9) / (0.1 + z9 * z9) ** 2))
    assert gain_33 == pytest.approx(11.5, abs=0.05)
    t53, st53 = _flap_limit_rice(7.26, v53, 35.0 - 17.0)
    t33, _ = _flap_limit_rice(gain_33, v33, 35.0 - 9.0)
    print(
        f"\nmean time to the flaps' limit in sigma_w 8 ft/s: Section 5.3 {t53:.1f} s, Section 3.3 approach {t33:.1f} s"
    )
    assert st53.sigma / DEG == pytest.approx(12.4, abs=0.1)
    assert t53 == pytest.approx(11.1, rel=0.02) and t33 == pytest.approx(12.8, rel=0.02)
    f = lambda dz: ((dz + 3.5) / 30.0) * (0.3 + ((dz + 3.5) / 30.0) ** 2) / (0.1 + ((dz + 3.5) / 30.0) ** 2)  # noqa: E731
    assert -0.34 * (f(35.0) - f(17.0)) / 0.105 == pytest.approx(-1.64, abs=0.01)
    assert -0.34 * (f(35.0) - f(9.0)) / 0.105 == pytest.approx(-2.30, abs=0.01)
    assert _flap_limit_rice(11.6, v53, 18.0, sigma_ft=2.0)[0] > 2000.0  # ours, in the doublets' 2 ft/s
    assert _flap_limit_rice(gain_33, v33, 26.0, sigma_ft=3.0)[0] > 20000.0  # the approach's 3 ft/s


def _in_section_4_4_4_turbulence(name: str) -> batch.Result:
    """The scenario in Section 4.4.4's turbulence (sigma_w 8 ft/s, L 1000 ft), 5 s."""
    sc = scenario.load(name)
    turbulence = {**sc.gust.turbulence, "natural": SECTION_4_4_4}
    sc = dataclasses.replace(sc, gust=dataclasses.replace(sc.gust, turbulence=turbulence))
    return batch.run_scenario(sc, batch.Settings(duration=5.0), keep_records=False)


# What each turbulent flight does in its first 5 s of Section 4.4.4's air, as measured (the scenarios' seeds): the
# two doublets put the flaps past their (3.14) operational limit, as Rice's rate above predicts; the 9-deg flaps of
# the approach stay inside in these 5 s. A change of any outcome is a finding.
SECTION_4_4_4_OUTCOME = {
    "rudder_doublet_flight_1": ("cmd.direct_lift_flap", 178),
    "rudder_doublet_flight_2": ("cmd.direct_lift_flap", 498),
    "landing_approach": None,
}


@pytest.mark.slow
@pytest.mark.parametrize("name", TURBULENT)
def test_section_4_4_4_turbulence_trips_only_on_a_genuine_limit(name):
    """The measured outcome of SECTION_4_4_4_OUTCOME; a trip is a genuine command-envelope exceedance after the
    engage transient, while following; a flight without one stays engaged."""
    result = _in_section_4_4_4_turbulence(name)
    sc = result.scenario
    assert result.signals["vss.state"][sc.engage_frame] == VSS.STATE_ENGAGED
    expected = SECTION_4_4_4_OUTCOME[name]
    if expected is None:
        print(f"\n{name}: no trip in 5 s of sigma_w 8 ft/s")
        assert not result.trips, result.trips[0].message
        assert_engaged_to_the_end(result)
        return
    assert result.trips, f"{name}: no trip in Section 4.4.4 turbulence (expected on {expected[0]})"
    trip = result.trips[0]
    print(f"\n{name}: {trip.message}")
    assert (trip.signal, trip.frame) == expected, trip.message
    assert trip.cause == VSS.CAUSE_LIMIT and trip.signal in COMMAND_ENVELOPE
    assert abs(trip.value) > abs(trip.limit)
    assert trip.frame > sc.engage_frame + 1, "a trip on the engage transient is a false trip"
    before = result.signals["err.e_q"][sc.engage_frame + 1 : trip.frame]
    assert np.all(np.abs(before) < TRIP_LIMITS["e_q"])  # it was following when the limit came


def _inputs(name: str) -> tuple:
    sc = scenario.load(name)
    return sc.inputs, sc.model, sc.condition, sc.duration, sc.engage_time, sc.gust.model_source


@pytest.mark.slow
@pytest.mark.parametrize("name", TURBULENT)
def test_turbulent_scenario_in_smooth_air_flies_without_trip(name):
    # in smooth air the flights differ only in their seeds, which then draw nothing: fly the first of a kind
    name = next(n for n in TURBULENT if _inputs(n) == _inputs(name))
    result = flown(name, natural_turbulence=False)
    assert_engaged_to_the_end(result)
    assert_following(result)


# -- determinism -------------------------------------------------------------------------------------------------
def _short(name: str, **kw) -> batch.Result:
    return batch.run_scenario(name, batch.Settings(duration=1.3, **kw), keep_records=False)


@pytest.mark.slow
def test_same_seed_gives_bitwise_identical_output_and_another_seed_does_not():
    name = TURBULENT[0] if TURBULENT else SCENARIOS[0]
    a, b = _short(name, natural_turbulence=True), _short(name, natural_turbulence=True)
    assert a.signals.keys() == b.signals.keys() and len(a.signals) > 250
    for n in a.signals:
        assert a.signals[n].dtype == b.signals[n].dtype
        assert a.signals[n].tobytes() == b.signals[n].tobytes(), n
    c = _short(name, natural_turbulence=True, seed=a.scenario.seed + 1)
    assert not np.array_equal(a.signals["tifs.beta"], c.signals["tifs.beta"])
    assert np.array_equal(a.signals["pilot.pedal_force"], c.signals["pilot.pedal_force"])  # same inputs


# -- dump and injected exceedance --------------------------------------------------------------------------------
HYDRAULIC = servo.HYDRAULIC_CHANNELS
TRIP_FRAME = 400  # 3 s engaged, 1 s after the elevator step: the surfaces are away from trim


def _flown_with(setup) -> tuple[batch.BatchSimulator, batch.Result]:
    sim = batch.BatchSimulator("elevator_step", batch.Settings(duration=7.0))
    setup(sim)
    return sim, sim.run()


def _assert_clean_disengage(sim: batch.BatchSimulator, r: batch.Result, k: int, cause: int) -> None:
    S = r.signals
    assert S["vss.state"][k - 1] == VSS.STATE_ENGAGED and S["vss.state"][k] == VSS.STATE_TRIPPED
    assert S["vss.cause"][k] == cause and S["vss.trip_frame"][k] == k and S["vss.trip_latched"][k]
    assert S["enable.engage"][k - 1] and not S["enable.engage"][k]
    # the servos drop the VSS in the frame of the trip (safety trip before servos, step 6 before 7)
    assert S["servo.vss_engaged"][k - 1] and not S["servo.vss_engaged"][k]
    assert np.all(S["vss.state"][k:] == VSS.STATE_TRIPPED)  # latched
    sp = sim.blocks.safety_pilot
    for ch in HYDRAULIC:
        pos, rate = S[f"servo.{ch}.position"], S[f"servo.{ch}.rate"]
        target = getattr(sp, ch)
        assert np.all(S[f"servo.{ch}.command"][k:] == target)  # the servos obey the safety pilot from frame k
        assert np.all(np.abs(rate[k:]) <= SERVOS.hydraulic[ch].rate_no_load * (1 + 1e-9)), ch  # Table 4.1 rates
        start = abs(pos[k - 1] - target)
        assert np.max(np.abs(pos[k:] - target)) <= 1.05 * start + 1e-6, ch  # overshoot of zeta = 0.7: 4.6 %
        assert abs(pos[-1] - target) < 0.01 * DEG + 0.01 * start, ch  # back at the safety pilot's position
    # after the trip the model computer tracks the TIFS again (it sees the trip one frame later)
    assert np.allclose(S["model_tcg.q"][k + 1 :], S["tifs.q"][k + 1 :], rtol=0, atol=1e-12)
    assert np.allclose(S["model_tcg.theta"][k + 1 :], S["tifs.theta"][k + 1 :], rtol=0, atol=1e-12)
    assert np.max(np.abs(S["tifs.q"][k:])) < 5 * DEG  # the safety pilot's trim: a bounded transient


@pytest.mark.slow
def test_dump_trips_within_one_frame_and_disengages_cleanly():
    sim, r = _flown_with(lambda s: s.at(TRIP_FRAME, lambda sim: sim.blocks.safety.dump("test_engineer")))
    _assert_clean_disengage(sim, r, TRIP_FRAME, VSS.CAUSE_DUMP)
    assert r.trips[0].frame == TRIP_FRAME and "test_engineer" in r.trips[0].message


@pytest.mark.slow
def test_injected_limit_exceedance_trips_within_one_frame_and_never_reaches_a_servo():
    hi = SERVOS.hydraulic["elevator"].travel_max

    def runaway(k, cmd):
        if k >= TRIP_FRAME:
            cmd.elevator = hi + 5 * DEG  # a VSS malfunction: the elevator command runs past its travel
        return cmd

    sim, r = _flown_with(lambda s: s.tap("cmd", runaway))
    _assert_clean_disengage(sim, r, TRIP_FRAME, VSS.CAUSE_LIMIT)
    assert r.trips[0].signal == "cmd.elevator" and r.trips[0].value == pytest.approx(hi + 5 * DEG)
    assert r.trips[0].limit == pytest.approx(hi)
    assert np.all(r.signals["servo.elevator.position"] < hi)


# -- the TIFS as its own model ----------------------------------------------------------------------------------
def _servo_delay(channel: str) -> float:
    """Equivalent delay 2 zeta / omega_n [s] of a Table 4.1 servo (omega_n = 2 pi f_90)."""
    p = SERVOS.hydraulic[channel]
    return 2 * p.damping_ratio / (2 * math.pi * p.phase_90_frequency)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "checks"),
    [
        ("elevator_step", [("q", "q_dot", "elevator"), ("theta", "q", "elevator")]),
        ("aileron_step", [("p", "p_dot", "aileron"), ("phi", "p", "aileron"), ("r", "r_dot", "rudder"),
                          ("beta", "beta_dot", "rudder")]),
    ],
)  # fmt: skip
def test_tifs_identity_model_follows_with_only_the_servo_lag(name, checks):
    r = flown(name, model="tifs_identity", duration=scenario.load(name).inputs[0].start + 5.0)
    assert not r.trips
    S, f = r.signals, r.following
    start = scenario.load(name).inputs[0].start
    trimmed = f & (r.time < start - 1e-9)
    assert trimmed.sum() > 150
    for field in ("e_q", "e_theta", "e_alpha", "e_n_z", "e_p", "e_phi", "e_beta", "e_r", "e_airspeed", "e_psi"):
        assert np.max(np.abs(S[f"err.{field}"][trimmed])) < 1e-9, field  # exact in trimmed flight
    for err, rate, channel in checks:
        e = np.max(np.abs(S[f"err.e_{err}"][f]))
        limit = _servo_delay(channel) * np.max(np.abs(S[f"model_tcg.{rate}"][f]))
        print(f"{name}: |e_{err}| {e:.3e} <= {limit:.3e} ({channel} servo delay x peak model {rate})")
        assert 0 < e <= limit


# -- ensembles -------------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_vectorized_members_equal_the_single_run_and_trip_alone():
    settings = batch.Settings(duration=4.0)
    single = batch.run_scenario("elevator_step", settings)
    sim = batch.BatchSimulator("elevator_step", settings, ensemble=3)
    sim.at(320, lambda s: s.blocks.safety.dump("rig", members=[2]))
    ens = sim.run()
    assert ens.signals["tifs.q"].shape == (single.n_frames, 3)
    for n in ("tifs.q", "tifs.alpha", "model_tcg.q", "cmd.elevator", "cmd.direct_lift_flap", "err.e_alpha"):
        for i in (0, 1):
            assert np.allclose(ens.signals[n][:, i], single.signals[n], rtol=1e-9, atol=1e-12), (n, i)
    trips = ens.trip_summary()
    assert list(trips["tripped"]) == [False, False, True] and trips["trip_frame"][2] == 320
    m2 = ens.member(2)
    assert np.allclose(m2.signals["model_tcg.q"][321:], m2.signals["tifs.q"][321:], atol=1e-12)  # it tracks
    assert not np.allclose(m2.signals["tifs.q"][330:], single.signals["tifs.q"][330:])


def summary_of(result: batch.Result) -> dict:
    return {"q": result.signals["tifs.q"].copy(), "trips": len(result.trips), "seed": result.scenario.seed}


@pytest.mark.slow
def test_processes_mode_reproduces_single_runs_bitwise():
    settings = batch.Settings(duration=1.2, natural_turbulence=True)
    name = SMOOTH[0]
    ens = batch.run_ensemble(name, 2, settings, mode="processes", reduce=summary_of, processes=2, signals=None)
    assert ens.seeds == [scenario.load(name).seed, scenario.load(name).seed + 1]
    for seed, member in zip(ens.seeds, ens.members, strict=True):
        single = batch.run_scenario(name, batch.Settings(duration=1.2, natural_turbulence=True, seed=seed))
        assert member["seed"] == seed and member["q"].tobytes() == single.signals["tifs.q"].tobytes()
    assert not np.array_equal(ens.members[0]["q"], ens.members[1]["q"])
    assert ens.frames_per_second > 0


@pytest.mark.slow
def test_vectorized_ensemble_in_turbulence_has_independent_members():
    settings = batch.Settings(duration=1.2, natural_turbulence=True)
    ens = batch.run_ensemble(SMOOTH[0], 4, settings, signals=(*batch.ENSEMBLE_SIGNALS, "tifs.beta"))
    r = ens.result
    beta = r.signals["tifs.beta"]
    assert beta.shape == (120, 4) and np.all(r.signals["vss.state"][100] == VSS.STATE_ENGAGED)
    assert len({b.tobytes() for b in beta.T}) == 4
    assert "err.e_q" in r.signals and "tifs.alpha" not in r.signals  # the selection only
    default = batch.run_ensemble(SMOOTH[0], 2, batch.Settings(duration=0.05)).result
    assert default.signals.keys() == set(batch.signal_names(batch.ENSEMBLE_SIGNALS))


# -- settings and frame protocol ---------------------------------------------------------------------------------
def test_settings_override_the_scenario_and_bad_values_stop_with_a_config_error():
    sc = batch.prepare_scenario("elevator_step", batch.Settings(frame_rate=200.0, seed=9, duration=2.0))
    assert sc.frame_rate == 200.0 and sc.seed == 9 and sc.n_frames == 400 and sc.engage_frame == 200
    for bad in (
        batch.Settings(frame_rate=0.5),
        batch.Settings(duration=-1.0),
        batch.Settings(model="no_such_model"),
        batch.Settings(seed=-3),
        batch.Settings(equations="euler"),
    ):
        with pytest.raises(ConfigError):
            batch.prepare_scenario("elevator_step", bad)
    with pytest.raises(ConfigError):
        batch.prepare_scenario("no_such_scenario")
    with pytest.raises(ConfigError):
        factory.gain_file("no_such_gains")


@pytest.mark.slow
def test_one_frame_follows_the_frame_protocol():
    sim = batch.BatchSimulator("elevator_step", batch.Settings(duration=1.2, frame_rate=200.0))
    assert sim.dt == 0.005 and sim.n_frames == 240
    out = sim.step()
    assert list(out) == [p for p in batch.FRAME_PREFIXES if p in out]  # the blocks' order
    assert set(out) >= {"tifs", "air", "pilot", "safety_pilot", "auto", "cockpit", "model_ctl", "gust", "model",
                        "model_tcg", "cmd", "err", "vss", "enable", "servo"}  # fmt: skip
    assert all(rec.frame == 0 and rec.stamp == 0.0 for rec in out.values())
    assert out["vss"].state == VSS.STATE_DISENGAGED and out["cmd"].elevator == sim.blocks.safety_pilot.elevator
    out = sim.step()
    assert all(rec.frame == 1 and rec.stamp == 0.005 for rec in out.values())
    assert "engage pending from frame 200" in out["vss"].message  # requested after frame 0, as `tifs rig` does
    r = sim.run()
    assert r.first_following_frame == 201 and r.records["tifs"][239].frame == 239
    frames = [k for k, p, _ in r.iter_records() if p == "servo"]
    assert frames == list(range(240))
    with pytest.raises(ValueError):
        sim.tap("no_such_prefix", lambda k, rec: rec)


@pytest.mark.slow
@pytest.mark.parametrize("ensemble", [None, 2])
def test_reset_flies_the_same_run_again(ensemble):
    settings = batch.Settings(duration=1.3, natural_turbulence=True)
    sim = batch.BatchSimulator(SMOOTH[0], settings, ensemble=ensemble, signals=("err", "tifs", "vss", "cmd"))
    a = sim.run()
    with pytest.raises(RuntimeError, match="reset"):
        sim.step()
    sim.reset()
    b = sim.run()
    assert a.signals["vss.state"][120].all() and len(a.signals) == len(b.signals)
    for n in a.signals:
        assert a.signals[n].tobytes() == b.signals[n].tobytes(), n
