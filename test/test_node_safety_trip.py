"""The safety_trip node over DDS equals the SafetyTrip block frame for frame (Section VIII): engage at the
requested frame, a dump trips and latches, reset clears; and a node whose data stops trips it (data age)."""

from __future__ import annotations

import pytest
from node_harness import NodeUnderTest, same, trimmed_frame

from tifs_vss.core.blocks import safety, safety_config
from tifs_vss.core.contract import signals

pytestmark = pytest.mark.ros

INPUTS = ["cmd", "tifs", "air", "err", "servo", "model_ctl", "model_tcg", "gust"]
REQUIRED = ("feel_system", "model_computer", "model_following", "gust_estimator", "servo_emulator", "airframe")


def _send_frame(node, k, skip=(), engaged=range(0)):
    rec = trimmed_frame(k)
    prev = trimmed_frame(k - 1, servos_engaged=k - 1 in engaged)["servo"] if k > 0 else None
    for p in INPUTS:
        if p in skip:
            continue
        if p == "servo":
            if prev is not None:
                node.send("servo", prev)  # servo[k-1]
        else:
            node.send(p, rec[p])
    return rec, prev


def _block_step(block, k, rec, prev, ages=None, active=None):
    ages = ages or {p: 0 for p in INPUTS}
    active = active or dict.fromkeys((*REQUIRED, "pilot_source", "safety_trip"), True)
    return block.step(
        k,
        k * 0.01,
        cmd=rec["cmd"],
        tifs=rec["tifs"],
        air=rec["air"],
        err=rec["err"],
        servo=prev,
        others={p: rec[p] for p in ("model_ctl", "model_tcg", "gust")},
        input_ages=ages,
        nodes_active=active,
    )


def test_safety_trip_node_equals_the_block_through_engage_dump_and_reset(ros_env):
    from tifs_msgs.srv import Disengage, Engage, ResetTrip

    node = NodeUnderTest("safety_trip", INPUTS, ["vss", "enable"], ros_env)
    block = safety.SafetyTrip("safety.yaml", servo_config="servos.yaml")
    expected = []
    try:
        node.bring_up()
        for k in range(60):
            if k == 5:
                resp = node.client.call(Engage, "/vss/engage", Engage.Request(station="rig", at_frame=20))
                assert resp.accepted, resp.reason
                assert block.request_engage(20, "rig")[0]
            if k == 40:
                resp = node.client.call(Disengage, "/vss/disengage", Disengage.Request(station="test_engineer"))
                assert resp.accepted
                block.dump("test_engineer")
            if k == 50:
                resp = node.client.call(ResetTrip, "/vss/reset_trip", ResetTrip.Request(station="test_engineer"))
                assert resp.accepted, resp.reason
                assert block.reset("test_engineer")[0]
            rec, prev = _send_frame(node, k, engaged=range(20, 40))  # the servos obey while engaged
            ages = {p: 0 for p in INPUTS}
            if k == 0:
                ages["servo"] = 10**9  # servo[-1] never exists: the node says "never received"
            expected.append(_block_step(block, k, rec, prev if k else None, ages))
            node.wait("vss", k + 1)
        vss, enable = node.received["vss"], node.received["enable"]
        for k in range(60):
            assert same(vss[k], expected[k][0]) == [], (k, vss[k].message, expected[k][0].message)
            assert same(enable[k], expected[k][1]) == [], k
        states = [v.state for v in vss]
        E, D, T = signals.VssStatus.STATE_ENGAGED, signals.VssStatus.STATE_DISENGAGED, signals.VssStatus.STATE_TRIPPED
        assert states[19] == D and states[20] == E and states[39] == E
        assert states[40] == T and vss[40].cause == signals.VssStatus.CAUSE_DUMP and vss[40].trip_latched
        assert states[50] == D and not enable[50].engage and enable[30].engage
    finally:
        rc, out = node.stop()
    assert rc == 0, out


def test_a_node_whose_data_stops_trips_within_the_stale_limit(ros_env):
    from tifs_msgs.srv import Engage

    node = NodeUnderTest("safety_trip", INPUTS, ["vss", "enable"], ros_env, {"stall_timeout": 0.3})
    try:
        node.bring_up()
        for k in range(30):
            if k == 2:
                assert node.client.call(Engage, "/vss/engage", Engage.Request(station="rig", at_frame=5)).accepted
            _send_frame(node, k, engaged=range(5, 100))
            node.wait("vss", k + 1)
        assert node.received["vss"][-1].state == signals.VssStatus.STATE_ENGAGED
        # the gust estimator dies: its gust[k] no longer comes; after the stall the frames go on without it
        for k in range(30, 40):
            _send_frame(node, k, skip=("gust",), engaged=range(5, 100))
            node.wait("vss", k + 1, timeout=15)
        vss = node.received["vss"]
        tripped = [v for v in vss if v.state == signals.VssStatus.STATE_TRIPPED]
        assert tripped, [v.message for v in vss[30:]]
        first = tripped[0]
        limit = safety_config.load_config("safety.yaml").inputs["tifs"].stale_after_frames
        assert first.frame - 29 <= limit + 1, "tripped within the stale limit of the last gust frame"
        assert first.cause in (signals.VssStatus.CAUSE_NODE_LOST, signals.VssStatus.CAUSE_STALE), first.message
        assert not node.received["enable"][-1].engage
    finally:
        rc, out = node.stop()
    assert rc == 0, out
