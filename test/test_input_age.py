"""Every input that can age reaches the safety trip: the ``input_age`` each frame record carries.

A node that computes on with a lost input (lockstep, after ``stall_timeout``) publishes outputs of the current
frame: by their frame counters they are fresh. Their ``input_age`` says from how old an input they were computed,
at their node or upstream in the frame, and the safety trip trips on it like on a stale input of its own
(docs/architecture.md, "Data age, not DDS liveliness").
"""

from __future__ import annotations

import math

import pytest
from node_harness import NodeUnderTest

from tifs_vss.core.blocks import safety, safety_config
from tifs_vss.core.contract import signals
from tifs_vss.nodes.framework import LOCKSTEP, FrameSync, Input


def _rec(k: int, input_age: int = 0):
    return signals.AircraftState(frame=k, stamp=0.01 * k, input_age=input_age, frame_id="model")


def _sync(upstream_ages: bool = True) -> FrameSync:
    inputs = (Input("tifs", trigger=True), Input("air"), Input("model", previous=True))
    initial = {"tifs": None, "air": None, "model": None}
    return FrameSync(inputs, LOCKSTEP, stall_timeout=1.0, initial=initial, upstream_ages=upstream_ages)


def _frames(sync: FrameSync, k: int, air_age: int, model_age: int, now: float = 0.0):
    sync.offer("air", signals.AirData(frame=k, stamp=0.01 * k, input_age=air_age), now)
    if k > 0:
        sync.offer("model", _rec(k - 1, model_age), now)
    return sync.offer("tifs", _rec(k), now)


def test_a_frame_carries_the_largest_age_of_its_current_inputs_upstream_but_not_of_its_feedbacks():
    sync = _sync()
    assert [f.input_age for f in _frames(sync, 0, 0, 0)] == [0]
    assert [f.input_age for f in _frames(sync, 1, 2, 0)] == [2]  # air was computed from a 2-frame-old input
    assert [f.input_age for f in _frames(sync, 2, 0, 7)] == [0]  # a k-1 feedback's own upstream: not passed on
    master = _sync(upstream_ages=False)  # the frame master's outputs are the next frame's
    _frames(master, 0, 0, 0)
    assert [f.input_age for f in _frames(master, 1, 5, 0)] == [0]


def test_a_lost_input_ages_the_outputs_frame_by_frame():
    sync = _sync()
    _frames(sync, 0, 0, 0)
    sync.offer("model", _rec(0), 0.0)
    sync.offer("tifs", _rec(1), 0.0)  # frame 1 waits for air[1], which never comes
    assert sync.poll(0.5) == []
    (f1,) = sync.poll(1.5)  # stall_timeout: air is lost, frame 1 computed with air[0]
    assert f1.ages["air"] == 1 and f1.input_age == 1
    ages = []
    for k in (2, 3, 4):
        sync.offer("model", _rec(k - 1), 2.0)
        ages += [f.input_age for f in sync.offer("tifs", _rec(k), 2.0)]
    assert ages == [2, 3, 4]


def _engaged_block():
    block = safety.SafetyTrip("safety.yaml", servo_config="servos.yaml")
    rec = _nominal(0)
    block.step(0, 0.0, **rec)
    ok, why = block.request_engage(0)
    assert ok, why
    for k in range(1, 4):
        status, _ = block.step(k, 0.01 * k, **_nominal(k))
    assert status.state == signals.VssStatus.STATE_ENGAGED, status.message
    return block


def _nominal(k: int, cmd_age: int = 0):
    from node_harness import trimmed_frame

    f = trimmed_frame(k, servos_engaged=k > 1)
    f["cmd"].input_age = cmd_age
    return {"cmd": f["cmd"], "tifs": f["tifs"], "air": f["air"], "err": f["err"], "servo": f["servo"]}


def test_the_safety_trip_trips_on_an_input_of_another_node_as_old_as_its_own_stale_limit():
    limit = safety_config.load_config("safety.yaml").upstream_stale_after_frames
    block = _engaged_block()
    status, enable = block.step(4, 0.04, **_nominal(4, cmd_age=limit - 1))
    assert status.state == signals.VssStatus.STATE_ENGAGED, status.message
    status, enable = block.step(5, 0.05, **_nominal(5, cmd_age=limit))
    assert status.state == signals.VssStatus.STATE_TRIPPED and not enable.engage
    assert status.cause == signals.VssStatus.CAUSE_STALE
    assert status.message == f"TRIP frame 5: cmd computed from an input {limit} frames old"
    assert status.value == limit and status.limit == limit


def test_an_aged_input_upstream_forbids_engaging():
    block = safety.SafetyTrip("safety.yaml", servo_config="servos.yaml")
    block.step(0, 0.0, **_nominal(0))
    assert block.request_engage(0)[0]
    for k in range(1, 6):
        status, _ = block.step(k, 0.01 * k, **_nominal(k, cmd_age=1))
    assert status.state == signals.VssStatus.STATE_DISENGAGED
    assert "computed from an input 1 frames old" in status.message
    status, _ = block.step(6, 0.06, **_nominal(6))
    assert status.state == signals.VssStatus.STATE_ENGAGED, status.message


@pytest.mark.ros
def test_a_node_that_flies_on_with_a_lost_input_says_how_old_it_is(ros_env):
    """The feel system over DDS, its model feedback lost after frame 2: its outputs of the next frames are fresh
    by their counters, and their input_age grows frame by frame."""
    node = NodeUnderTest("feel_system", ["pilot", "model"], ["cockpit", "model_ctl"], ros_env)
    try:
        node.bring_up()
        for k in range(3):
            if k > 0:
                node.send("model", _rec(k - 1))
            node.send("pilot", signals.PilotForces(frame=k, stamp=0.01 * k, column_force=0.0))
            node.wait("model_ctl", k + 1)
        for k in range(3, 8):  # model[2..6] never come: each frame waits one stall, then flies on
            node.send("pilot", signals.PilotForces(frame=k, stamp=0.01 * k, column_force=0.0))
            node.wait_frame("model_ctl", k, timeout=30.0)
        ctl = {r.frame: r for r in node.received["model_ctl"]}
        assert [ctl[k].input_age for k in range(8)] == [0, 0, 0, 1, 2, 3, 4, 5]
        assert all(math.isclose(ctl[k].stamp, 0.01 * k) for k in range(1, 8))
    finally:
        rc, out = node.stop()
    assert rc == 0, out
