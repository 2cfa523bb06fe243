"""The feel_system node over DDS equals the FeelSystem block frame for frame (Section VII, Table 7.1)."""

from __future__ import annotations

import math

import pytest
from node_harness import NodeUnderTest, same

from tifs_vss.core.blocks import feel
from tifs_vss.core.contract import signals, units

pytestmark = pytest.mark.ros


def _pilot(k):
    # a column doublet of +-15 lb and a wheel step, over 60 frames at 100 Hz
    col = 15.0 * units.LBF * (1.0 if 10 <= k < 30 else -1.0 if 30 <= k < 50 else 0.0)
    return signals.PilotForces(
        frame=k,
        stamp=k * 0.01,
        column_force=col,
        wheel_force=5.0 * units.LBF * (k >= 20),
        pedal_force=0.0,
        throttle_lever=math.radians(45.0) if k == 5 else math.nan,
        pitch_trim=0.0,
        roll_trim=0.0,
        yaw_trim=0.0,
    )


def _model(k):
    # the model computer writes its own state in the model's axes (frame_id "model", core/blocks/model_computer.py)
    return signals.AircraftState(
        frame=k, stamp=k * 0.01, n_z=-1.0 - 0.01 * k, q_dot=0.002 * k, airspeed=97.0, frame_id="model"
    )


def test_feel_system_node_equals_the_block(ros_env):
    node = NodeUnderTest("feel_system", ["pilot", "model"], ["cockpit", "model_ctl"], ros_env)
    block = feel.FeelSystem(feel.load_config("feel.yaml"))
    n = 60
    try:
        node.bring_up()
        expected = []
        for k in range(n):
            if k > 0:
                node.send("model", _model(k - 1))  # the k-1 feedback, as the model computer sends it
            node.send("pilot", _pilot(k))
            expected.append(block.step(0.01, _pilot(k), _model(k - 1) if k > 0 else None))
            node.wait("model_ctl", k + 1)  # lockstep: one frame in flight, as in the graph
        cockpit, ctl = node.received["cockpit"], node.received["model_ctl"]
        for k in range(n):
            assert cockpit[k].frame == k and ctl[k].frame == k
            assert same(cockpit[k], expected[k][0]) == [], k
            assert same(ctl[k], expected[k][1]) == [], k
        assert any(c.column_position != 0.0 for c in cockpit)
        diag = node.diagnostic(frames_computed=n)
        assert diag["frames_computed"] == str(n) and diag["level"] == 0
    finally:
        rc, out = node.stop()
    assert rc == 0, out
