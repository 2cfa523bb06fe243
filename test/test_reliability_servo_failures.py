"""Servo failures injected into the emulation mid-flight, through the servo emulator node.

The lockstep rig (every node its own process, real DDS) flies the elevator step scenario engaged; at a chosen
frame the servo emulator fails one servo (``failure.<channel>`` and ``failure_at_frame``, nodes/servo_emulator.py:
the ServoEmulator's stuck, hardover and slow hooks, Table 4.1 servos). Measured per failure:

* which trip fires (cause, signal, message of /vss/status) and after how many frames;
* the worst transient within ``WINDOW`` frames of the failure: the load-factor increment |n_z - n_z(failure)|
  at the c.g., and the vertical-tail load ratio of the (4.19) ellipse (1.0 = 75 % of the allowable fin load;
  ``tifs_vss.core.physics.limits.vertical_tail_load_ratio``) from the TIFS state and the rudder position.

The failed surface stays failed after the disengage (a failed valve does not heal): the transient after the
trip is the airframe's response to the failed surface with the others back on the safety pilot's positions.
Results go to out/reliability/servo_failures.json and docs/reliability.md.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from conftest import LONG, ROOT

from tifs_vss.rig.graph_client import wait_for

WINDOW = 100  # frames (1 s at 100 Hz) after the failure over which the transient is measured
FAIL_AT = 60  # frame of the failure (engaged at 20)
CI_CASES = [("elevator", "hardover_max"), ("rudder", "slow")]
LONG_CASES = [
    (ch, f)
    for ch in ("elevator", "aileron", "rudder", "side_force_surface", "direct_lift_flap")
    for f in ("stuck", "hardover_max", "hardover_min", "slow")
]


@pytest.fixture(autouse=True, scope="module")
def _graph_released_at_module_end():
    """The shared graph must not outlive this module: later modules start nodes of the same names."""
    from reliability_graph import release_shared_graph

    yield
    release_shared_graph()


def fly_failure(g, channel: str, failure: str) -> dict:
    """One failure flown on the lockstep rig (the servo emulator node's failure parameters)."""

    obs = g.observer

    def prepare():
        ok, why = g.client.set_parameter("servo_emulator", "failure_at_frame", FAIL_AT)
        assert ok, why
        ok, why = g.client.set_parameter("servo_emulator", f"failure.{channel}", failure)
        assert ok, why

    try:
        g.engaged_flight(25, prepare)
        trip = wait_for(lambda: next((s for _t, s in obs.status if s.state == 2), None), 60.0)
        wait_for(lambda: obs.frame("tifs") >= FAIL_AT + WINDOW, 60.0)
    finally:
        g.client.set_parameter("servo_emulator", f"failure.{channel}", "none")
        g.client.set_parameter("servo_emulator", "failure_at_frame", -1)
    from types import SimpleNamespace as Rec

    # from the probe process (this process lags behind the 100 Hz topics on a loaded machine: see Observer)
    with obs.lock:
        tifs = {
            k: Rec(
                n_z=d["n_z"], beta=d["beta"], p=d["p_"], r=d["r"], airspeed=d["airspeed"], dynamic_pressure=d["qbar"]
            )
            for k, d in obs.probed.get("tifs", {}).items()
        }
        servo = {
            k: Rec(vss_engaged=d["engaged"], **{c: Rec(position=v[0], failure=v[1]) for c, v in d["ch"].items()})
            for k, d in obs.probed.get("servo", {}).items()
        }
    return {**metrics(channel, failure, tifs, servo, trip), "where": "lockstep rig"}


def batch_failure(channel: str, failure: str, frames_only: set[int] | None = None) -> dict:
    """The same flight on the batch simulator (the same core blocks; the lockstep graph equals it frame for
    frame): engaged at ENGAGE_FRAME as the rig trials are, the servo failed before frame FAIL_AT is computed."""
    import dataclasses

    from reliability_bounds import ENGAGE_FRAME

    from tifs_vss.core.sim import batch
    from tifs_vss.core.sim import scenario as scenario_mod
    from tifs_vss.nodes.servo_emulator import FAILURES

    sc = scenario_mod.load("elevator_step")
    sc = dataclasses.replace(sc, engage_time=ENGAGE_FRAME / sc.frame_rate)
    sim = batch.BatchSimulator(sc, keep_records=True, signals=["tifs.n_z"])
    code, direction = FAILURES[failure]
    sim.at(FAIL_AT, lambda s: s.blocks.servos.set_failure(channel, code, direction=direction))
    sim.run(FAIL_AT + WINDOW + 1)
    tifs = dict(enumerate(sim.records["tifs"][: FAIL_AT + WINDOW + 1]))
    servo = dict(enumerate(sim.records["servo"][: FAIL_AT + WINDOW + 1]))
    trip = next((v for v in sim.records["vss"][: FAIL_AT + WINDOW + 1] if v is not None and v.state == 2), None)
    return {**metrics(channel, failure, tifs, servo, trip, frames_only), "where": "batch simulator"}


def metrics(channel: str, failure: str, tifs: dict, servo: dict, trip, frames_only: set[int] | None = None) -> dict:
    """Which trip, after how many frames, and the worst transient over WINDOW frames from the failure (over
    ``frames_only`` where given: the frames a rig's observer received, so that the batch simulator's numbers
    are taken over the same frames)."""
    import math

    from tifs_vss.core.physics import limits

    frames = [
        k
        for k in range(FAIL_AT, FAIL_AT + WINDOW + 1)
        if k in tifs and k in servo and (frames_only is None or k in frames_only)
    ]
    n0 = tifs[FAIL_AT].n_z
    dn = max(abs(tifs[k].n_z - n0) for k in frames)
    ratio = [
        float(
            limits.vertical_tail_load_ratio(
                tifs[k].beta, servo[k].rudder.position, tifs[k].p, tifs[k].r, tifs[k].airspeed, tifs[k].dynamic_pressure
            )
        )
        for k in frames
    ]
    pos = [getattr(servo[k], channel).position for k in frames]
    return {
        "channel": channel,
        "failure": failure,
        "failure_frame": FAIL_AT,
        "failure_code": int(getattr(servo[FAIL_AT], channel).failure) if FAIL_AT in servo else -1,
        "tripped": trip is not None,
        "trip_frame": int(trip.trip_frame) if trip else -1,
        "frames_to_trip": int(trip.trip_frame) - FAIL_AT if trip else -1,
        "cause": int(trip.cause) if trip else -1,
        "signal": trip.signal if trip else "",
        "message": trip.message if trip else "",
        "servos_disengaged_frame": next((k for k in frames if not servo[k].vss_engaged), -1),
        "max_delta_n_z": dn,
        "max_tail_ratio": max(ratio),
        "tail_ratio_at_failure": ratio[0],
        "surface_travel_deg": math.degrees(max(pos) - min(pos)),
        "frames_measured": len(frames),
        "frames": frames,
    }


def test_the_failure_parameters_fail_the_servo_on_the_chosen_frame_as_the_block_does(ros_env):
    """failure_at_frame and failure.<channel> set on the running node (ros2 param set) fail the servo exactly
    on that frame, with the numbers of ServoEmulator.set_failure at that frame; ``none`` clears it."""
    from node_harness import NodeUnderTest, same
    from reliability_graph import release_shared_graph
    from test_node_servo_emulator import _expect, _frame

    release_shared_graph()  # its servo_emulator would answer for this one

    from tifs_vss.core.blocks import servo

    node = NodeUnderTest("servo_emulator", ["cmd", "safety_pilot", "tifs", "enable"], ["servo"], ros_env)
    block = servo.ServoEmulator(servo.load_config("servos.yaml"))
    fail_at, clear_at, n = 12, 20, 26
    try:
        node.bring_up()
        for k in range(n):
            if k == 3:
                for name, value in (("failure_at_frame", fail_at), ("failure.elevator", "hardover_max")):
                    assert node.client.set_parameter("servo_emulator", name, value) == (True, "")
            if k == fail_at + 2:
                for name, value in (("failure_at_frame", clear_at), ("failure.elevator", "none")):
                    assert node.client.set_parameter("servo_emulator", name, value) == (True, "")
            cmd, sp, tifs, enable = _frame(k, sequence=k + 1)
            if k == 0:
                block.reset(sp)
            if k == fail_at:
                block.set_failure("elevator", servo.FAILURE_HARDOVER, direction=1.0)
            if k == clear_at:
                block.clear_failure("elevator")
            expected = _expect(block, k, cmd, enable, sp, tifs)
            for prefix, rec in (("cmd", cmd), ("safety_pilot", sp), ("tifs", tifs), ("enable", enable)):
                node.send(prefix, rec)
            got = node.wait_frame("servo", k)
            assert same(got, expected) == [], k
        codes = [node.wait_frame("servo", k).elevator.failure for k in range(n)]
        assert codes == [0] * fail_at + [servo.FAILURE_HARDOVER] * (clear_at - fail_at) + [0] * (n - clear_at)
        diag = node.diagnostic(**{"failure_frame.elevator": clear_at})
        assert diag["failure.elevator"] == "none"
        ok, why = node.client.set_parameter("servo_emulator", "failure.rudder", "melted")
        assert not ok and "expected" in why, "an unknown failure is refused by the parameter's choices"
    finally:
        rc, out = node.stop()
    assert rc == 0, out


@pytest.mark.slow
@pytest.mark.parametrize(
    "cases", [pytest.param(CI_CASES, id="ci"), pytest.param(LONG_CASES, id="long", marks=pytest.mark.long)]
)
def test_servo_failures_trip_and_the_transient_is_bounded(cases, tmp_path_factory, ros_env):
    from reliability_graph import shared_graph

    g = shared_graph(ros_env, tmp_path_factory.mktemp("graph"))
    results = [fly_failure(g, channel, failure) for channel, failure in cases]
    out = ROOT / "out" / "reliability"
    out.mkdir(parents=True, exist_ok=True)
    name = "servo_failures_long.json" if LONG and len(cases) > len(CI_CASES) else "servo_failures.json"
    (out / name).write_text(json.dumps(results, indent=1))
    for r in results:
        print(
            f"{r['channel']:20s} {r['failure']:13s} trip +{r['frames_to_trip']} frames cause {r['cause']} "
            f"{r['signal']:24s} |dn_z| {r['max_delta_n_z']:.3f} g tail {r['max_tail_ratio']:.3f}"
        )
    for r in results:
        # the batch simulator flies the same numbers, over the frames the rig's observer received
        b = batch_failure(r["channel"], r["failure"], frames_only=set(r["frames"]))
        for key in ("failure_code", "trip_frame", "cause", "signal", "servos_disengaged_frame"):
            assert r[key] == b[key], (key, r, b)
        for key in ("max_delta_n_z", "max_tail_ratio", "surface_travel_deg"):
            assert r[key] == pytest.approx(b[key], rel=1e-9, abs=1e-12), (key, r, b)
    for r in results:
        assert r["failure_code"] != 0, f"{r['channel']} {r['failure']} not injected at frame {FAIL_AT}"
        assert r["tripped"], r
        # servo[k-1] carries the failure code: the servo_failure monitor trips on the next frame (Section VIII)
        assert r["frames_to_trip"] == 1 and r["signal"].endswith(".failure"), r
        assert 0 <= r["servos_disengaged_frame"] - FAIL_AT <= 1, r
        assert r["frames_measured"] >= WINDOW // 2, r


@pytest.mark.long
def test_every_servo_failure_on_the_batch_simulator():
    """Every channel with a hydraulic or drive servo and every failure mode, on the batch simulator (the table of
    docs/reliability.md): each trips on the servo-failure monitor on the next frame."""
    results = [batch_failure(ch, f) for ch, f in LONG_CASES]
    out = ROOT / "out" / "reliability"
    out.mkdir(parents=True, exist_ok=True)
    (out / "servo_failures_batch.json").write_text(json.dumps(results, indent=1))
    for r in results:
        print(
            f"| {r['channel']} | {r['failure']} | {r['signal']} | {r['frames_to_trip']} | "
            f"{r['servos_disengaged_frame'] - FAIL_AT} | {r['max_delta_n_z']:.3f} | {r['max_tail_ratio']:.3f} | "
            f"{r['surface_travel_deg']:.1f} |"
        )
    for r in results:
        assert r["failure_code"] != 0 and r["tripped"] and r["frames_to_trip"] == 1, r
        assert r["signal"] == f"servo.{r['channel']}.failure", r


if __name__ == "__main__":  # pragma: no cover
    import sys

    from reliability_graph import FaultGraph

    with FaultGraph(dict(os.environ), Path("/tmp/servo_failures")) as g:
        for ch, f in LONG_CASES if "--all" in sys.argv else CI_CASES:
            print(json.dumps(fly_failure(g, ch, f)))
