"""Evaluation-cockpit feel system against Section VII of AFFDL-TR-72-39: the static force-feel elements
(gradient, breakout, hysteresis, split hysteresis, deadband) against their closed forms, the second-order
dynamics against the closed-form step response, the ranges of Table 7.1, the trim rates of Table 7.2 and the
proportional trim of Table 7.3, bobweight, scheduled gradient and boosted-control emulation."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import integrate, optimize

from tifs_vss.core.blocks import feel
from tifs_vss.core.contract import signals, units
from tifs_vss.core.contract.config import ConfigError
from tifs_vss.core.contract.units import DEG, G0, IN, LBF, PSF

DT = 0.01
CONFIG_FILE = Path(feel.__file__).parents[3] / "config" / "feel.yaml"


def axis(**kw):
    """A column axis in SI with everything off unless given (omega_n = 0: no dynamics, to see the statics)."""
    base = dict(
        name="column",
        gradient=10.0 * LBF / IN,
        breakout=0.0,
        hysteresis=0.0,
        split_hysteresis=0.0,
        deadband=0.0,
        natural_frequency=0.0,
        damping_ratio=0.7,
        max_force=100.0 * LBF,
        max_displacement=5.0 * IN,
        gearing_from_force=False,
        gearing=2.0 * DEG / IN,
    )
    base.update(kw)
    return feel.FeelAxis(feel.FeelAxisParams(**base))


def sweep(a, forces_lb, **kw):
    return np.array([a.step(DT, f * LBF, **kw)["position"] for f in forces_lb]) / IN


# --- statics --------------------------------------------------------------------------------------------
def test_force_gradient():
    """Item 1: linear force vs position gradient, x = F/K."""
    x = sweep(axis(), [0, 10, 25, -40])
    np.testing.assert_allclose(x, [0.0, 1.0, 2.5, -4.0], atol=1e-12)


def test_breakout_force():
    """Item 2: no motion below the breakout, then the gradient from the breakout on."""
    x = sweep(axis(breakout=5 * LBF), [3, 4.99, 5.0, 15, -3, -25])
    np.testing.assert_allclose(x, [0, 0, 0, 1.0, 0, -2.0], atol=1e-12)


def test_hysteresis_band_is_two_h_wide():
    """Item 3: a friction band of +-H: moving out x = (F - H)/K, back x = (F + H)/K, in between it stays."""
    h = 2.0
    a = axis(hysteresis=h * LBF)
    up = sweep(a, np.arange(0.0, 30.01, 1.0))
    down = sweep(a, np.arange(30.0, -30.01, -1.0))
    np.testing.assert_allclose(up[np.arange(0, 31) > h], (np.arange(0, 31)[np.arange(0, 31) > h] - h) / 10.0)
    forces_down = np.arange(30.0, -30.01, -1.0)
    moving = forces_down < 30.0 - 2 * h
    np.testing.assert_allclose(down[moving], (forces_down[moving] + h) / 10.0)
    assert np.all(down[~moving] == pytest.approx(up[-1]))  # held while the force falls by less than 2H
    assert sweep(a, [0.0])[-1] == pytest.approx(-h / 10.0)  # released after a push: off centre by H/K
    b = axis(hysteresis=h * LBF)
    assert sweep(b, [30.0, 0.0])[-1] == pytest.approx(h / 10.0)  # and after a pull on the other side


def test_split_hysteresis_closes_at_neutral():
    """Item 4, 'a combination of breakout force and hysteresis': S to move out of neutral, a band of S on the
    way back, and the control recentres when released (unlike plain hysteresis)."""
    s = 4.0
    a = axis(split_hysteresis=s * LBF)
    assert sweep(a, [3.9])[-1] == 0.0
    assert sweep(a, [24.0])[-1] == pytest.approx((24.0 - s) / 10.0)
    assert sweep(a, [22.0])[-1] == pytest.approx((24.0 - s) / 10.0)  # inside the band: held
    assert sweep(a, [15.0])[-1] == pytest.approx(15.0 / 10.0)  # returning on the gradient line
    assert sweep(a, [0.0])[-1] == 0.0
    assert sweep(a, [-10.0])[-1] == pytest.approx(-(10.0 - s) / 10.0)


def test_deadband_is_free_play():
    """Item 5: +-D of displacement with no force; beyond it the gradient."""
    d = 0.5 * IN
    a = axis(deadband=d)
    assert sweep(a, [0.0])[-1] == 0.0
    assert sweep(a, [10.0])[-1] == pytest.approx(0.5 + 1.0)
    assert sweep(a, [0.0])[-1] == pytest.approx(0.5)  # released inside the free play: it stays
    assert sweep(a, [-20.0])[-1] == pytest.approx(-0.5 - 2.0)


def test_maximum_force_and_displacement_saturate():
    a = axis()
    out = a.step(DT, 150.0 * LBF)
    assert out["force"] == pytest.approx(100.0 * LBF) and out["saturated"]
    assert out["position"] == pytest.approx(5.0 * IN)  # 100 lb at 10 lb/in: the 5 in stop as well
    a = axis(gradient=15.0 * LBF / IN)
    out = a.step(DT, 90.0 * LBF)
    assert out["position"] == pytest.approx(5.0 * IN) and out["saturated"]


# --- dynamics -------------------------------------------------------------------------------------------
def _step_response(wn, zeta, n=200):
    a = axis(natural_frequency=wn, damping_ratio=zeta)
    return np.array([a.step(DT, 20.0 * LBF)["position"] for _ in range(n)]) / (2.0 * IN)


@pytest.mark.parametrize("wn, zeta", [(10.0, 0.3), (25.0, 0.7), (50.0, 0.1), (5.0, 1.5)])
def test_second_order_step_response_matches_the_closed_form(wn, zeta):
    """'The feel system position is related to the force command by a second-order transfer function' with
    the commanded position ramped over one frame: y(t) = (r(t) - r(t - T))/T, r the ramp response."""

    def s(t):
        if t <= 0:
            return 0.0
        if zeta < 1:
            wd = wn * math.sqrt(1 - zeta**2)
            return 1 - math.exp(-zeta * wn * t) * (math.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * math.sin(wd * t))
        r1, r2 = -wn * (zeta - math.sqrt(zeta**2 - 1)), -wn * (zeta + math.sqrt(zeta**2 - 1))
        return 1 + (r2 * math.exp(r1 * t) - r1 * math.exp(r2 * t)) / (r1 - r2)

    y = _step_response(wn, zeta)
    for k in range(len(y)):
        t = (k + 1) * DT
        expected = integrate.quad(s, t - DT, t, epsabs=1e-13)[0] / DT
        assert y[k] == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("wn, zeta", [(8.0, 0.2), (20.0, 0.5), (40.0, 0.3)])
def test_natural_frequency_and_damping_recovered_from_a_step_response(wn, zeta):
    """Table 7.1 'natural frequency' and 'damping ratio': fit exp(sigma t)(a cos wd t + b sin wd t) to the
    step response after the command has settled and compare omega_n, zeta with the setting."""
    y = _step_response(wn, zeta, n=300)
    t = (np.arange(len(y)) + 1) * DT
    m = t > 2 * DT

    def model(t, sigma, wd, a, b):
        return 1.0 + np.exp(sigma * t) * (a * np.cos(wd * t) + b * np.sin(wd * t))

    wd0 = wn * math.sqrt(1 - zeta**2)
    (sigma, wd, _, _), _ = optimize.curve_fit(model, t[m], y[m], p0=[-zeta * wn * 0.9, wd0 * 1.1, -1.0, 0.0])
    wn_fit = math.hypot(sigma, wd)
    assert wn_fit == pytest.approx(wn, rel=1e-4)
    assert -sigma / wn_fit == pytest.approx(zeta, rel=1e-4)


# --- the configuration: Table 7.1, 7.2, 7.3 -------------------------------------------------------------
def _write(tmp_path, edit, widen=True):
    data = yaml.safe_load(CONFIG_FILE.read_text())
    edit(data)
    if widen:  # take the file's own min/max away: the code must still enforce the tables
        for ax in feel.AXES:
            for v in data[ax].values():
                if isinstance(v, dict):
                    v.pop("min", None), v.pop("max", None)
                    for w in v.values():
                        if isinstance(w, dict):
                            w.pop("min", None), w.pop("max", None)
    p = tmp_path / "feel.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_shipped_config_loads_and_is_inside_the_tables():
    cfg = feel.load_config()
    col = cfg.axes["column"]
    assert col.gradient == pytest.approx(20.0 * LBF / IN) and col.max_displacement == pytest.approx(5.0 * IN)


RANGE_CASES = [
    (ax, name, hi * (1.05 if hi > 0 else 1) + (0.01 if hi == 0 else 0), unit)
    for ax, rows in feel.TABLE_7_1.items()
    for name, (lo, hi, unit) in rows.items()
] + [
    (ax, name, lo * 0.9, unit) for ax, rows in feel.TABLE_7_1.items() for name, (lo, hi, unit) in rows.items() if lo > 0
]


@pytest.mark.parametrize("ax, name, value, unit", RANGE_CASES)
def test_every_table_7_1_range_is_enforced(tmp_path, ax, name, value, unit):
    def edit(d):
        if name.startswith("gearing_"):
            d[ax]["gearing"][name.split("_", 1)[1]] = {"value": value, "unit": unit}
        else:
            d[ax][name] = {"value": value, "unit": unit}

    key = f"{ax}.gearing.{name.split('_', 1)[1]}" if name.startswith("gearing_") else f"{ax}.{name}"
    with pytest.raises(ConfigError, match=rf"{key}: got .* expected a value in \["):
        feel.load_config(_write(tmp_path, edit))


def test_a_value_in_other_units_is_converted_before_the_check(tmp_path):
    def edit(d):
        d["column"]["gradient"] = {"value": 500.0 * LBF / IN * 1.01, "unit": "N/m"}

    with pytest.raises(ConfigError, match="column.gradient"):
        feel.load_config(_write(tmp_path, edit))

    def fine(d):
        d["column"]["max_displacement"] = {"value": 0.1, "unit": "m"}  # 3.94 in

    assert feel.load_config(_write(tmp_path, fine)).axes["column"].max_displacement == pytest.approx(0.1)


TRIM_CASES = [(ax, inj) for ax in feel.AXES for inj in feel.INJECTIONS]
SWITCH = {"column": "pitch_trim", "wheel": "roll_trim", "pedals": "yaw_trim"}


def _set_trim(d, ax, mode, injection, rate_factor=1.0, authority_factor=1.0):
    """Trim of ``ax`` at the Table 7.2 rate and Table 7.3 authority of ``injection``, times the factors."""
    rate, runit = feel.TABLE_7_2[ax][injection]
    auth, aunit = feel.TABLE_7_3[ax][injection]
    d[ax]["trim"] = {
        "mode": mode,
        "injection": injection,
        "rate": {"value": rate * rate_factor, "unit": runit},
        "authority": {"value": auth * authority_factor, "unit": aunit},
    }


@pytest.mark.parametrize("ax, injection", TRIM_CASES)
def test_trim_rates_of_table_7_2(tmp_path, ax, injection):
    """Table 7.2 maximum trim rates: accepted at the maximum, rejected beyond; full switch for 1 s moves the
    trim by exactly the rate."""
    rate, runit = feel.TABLE_7_2[ax][injection]

    def edit(d, r=1.0):
        _set_trim(d, ax, "rate", injection, rate_factor=r)

    fs = feel.FeelSystem(feel.load_config(_write(tmp_path, edit)))
    switch = SWITCH[ax]
    for k in range(100):
        cockpit, _ = fs.step(
            DT, signals.PilotForces(frame=k, column_force=0.0, wheel_force=0.0, pedal_force=0.0, **{switch: 1.0})
        )
    trim = getattr(cockpit, f"{feel.PREFIX[ax]}_trim")
    assert trim == pytest.approx(units.to_si(rate, runit) * 1.0, rel=1e-9)
    with pytest.raises(ConfigError, match=rf"{ax}\.trim\.rate"):
        feel.load_config(_write(tmp_path, lambda d: edit(d, 1.05)))


@pytest.mark.parametrize("ax, injection", TRIM_CASES)
def test_proportional_trim_of_table_7_3(tmp_path, ax, injection):
    """Table 7.3 maximum proportional trim: switch +-1 gives +-authority at once; beyond the table rejected."""
    auth, aunit = feel.TABLE_7_3[ax][injection]

    def edit(d, a=1.0):
        _set_trim(d, ax, "proportional", injection, authority_factor=a)

    fs = feel.FeelSystem(feel.load_config(_write(tmp_path, edit)))
    switch = SWITCH[ax]
    for value in (1.0, -0.5, 3.0):
        cockpit, _ = fs.step(
            DT, signals.PilotForces(frame=0, column_force=0.0, wheel_force=0.0, pedal_force=0.0, **{switch: value})
        )
        expected = max(-1.0, min(1.0, value)) * units.to_si(auth, aunit)
        assert getattr(cockpit, f"{feel.PREFIX[ax]}_trim") == pytest.approx(expected, rel=1e-12)
    with pytest.raises(ConfigError, match=rf"{ax}\.trim\.authority"):
        feel.load_config(_write(tmp_path, lambda d: edit(d, 1.05)))


def test_trim_injection_points():
    """Section VII: trim into the position loop moves the control, into the force loop acts like a force,
    into the surface moves only the model control (the movable stabilizer)."""
    K = 10.0 * LBF / IN
    G = 2.0 * DEG / IN
    for inj, check in (
        (0, lambda o: (o["position"] == pytest.approx(1.0 * IN), o["model_control"] == pytest.approx(-G * IN))),
        (1, lambda o: (o["position"] == pytest.approx(1.0 * IN), o["model_control"] == pytest.approx(-G * IN))),
        (2, lambda o: (o["position"] == 0.0, o["model_control"] == pytest.approx(-1.0 * DEG))),
    ):
        authority = (1.0 * IN, 10.0 * LBF, 1.0 * DEG)[inj]
        a = axis(trim_proportional=True, trim_injection=inj, trim_authority=authority)
        assert K * IN == pytest.approx(10.0 * LBF)
        assert all(check(a.step(DT, 0.0, trim_switch=1.0)))


# --- further features -----------------------------------------------------------------------------------
def test_bobweight_normal_and_pitch_acceleration():
    """Item 7: bobweight W_bw per g of load-factor increment, plus W_bw l q_dot/g0 ahead of the c.g."""
    cfg = feel.load_config()
    w, arm = 8.0 * LBF, 30.0 * 0.3048
    col = dataclasses.replace(
        cfg.axes["column"],
        bobweight_force_per_g=w,
        bobweight_arm=arm,
        breakout=0.0,
        hysteresis=0.0,
        natural_frequency=0.0,
        boost=False,
    )
    fs = feel.FeelSystem(dataclasses.replace(cfg, axes={**cfg.axes, "column": col}))
    model = signals.AircraftState(n_z=-2.0, q_dot=0.0)  # a 2 g pull: Delta n = 1
    cockpit, _ = fs.step(DT, signals.PilotForces(column_force=0.0, wheel_force=0.0, pedal_force=0.0), model)
    assert cockpit.column_position == pytest.approx(-w / col.gradient)
    model = signals.AircraftState(n_z=-1.0, q_dot=0.2)
    cockpit, _ = fs.step(DT, signals.PilotForces(column_force=0.0, wheel_force=0.0, pedal_force=0.0), model)
    assert cockpit.column_position == pytest.approx(-w * arm * 0.2 / G0 / col.gradient)


def test_force_gradient_scheduled_on_dynamic_pressure(tmp_path):
    """Item 8: the gradient as a nonlinear function of a chosen signal, here the model's q-bar."""

    def edit(d):
        d["column"]["gradient_schedule"] = {
            "signal": "dynamic_pressure",
            "breakpoints": {"value": [50.0, 100.0, 200.0], "unit": "psf"},
            "factors": {"value": [0.5, 1.0, 3.0], "unit": "1"},
        }
        d["column"]["breakout"]["value"] = 0.0
        d["column"]["hysteresis"]["value"] = 0.0
        d["column"]["natural_frequency"]["value"] = 0.0

    fs = feel.FeelSystem(feel.load_config(_write(tmp_path, edit, widen=False)))
    k0 = 20.0 * LBF / IN
    for q_psf, factor in ((25.0, 0.5), (75.0, 0.75), (150.0, 2.0), (400.0, 3.0)):
        model = signals.AircraftState(dynamic_pressure=q_psf * PSF, n_z=-1.0, q_dot=0.0)
        fs.reset()
        cockpit, _ = fs.step(DT, signals.PilotForces(column_force=30.0 * LBF, wheel_force=0.0, pedal_force=0.0), model)
        assert cockpit.column_position == pytest.approx(30.0 * LBF / (k0 * factor)), q_psf

    def too_steep(d):
        edit(d)
        d["column"]["gradient_schedule"]["factors"]["value"] = [0.5, 1.0, 30.0]  # 600 lb/in > Table 7.1

    with pytest.raises(ConfigError, match="gradient_schedule.factors"):
        feel.load_config(_write(tmp_path, too_steep, widen=False))


def test_boosted_control_lag_and_rate_limit():
    """Section VII: 'a first-order lag with a rate limit can be provided to simulate a boosted control'."""
    tau, rate = 0.1, 20.0 * DEG
    a = axis(boost=True, boost_time_constant=tau, boost_rate_limit=rate)
    out = [a.step(DT, 5.0 * LBF)["model_control"] for _ in range(100)]  # 0.5 in -> -1 deg: below the rate limit
    final = -1.0 * DEG
    for k in (9, 29, 99):
        assert out[k] == pytest.approx(final * (1 - math.exp(-(k + 1) * DT / tau)), rel=1e-9)
    a = axis(boost=True, boost_time_constant=tau, boost_rate_limit=rate)
    out = np.array([a.step(DT, 50.0 * LBF)["model_control"] for _ in range(30)])  # -10 deg: rate limited
    np.testing.assert_allclose(np.diff(out[:20]), -rate * DT, rtol=1e-9)


def test_gearing_from_force_or_position_and_polarity():
    """'The command signal to the model computer can be derived from either control force or position';
    pull (column +), clockwise wheel, right pedal give negative elevator, aileron, rudder."""
    a = axis(breakout=2.0 * LBF)
    assert a.step(DT, 12.0 * LBF)["model_control"] == pytest.approx(-2.0 * DEG)  # 1 in at 2 deg/in
    a = axis(breakout=2.0 * LBF, gearing_from_force=True, gearing=0.1 * DEG / LBF)
    assert a.step(DT, 12.0 * LBF)["model_control"] == pytest.approx(-1.0 * DEG)  # (12 - 2) lb at .1 deg/lb
    fs = feel.FeelSystem()
    _, model = fs.step(DT, signals.PilotForces(column_force=30 * LBF, wheel_force=20 * LBF, pedal_force=60 * LBF))
    assert model.elevator < 0 and model.aileron < 0 and model.rudder < 0


def test_non_finite_force_propagates_for_that_frame_and_leaves_the_state():
    a = axis(natural_frequency=20.0)
    for _ in range(50):
        a.step(DT, 20.0 * LBF)
    before = a.position.copy()
    out = a.step(DT, math.nan)
    assert math.isnan(out["position"]) and math.isnan(out["model_control"])
    assert a.position == before
    assert math.isfinite(a.step(DT, 20.0 * LBF)["position"])


def test_feel_system_records_and_throttle_pass_through():
    fs = feel.FeelSystem()
    fs.reset(throttle_lever=60.0 * DEG, neutral={"elevator": -5.0 * DEG})
    pilot = signals.PilotForces(frame=7, stamp=0.07, column_force=0.0, wheel_force=0.0, pedal_force=0.0)
    cockpit, model = fs.step(DT, pilot)
    assert (cockpit.frame, model.frame, model.source) == (7, 7, "feel_system")
    assert model.throttle == pytest.approx(60.0 * DEG) and cockpit.throttle_lever == pytest.approx(60.0 * DEG)
    assert model.elevator == pytest.approx(-5.0 * DEG) and model.aileron == 0.0
    _, model = fs.step(DT, dataclasses.replace(pilot, throttle_lever=70.0 * DEG))
    assert model.throttle == pytest.approx(70.0 * DEG)


def test_ensemble_matches_single_runs():
    forces = np.array([0.0, 15.0, 40.0]) * LBF
    ens = feel.FeelSystem(batch_shape=(3,))
    singles = [feel.FeelSystem() for _ in range(3)]
    for k in range(80):
        f = forces * math.sin(0.05 * k)
        c_e, m_e = ens.step(DT, signals.PilotForces(frame=k, column_force=f, wheel_force=f / 4, pedal_force=2 * f))
        for i, s in enumerate(singles):
            c, m = s.step(
                DT,
                signals.PilotForces(
                    frame=k, column_force=float(f[i]), wheel_force=float(f[i] / 4), pedal_force=float(2 * f[i])
                ),
            )
            assert c_e.column_position[i] == pytest.approx(c.column_position, abs=1e-15)
            assert m_e.rudder[i] == pytest.approx(m.rudder, abs=1e-15)
