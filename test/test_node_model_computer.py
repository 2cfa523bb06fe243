"""The model_computer node over DDS equals the ModelComputer block frame for frame: tracking the TIFS while
disengaged, initializing from it on the frame after vss says ENGAGED, then flying the model (Section 2.5)."""

from __future__ import annotations

import math

import pytest
from node_harness import NodeUnderTest, same, trimmed_frame

from tifs_vss.core.blocks import model_computer
from tifs_vss.core.contract import signals
from tifs_vss.core.physics import aircraft, trim
from tifs_vss.core.sim import scenario

pytestmark = pytest.mark.ros


def test_model_computer_node_equals_the_block(ros_env):
    sc = scenario.load("elevator_step")
    tifs = aircraft.load_aircraft("tifs.yaml")
    tifs_controls = dict(trim.trim(tifs, sc.flight_condition()).controls)
    block = model_computer.ModelComputer(str(sc.model_file), tifs=tifs, controls="incremental")
    node = NodeUnderTest(
        "model_computer",
        ["model_ctl", "auto", "vss", "tifs"],
        ["model", "model_tcg"],
        ros_env,
        {"scenario": "elevator_step"},
    )
    n, engage = 60, 10
    try:
        node.bring_up()
        for k in range(n):
            rec = trimmed_frame(k)
            ctl = signals.ModelControls(
                frame=k, stamp=k * 0.01, elevator=0.0, aileron=0.0, rudder=0.0, throttle=math.nan, source="feel_system"
            )
            auto = signals.ModelControls(
                frame=k,
                stamp=k * 0.01,
                elevator=math.radians(-1.0) * (k >= 30),
                aileron=0.0,
                rudder=0.0,
                throttle=0.0,
                flap=0.0,
            )
            if k > 0:
                vss = signals.VssStatus(frame=k - 1, stamp=(k - 1) * 0.01)
                vss.state = vss.STATE_ENGAGED if k - 1 >= engage else vss.STATE_DISENGAGED
                node.send("vss", vss)
            engaged = k - 1 >= engage
            node.send("tifs", rec["tifs"])
            node.send("auto", auto)
            node.send("model_ctl", ctl)
            exp = block.step(
                0.01,
                ctl,
                auto,
                None,
                frame=k,
                stamp=k * 0.01,
                engaged=engaged,
                tifs_state=rec["tifs"],
                tifs_controls=tifs_controls,
            )
            got = node.wait("model", k + 1)[k], node.wait("model_tcg", k + 1)[k]
            assert same(got[0], exp[0]) == [], k
            assert same(got[1], exp[1]) == [], k
        model = node.received["model"]
        assert model[-1].q != model[29].q  # the automatic elevator step pitches the model
    finally:
        rc, out = node.stop()
    assert rc == 0, out
