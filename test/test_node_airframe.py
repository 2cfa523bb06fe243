"""The airframe node (the frame master) over DDS equals the Airframe block frame for frame: held at frame 0
until released, integrating x_p[k] -> x_p[k+1] with servo[k] (docs/architecture.md steps 0 and 8)."""

from __future__ import annotations

import math

import pytest
from node_harness import NodeUnderTest, same, trimmed_frame

from tifs_vss.core.blocks import airframe, sensors, turbulence
from tifs_vss.core.physics import aircraft, trim
from tifs_vss.core.sim import scenario

pytestmark = pytest.mark.ros


def _block(sc):
    nat = turbulence.TurbulenceSource.from_config(
        "natural", overrides=sc.turbulence_overrides("natural"), seed=[sc.seed, turbulence.BLOCK_ID_NATURAL_TURBULENCE]
    )
    sen = sensors.AirDataSensors.from_config(seed=sc.seed)
    tifs = aircraft.load_aircraft("tifs.yaml")
    block = airframe.Airframe(tifs, dt=0.01, sensors=sen, turbulence=nat)
    block.reset(trim.trim(tifs, sc.flight_condition()))
    return block


@pytest.mark.parametrize("name", ["elevator_step", "rudder_doublet_flight_1"])  # smooth air, and turbulence
def test_airframe_node_equals_the_block(name, ros_env):
    sc = scenario.load(name)
    block = _block(sc)
    node = NodeUnderTest("airframe", ["servo", "safety_pilot"], ["tifs", "air"], ros_env, {"scenario": name})
    n = 40
    try:
        node.bring_up()
        first = node.wait("tifs", 1)[0]
        expected_tifs, expected_air = [], []
        t0, a0 = block.output(0, 0.0)
        expected_tifs.append(t0)
        expected_air.append(a0)
        assert same(first, t0) == []
        ok, why = node.client.set_parameter("airframe", "hold_frame", n)
        assert ok, why
        for k in range(n):
            rec = trimmed_frame(k)
            servo = rec["servo"]
            servo.elevator.position += math.radians(1.0) * (k >= 10)  # a surface step: the plant responds
            node.send("safety_pilot", rec["cmd"])  # the safety pilot holds the trim
            node.send("servo", servo)
            block.step(0.01, servo)
            t, a = block.output(k + 1, (k + 1) * 0.01)
            expected_tifs.append(t)
            expected_air.append(a)
            node.wait_frame("tifs", k + 1)
            node.wait_frame("air", k + 1)
        got_t, got_a = node.received["tifs"], node.received["air"]
        by_frame = {g.frame: g for g in got_t}  # frame 0 may have been re-sent while held
        air_by_frame = {g.frame: g for g in got_a}
        for k in range(n + 1):
            assert same(by_frame[k], expected_tifs[k]) == [], k
            assert same(air_by_frame[k], expected_air[k]) == [], k
        assert by_frame[n].q != by_frame[5].q  # the elevator step moved the airplane
    finally:
        rc, out = node.stop()
    assert rc == 0, out
