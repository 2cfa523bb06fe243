"""The servo_emulator node over DDS equals the ServoEmulator block frame for frame (Table 4.1, Section VIII),
and a heartbeat that stops arriving disengages the servos by themselves (the engage-enable fail-safe)."""

from __future__ import annotations

import math

import pytest
from node_harness import NodeUnderTest, same

from tifs_vss.core.blocks import servo
from tifs_vss.core.contract import signals, units

pytestmark = pytest.mark.ros

SAFETY = signals.SurfaceCommands(
    elevator=math.radians(-2.0),
    aileron=0.0,
    rudder=0.0,
    throttle=math.radians(55.0),
    side_force_surface=0.0,
    direct_lift_flap=math.radians(17.0),
    fowler_flap=math.radians(30.0),
    gear=0.0,
    source="safety_pilot",
)


def _frame(k, sequence):
    cmd = signals.SurfaceCommands(frame=k, stamp=k * 0.01, source="model_following")
    cmd.elevator = math.radians(-2.0 + 3.0 * (k >= 10))
    cmd.aileron = math.radians(2.0 * (k >= 5))
    cmd.direct_lift_flap = math.radians(17.0 + 5.0 * math.sin(0.2 * k))
    sp = signals.SurfaceCommands(**{**signals.to_dict(SAFETY), "frame": k, "stamp": k * 0.01})
    tifs = signals.AircraftState(
        frame=k,
        stamp=k * 0.01,
        dynamic_pressure=60.0 * units.PSF,
        alpha=math.radians(4.0),
        airspeed=75.0,
        altitude=3048.0,
    )
    enable = signals.EngageEnable(frame=k, stamp=k * 0.01, engage=True, sequence=sequence)
    return cmd, sp, tifs, enable


def _expect(block, k, cmd, enable, sp, tifs):
    """The block's own step for frame k, straight from the records (no messages in between)."""
    return block.step(0.01, cmd, enable, sp, tifs.dynamic_pressure, tifs.alpha, airspeed=tifs.airspeed,
                      altitude=tifs.altitude, frame=k, stamp=k * 0.01)  # fmt: skip


def test_servo_emulator_node_equals_the_block_and_fails_safe_without_heartbeat(ros_env):
    node = NodeUnderTest(
        "servo_emulator", ["cmd", "safety_pilot", "tifs", "enable"], ["servo"], ros_env, {"stall_timeout": 0.3}
    )
    block = servo.ServoEmulator(servo.load_config("servos.yaml"))
    n_engaged, n_frozen = 40, 20
    try:
        node.bring_up()
        expected = []
        for k in range(n_engaged):
            cmd, sp, tifs, enable = _frame(k, sequence=k + 1)
            if k == 0:
                block.reset(sp)
            for prefix, rec in (("cmd", cmd), ("safety_pilot", sp), ("tifs", tifs), ("enable", enable)):
                node.send(prefix, rec)
            expected.append(_expect(block, k, cmd, enable, sp, tifs))
            node.wait("servo", k + 1)
        # the safety trip freezes: the heartbeat stops; the emulator computes on after the stall timeout
        for k in range(n_engaged, n_engaged + n_frozen):
            cmd, sp, tifs, _ = _frame(k, sequence=0)
            for prefix, rec in (("cmd", cmd), ("safety_pilot", sp), ("tifs", tifs)):
                node.send(prefix, rec)
            expected.append(_expect(block, k, cmd, None, sp, tifs))
            expected[-1].input_age = k - (n_engaged - 1)  # computed on with the heartbeat of the last frame
            node.wait("servo", k + 1, timeout=15)
        got = node.received["servo"]
        for k, (g, e) in enumerate(zip(got, expected, strict=True)):
            assert g.frame == k and same(g, e) == [], k
        assert got[n_engaged - 1].vss_engaged and not got[-1].vss_engaged and not got[-1].heartbeat_fresh
        assert got[-1].elevator.command == pytest.approx(SAFETY.elevator)  # back to the safety pilot
        diag = node.diagnostic(frame=n_engaged + n_frozen - 1)
        assert diag["enable.lost"] == "1"
    finally:
        rc, out = node.stop()
    assert rc == 0, out
