"""Recovery of the lockstep frame synchronizer after faults (tifs_vss/nodes/framework/ FrameSync).

The fault-injection trials (test_reliability_faults.py) found four ways a lockstep node could fail to recover
after a node was frozen, killed, restarted or flooded; each rule is checked here on the synchronizer alone,
with the scenario that showed it:

1. A frame whose every current sample was dropped (a full DDS queue while the node was frozen) must still
   start the stall clock, else the node waits for ever (gust_estimator SIGSTOP/SIGCONT: stuck at frame 61).
2. A lost input that delivers again for the pending frame (or the one just computed) is waited for again;
   before, an input published after the trigger never rejoined and stayed one frame old for good.
3. A node left behind a stream of frames (the frame master flew on without it) jumps to the stream, so that
   its outputs are fresh again; before, it computed every stale frame and never caught up (feel_system kill
   and restart: the model computer and the safety trip 1000 frames behind, the VSS never resettable).
   One stray far-ahead sample (a corrupt frame counter) makes no jump, and a jump keeps the stall clock.
4. Samples far beyond any frame the node can wait for are dropped and counted (bounded buffers).
5. A current input not yet heard from in a flight is never lost by a stall: the first frame after a kill and
   restart waits for the new endpoints to match instead of computing from initial records (the model computer
   raised on a missing TIFS state and the next flight never started); a k-1 feedback is still lost as before.
6. The frame master held at its frame loses nothing and re-sends the frame until the graph answers it, however
   late a subscriber matches (before, its stall released the held frame after stall_timeout, the re-sends
   stopped, and a graph whose endpoints matched later never computed frame 0: the next flight after a restart
   did not start). Checked with a real master process over DDS.
7. The safety trip's frame watchdog counts from the arrival of the newest frame, not from its computation: a
   frame master stopped in the middle of a frame (the composed process stopped after publishing the TIFS state
   and before the commands) leaves a frame that is computed on a stall, and counting from that computation
   added one stall to the disengage (airframe SIGSTOP: 4.2 and 4.5 s against the 3.4-s bound).

The clock-step rule (timers on the steady clock) is checked with a real clock step in
test_reliability_faults.py; the restarts of every node in test_reliability_faults.py as well.
"""

from __future__ import annotations

import subprocess
import sys

import pytest
from conftest import ROOT

from tifs_vss.core.contract import signals
from tifs_vss.nodes.framework import LOCKSTEP, FrameSync, Input

INPUTS = (Input("air", trigger=True), Input("tifs"))


def _state(k):
    return signals.AircraftState(frame=k, stamp=k * 0.01)


def _air(k):
    return signals.AirData(frame=k, stamp=k * 0.01)


def _run(s, k, t):
    s.offer("tifs", _state(k), t)
    return s.offer("air", _air(k), t)


def test_a_frame_whose_samples_were_all_dropped_still_stalls_and_goes_on():
    s = FrameSync(INPUTS, LOCKSTEP, 1.0)
    for k in range(3):
        assert [f.k for f in _run(s, k, 0.0)] == [k]
    # frozen: frames 3 and 4 fell out of the queue; 5 and 6 are what it finds when it thaws
    for k in (5, 6):
        s.offer("tifs", _state(k), 10.0)
        assert s.offer("air", _air(k), 10.0) == []
    assert s.poll(10.5) == []  # the stall clock started at the first later sample
    frames = s.poll(11.1)
    assert [f.k for f in frames] == [3, 4, 5, 6] and s.stalls == 1
    assert frames[0].ages == {"air": 1, "tifs": 1} and frames[2].ages == {"air": 0, "tifs": 0}
    assert s.lost == frozenset(), "back in step: nothing lost any more"


def test_a_lost_input_delivering_again_is_waited_for_again():
    s = FrameSync((Input("tifs", trigger=True), Input("air")), LOCKSTEP, 1.0)
    _run(s, 0, 0.0)
    s.offer("tifs", _state(1), 0.0)
    (f1,) = s.poll(1.5)
    assert s.lost == {"air"} and f1.ages["air"] == 1
    (f2,) = s.offer("tifs", _state(2), 1.6)  # air lost: not waited for
    assert f2.ages["air"] == 2
    assert s.offer("air", _air(2), 1.61) == []  # air is back, for the frame just computed: late, but back
    assert s.lost == frozenset()
    assert s.offer("tifs", _state(3), 1.62) == [], "frame 3 waits for air again"
    (f3,) = s.offer("air", _air(3), 1.63)
    assert f3.ages == {"tifs": 0, "air": 0}


def test_a_node_left_behind_jumps_to_the_stream_and_a_stray_sample_does_not_move_it():
    s = FrameSync(INPUTS, LOCKSTEP, 1.0)
    _run(s, 0, 0.0)
    s.offer("tifs", _state(500), 0.1)  # one stray (corrupt) frame counter
    assert s.resyncs == 0 and s.next_k == 1
    for k in range(40, 45):  # the graph's stream, far ahead: this node was left behind
        s.offer("tifs", _state(k), 0.2)
    assert s.resyncs == 1 and s.next_k == 41 and s.frames_jumped == 40
    (f41,) = s.offer("air", _air(41), 0.2)
    assert f41.k == 41 and f41.ages["tifs"] == 0


def test_a_jump_keeps_the_stall_clock_of_the_frame_that_was_waiting():
    s = FrameSync(INPUTS, LOCKSTEP, 1.0)
    _run(s, 0, 0.0)
    s.offer("tifs", _state(1), 0.0)  # frame 1 waits for air from t = 0
    t = 0.0
    for k in range(12, 60):  # an upstream racing ahead keeps making this node jump
        t += 0.02
        s.offer("tifs", _state(k), t)
    assert s.resyncs >= 1
    frames = s.poll(1.01)  # 1 s after the first wait, not after the last jump
    assert frames and s.lost == {"air"}


def test_samples_far_beyond_the_pending_frame_are_dropped_and_counted():
    s = FrameSync(INPUTS, LOCKSTEP, 1.0)
    _run(s, 0, 0.0)
    for k in [10_000] * 30 + list(range(20_000, 20_180, 2)) + list(range(30_000, 30_009)):  # repeats, gaps, short
        s.offer("tifs", _state(k), 0.1)
    assert s.stats["tifs"].ahead == 100 and s.stats["tifs"].duplicates == 29 and s.next_k == 1 and s.resyncs == 0
    assert max(len(b) for b in s._buf.values()) <= 2


def test_a_node_frozen_longer_than_the_window_rejoins_the_graph():
    """The fault campaign found it: a safety trip frozen for 16 s (the graph flew 1000 frames on without it) took
    every sample after its thaw as a babbling source's, beyond the window, and never computed a frame again. A run
    of resync_frames consecutive frames of a current input beyond the window is the graph's present: it rejoins."""
    s = FrameSync(INPUTS, LOCKSTEP, 1.0, rejoin_rate=5000.0)  # 50 x real time at 100 Hz (VssNode.REJOIN_SPEEDUP)
    _run(s, 0, 0.0)
    far = s.next_k + s.window + 500
    for k in range(far, far + s.resync_frames - 1):
        assert s.offer("tifs", _state(k), 16.0) == []
    assert s.resyncs == 0 and s.stats["tifs"].ahead == s.resync_frames - 1
    k = far + s.resync_frames - 1
    s.offer("tifs", _state(k), 16.0)  # 16 s idle: the graph can have flown 80,000 frames
    assert s.resyncs == 1 and s.next_k == k
    (f,) = s.offer("air", _air(k), 16.0)
    assert f.k == k and f.ages["tifs"] == 0


def test_a_far_future_stream_the_graph_cannot_have_flown_does_not_move_a_node():
    """The fuzzers' far-future counters (10 million frames ahead, consecutive) while the node computes: no rejoin."""
    s = FrameSync(INPUTS, LOCKSTEP, 1.0, rejoin_rate=5000.0)
    _run(s, 0, 0.0)
    for k in range(10**7, 10**7 + 100):
        s.offer("tifs", _state(k), 0.5)  # 0.5 s idle: at most 2500 frames flown
    assert s.resyncs == 0 and s.next_k == 1 and s.stats["tifs"].ahead == 100


def test_a_wrong_first_counter_does_not_silence_a_node_for_good():
    """Found by fuzzing: a stray later frame as the first trigger (frame 5000 before frame 0 of a new
    run) left the node waiting for frame 5000 while the graph flew 0, 1, 2, ...: silent for good. A run of 10
    consecutive trigger frames back there, with nothing computed for two stall timeouts, rejoins the graph."""
    s = FrameSync(INPUTS, LOCKSTEP, 1.0)
    s.offer("air", _air(5000), 0.0)  # the stray, first
    out = []
    t = 0.0
    for k in range(0, 40):
        t += 0.1
        out += s.offer("tifs", _state(k), t)
        out += s.offer("air", _air(k), t)
        out += s.poll(t)
    assert s.resyncs == 1 and out and out[-1].k == 39 and all(f.ages["tifs"] == 0 for f in out[-5:])
    assert all(f.k < 5000 for f in out)


def test_a_healthy_node_never_jumps_back_for_a_lagging_input():
    s = FrameSync(INPUTS, LOCKSTEP, 1.0)
    for k in range(0, 50):
        _run(s, k, 0.01 * k)
    for k in range(10, 30):  # a stream of old frames (a restarted upstream catching up) while frames go on
        s.offer("air", _air(k), 0.6)
    assert s.resyncs == 0 and s.next_k == 50


def test_a_current_input_never_heard_from_is_waited_for_and_a_k_minus_1_feedback_is_lost_as_before():
    ins = (Input("air", trigger=True), Input("tifs"), Input("vss", previous=True))
    s = FrameSync(ins, LOCKSTEP, 1.0, {"tifs": None, "vss": signals.VssStatus(frame=0, stamp=0.0)})
    assert s.offer("air", _air(0), 0.0) == []  # frame 0 begun; tifs not heard from in this flight
    assert s.poll(30.0) == [] and s.lost == frozenset() and s.stalls == 0, "waits for the first tifs"
    (f0,) = s.offer("tifs", _state(0), 30.1)
    assert f0.ages == {"air": 0, "tifs": 0, "vss": 0}  # vss[-1]: the initial record stands in, as always
    s.offer("air", _air(1), 30.2)
    s.offer("tifs", _state(1), 30.2)
    (f1,) = s.poll(31.3)  # vss[0] never came: a k-1 feedback is lost after the stall, as before
    assert s.lost == {"vss"} and f1.k == 1 and s.stalls == 1
    s.offer("vss", signals.VssStatus(frame=1, stamp=0.01), 31.4)
    s.offer("air", _air(2), 31.4)  # tifs[2] never comes: heard from in this flight, so lost after the stall
    assert s.poll(32.0) == []
    (f2,) = s.poll(32.5)
    assert s.lost == {"tifs"} and f2.ages["tifs"] == 1 and s.stalls == 2


def test_the_frame_idle_time_counts_from_a_frames_arrival_not_from_a_stall_that_computed_it():
    s = FrameSync((Input("tifs", trigger=True), Input("air")), LOCKSTEP, 1.0)
    _run(s, 0, 0.0)
    assert s.frame_idle_time(0.5) == pytest.approx(0.5)
    s.offer("tifs", _state(1), 1.0)  # frame 1 begins; the air data of frame 1 never comes (its source stopped)
    assert s.frame_idle_time(1.5) == pytest.approx(0.5), "a pending frame counts from its arrival"
    (f1,) = s.poll(2.25)  # computed on the stall, the air data lost
    assert f1.k == 1 and s.lost == {"air"}
    assert s.idle_time(3.05) == pytest.approx(0.8)
    assert s.frame_idle_time(3.05) == pytest.approx(2.05), "from frame 1's arrival at 1.0 s"
    (f2,) = s.offer("tifs", _state(2), 3.1)  # the frames go on (air still lost)
    assert f2.k == 2 and s.frame_idle_time(3.2) == pytest.approx(0.1)


def _master_diag(client, key):
    d = client.diagnostic("base_master") or {}
    return int(d.get(key, -1))


@pytest.mark.ros
def test_a_held_frame_master_resends_its_frame_until_the_graph_answers_however_late_it_matches(ros_env):
    """The next flight after a kill and restart did not start: the new endpoints matched more than stall_timeout
    after the frame master's first publish, by then its stall had released the held frame 0 with its servo
    input lost, and it re-sent frame 0 no more. Here the master is held with no servo source for many stall
    timeouts; a subscriber that matches only then still receives frame 0, the servo loop that starts only then
    closes it, and frame 0 is integrated with the servo states (nothing was lost while held)."""
    from tifs_vss.io import convert
    from tifs_vss.nodes.framework import message_type, topic_qos
    from tifs_vss.rig.graph_client import GraphClient, wait_for

    def start(which, *params):
        args = [sys.executable, str(ROOT / "test" / "base_test_nodes.py"), which, "--ros-args"]
        args += ["-p", "clock_mode:=lockstep", "-p", "diagnostics_period:=0.2", *params]
        return subprocess.Popen(args, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    master = start("master", "-p", "stall_timeout:=0.3", "-p", "resend_period:=0.1")
    echo = None
    client = GraphClient("test_held_master")
    try:
        assert wait_for(lambda: client.get_state("base_master", 1.0) == "unconfigured", 60)
        assert client.change_state("base_master", "configure") and client.change_state("base_master", "activate")
        # ten re-sends at 0.1 s: three stall timeouts and more, held at frame 0 with no servo states
        resent = wait_for(lambda: _master_diag(client, "resends") >= 10, 30)
        assert resent, f"the held master stopped re-sending frame 0: {client.diagnostic('base_master')}"
        assert _master_diag(client, "servo.lost") == 0 and _master_diag(client, "stalls") == 0
        states = {}
        client.subscribe(
            "/tifs/state",
            message_type("tifs"),
            lambda m: states.setdefault(m.frame, convert.from_msg(m)),
            topic_qos("tifs"),
        )
        assert wait_for(lambda: 0 in states, 30), "a subscriber that matched late never received the held frame"
        echo = start("echo")
        assert wait_for(lambda: client.get_state("base_servo_echo", 1.0) == "unconfigured", 60)
        assert client.change_state("base_servo_echo", "configure") and client.change_state(
            "base_servo_echo", "activate"
        )
        assert wait_for(lambda: _master_diag(client, "servo.received") >= 1, 30)
        assert client.set_parameter("base_master", "hold_frame", 5)[0]
        assert wait_for(lambda: 5 in states, 30)
        x = 0.0
        for k in range(1, 6):  # the echo's law u[k] = x[k] + 1 from frame 0 on: frame 0 had its servo states
            x = x + 0.01 * (x + 1.0)
            assert states[k].q == x, (k, states[k].q, x)
        assert _master_diag(client, "servo.lost") == 0 and _master_diag(client, "stalls") == 0
    finally:
        for proc in (master, echo):
            if proc is not None and proc.poll() is None:
                proc.terminate()
                proc.wait(timeout=15)
        client.close()
