"""The TIFS plant block (core/blocks/airframe.py): frame protocol, servo and thrust inputs, gusts, sensors, faults."""

import math

import numpy as np
import pytest

from tifs_vss.core.blocks.airframe import Airframe
from tifs_vss.core.blocks.sensors import AirDataSensors
from tifs_vss.core.blocks.turbulence import TurbulenceSource
from tifs_vss.core.contract import signals
from tifs_vss.core.contract.units import DEG
from tifs_vss.core.physics.trim import load_condition, trim

DT = 0.01


@pytest.fixture(scope="module")
def trimmed():
    af = Airframe("tifs.yaml")
    return trim(af.aircraft, load_condition("conditions/section_3_3_190kt_sea_level.yaml"))


def _servo(positions, thrust=math.nan):
    rec = signals.ServoStates(thrust=thrust)
    for name, v in positions.items():
        getattr(rec, name).position = v
    return rec


def test_trim_holds_with_trim_surfaces(trimmed):
    af = Airframe()
    af.reset(trimmed)
    servo = _servo(trimmed.controls)
    for k in range(500):
        state, air = af.output(k, k * DT)
        af.step(DT, servo)
    assert state.frame == 499 and state.reference == signals.AircraftState.REFERENCE_TIFS_CG
    assert state.alpha == pytest.approx(trimmed.outputs["alpha"], abs=1e-8)
    assert state.n_z == pytest.approx(-math.cos(state.phi) * math.cos(state.theta), abs=1e-8)  # 1 g, body axes
    assert state.q == pytest.approx(0.0, abs=1e-9)
    assert state.north == pytest.approx(499 * DT * trimmed.outputs["airspeed"], rel=1e-6)
    # perfect sensors without a sensor block: vanes = total angles, pitot-static = ISA air data
    assert air.alpha_vane == state.alpha and air.true_airspeed == pytest.approx(state.airspeed)
    assert air.calibrated_airspeed == pytest.approx(state.equivalent_airspeed, rel=1e-3)  # sea level


def test_output_is_x_k_and_step_uses_servo_k(trimmed):
    af = Airframe()
    af.reset(trimmed)
    s0, _ = af.output(0, 0.0)
    pos = dict(trimmed.controls)
    pos["elevator"] -= 2 * DEG
    af.step(DT, _servo(pos))
    s1, _ = af.output(1, DT)
    assert s1.q > 0 and s0.q == 0.0  # the elevator of frame 0 moved the state of frame 1
    assert s1.q_dot > s0.q_dot  # and frame 1's derivatives use it (zero-order hold)


def test_thrust_input_from_the_servo_emulation(trimmed):
    af = Airframe()
    af.reset(trimmed)
    s0, _ = af.output(0, 0.0)
    extra = 2000.0
    af.step(DT, _servo(trimmed.controls, thrust=trimmed.thrust + extra))
    s1, _ = af.output(1, DT)
    assert s1.airspeed_dot == pytest.approx(extra * math.cos(trimmed.outputs["alpha"]) / af.aircraft.mass, rel=0.01)
    assert af.truth.thrust == pytest.approx(trimmed.thrust + extra)


def test_bad_servo_input_holds_and_counts(trimmed):
    af = Airframe()
    af.reset(trimmed)
    af.output(0, 0.0)
    pos = dict(trimmed.controls)
    pos["rudder"] = math.nan
    af.step(DT, _servo(pos))
    assert af.input_faults == 1 and af.controls["rudder"] == trimmed.controls["rudder"]
    assert af.last_faults == ["rudder"]
    af.step(DT, {"elevator": 0.0})  # a mapping missing channels: they hold, one fault per frame
    assert af.input_faults == 2 and af.controls["elevator"] == 0.0 and "thrust" not in af.last_faults
    af.step(DT, _servo(trimmed.controls, thrust=math.inf))  # a non-finite thrust: the static fit, counted
    assert af.input_faults == 3 and af.last_faults == ["thrust"] and af.thrust is None


def test_gust_enters_the_air_data_not_the_inertial_state(trimmed):
    af = Airframe()
    af.reset(trimmed)
    up = signals.GustEstimate(source=signals.GustEstimate.SOURCE_CANNED, u_g=0.0, v_g=0.0, w_g=-2.0)
    state, air = af.output(0, 0.0, gust=up)
    a0 = trimmed.outputs["alpha"]
    assert state.alpha > a0 + 0.015 and state.alpha_inertial == pytest.approx(a0)
    assert air.alpha_vane == state.alpha
    af.step(DT, _servo(trimmed.controls))  # the latched gust acts over the step: the airplane heaves up
    s1, _ = af.output(1, DT)
    assert s1.w < state.w


def test_with_real_sensors_and_natural_turbulence(trimmed):
    sensors = AirDataSensors.from_config(seed=[1, 43])
    turbulence = TurbulenceSource.from_config(
        "natural", overrides={"natural": {"enabled": {"value": True}}}, seed=[1, 44]
    )
    af = Airframe(sensors=sensors, turbulence=turbulence)
    af.reset(trimmed)
    servo = _servo(trimmed.controls)
    alphas = []
    for k in range(200):
        state, air = af.output(k, k * DT)
        alphas.append(state.alpha - state.alpha_inertial)
        assert math.isfinite(air.alpha_vane) and math.isfinite(air.static_pressure)
        af.step(DT, servo)
    assert np.std(alphas) > 1e-4  # the TIFS flies through the turbulence: total and inertial alpha differ
    assert af.truth.gust is not None


def test_divergence_is_flagged_not_raised(trimmed):
    af = Airframe()
    af.reset(trimmed)
    s0, _ = af.output(0, 0.0)
    climbing = signals.AircraftState(**{**signals.to_dict(s0), "altitude": 31999.0, "w": -150.0})
    af.reset(climbing, controls=trimmed.controls)  # leaves the ISA (32 km) within the step: NaN air data
    af.output(0, 0.0)
    af.step(DT, _servo(trimmed.controls))
    assert af.diverged
    state, _ = af.output(1, DT)
    assert math.isnan(state.alpha) and math.isnan(state.u) and state.frame == 1
    with pytest.raises(ValueError, match="dt"):
        af.step(0.0, _servo(trimmed.controls))
    with pytest.raises(RuntimeError, match="reset"):
        Airframe().output(0, 0.0)


def test_ensemble_from_records(trimmed):
    af = Airframe()
    af.reset(trimmed)
    s0, _ = af.output(0, 0.0)
    n = 4
    rec = signals.AircraftState(
        **{k: np.full(n, v) if isinstance(v, float) else v for k, v in signals.to_dict(s0).items()}
    )
    rec.q = np.array([0.0, 0.01, 0.02, 0.03])
    ens = Airframe()
    ens.reset(rec, controls={k: np.full(n, v) for k, v in trimmed.controls.items()}, thrust=np.full(n, trimmed.thrust))
    s, air = ens.output(0, 0.0)
    assert s.q.shape == (n,) and air.alpha_vane.shape == (n,)
    ens.step(DT, {k: np.full(n, v) for k, v in trimmed.controls.items()} | {"thrust": np.full(n, trimmed.thrust)})
    s1, _ = ens.output(1, DT)
    assert np.all(np.diff(s1.theta) > 0)
