"""tifs_vss.core.sim.scenario: the scenario schema, the input shapes and the player.

The shipped scenarios are the inputs of Figures 5.1 to 5.7 at the Section 5.3 flight condition
(V_ind = 135 kt, h_p = 10,000 ft, delta_F = 30 deg, delta_z = 17 deg, gamma = 0). Each shape is checked
against its closed form.
"""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from tifs_vss.core.contract import signals, units
from tifs_vss.core.contract.config import ConfigError
from tifs_vss.core.sim import scenario

FIGURES = {  # Section 5.3, the table of inputs: figure -> (scenario, channel, shape, source)
    "5-1": ("elevator_step", "auto.elevator", "step"),
    "5-2": ("elevator_doublet", "pilot.column_force", "doublet"),
    "5-3": ("throttle_step", "auto.throttle", "step"),
    "5-4": ("aileron_step", "auto.aileron", "step"),
    "5-5": ("rudder_doublet_flight_1", "pilot.pedal_force", "doublet"),
    "5-6": ("rudder_doublet_flight_2", "pilot.pedal_force", "doublet"),
}


APPROACH = "landing_approach"  # Section 3.3's emergency approach, not a Section 5.3 flight


@pytest.mark.parametrize("name", [n for n in scenario.names() if n != APPROACH])
def test_every_shipped_scenario_loads_at_the_section_5_3_condition(name):
    sc = scenario.load(name)
    assert sc.model == "bomber_table_3_1" and sc.model_file.exists()  # Table 3.1 bomber
    c = sc.flight_condition()  # Section 5.3: 135 KIAS, 10,000 ft, delta_F 30 deg, delta_z 17 deg, gamma 0
    assert c.airspeed == pytest.approx(135.0 * units.KT) and c.airspeed_kind == "ias"
    assert c.altitude == pytest.approx(10_000.0 * units.FT)
    assert c.configuration["fowler_flap"] == pytest.approx(math.radians(30.0))
    assert c.fixed["direct_lift_flap"] == pytest.approx(math.radians(17.0))
    assert c.gamma == 0.0
    assert sc.frame_rate == 100.0 and sc.dt == 0.01  # Section VIII: 100 samples/s
    assert 0 < sc.engage_frame < sc.n_frames
    assert all(sig.start >= sc.engage_time for sig in sc.inputs if sig.shape != "table")


def test_the_landing_approach_flies_at_the_section_3_3_glide_slope():
    sc = scenario.load(APPROACH)
    assert sc.model == "bomber_table_3_1"
    c = sc.flight_condition()  # Section 3.3.2: 190 kt, 3-deg glide slope, gear down, delta_F 0; delta_z 9 deg (4.4.1)
    assert c.airspeed == pytest.approx(190.0 * units.KT) and c.airspeed_kind == "eas" and c.altitude == 0.0
    assert c.gamma == pytest.approx(math.radians(-3.0)) and c.configuration["fowler_flap"] == 0.0
    assert c.fixed["direct_lift_flap"] == pytest.approx(math.radians(9.0))
    assert sc.gust.natural_turbulence and sc.gust.model_source == "measured"
    assert sc.frame_rate == 100.0 and 0 < sc.engage_frame < sc.n_frames


@pytest.mark.parametrize("figure", sorted(FIGURES))
def test_figure_inputs_have_the_reported_kind_and_source(figure):
    name, channel, shape = FIGURES[figure]
    sc = scenario.load(name)
    assert [(s.channel, s.shape) for s in sc.inputs] == [(channel, shape)]
    assert f"Figure {figure.replace('-', '.')}" in sc.source
    # "Automatic" inputs go into the model computer (auto.*), "Evaluation pilot" ones are forces (pilot.*)


def test_the_two_rudder_doublet_flights_fly_the_same_input_through_different_air():
    a, b = scenario.load("rudder_doublet_flight_1"), scenario.load("rudder_doublet_flight_2")
    assert a.inputs == b.inputs and a.seed != b.seed
    assert a.gust.natural_turbulence and b.gust.natural_turbulence


def test_maneuvering_flight_is_evaluation_pilot_input_on_all_three_axes():
    sc = scenario.load("maneuvering")  # Figure 5.7
    assert {s.channel for s in sc.inputs} == {"pilot.wheel_force", "pilot.column_force", "pilot.pedal_force"}


# ---------------------------------------------------------------------------------------------------------
# Shapes against closed forms
# ---------------------------------------------------------------------------------------------------------
def _sig(**kw):
    return scenario.InputSignal(channel="auto.elevator", **kw)


T = np.arange(0, 1001) * 0.01  # t_k = k dt, as the frames see it


def test_step_and_pulse():
    step = _sig(shape="step", start=3.0, amplitude=2.0).value(T)
    assert step[299] == 0.0 and step[300] == 2.0 and step[-1] == 2.0  # frame 300 is t = 3.00 s
    pulse = _sig(shape="pulse", start=1.0, width=0.5, amplitude=-1.0).value(T)
    assert np.count_nonzero(pulse) == 50 and pulse[100] == -1.0 and pulse[150] == 0.0


def test_doublet_has_zero_net_area():
    d = _sig(shape="doublet", start=2.0, width=1.0, amplitude=3.0).value(T)
    assert d[199] == 0.0 and d[200] == 3.0 and d[299] == 3.0 and d[300] == -3.0 and d[399] == -3.0 and d[400] == 0
    assert d.sum() == 0.0


def test_ramp_rises_linearly_then_holds():
    r = _sig(shape="ramp", start=1.0, duration=2.0, amplitude=4.0).value(T)
    np.testing.assert_allclose(r[100:301], 4.0 * (T[100:301] - 1.0) / 2.0, atol=1e-12)
    assert r[99] == 0.0 and r[-1] == 4.0


def test_sine_and_linear_and_logarithmic_sweeps():
    s = _sig(shape="sine", start=1.0, amplitude=2.0, frequency=0.5, phase=0.0, duration=4.0).value(T)
    np.testing.assert_allclose(s[100:500], 2.0 * np.sin(np.pi * (T[100:500] - 1.0)), atol=1e-12)
    assert s[500] == 0.0
    lin = _sig(shape="sweep", start=0.0, duration=10.0, amplitude=1.0, f_start=0.1, f_end=2.0, law="linear")
    phase = lin._sweep_phase(T)
    f_inst = np.gradient(phase, T) / (2 * np.pi)  # instantaneous frequency f0 + (f1 - f0) t / T
    np.testing.assert_allclose(f_inst[1:-1], 0.1 + 1.9 * T[1:-1] / 10.0, rtol=1e-3)
    log = _sig(shape="sweep", start=0.0, duration=10.0, amplitude=1.0, f_start=0.1, f_end=2.0, law="logarithmic")
    f_log = np.gradient(log._sweep_phase(T), T) / (2 * np.pi)  # f0 (f1/f0)^(t/T)
    np.testing.assert_allclose(f_log[1:-1], 0.1 * 20.0 ** (T[1:-1] / 10.0), rtol=2e-3)


def test_3211_widths_and_signs():
    v = _sig(shape="3211", start=1.0, width=0.5, amplitude=2.0).value(T)
    # +A for 3w, -A for 2w, +A for w, -A for w: 150, 100, 50, 50 frames
    assert list(v[100:250]) == [2.0] * 150 and list(v[250:350]) == [-2.0] * 100
    assert list(v[350:400]) == [2.0] * 50 and list(v[400:450]) == [-2.0] * 50 and v[450] == 0.0 and v[99] == 0.0
    assert v.sum() * 0.01 == pytest.approx(2.0 * 0.5)  # net area A w


def test_table_linear_and_hold():
    lin = _sig(shape="table", times=(1.0, 2.0, 4.0), values=(0.0, 2.0, -2.0), interpolation="linear")
    assert lin.value(0.0) == 0.0 and lin.value(1.5) == pytest.approx(1.0) and lin.value(3.0) == pytest.approx(0.0)
    assert lin.value(9.0) == -2.0
    hold = _sig(shape="table", times=(1.0, 2.0, 4.0), values=(5.0, 2.0, -2.0), interpolation="hold")
    assert list(hold.value([0.5, 1.0, 1.99, 2.0, 3.9, 4.0, 8.0])) == [5.0, 5.0, 5.0, 2.0, 2.0, -2.0, -2.0]


# ---------------------------------------------------------------------------------------------------------
# The player
# ---------------------------------------------------------------------------------------------------------
def test_player_adds_inputs_to_the_base_records_frame_by_frame():
    sc = scenario.load("elevator_doublet")
    trim = signals.SurfaceCommands(elevator=math.radians(-2.0), throttle=math.radians(50.0), source="safety_pilot")
    player = scenario.InputPlayer(sc, base={"safety_pilot": trim})
    r = player.frame(350)
    assert set(r) == {"pilot", "auto", "safety_pilot"}
    assert r["pilot"].frame == 350 and r["pilot"].stamp == pytest.approx(3.5)
    assert r["pilot"].column_force == pytest.approx(15.0 * units.LBF)  # first half: pull
    assert player.frame(450)["pilot"].column_force == pytest.approx(-15.0 * units.LBF)
    assert math.isnan(r["pilot"].throttle_lever)  # NaN: the feel system holds the throttle
    assert r["auto"].elevator == 0.0 and r["safety_pilot"].elevator == trim.elevator
    assert r["pilot"].source == "scenario:elevator_doublet"
    assert trim.elevator == math.radians(-2.0)  # the caller's record is never modified


def test_player_arrays_equal_the_frames():
    sc = scenario.load("maneuvering")
    player = scenario.InputPlayer(sc)
    t = sc.times()
    arr = player.arrays("pilot", t)
    frames = [player.frame(k)["pilot"] for k in range(0, sc.n_frames, 37)]
    for f in frames:
        for name, values in arr.items():
            assert getattr(f, name) == values[f.frame]


def test_inputs_on_one_channel_add_up(tmp_path):
    text = _minimal() + textwrap.dedent(
        """
        inputs:
          - {channel: pilot.wheel_force, shape: step, start: {value: 1, unit: s}, amplitude: {value: 10, unit: N}}
          - {channel: pilot.wheel_force, shape: step, start: {value: 2, unit: s}, amplitude: {value: 5, unit: N}}
        """
    )
    sc = scenario.load(_write(tmp_path, "two", text))
    assert list(sc.channel_values([0.5, 1.5, 2.5])["pilot.wheel_force"]) == [0.0, 10.0, 15.0]


# ---------------------------------------------------------------------------------------------------------
# Bad files fail with one line naming file, key, value and what was expected
# ---------------------------------------------------------------------------------------------------------
def _minimal(name="x"):
    return textwrap.dedent(
        f"""\
        name: {name}
        model: bomber_table_3_1
        condition: section_5_3
        duration: {{value: 10, unit: s}}
        frame_rate: {{value: 100, unit: Hz}}
        seed: 1
        engage_time: {{value: 1, unit: s}}
        """
    )


def _write(tmp_path, name, text):
    p = tmp_path / f"{name}.yaml"
    p.write_text(text.replace("name: x", f"name: {name}"))
    return p


@pytest.mark.parametrize(
    "extra, key, expected",
    [
        (
            "inputs: [{channel: auto.elevator, shape: step, start: {value: 1, unit: s}, "
            "amplitude: {value: 1, unit: lb}}]",
            "inputs[0].amplitude",
            "a angle unit",
        ),
        ("inputs: [{channel: auto.column_force, shape: step}]", "inputs[0].channel", "a field of ModelControls"),
        ("inputs: [{channel: cockpit.elevator, shape: step}]", "inputs[0].channel", "<prefix>.<field>"),
        ("inputs: [{channel: auto.elevator, shape: square}]", "inputs[0].shape", "one of"),
        (
            "inputs: [{channel: auto.elevator, shape: step, start: {value: 1, unit: s}, "
            "amplitude: {value: 1, unit: deg}, width: {value: 1, unit: s}}]",
            "inputs[0].width",
            "no such key",
        ),
        (
            "inputs: [{channel: auto.elevator, shape: sweep, start: {value: 0, unit: s}, amplitude: {value: 1, "
            "unit: deg}, duration: {value: 5, unit: s}, f_start: {value: 1, unit: Hz}, f_end: {value: 60, unit: Hz}}]",
            "inputs[0].f_end",
            "Nyquist",
        ),
        ("gust: {model_source: taped}", "gust.model_source", "one of ['measured', 'canned', 'none']"),
        ("colour: blue", "colour", "no such key"),
    ],
)
def test_bad_scenarios_raise_a_one_line_config_error(tmp_path, extra, key, expected):
    p = _write(tmp_path, "bad", _minimal() + extra + "\n")
    with pytest.raises(ConfigError) as err:
        scenario.load(p)
    assert err.value.key == key and expected in str(err.value) and str(p) in str(err.value)
    assert "\n" not in str(err.value)


def test_model_and_condition_must_name_existing_files(tmp_path):
    bad = _minimal("m").replace("condition: section_5_3", "condition: section_9_9")
    with pytest.raises(ConfigError, match="a file in config/conditions") as err:
        scenario.load(_write(tmp_path, "m", bad))
    assert err.value.key == "condition"
    bad = _minimal("m").replace("model: bomber_table_3_1", "model: zeppelin")
    with pytest.raises(ConfigError, match="a file in config/models"):
        scenario.load(_write(tmp_path, "m", bad))


def test_name_must_match_the_file_and_engage_must_come_before_the_end(tmp_path):
    p = tmp_path / "other.yaml"
    p.write_text(_minimal("x"))
    with pytest.raises(ConfigError, match="the file name 'other'"):
        scenario.load(p)
    late = _minimal("late").replace("engage_time: {value: 1, unit: s}", "engage_time: {value: 12, unit: s}")
    with pytest.raises(ConfigError, match="before the end of the run"):
        scenario.load(_write(tmp_path, "late", late))
    with pytest.raises(ConfigError, match="a scenario name"):
        scenario.load("no_such_scenario")
