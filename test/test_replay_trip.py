"""Replay of a bag into a fresh safety-trip node reproduces the recorded trip (report Section VIII:
"nodes can be re-run against recorded data, for example the safety trip with new limits").

The bags are the sample bags of ``bags/`` (tifs_vss/io/sample_bags.py), recorded by ``tifs rig`` over DDS:

- ``elevator_step_q_trip_rig``: the Figure 5.1 elevator step flown with a test-card monitor |q| <= 1 deg/s
  added to config/safety.yaml; the rig tripped at frame 487 (q = 1.002 deg/s);
- ``elevator_step_rig``: the same step with the shipped limits, no trip.

Each test starts a real ``safety_trip`` node process (its ros2-run executable), brings it up through its
lifecycle, records its ``/vss/status`` with ``tifs record --topics vss`` and replays the bag's inputs of the
safety trip in lockstep (``replay(bag, lockstep=True, wait_topic="/vss/status", vss_requests=True)``: the
recorded engage request is issued again, between the same frames).
"""

from __future__ import annotations

import math
import subprocess

import pytest
from conftest import ROOT
from node_harness import ros2_run

from tifs_vss.core.contract import signals
from tifs_vss.io import bag, sample_bags
from tifs_vss.rig import recorder as record
from tifs_vss.rig import replayer as replay

pytestmark = [pytest.mark.ros, pytest.mark.slow]

TRIPPED = ROOT / "bags" / "elevator_step_q_trip_rig"
CLEAN = ROOT / "bags" / "elevator_step_rig"
# what the safety trip reads (tifs_vss/nodes/safety_trip.py INPUTS): cmd, tifs, air, err, servo[k-1] and the
# supervised outputs of the nodes that do not feed it otherwise
INPUTS = ["cmd", "tifs", "air", "err", "servo", "model_ctl", "model_tcg", "gust"]
S = signals.VssStatus
FIELDS = ("state", "cause", "signal", "value", "limit", "trip_frame", "trip_latched", "engage_light", "message")


def _statuses(bag_path, frames: int | None = None) -> dict[int, signals.VssStatus]:
    """The first /vss/status of every frame (a node re-sends a frame it is asked for again), of the flown
    frames only: the status a safety trip publishes as it shuts down (frame n, after the last) is not a frame
    of the flight. ``frames``: how many were flown (default: the bag's /tifs/state frames)."""
    reader = bag.BagReader(bag_path)
    if frames is None:
        frames = reader.topics()["/tifs/state"].message_count
    out: dict[int, signals.VssStatus] = {}
    for m in reader.messages(["/vss/status"]):
        rec = m.record()
        if int(rec.frame) < frames:
            out.setdefault(int(rec.frame), rec)
    return out


def _first_trip(status: dict[int, signals.VssStatus]) -> signals.VssStatus | None:
    return next((status[k] for k in sorted(status) if status[k].state == S.STATE_TRIPPED), None)


def _rerun(tmp_path, ros_env, source, safety_config, name):
    """A fresh safety_trip node fed ``source`` in lockstep; returns (replayed statuses, replay result)."""
    from tifs_vss.rig.graph_client import GraphClient, wait_for

    reader = bag.BagReader(source)
    args = [ros2_run("safety_trip"), "--ros-args", "-p", f"safety_config:={safety_config}"]
    # the replayer sets the pace: a starved test process must not look like a lost input or a dead frame master
    args += ["-p", "stall_timeout:=10.0", "-p", "frame_watchdog:=30.0"]
    args += ["-p", f"scenario:={reader.describe('scenario')}", "-p", f"frame_rate:={reader.describe('frame_rate')}"]
    node = subprocess.Popen(args, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rec = record.start_recorder(tmp_path / name, topics=["vss"], env=ros_env, wait_ready=False)  # both start
    client = GraphClient(f"test_replay_trip_{name}")
    try:
        assert wait_for(lambda: node.poll() is not None or client.get_state("safety_trip", 0.5) == "unconfigured", 30)
        assert node.poll() is None, node.stdout.read()
        assert client.change_state("safety_trip", "configure"), client.diagnostic("safety_trip")
        assert client.change_state("safety_trip", "activate")
        rec.wait_ready()
        # the replay begins only once the recorder has matched the safety trip's status publisher (its ready line
        # says only that its subscription exists): every status from frame 0 on is recorded
        assert wait_for(lambda: not rec.unmatched({"/vss/status": 1}), 20), f"recorder not matched: {rec.graph}"
        result = replay.replay(
            source,
            topics=INPUTS,
            lockstep=True,
            wait_topic="/vss/status",
            vss_requests=True,
            timeout=10.0,
            wait_subscribers=1,
            wait_subscribers_timeout=20.0,
        )
        got = rec.stop()
        rec = None
        assert got.returncode == 0
    finally:
        if rec is not None:
            rec.kill()
        client.close()
        node.send_signal(2)
        try:
            node.wait(timeout=15)
        except subprocess.TimeoutExpired:
            node.kill()
            node.wait()
    return _statuses(tmp_path / name, reader.topics()["/tifs/state"].message_count), result


def _differences(a: signals.VssStatus, b: signals.VssStatus) -> list[str]:
    out = []
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        if not (x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))):
            out.append(f"{f}: {x!r} != {y!r}")
    return out


def test_replayed_safety_trip_reproduces_the_recorded_trip(tmp_path, ros_env):
    recorded = _statuses(TRIPPED)
    trip = _first_trip(recorded)
    assert trip is not None and trip.cause == S.CAUSE_LIMIT and trip.signal == "tifs.q", "the sample bag tripped"
    config = sample_bags.q_limit_safety_config(tmp_path / "safety_q_limit.yaml")
    replayed, result = _rerun(tmp_path, ros_env, TRIPPED, config, "same_limits")
    assert [r["accepted"] for r in result.requests] == [True], result.requests  # the engage, again
    again = _first_trip(replayed)
    assert again is not None, "the replayed node tripped"
    # the same trip: frame, cause, signal, value and limit, bit for bit
    assert (again.frame, again.trip_frame, again.cause, again.signal) == (
        trip.frame,
        trip.trip_frame,
        trip.cause,
        trip.signal,
    )
    assert (again.value, again.limit, again.message) == (trip.value, trip.limit, trip.message)
    # and every status before it, frame for frame (engage at the same frame, the same ready flags)
    frames = [k for k in sorted(recorded) if k <= trip.frame]
    assert frames == list(range(trip.frame + 1))
    missed = [k for k in frames if k not in replayed]
    assert missed == [], f"statuses not recorded: {missed[:10]}"
    diffs = {k: d for k in frames if k in replayed and (d := _differences(replayed[k], recorded[k]))}
    assert diffs == {}, dict(list(diffs.items())[:5])
    print(
        f"\nrecorded trip: frame {trip.frame}, {trip.signal} = {math.degrees(trip.value):.4f} deg/s beyond "
        f"{math.degrees(trip.limit):.4f} deg/s; replayed: frame {again.frame}, the same; "
        f"{result.frames} frames replayed in {result.wall_time:.1f} s"
    )


def test_rerun_with_a_wider_limit_does_not_trip_where_the_flight_did(tmp_path, ros_env):
    """The "new limits" use: the same inputs against |q| <= 1.5 deg/s. The flight's q peaks at 1.24 deg/s, so
    no q trip; but the recorded servos reverted at the recorded trip (frame 487), so from then on the data is
    the disengaged airplane and the node trips later on the servos' own report (the servo link monitor)."""
    trip = _first_trip(_statuses(TRIPPED))
    config = sample_bags.q_limit_safety_config(tmp_path / "safety_q_wide.yaml", 1.5)
    replayed, _ = _rerun(tmp_path, ros_env, TRIPPED, config, "wider_limit")
    assert all(replayed[k].state == S.STATE_ENGAGED for k in range(100, trip.frame + 1)), "engaged through 487"
    later = _first_trip(replayed)
    assert later is None or (later.frame > trip.frame and later.signal != "tifs.q"), later
    if later is not None:
        print(f"\nwider limit: no q trip; tripped later at frame {later.frame} ({later.message})")


@pytest.mark.long  # a third node and replay: the CI budget
def test_a_clean_flight_replayed_against_the_test_limit_trips_where_the_rig_did(tmp_path, ros_env):
    """Prediction: a flight without a trip, replayed against the tighter limit, trips at the frame (and with
    the value) at which the rig flying that limit tripped: lockstep runs are deterministic."""
    trip = _first_trip(_statuses(TRIPPED))
    assert _first_trip(_statuses(CLEAN)) is None, "the clean sample did not trip"
    config = sample_bags.q_limit_safety_config(tmp_path / "safety_q_limit.yaml")
    replayed, _ = _rerun(tmp_path, ros_env, CLEAN, config, "clean_flight")
    predicted = _first_trip(replayed)
    assert predicted is not None
    assert (predicted.frame, predicted.signal, predicted.value, predicted.limit) == (
        trip.frame,
        trip.signal,
        trip.value,
        trip.limit,
    )
