"""tifs_vss.nodes.framework: the frame synchronizer, parameters, lifecycle and diagnostics.

The synchronizer is checked directly against the frame protocol of docs/architecture.md (frame k waits
for every input of frame k and the k-1 feedbacks; real time takes the latest), then the same rules are
checked end to end with a real node process (test/base_test_nodes.py) over real DDS on loopback, with this
test process as the other node: it publishes the inputs frame by frame and drives the lifecycle services.
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time

import pytest
from conftest import ROOT

from tifs_vss.core.contract import signals
from tifs_vss.nodes.framework import LOCKSTEP, REALTIME, FrameSync, Input, ParamSpec

RELAY = [sys.executable, str(ROOT / "test" / "base_test_nodes.py")]


def _state(k, q=0.0, stamp=None):
    r = signals.AircraftState(frame=k, q=q)
    r.stamp = k * 0.01 if stamp is None else stamp
    return r


def _air(k):
    return signals.AirData(frame=k, stamp=k * 0.01)


def _vss(k):
    return signals.VssStatus(frame=k, stamp=k * 0.01)


def _same(a, b) -> bool:
    """Records equal field for field, NaN equal to NaN (bit-identical resends)."""
    da, db = signals.to_dict(a), signals.to_dict(b)
    return da.keys() == db.keys() and all(
        (isinstance(v, float) and math.isnan(v) and math.isnan(db[k])) or v == db[k] for k, v in da.items()
    )


INPUTS = (Input("tifs", trigger=True), Input("air"), Input("vss", previous=True))


# ---------------------------------------------------------------------------------------------------------
# The synchronizer alone
# ---------------------------------------------------------------------------------------------------------
def test_lockstep_waits_for_every_input_of_frame_k_and_the_k_minus_1_feedback():
    s = FrameSync(INPUTS, LOCKSTEP, 1.0, {"vss": _vss(0)})
    assert s.offer("air", _air(0), 0.0) == []
    (f0,) = s.offer("tifs", _state(0), 0.0)  # vss[-1]: the initial record stands in
    assert f0.k == 0 and f0.ages == {"tifs": 0, "air": 0, "vss": 0}
    assert s.offer("tifs", _state(1), 0.1) == []
    assert s.offer("air", _air(1), 0.1) == []  # still waiting for vss[0]
    assert s.waiting_for() == ["vss"]
    (f1,) = s.offer("vss", _vss(0), 0.1)
    assert f1.k == 1 and f1.inputs["vss"].frame == 0 and f1.inputs["air"].frame == 1
    assert f1.stamp == pytest.approx(0.01)


def test_lockstep_releases_frames_in_order_when_inputs_arrive_early():
    s = FrameSync(INPUTS, LOCKSTEP, 1.0, {"vss": _vss(0)})
    for k in range(3):
        s.offer("air", _air(k), 0.0)
        s.offer("vss", _vss(k), 0.0)
    frames = []
    for k in (0, 1, 2):
        frames += s.offer("tifs", _state(k), 0.0)
    assert [f.k for f in frames] == [0, 1, 2]
    assert [f.inputs["vss"].frame for f in frames] == [0, 0, 1]  # k-1 feedback (initial at k=0)


def test_lockstep_stall_loses_the_missing_input_and_its_age_grows():
    s = FrameSync(INPUTS, LOCKSTEP, 0.5, {"vss": _vss(0)})
    s.offer("air", _air(0), 0.0)
    s.offer("tifs", _state(0), 0.0)
    s.offer("vss", _vss(0), 0.0)
    s.offer("tifs", _state(1), 1.0)  # air[1] never comes
    assert s.poll(1.2) == []  # not yet past stall_timeout
    (f1,) = s.poll(1.6)
    assert f1.ages["air"] == 1 and s.lost == {"air"} and s.stalls == 1
    s.offer("vss", _vss(1), 1.7)
    (f2,) = s.offer("tifs", _state(2), 1.7)  # a lost input is no longer waited for
    assert f2.ages["air"] == 2 and s.stats["air"].age == 2 and s.stats["air"].lost == 1
    s.offer("vss", _vss(2), 1.8)
    s.offer("air", _air(3), 1.8)  # the input comes back
    (f3,) = s.offer("tifs", _state(3), 1.8)
    assert f3.ages["air"] == 0 and s.lost == frozenset()


def test_an_input_of_two_stall_timeouts_waits_out_its_sources_stall_and_the_frame_stalls_once():
    """The servos' heartbeat (``stall_timeouts=2``): the safety trip decides frame k only after its own stall on
    the data both wait for, so the servos must not step on without that decision (a trip, or a dump the rig sent
    when the frame master died, would otherwise be discarded as late)."""
    inputs = (Input("vss", trigger=True, stall_timeouts=2), Input("tifs"), Input("air"))
    s = FrameSync(inputs, LOCKSTEP, 1.0)
    for k in (0, 1):
        s.offer("tifs", _state(k), 0.0)
        s.offer("air", _air(k), 0.0)
    s.offer("vss", _vss(0), 0.0)
    s.offer("tifs", _state(2), 1.0)  # frame 2 begins; air[2] and vss[2] never come
    assert [f.k for f in s.offer("vss", _vss(1), 1.0)] == [1]
    assert s.poll(2.1) == [] and s.lost == {"air"} and s.stalls == 1  # one timeout: air lost, vss still awaited
    (f2,) = s.offer("vss", _vss(2), 2.5)  # the source's decision, after its own stall: used, fresh
    assert f2.k == 2 and f2.ages["vss"] == 0 and f2.ages["air"] == 1
    s.offer("tifs", _state(3), 3.0)  # frame 3: vss[3] never comes (the source is dead)
    assert s.poll(4.1) == [] and s.stalls == 1
    (f3,) = s.poll(5.1)  # two timeouts: lost; one stall of frame 3 for both of its lost inputs
    assert f3.k == 3 and f3.ages["vss"] == 1 and s.lost == {"air", "vss"} and s.stalls == 2


def test_a_new_flight_has_its_own_ages_and_its_frame_0_is_not_out_of_order():
    """The fault campaign read a node's age_frames_max across flights (a killed input's 15,000 frames showed in
    every later flight of the process); a reset (activation: a new flight) starts the per-flight figures again."""
    s = FrameSync(INPUTS, LOCKSTEP, 0.5, {"vss": _vss(0)})
    s.offer("air", _air(0), 0.0)
    s.offer("tifs", _state(0), 0.0)
    s.offer("vss", _vss(0), 0.0)
    s.offer("tifs", _state(1), 1.0)
    s.poll(1.6)  # air lost: age 1
    for k in range(2, 40):
        s.offer("vss", _vss(k - 1), 2.0)
        s.offer("tifs", _state(k), 2.0)
    assert s.stats["air"].age_max == 39 and s.stats["tifs"].last_frame == 39
    s.reset()
    s.offer("air", _air(0), 3.0)
    s.offer("tifs", _state(0), 3.0)
    st = s.stats["tifs"]
    assert st.out_of_order == 0 and st.last_frame == 0 and s.stats["air"].age_max == 0
    assert s.stats["air"].lost == 1 and st.received == 41  # the counters are kept


def test_lockstep_duplicate_trigger_asks_for_a_resend_and_counters_count():
    s = FrameSync(INPUTS, LOCKSTEP, 1.0, {"vss": _vss(0)})
    s.offer("air", _air(0))
    s.offer("tifs", _state(0))
    (again,) = s.offer("tifs", _state(0))
    assert again.resend and again.k == 0
    s.offer("air", _air(0))
    s.offer("air", _air(3))  # 1 and 2 missing
    s.offer("air", _air(2))  # late fill: out of order
    st = s.stats
    assert st["tifs"].duplicates == 1 and st["air"].duplicates == 1
    assert st["air"].out_of_order == 1 and st["air"].missing == 1


def test_realtime_computes_on_the_trigger_with_the_latest_of_the_rest():
    s = FrameSync(INPUTS, REALTIME, 1.0, {"vss": _vss(0), "air": _air(0)})
    s.offer("air", _air(0))
    (f0,) = s.offer("tifs", _state(0))
    assert f0.ages == {"tifs": 0, "air": 0, "vss": 0}
    s.offer("vss", _vss(0))
    s.offer("vss", _vss(1))  # newer than frame 1 needs (k-1 = 0): must not be used
    (f1,) = s.offer("tifs", _state(1))
    assert f1.inputs["vss"].frame == 0 and f1.ages["air"] == 1 and s.stats["air"].late == 1
    (f4,) = s.offer("tifs", _state(4))  # 2 and 3 never came
    assert s.skipped == 2 and f4.ages["air"] == 4 and f4.inputs["vss"].frame == 1
    assert s.offer("tifs", _state(3)) == []  # an old trigger is never computed


def test_realtime_falls_back_to_the_frame_master_clock_when_the_trigger_dies():
    """A node whose trigger source dies must not go silent: the safety trip must still trip on the age."""
    ins = (Input("air", trigger=True), Input("tifs"))
    s = FrameSync(ins, REALTIME, 1.0, {}, clock="tifs", trigger_timeout=3)
    for k in range(3):
        s.offer("tifs", _state(k))
        assert len(s.offer("air", _air(k))) == 1
    frames = [f for k in range(3, 10) for f in s.offer("tifs", _state(k))]  # air is dead from frame 3 on
    assert [f.k for f in frames] == [6, 7, 8, 9]  # more than 3 frames behind: computed on the clock
    assert [f.ages["air"] for f in frames] == [4, 5, 6, 7] and s.clock_frames == 4
    assert s.offer("air", _air(5)) == []  # the old trigger coming back is never computed twice


def test_synchronizer_rejects_bad_input_sets():
    with pytest.raises(ValueError, match="exactly one trigger"):
        FrameSync((Input("tifs"), Input("air")), LOCKSTEP)
    with pytest.raises(ValueError, match="clock mode"):
        FrameSync(INPUTS, "fast")


def test_param_spec_states_unit_and_range():
    spec = ParamSpec("frame_rate", 100.0, "Hz", "frame rate", 1.0, 1000.0)
    assert spec.check(100) is None  # an integer is fine for a float
    assert spec.check(5000.0) == "a value in [1, 1000] Hz"
    assert spec.check(math.nan) is not None and spec.check("fast") is not None
    d = spec.descriptor()
    assert d.description.endswith("[Hz]") and d.floating_point_range[0].to_value == 1000.0 and d.read_only
    assert ParamSpec("m", "a", choices=("a", "b")).check("c") == "one of ['a', 'b']"


# ---------------------------------------------------------------------------------------------------------
# Parameters at start-up: a bad value stops the process with name, value and range
# ---------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "args, expected",
    [
        (["-p", "frame_rate:=5000.0"], "parameter 'frame_rate': got 5000.0, expected a value in [1, 1000] Hz"),
        (["-p", "gain:=-1.0"], "parameter 'gain': got -1.0, expected a value in [0, 10]"),
        (["-p", "flavour:=odd"], "parameter 'flavour': got 'odd', expected one of ['plain', 'fancy']"),
        (["-p", "depth:=12"], "parameter 'depth': got 12, expected an integer in [1, 9] frames"),
        (["-p", "clock_mode:=fast"], "parameter 'clock_mode': got 'fast', expected one of ['lockstep', 'realtime']"),
    ],
)
def test_bad_parameter_fails_at_start_up(args, expected, ros_env):
    proc = subprocess.run([*RELAY, "--ros-args", *args], capture_output=True, text=True, timeout=60, env=ros_env)
    assert proc.returncode == 2, proc.stderr
    assert expected in proc.stderr and "Traceback" not in proc.stderr


def test_bad_parameter_in_a_params_file_fails_at_start_up(tmp_path, ros_env):
    f = tmp_path / "nodes.yaml"
    f.write_text("/**:\n  ros__parameters:\n    frame_rate: 100\nbase_relay:\n  ros__parameters:\n    gain: 11\n")
    proc = subprocess.run(
        [*RELAY, "--ros-args", "--params-file", str(f)], capture_output=True, text=True, timeout=60, env=ros_env
    )
    assert proc.returncode == 2
    assert "parameter 'gain': got 11.0, expected a value in [0, 10]" in proc.stderr


def test_help_prints_usage_and_exits_0(ros_env):
    proc = subprocess.run([*RELAY, "--help"], capture_output=True, text=True, timeout=60, env=ros_env)
    assert proc.returncode == 0
    assert "/tifs/state" in proc.stdout and "frame_rate = 100.0 [Hz]" in proc.stdout


# ---------------------------------------------------------------------------------------------------------
# A real node process over DDS
# ---------------------------------------------------------------------------------------------------------
class Harness:
    """This test process as the other node: publishes tifs/air/vss, listens to gust/enable, runs lifecycle."""

    def __init__(self, client):
        from tifs_vss.io import convert
        from tifs_vss.nodes.framework import message_type, topic_qos

        self.client, self.convert = client, convert
        self.pubs = {
            p: client.publisher(t, message_type(p), topic_qos(p))
            for p, t in (("tifs", "/tifs/state"), ("air", "/tifs/air_data"), ("vss", "/vss/status"))
        }
        self.gust, self.enable = [], []
        self.subs = {
            "gust": client.subscribe(
                "/gust/estimate", message_type("gust"), lambda m: self.gust.append(convert.from_msg(m)), 100
            ),
            "enable": client.subscribe(
                "/vss/engage_enable", message_type("enable"), lambda m: self.enable.append(convert.from_msg(m)), 100
            ),
        }

    def send(self, prefix, record):
        self.pubs[prefix].publish(self.convert.to_msg(record))

    def wait_gust(self, n, timeout=10.0):
        from tifs_vss.rig.graph_client import wait_for

        return wait_for(lambda: len(self.gust) >= n, timeout)

    def matched(self):
        from node_harness import wait_matched

        wait_matched(self.pubs, self.subs, 20, "base_relay")
        return True


@pytest.fixture()
def client():
    from tifs_vss.rig.graph_client import GraphClient

    c = GraphClient("test_node_base")
    yield c
    c.close()


def _start(ros_env, *params):
    args = [*RELAY, "--ros-args", "-p", "diagnostics_period:=0.2", *params]
    return subprocess.Popen(args, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        rc = proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
        rc = proc.wait()
    return rc, proc.stderr.read()


@pytest.mark.ros
def test_lifecycle_lockstep_frames_diagnostics_and_clean_exit(client, ros_env):
    from tifs_vss.rig.graph_client import wait_for

    # the stall timeout outlasts this test's own turn (a /diagnostics report, then a send) on a loaded machine:
    # frame 1 must wait for vss[0], which a stall would lose
    proc = _start(ros_env, "-p", "clock_mode:=lockstep", "-p", "stall_timeout:=2.0", "-p", "gain:=3.0")
    try:
        h = Harness(client)
        assert wait_for(lambda: client.get_state("base_relay", 1.0) == "unconfigured", 30)
        assert client.count_publishers("/gust/estimate") == 0
        assert client.change_state("base_relay", "configure")
        # its subscriptions (made at configure) are matched by our publishers: it is discovered as configured
        assert wait_for(lambda: all(p.get_subscription_count() >= 1 for p in h.pubs.values()), 20)
        assert client.count_publishers("/gust/estimate") == 0, "an inactive node publishes nothing"
        assert client.change_state("base_relay", "activate")
        assert h.matched()
        # frame 0: the k-1 feedback is the initial record
        h.send("air", _air(0))
        h.send("tifs", _state(0, q=0.5))
        assert h.wait_gust(1)
        g0 = h.gust[0]
        assert (g0.frame, g0.q_g, g0.alpha_g, g0.airspeed_g) == (0, 1.5, 0.0, 0.0)
        # frame 1 waits for vss[0]
        h.send("tifs", _state(1, q=1.0))
        h.send("air", _air(1))

        def has_frame_1():  # the node took tifs[1] and air[1]: all it lacks for frame 1 is vss[0]
            d = client.diagnostic("base_relay") or {}
            return d if (d.get("tifs.received"), d.get("air.received")) == ("2", "2") else None

        d = wait_for(has_frame_1, 10)
        assert d and d["waiting_for"] == "vss", d
        assert len(h.gust) == 1, "lockstep must wait for the k-1 feedback"
        h.send("vss", _vss(0))
        assert h.wait_gust(2)
        assert h.gust[1].frame == 1 and h.gust[1].airspeed_g == 0.0 and h.gust[1].stamp == pytest.approx(0.01)
        # a duplicate trigger re-sends frame 1's outputs, identical
        h.send("tifs", _state(1, q=1.0))
        assert h.wait_gust(3)
        assert _same(h.gust[2], h.gust[1])
        # a stall: air[2] never comes; after stall_timeout the frame goes with air[1], age 1
        h.send("vss", _vss(1))
        h.send("tifs", _state(2, q=2.0))
        assert h.wait_gust(4, timeout=10)
        g2 = h.gust[3]
        assert (g2.frame, g2.alpha_g, g2.beta_g) == (2, 1.0, 1.0)
        diag = wait_for(lambda: (d := client.diagnostic("base_relay")) and d.get("air.lost") == "1" and d, 5)
        assert diag["level"] == 2 and "air" in diag["message"]  # ERROR: an input lost
        assert diag["tifs.duplicates"] == "1" and diag["frames_computed"] == "3" and diag["stalls"] == "1"
        assert diag["lifecycle_state"] == "active" and diag["clock_mode"] == "lockstep"
        # deactivate: the node leaves the VSS disengaged on its way out
        n_enable = len(h.enable)
        assert client.change_state("base_relay", "deactivate")
        assert wait_for(lambda: len(h.enable) > n_enable, 5)
        assert h.enable[-1].engage is False
        assert client.get_state("base_relay") == "inactive"
        assert wait_for(lambda: client.count_publishers("/gust/estimate") == 0, 10), "deactivated: no publisher"
        assert wait_for(lambda: h.subs["enable"].get_publisher_count() == 0, 10)
        # active again, then SIGINT: status 0, disengaged on the wire
        assert client.change_state("base_relay", "activate")
        assert wait_for(lambda: h.subs["enable"].get_publisher_count() >= 1, 10), "the new heartbeat publisher"
        n_enable = len(h.enable)
    finally:
        rc, err = _stop(proc)
    assert rc == 0, err
    assert wait_for(lambda: len(h.enable) > n_enable, 5), "no disengaged heartbeat at shutdown"
    assert h.enable[-1].engage is False


@pytest.mark.ros
def test_realtime_runs_on_the_trigger_and_reports_latency(client, ros_env):
    from tifs_vss.rig.graph_client import wait_for

    # every trigger is computed here: a queue that holds them all (the default of 1 keeps only the newest, below)
    proc = _start(ros_env, "-p", "clock_mode:=realtime", "-p", "realtime_queue_depth:=100")
    try:
        h = Harness(client)
        assert wait_for(lambda: client.get_state("base_relay", 1.0) == "unconfigured", 30)
        assert client.change_state("base_relay", "configure") and client.change_state("base_relay", "activate")
        assert h.matched()
        h.send("air", _air(0))
        assert wait_for(lambda: (client.diagnostic("base_relay") or {}).get("air.received") == "1", 10)
        for k in range(5):  # only the trigger: the latest air (frame 0) is used, older by k frames
            h.send("tifs", _state(k, stamp=time.time()))
            time.sleep(0.01)
        assert h.wait_gust(5)
        assert [g.beta_g for g in h.gust] == [0.0, 1.0, 2.0, 3.0, 4.0]
        h.send("tifs", _state(9, stamp=time.time()))  # 5..8 skipped
        assert h.wait_gust(6)
        diag = wait_for(lambda: (d := client.diagnostic("base_relay")) and d.get("frame") == "9" and d, 5)
        assert diag["frames_skipped"] == "4" and diag["air.late"] == "5"
        assert float(diag["tifs.latency_ms_max"]) > 0.0  # receive time minus stamp: measured, not bounded
    finally:
        rc, err = _stop(proc)
    assert rc == 0, err


@pytest.mark.ros
def test_realtime_a_node_that_fell_behind_takes_the_newest_trigger_not_the_backlog(client, ros_env):
    """realtime_queue_depth 1 (the default): a node frozen while five frames went by computes the newest one when
    it runs again, and counts the four it skipped, instead of working off the backlog (docs/performance.md)."""
    import signal

    from tifs_vss.rig.graph_client import wait_for

    proc = _start(ros_env, "-p", "clock_mode:=realtime")
    try:
        h = Harness(client)
        assert wait_for(lambda: client.get_state("base_relay", 1.0) == "unconfigured", 30)
        assert client.change_state("base_relay", "configure") and client.change_state("base_relay", "activate")
        assert h.matched()
        h.send("air", _air(0))
        h.send("tifs", _state(0, stamp=time.time()))
        assert h.wait_gust(1)
        proc.send_signal(signal.SIGSTOP)  # the node falls behind: five triggers while it cannot run
        try:
            for k in range(1, 6):
                h.send("tifs", _state(k, stamp=time.time()))
                time.sleep(0.01)
            time.sleep(0.2)  # frozen a while after the last trigger
        finally:
            proc.send_signal(signal.SIGCONT)
        diag = wait_for(lambda: (d := client.diagnostic("base_relay")) and d.get("frame") == "5" and d, 10)
        assert diag and diag["frames_skipped"] == "4", diag
        assert h.wait_gust(2)  # frame 5's output went out before the diagnostics that show frame 5
        assert [g.frame for g in h.gust] == [0, 5], "the newest trigger only"
    finally:
        rc, err = _stop(proc)
    assert rc == 0, err


# ---------------------------------------------------------------------------------------------------------
# The frame master closing a loop with a second node process
# ---------------------------------------------------------------------------------------------------------
def _start_named(which, ros_env, *params):
    args = [*RELAY[:2], which, "--ros-args", "-p", "diagnostics_period:=0.2", *params]
    return subprocess.Popen(args, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _closed_loop(x0, dt, n):
    """x[k+1] = x[k] + dt (x[k] + 1), the master's plant with the echo's law, in the same float operations."""
    xs = [x0]
    for _ in range(n):
        xs.append(xs[-1] + dt * (xs[-1] + 1.0))
    return xs


@pytest.mark.ros
def test_frame_master_lockstep_holds_runs_and_survives_a_dead_loop(client, ros_env):
    from rosgraph_msgs.msg import Clock

    from tifs_vss.io import convert
    from tifs_vss.nodes.framework import message_type, topic_qos
    from tifs_vss.rig.graph_client import wait_for

    echo = _start_named("echo", ros_env, "-p", "clock_mode:=lockstep")
    # stall_timeout 1 s: with less, a loaded machine (make test on 2 cores) may declare the echo lost mid-loop
    master = _start_named("master", ros_env, "-p", "clock_mode:=lockstep", "-p", "stall_timeout:=1.0")
    states, clocks = {}, []
    client.subscribe(
        "/tifs/state",
        message_type("tifs"),
        lambda m: states.setdefault(m.frame, convert.from_msg(m)),
        topic_qos("tifs"),
    )
    client.subscribe("/clock", Clock, lambda m: clocks.append(m.clock.sec + 1e-9 * m.clock.nanosec), 10)
    try:
        for name in ("base_servo_echo", "base_master"):
            assert wait_for(lambda n=name: client.get_state(n, 1.0) == "unconfigured", 30)
            assert client.change_state(name, "configure") and client.change_state(name, "activate")

        def held_at(k):  # the master has the echo's frame k (re-sending frame k until then) and holds there
            d = client.diagnostic("base_master") or {}
            return d if d.get("held") == "True" and int(d.get("servo.received", 0)) >= k + 1 else None

        # held at frame 0: the master re-publishes frame 0 until the loop has it, and does not move on
        assert wait_for(lambda: 0 in states, 10)
        d = wait_for(lambda: held_at(0), 10)
        assert d and d["master_frame"] == "0" and max(states) == 0, d
        ok, why = client.set_parameter("base_master", "hold_frame", 50)
        assert ok, why
        assert wait_for(lambda: 50 in states, 20)
        d = wait_for(lambda: held_at(50), 10)
        assert d and d["master_frame"] == "50" and max(states) == 50, ("held at frame 50", d)
        xs = _closed_loop(0.0, 0.01, 50)
        assert [states[k].q for k in range(51)] == xs  # bit-identical: the lockstep loop is the recursion
        assert clocks[-1] == pytest.approx(0.5) and all(b >= a for a, b in zip(clocks, clocks[1:], strict=False))
        bad, _ = client.set_parameter("base_master", "frame_rate", 50.0)
        assert not bad, "frame_rate is read-only while running"
        # the loop dies (kill -9): after stall_timeout the master declares servo lost and frames go on
        echo.kill()
        echo.wait()
        assert client.set_parameter("base_master", "hold_frame", 80)[0]
        assert wait_for(lambda: 80 in states, 20)
        diag = wait_for(lambda: (d := client.diagnostic("base_master")) and d.get("master_frame") == "80" and d, 5)
        assert diag["servo.lost"] == "1"
        assert diag["level"] == 2 and int(diag["servo.age_frames"]) >= 25
        u50 = xs[50] + 1.0  # the last servo sample: the master holds it (age grows) and integrates on
        x = states[51].q
        for _ in range(51, 80):
            x = x + 0.01 * u50
        assert states[51].q == xs[50] + 0.01 * u50 and states[80].q == x
    finally:
        rc_m, err_m = _stop(master)
        _stop(echo)
    assert rc_m == 0, err_m


@pytest.mark.ros
def test_frame_master_realtime_keeps_the_wall_clock_schedule(client, ros_env):
    from tifs_vss.io import convert
    from tifs_vss.nodes.framework import message_type, topic_qos
    from tifs_vss.rig.graph_client import wait_for

    echo = _start_named("echo", ros_env, "-p", "clock_mode:=realtime")
    master = _start_named("master", ros_env, "-p", "clock_mode:=realtime")
    states, received = {}, {}

    def on_state(m):
        received.setdefault(m.frame, time.time())
        states.setdefault(m.frame, convert.from_msg(m))

    client.subscribe("/tifs/state", message_type("tifs"), on_state, topic_qos("tifs"))
    try:
        for name in ("base_servo_echo", "base_master"):
            assert wait_for(lambda n=name: client.get_state(n, 1.0) == "unconfigured", 30)
            assert client.change_state(name, "configure") and client.change_state(name, "activate")
        assert wait_for(lambda: 0 in states, 10)
        assert client.set_parameter("base_master", "hold_frame", 200)[0]
        assert wait_for(lambda: 200 in states, 30)
        ks = sorted(k for k in states if k > 0)  # a frame that overran is integrated but not published
        # real time never runs ahead of the wall clock: no frame arrives before its deadline (its stamp; 1 ms for
        # the master's pairing of the monotonic deadline with the system clock). An ordering: lateness passes.
        early = {k: states[k].stamp - received[k] for k in ks if received[k] < states[k].stamp - 1e-3}
        assert not early, f"frames received before their deadlines [s early]: {dict(list(early.items())[:5])}"
        gaps = [(states[b].stamp - states[a].stamp) - 0.01 * (b - a) for a, b in zip(ks[1:], ks[2:], strict=False)]
        assert all(abs(g) < 1e-6 for g in gaps), "stamps are the deadlines, k dt apart"
        diag = wait_for(lambda: (d := client.diagnostic("base_master")) and d.get("master_frame") == "200" and d, 5)
        published = len([k for k in states if k > 0])
        assert published + int(diag["frames_overrun"]) == 200  # every frame integrated, published or counted
        assert "lateness_ms_p99" in diag and "servo.latency_ms_p50" in diag
        # with the latest servo of each frame the plant is x[k+1] = x[k] + dt u, u from some frame <= k
        assert states[200].q > 0.0
    finally:
        rc_m, err_m = _stop(master)
        rc_e, err_e = _stop(echo)
    assert rc_m == 0, err_m
    assert rc_e == 0, err_e
