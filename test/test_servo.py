"""Servo emulation against Table 4.1 of AFFDL-TR-72-39 (frequencies for 90 deg phase lag, rate limits at no
load and at design hinge moment, hinge-moment deflection limits), Section 5.3 (about 1 s thrust lag), and the
engage-enable heartbeat of docs/architecture.md ("if electrical power is removed, the system automatically
disengages", Section VIII)."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from tifs_vss.core.blocks import servo
from tifs_vss.core.contract import signals
from tifs_vss.core.contract.config import ConfigError
from tifs_vss.core.contract.units import DEG, FT, FT_LB, KT, LBF, PSF
from tifs_vss.core.physics import atmosphere, hinge_moments

CFG = servo.load_config()
DT = 0.01
Q_190KT = float(atmosphere.dynamic_pressure(190.0 * KT, 0.0))
ALPHA_TRIM = 0.68 * DEG

TABLE_4_1 = {  # f_90 [Hz], rate no load, rate at design hinge moment [deg/s]
    "elevator": (2.0, 88.0, 60.0),
    "aileron": (3.7, 77.0, 60.0),
    "rudder": (3.0, 76.0, 60.0),
    "side_force_surface": (7.0, 89.0, 60.0),
    "direct_lift_flap": (4.1, 58.0, 40.0),
}


def single(name, params=None, substeps=None):
    s = servo.HydraulicServo(
        params or CFG.hydraulic[name], hinge_moments.model(name), substeps=substeps or CFG.substeps
    )
    s.reset(0.0)
    return s


def run(s, commands, qbar=0.0, alpha=0.0):
    out = [s.step(DT, u, qbar, alpha) for u in commands]
    return {k: np.array([o[k] for o in out]) for k in out[0]}


def surface_commands(frame=0, **values):
    base = dict.fromkeys(signals.SERVO_CHANNELS, 0.0)
    base["throttle"] = 60.0 * DEG
    base.update(values)
    return signals.SurfaceCommands(frame=frame, stamp=frame * DT, **base)


def eq_3_21(throttle, tas, h_p):
    """Thrust of eq. (3.21) as reconstructed in config/tifs.yaml, written out here as the oracle [N]."""
    d = np.asarray(throttle) / DEG
    v, h = np.asarray(tas) / FT, np.asarray(h_p) / FT
    return (d - 34.0) * (320.0 + v / 100.0 * (8.88 * h / 1e4 - 36.4) - 63.2 * h / 1e4) * LBF


# --- configuration --------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(TABLE_4_1))
def test_config_carries_table_4_1(name):
    f90, r0, rd = TABLE_4_1[name]
    p = CFG.hydraulic[name]
    assert float(p.phase_90_frequency) == f90
    assert float(p.omega_n) == pytest.approx(2 * math.pi * f90)
    assert float(p.rate_no_load) / DEG == pytest.approx(r0)
    assert float(p.rate_design_load) / DEG == pytest.approx(rd)


def test_travel_agrees_with_the_physics_aircraft_file():
    """Table 4.1 travel appears in config/servos.yaml and config/tifs.yaml: they must agree."""
    aircraft = pytest.importorskip("tifs_vss.core.physics.aircraft")
    tifs = aircraft.load_aircraft("tifs.yaml")
    for ch in signals.SERVO_CHANNELS:
        assert CFG.travel(ch) == pytest.approx(tifs.controls[ch].travel), ch


def _edit_config(tmp_path: Path, edit) -> Path:
    data = yaml.safe_load((Path(servo.__file__).parents[3] / "config" / "servos.yaml").read_text())
    edit(data)
    p = tmp_path / "servos.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_config_rejects_out_of_range_and_inconsistent_values(tmp_path):
    def too_fast(d):
        d["hydraulic"]["elevator"]["rate_design_load"]["value"] = 90.0

    with pytest.raises(ConfigError, match="rate_design_load"):
        servo.load_config(_edit_config(tmp_path, too_fast))

    def beyond_design(d):
        d["hydraulic"]["aileron"]["hinge_moment_limit"]["value"] = 500.0

    with pytest.raises(ConfigError, match=r"hydraulic\.aileron\.hinge_moment_limit.*\[0, 410\]"):
        servo.load_config(_edit_config(tmp_path, beyond_design))

    def typo(d):
        d["hydraulic"]["rudder"]["rate_no_lod"] = d["hydraulic"]["rudder"].pop("rate_no_load")

    with pytest.raises(ConfigError, match="rate_no_l"):
        servo.load_config(_edit_config(tmp_path, typo))


# --- dynamics -------------------------------------------------------------------------------------------
def _phase_gain(name, f, amplitude=0.5 * DEG, seconds=6.0):
    s = single(name)
    t = np.arange(int(seconds / DT)) * DT
    u = amplitude * np.sin(2 * math.pi * f * t)
    out = run(s, u)
    assert not out["rate_saturated"].any()  # small amplitude: below the rate limit, the linear servo
    m = t >= 2.0
    basis = np.column_stack([np.sin(2 * math.pi * f * t[m]), np.cos(2 * math.pi * f * t[m])])
    (a, b), *_ = np.linalg.lstsq(basis, out["position"][m], rcond=None)
    return math.degrees(math.atan2(b, a)), math.hypot(a, b) / amplitude


@pytest.mark.parametrize("name", list(TABLE_4_1))
def test_sine_sweep_shows_90_deg_phase_lag_at_the_table_frequency(name):
    """Table 4.1 'Frequency for 90 deg phase lag': a sweep through it crosses -90 deg exactly there."""
    f90 = TABLE_4_1[name][0]
    phases = {f: _phase_gain(name, f)[0] for f in (0.5 * f90, 0.8 * f90, f90, 1.25 * f90)}
    assert phases[f90] == pytest.approx(-90.0, abs=0.2)
    assert phases[0.5 * f90] > phases[0.8 * f90] > -90.0 > phases[1.25 * f90]
    # gain at omega_n is 1/(2 zeta) of the second-order servo (less the triangle hold's sinc^2, < 2 %)
    gain = _phase_gain(name, f90)[1]
    assert gain == pytest.approx(1.0 / (2.0 * float(CFG.hydraulic[name].damping_ratio)), rel=0.02)


@pytest.mark.parametrize("name", list(TABLE_4_1))
def test_no_load_rate_limit(name):
    """Table 4.1 'Surface rate limit (no load)': a full-travel step at q-bar = 0 moves at exactly that rate."""
    p = CFG.hydraulic[name]
    s = single(name)
    s.reset(float(p.travel_min))
    out = run(s, [float(p.travel_max)] * 150)
    peak = np.max(out["rate"]) / DEG
    assert peak == pytest.approx(TABLE_4_1[name][1], rel=2e-3)
    assert out["rate_saturated"][:10].all()
    slope = np.max(np.diff(out["position"])) / DT / DEG
    assert slope == pytest.approx(TABLE_4_1[name][1], rel=2e-3)


@pytest.mark.parametrize("name", list(TABLE_4_1))
def test_rate_law_passes_through_both_table_rates(name):
    """r(0) = no-load rate, r(design servo hinge moment) = rate under design load, falling in between."""
    p = CFG.hydraulic[name]
    _, r0, rd = TABLE_4_1[name]
    h_d = float(p.design_servo_hinge_moment)
    assert float(p.rate_limit(0.0)) / DEG == pytest.approx(r0)
    assert float(p.rate_limit(h_d)) / DEG == pytest.approx(rd)
    rates = p.rate_limit(np.linspace(0.0, h_d, 11))
    assert np.all(np.diff(rates) < 0)
    assert float(p.rate_limit(-h_d)) / DEG == pytest.approx(r0)  # an aiding load is not credited


def test_rate_under_design_hinge_moment_in_motion():
    """The rudder (current limit = design, Table 4.1) passing through its design hinge moment of 1205 ft-lb
    moves at the 60 deg/s of Table 4.1. The relief valve is set higher here so the surface gets through."""
    p = dataclasses.replace(CFG.hydraulic["rudder"], hinge_moment_limit=3000.0 * FT_LB, travel_max=60.0 * DEG)
    m = hinge_moments.model("rudder")
    q = 1205.0 / (m.gradient * 35.0) * PSF  # design hinge moment at 35 deg, where the rate changes slowly
    s = single("rudder", p)
    out = run(s, [60.0 * DEG] * 200, qbar=q)
    hm = -out["hinge_moment"] / FT_LB
    i = int(np.argmin(np.abs(hm - 1205.0)))
    assert abs(hm[i] - 1205.0) < 20.0
    assert out["rate"][i] / DEG == pytest.approx(60.0, rel=0.03)


def test_hinge_moment_saturation_where_table_4_1_says():
    """At 190 kt (q-bar 122.2 psf, alpha 0.68 deg) each surface, commanded to its stop, settles at the Table 4.1
    hinge-moment limit: aileron 17.4 deg, SFS 26.2 deg, rudder 16.2 deg, elevator 5.2 deg from trim; the DLF
    reaches its 40 deg stop (Section 4.4.1: full deflection available)."""
    expected = {"aileron": 17.4, "side_force_surface": 26.2, "rudder": 1980.0 / 122.2, "direct_lift_flap": 40.0}
    for name, limit in expected.items():
        s = single(name)
        out = run(s, [float(CFG.hydraulic[name].travel_max)] * 300, Q_190KT, ALPHA_TRIM)
        assert out["position"][-1] / DEG == pytest.approx(limit, abs=0.07), name
        if name == "direct_lift_flap":
            assert out["position_saturated"][-1] and not out["hinge_moment_saturated"][-1]
        else:
            assert out["hinge_moment_saturated"][-1] and not out["position_saturated"][-1]
            limit_ftlb = float(CFG.hydraulic[name].hinge_moment_limit) / FT_LB
            assert -out["hinge_moment"][-1] / FT_LB == pytest.approx(limit_ftlb, rel=1e-6)
    s = single("elevator")
    s.reset(-3.0 * DEG)  # trimmed there: the tab makes it the zero-hinge-moment position
    out = run(s, [-26.0 * DEG] * 300, Q_190KT, ALPHA_TRIM)
    assert out["position"][-1] / DEG == pytest.approx(-3.0 - 5.2, abs=0.05)


def test_rising_dynamic_pressure_blows_the_surface_back():
    s = single("side_force_surface")
    out = run(s, [30.0 * DEG] * 100, 50.0 * PSF)
    assert out["position"][-1] / DEG == pytest.approx(30.0, abs=0.01)  # 3200/50 > 30: travel governs
    out = run(s, [30.0 * DEG] * 100, 200.0 * PSF)
    assert out["position"][-1] / DEG == pytest.approx(16.0, abs=0.01)  # 3200/200
    assert np.max(np.abs(out["rate"])) <= CFG.hydraulic["side_force_surface"].rate_no_load * (1 + 1e-9)


# --- failures -------------------------------------------------------------------------------------------
def test_stuck_hardover_float_hydraulics_slow():
    name = "direct_lift_flap"
    p = CFG.hydraulic[name]
    s = single(name)
    run(s, [10.0 * DEG] * 100)
    s.set_failure(servo.FAILURE_STUCK)
    out = run(s, [-20.0 * DEG] * 50)
    assert np.all(out["position"] == pytest.approx(10.0 * DEG, abs=1e-6)) and np.all(out["rate"] == 0.0)
    assert np.all(out["failure"] == servo.FAILURE_STUCK)
    s.clear_failure()
    s.set_failure(servo.FAILURE_HARDOVER, direction=-1)
    out = run(s, [0.0] * 200)
    assert out["position"][-1] == pytest.approx(float(p.travel_min))
    assert np.max(np.abs(out["rate"])) <= float(p.rate_no_load) * (1 + 1e-9)
    s.clear_failure()
    run(s, [0.0] * 200)
    # float: to the zero-hinge-moment position -4.7 (1 + .29 alpha) deg (reconstructed Table 4.1 DLF row)
    s.set_failure(servo.FAILURE_FLOAT)
    out = run(s, [20.0 * DEG] * 200, 100.0 * PSF, 4.0 * DEG)
    assert out["position"][-1] / DEG == pytest.approx(-4.7 * (1 + 0.29 * 4.0), abs=1e-3)
    assert abs(out["hinge_moment"][-1]) < 1e-3
    s.clear_failure()
    # slow: the rate limit falls to slow_factor x the no-load rate
    s.reset(-30.0 * DEG)
    s.set_failure(servo.FAILURE_SLOW)
    out = run(s, [30.0 * DEG] * 300)
    assert np.max(out["rate"]) == pytest.approx(float(p.slow_factor * p.rate_no_load), rel=1e-3)
    s.clear_failure()


def test_loss_of_hydraulics_bleeds_capability_away():
    """With the pressure gone the surface cannot hold an air load: it blows back to its floating position;
    with no air load it stays where it is."""
    name = "side_force_surface"
    p = CFG.hydraulic[name]
    s = single(name)
    run(s, [10.0 * DEG] * 100, 100.0 * PSF)
    s.set_failure(servo.FAILURE_HYDRAULICS)
    n_bleed = int(round(float(p.hydraulic_bleed_time) / DT))
    out = run(s, [10.0 * DEG] * (n_bleed + 100), 100.0 * PSF)
    assert s.pressure.max() == 0.0
    assert abs(out["position"][-1]) < 1e-6 and out["hinge_moment_saturated"][-1]
    s2 = single(name)
    run(s2, [10.0 * DEG] * 100, 0.0)
    s2.set_failure(servo.FAILURE_HYDRAULICS)
    out = run(s2, [-10.0 * DEG] * (n_bleed + 50), 0.0)
    assert out["position"][-1] / DEG < 10.0 and out["rate"][-1] == pytest.approx(0.0, abs=1e-9)
    s2.clear_failure()
    out = run(s2, [-10.0 * DEG] * 200, 0.0)
    assert out["position"][-1] / DEG == pytest.approx(-10.0, abs=1e-3)


def test_unknown_failure_code_is_rejected():
    with pytest.raises(ValueError, match="unknown failure code"):
        single("rudder").set_failure(9)


def test_non_finite_air_data_holds_the_last_value():
    s = single("rudder")
    run(s, [30.0 * DEG] * 200, Q_190KT)
    before = s.position.copy()
    out = run(s, [30.0 * DEG] * 20, np.nan)
    assert s.air_data_faults == 20
    assert np.isfinite(out["position"]).all() and out["position"][-1] == pytest.approx(before)


# --- the block: heartbeat, source selection, thrust ----------------------------------------------------
def emulator(**kw):
    e = servo.ServoEmulator(thrust=eq_3_21, **kw)
    e.reset(surface_commands())
    return e


def beat(seq, engage=True, frame=0):
    return signals.EngageEnable(frame=frame, stamp=frame * DT, engage=engage, sequence=seq)


def test_heartbeat_goes_stale_after_exactly_the_configured_frames():
    """docs/architecture.md: the servos obey cmd only while the heartbeat sequence advances."""
    e = emulator()
    n = CFG.heartbeat_timeout_frames
    cmd, sp = surface_commands(elevator=5.0 * DEG), surface_commands()
    for k in range(10):
        out = e.step(DT, cmd, beat(k + 1), sp, 0.0, 0.0)
        assert out.vss_engaged and out.heartbeat_fresh
    frozen = beat(10)  # the same sequence again: a frozen sender
    states = [e.step(DT, cmd, frozen, sp, 0.0, 0.0) for _ in range(n + 2)]
    assert [s.heartbeat_fresh for s in states] == [True] * (n - 1) + [False] * 3
    assert [s.vss_engaged for s in states] == [True] * (n - 1) + [False] * 3
    assert states[-1].elevator.command == 0.0  # the safety pilot's position


def test_missing_heartbeat_counts_like_a_frozen_one():
    e = emulator()
    n = CFG.heartbeat_timeout_frames
    sp = surface_commands()
    e.step(DT, sp, beat(1), sp, 0.0, 0.0)
    states = [e.step(DT, sp, None, sp, 0.0, 0.0) for _ in range(n)]
    assert [s.heartbeat_fresh for s in states] == [True] * (n - 1) + [False]


def test_engage_false_reverts_in_the_same_frame_and_a_woken_sender_must_rearm():
    e = emulator()
    cmd, sp = surface_commands(rudder=10.0 * DEG), surface_commands()
    e.step(DT, cmd, beat(1), sp, 0.0, 0.0)
    assert not e.step(DT, cmd, beat(2, engage=False), sp, 0.0, 0.0).vss_engaged
    assert e.step(DT, cmd, beat(3, engage=True), sp, 0.0, 0.0).vss_engaged
    for _ in range(CFG.heartbeat_timeout_frames):
        e.step(DT, cmd, None, sp, 0.0, 0.0)
    assert not e.vss_engaged
    # the sender wakes up still saying engage: no re-engagement until it has said engage = false once
    assert not e.step(DT, cmd, beat(4, engage=True), sp, 0.0, 0.0).vss_engaged
    assert not e.step(DT, cmd, beat(5, engage=False), sp, 0.0, 0.0).vss_engaged
    assert e.step(DT, cmd, beat(6, engage=True), sp, 0.0, 0.0).vss_engaged


def test_disengage_transient_is_bounded_by_the_servo_rate_limits():
    """On disengage the surfaces go to the safety pilot's positions under their rate limits."""
    e = emulator()
    far = {c: 0.8 * CFG.travel(c)[1] for c in servo.HYDRAULIC_CHANNELS}
    cmd, sp = surface_commands(**far), surface_commands()
    for k in range(100):
        e.step(DT, cmd, beat(k + 1), sp, 0.0, 0.0)
    hist = [e.step(DT, cmd, beat(200 + k, engage=False), sp, 0.0, 0.0) for k in range(200)]
    for c in servo.HYDRAULIC_CHANNELS:
        pos = np.array([getattr(h, c).position for h in hist])
        rate = np.array([getattr(h, c).rate for h in hist])
        assert np.max(np.abs(rate)) <= float(CFG.hydraulic[c].rate_no_load) * (1 + 1e-9), c
        assert abs(pos[-1]) < 0.05 * DEG, c
        assert np.min(pos) > -0.1 * far[c], c  # a well-damped return, no large overshoot


def test_nan_channel_follows_the_safety_pilot_and_nan_everywhere_holds():
    e = emulator()
    cmd = surface_commands(gear=math.nan, fowler_flap=math.nan, aileron=5.0 * DEG)
    sp = surface_commands(gear=1.0, fowler_flap=10.0 * DEG)
    out = e.step(DT, cmd, beat(1), sp, 0.0, 0.0)
    assert out.gear.command == 1.0 and out.fowler_flap.command == pytest.approx(10.0 * DEG)
    assert out.aileron.command == pytest.approx(5.0 * DEG)
    blank = signals.SurfaceCommands()
    out = e.step(DT, blank, beat(2), blank, 0.0, 0.0)
    assert out.aileron.command == pytest.approx(5.0 * DEG) and out.gear.command == 1.0


def test_thrust_lags_the_throttle_by_the_section_5_3_time_constant():
    """Section 5.3: 'a time lag on the order of one second to a throttle step command'."""
    e = emulator()
    tau = CFG.thrust_time_constant
    assert tau == 1.0
    v, h = 190.0 * KT, 0.0
    sp = surface_commands(throttle=66.3 * DEG)
    e.reset(sp)
    t0 = e.step(DT, sp, beat(1), sp, 0.0, 0.0, airspeed=v, altitude=h).thrust
    cmd = surface_commands(throttle=90.0 * DEG)
    thrust = [e.step(DT, cmd, beat(k + 2), sp, 0.0, 0.0, airspeed=v, altitude=h).thrust for k in range(300)]
    lever = (90.0 - 66.3) * DEG
    lever_time = lever / float(CFG.drive["throttle"].rate_limit)  # the lever itself is rate limited
    t_final = float(eq_3_21(90.0 * DEG, v, h))
    for k in (50, 100, 124, 200):
        t = (k + 1) * DT  # thrust[k] is at the end of frame k + 1 of the step
        # closed form: a lever ramp of duration T_r through the lag tau, then held
        expected = 1.0 - (tau / lever_time) * (math.exp(-(t - lever_time) / tau) - math.exp(-t / tau))
        assert (thrust[k] - t0) / (t_final - t0) == pytest.approx(expected, abs=0.008), k
    assert (t_final - t0) / LBF == pytest.approx(4800.0, rel=0.01)  # Section 4.4.1: Delta T_max = 4800 lb


def test_default_thrust_is_the_physics_core_eq_3_21():
    pytest.importorskip("tifs_vss.core.physics.aircraft")
    fn = servo.tifs_thrust()
    for throttle, v, h in [(66.3, 190.0, 0.0), (90.0, 135.0, 10000.0), (34.0, 200.0, 5000.0)]:
        got = fn(throttle * DEG, v * KT, h * FT)
        assert got == pytest.approx(float(eq_3_21(throttle * DEG, v * KT, h * FT)), rel=1e-12)


def test_ensemble_members_equal_single_runs():
    """Vectorized over a leading ensemble dimension: each member is exactly its own single run."""
    n = 3
    ens = servo.ServoEmulator(thrust=eq_3_21, batch_shape=(n,))
    ens.reset(surface_commands())
    ens.set_failure("rudder", servo.FAILURE_STUCK, members=1)
    singles = [emulator() for _ in range(n)]
    singles[1].set_failure("rudder", servo.FAILURE_STUCK)
    amp = np.array([2.0, 5.0, 9.0]) * DEG
    for k in range(120):
        u = amp * math.sin(0.1 * k)
        cmd = surface_commands(frame=k, elevator=u, rudder=-u, direct_lift_flap=3 * u)
        e_out = ens.step(DT, cmd, beat(k + 1), surface_commands(frame=k), Q_190KT, ALPHA_TRIM)
        for i, s in enumerate(singles):
            c = surface_commands(frame=k, elevator=float(u[i]), rudder=float(-u[i]), direct_lift_flap=float(3 * u[i]))
            o = s.step(DT, c, beat(k + 1), surface_commands(frame=k), Q_190KT, ALPHA_TRIM)
            for ch in ("elevator", "rudder", "direct_lift_flap"):
                assert getattr(e_out, ch).position[i] == pytest.approx(getattr(o, ch).position, abs=1e-14)
                assert getattr(e_out, ch).hinge_moment[i] == pytest.approx(getattr(o, ch).hinge_moment, abs=1e-9)
    assert e_out.rudder.failure.tolist() == [0, servo.FAILURE_STUCK, 0]


def test_bad_arguments_are_clear_errors():
    e = emulator()
    with pytest.raises(ValueError, match="dt must be positive"):
        e.step(0.0, None, None, surface_commands(), 0.0, 0.0)
    with pytest.raises(ValueError, match="unknown servo channel"):
        e.set_failure("flaps", servo.FAILURE_STUCK)
    with pytest.raises(ValueError, match="no trim tab"):
        e.retrim("gear")


def test_retrim_moves_the_elevator_zero_hinge_moment_position():
    e = emulator()
    cmd = surface_commands(elevator=-4.0 * DEG)
    for k in range(200):
        out = e.step(DT, cmd, beat(k + 1), cmd, Q_190KT, ALPHA_TRIM)
    assert abs(out.elevator.hinge_moment) > 0.5 * float(CFG.hydraulic["elevator"].hinge_moment_limit)
    e.retrim("elevator")
    out = e.step(DT, cmd, beat(300), cmd, Q_190KT, ALPHA_TRIM)
    assert abs(out.elevator.hinge_moment) < 1.0
