"""The servo box over Zenoh (tifs_vss/stations/servo_box.py) with the VSS-side bridge node
(tifs_vss/nodes/zenoh_servo_bridge.py), each in its own process; this process plays the rest of the graph over
DDS (loopback, this session's domain) and, where it needs to see the box directly, is a Zenoh peer too.

* Through the link the servos are the same core block: the box's servo states equal the ServoEmulator's,
  frame for frame, while engaged and when the engage-enable heartbeat stops (report Section VIII fail-safe).
* kill -9 of the VSS side: the box hands its surfaces to the safety pilot by itself, after exactly the
  block's heartbeat_timeout_frames frames of its own clock, within the documented bound (plus the box's own
  measured scheduling delay).
* kill -9 of the box: the bridge reports the link lost within its heartbeat bound and forwards no servo state
  after that; a new box on the same endpoint brings the link back.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import ROOT
from node_harness import same, wait_matched
from test_node_servo_emulator import SAFETY, _frame
from test_zenoh_link import free_port, read_event

from tifs_vss.core.blocks import servo
from tifs_vss.core.contract import patch_panel
from tifs_vss.io import convert
from tifs_vss.io import zenoh_link as zl
from tifs_vss.nodes.framework import message_type, topic_qos
from tifs_vss.rig.graph_client import GraphClient, wait_for

pytestmark = pytest.mark.ros
BRIDGE = "zenoh_servo_bridge"


def frame_inputs(k: int, sequence: int) -> dict:
    """The inputs of frame k that the servo_emulator node's own test feeds it (the same numbers, so the two
    tests check the same thing: the servos behind the link are the servos in the graph)."""
    return dict(zip(("cmd", "safety_pilot", "tifs", "enable"), _frame(k, sequence), strict=True))


def expected_step(block, ins, with_enable: bool):
    tifs = ins["tifs"]
    return block.step(
        0.01,
        ins["cmd"],
        ins["enable"] if with_enable else None,
        ins["safety_pilot"],
        tifs.dynamic_pressure,
        tifs.alpha,
        airspeed=tifs.airspeed,
        altitude=tifs.altitude,
        frame=ins["cmd"].frame,
        stamp=ins["cmd"].stamp,
    )


def link_both_ways(diag: dict | None) -> bool:
    """The bridge hears the box and the box hears the bridge (its heartbeat says so): each side's Zenoh session
    knows the other's subscribers, so the first frame sent is not lost to an undeclared subscriber."""
    d = diag or {}
    return d.get("servo_link") == "up" and d.get("servo_link.box_hears_us") == "True"


class Rig:
    """The servo box and the bridge node (child processes), or the graph's own servo_emulator node
    (``servos="emulated"``, the DDS baseline), and this process as the rest of the graph."""

    def __init__(self, env: dict, clock: str = "lockstep", servos: str = "zenoh", certs: str | None = None):
        self.env, self.certs = env, certs
        self.port = free_port()
        self.endpoint = f"{'tls' if certs else 'tcp'}/127.0.0.1:{self.port}"
        self.node = BRIDGE if servos == "zenoh" else "servo_emulator"
        self.box = self.start_box() if servos == "zenoh" else None
        self.client = GraphClient("test_servo_box")
        panel = patch_panel.default()
        self.pubs = {
            p: self.client.publisher(panel.topics[p].topic, message_type(p), topic_qos(p))
            for p in ("cmd", "safety_pilot", "tifs", "enable")
        }
        self.servo: list = []
        self.servo_wall: list[float] = []
        self.sub = self.client.subscribe(
            panel.topics["servo"].topic, message_type("servo"), self._on_servo, topic_qos("servo")
        )
        params = {"clock_mode": clock, "stall_timeout": 0.3, "diagnostics_period": 0.2}
        if servos == "zenoh":
            args = [sys.executable, "-m", "tifs_vss.nodes.zenoh_servo_bridge", "--ros-args"]
            params["endpoint"] = self.endpoint
            if certs:  # an empty `-p certs:=` is not a valid ROS argument
                params["certs"] = certs
        else:
            from node_harness import ros2_run

            args = [ros2_run("servo_emulator"), "--ros-args"]
        for k, v in params.items():
            args += ["-p", f"{k}:={v}"]
        self.bridge = subprocess.Popen(
            args, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )

    def start_box(self) -> subprocess.Popen:
        extra = ["--certs", self.certs] if self.certs else []
        box = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "tifs_vss.cli",
                "servo-box",
                "--listen",
                self.endpoint,
                "--json",
                "--status-period",
                "0.5",
                *extra,
            ],
            cwd=ROOT,
            env=self.env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.box_ready = read_event(box, "ready")
        return box

    def _on_servo(self, msg) -> None:
        self.servo.append(convert.from_msg(msg))
        self.servo_wall.append(time.monotonic())

    def bring_up(self) -> None:
        c = self.client
        n = self.node
        assert wait_for(lambda: self.bridge.poll() is not None or c.get_state(n, 0.5) == "unconfigured", 30)
        assert self.bridge.poll() is None, self.bridge.stdout.read()
        assert c.change_state(n, "configure"), (c.diagnostic(n) or {}).get("message")
        assert c.change_state(n, "activate")
        wait_matched(self.pubs, {"servo": self.sub}, 30, n)
        if self.box is not None:
            assert wait_for(lambda: link_both_ways(c.diagnostic(n)), 30), c.diagnostic(n)

    def send(self, ins: dict, with_enable: bool = True) -> None:
        for p in ("cmd", "safety_pilot", "tifs"):
            self.pubs[p].publish(convert.to_msg(ins[p]))
        if with_enable:
            self.pubs["enable"].publish(convert.to_msg(ins["enable"]))

    def wait_servo(self, n: int, timeout: float = 15.0) -> list:
        assert wait_for(lambda: len(self.servo) >= n, timeout), (len(self.servo), n, self.client.diagnostic(BRIDGE))
        return self.servo

    def close(self) -> tuple[str, str]:
        outs = []
        for proc, sig in ((self.bridge, signal.SIGINT), (self.box, signal.SIGTERM)):
            if proc is None:
                outs.append("")
                continue
            if proc.poll() is None:
                proc.send_signal(sig)
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            outs.append(proc.stdout.read() if proc.stdout else "")
        self.client.close()
        return outs[0], outs[1]


@pytest.fixture()
def rig(ros_env):
    r = Rig(ros_env)
    try:
        r.bring_up()
        yield r
    finally:
        r.close()


def test_the_box_is_the_servo_emulator_frame_for_frame_and_fails_safe_without_heartbeat(rig):
    block = servo.ServoEmulator(servo.load_config("servos.yaml"))
    expected = []
    n_engaged, n_frozen = 40, 20
    for k in range(n_engaged + n_frozen):
        ins = frame_inputs(k, sequence=k + 1)
        if k == 0:
            block.reset(ins["safety_pilot"])
        beating = k < n_engaged  # then the safety trip freezes: no engage-enable any more
        rig.send(ins, with_enable=beating)
        expected.append(expected_step(block, ins, with_enable=beating))
        rig.wait_servo(k + 1)
    got = rig.servo
    for k, (g, e) in enumerate(zip(got, expected, strict=True)):
        assert g.frame == k and same(g, e) == [], (k, same(g, e))
    assert got[n_engaged - 1].vss_engaged and not got[-1].vss_engaged and not got[-1].heartbeat_fresh
    assert got[-1].elevator.command == pytest.approx(SAFETY.elevator)  # back to the safety pilot
    diag = rig.client.diagnostic(BRIDGE)
    assert diag["servo_link"] == "up" and diag["servo_link.payloads_refused"] == "0"
    assert float(diag["servo_link.round_trip_ms_p50"]) > 0.0


def _box_events(box: subprocess.Popen, names: set[str], timeout: float) -> dict[str, dict]:
    import json

    found: dict[str, dict] = {}
    done = threading.Event()

    def reader():
        for line in box.stdout:
            try:
                ev = json.loads(line)
            except ValueError:
                continue
            if ev.get("event") in names and ev["event"] not in found:
                found[ev["event"]] = ev
                if set(found) == names:
                    done.set()
                    return

    threading.Thread(target=reader, daemon=True).start()
    done.wait(timeout)
    return found


class BoxWatcher:
    """A Zenoh peer of this process on the box's endpoint: the servo states the box sends, as it sends them."""

    def __init__(self, endpoint: str):
        self.endpoint = endpoint
        self.seen: list = []

    def __enter__(self) -> list:
        self.link = zl.open_session("loopback", connect=[self.endpoint], warn=lambda w: None)
        key = zl.key_expr("tifs", "servo/state")
        self.sub = zl.subscribe_records(self.link.session, key, "ServoStates", lambda r, _raw: self.seen.append(r))
        return self.seen

    def __exit__(self, *exc) -> None:
        self.sub.undeclare()
        self.link.close()


def test_killing_the_vss_side_makes_the_box_revert_by_itself(rig):
    """The bridge (the VSS end of the link) is killed while the box is engaged; a Zenoh peer of our own
    watches the box's servo states directly."""
    with BoxWatcher(rig.endpoint) as seen:
        for k in range(30):
            rig.send(frame_inputs(k, sequence=k + 1))
            rig.wait_servo(k + 1)
        assert rig.servo[-1].vss_engaged
        events = {}
        watcher = threading.Thread(
            target=lambda: events.update(_box_events(rig.box, {"free_running", "reverted"}, 20.0)), daemon=True
        )
        watcher.start()
        rig.bridge.kill()  # kill -9 of the VSS side
        rig.bridge.wait()
        watcher.join(25)
        assert set(events) == {"free_running", "reverted"}, events
        n = servo.load_config("servos.yaml").heartbeat_timeout_frames
        revert = events["reverted"]
        bound = rig.box_ready["fail_safe_bound_s"]
        print(
            f"box reverted {1e3 * revert['since_last_s']:.1f} ms after the VSS's last heartbeat "
            f"(bound {1e3 * bound:.0f} ms, own delay {1e3 * revert['own_delay_s']:.1f} ms; "
            f"{1e3 * revert['since_last_frame_s']:.0f} ms after its last frame)"
        )
        assert revert["reason"] == "vss link lost"  # a lockstep VSS: its frames may be slow, its heartbeat not
        assert revert["free_frames"] == n, "the block's own heartbeat logic, on the box's clock"
        assert zl.load_settings().heartbeat_timeout < revert["since_last_s"]
        assert revert["since_last_s"] <= bound + revert["own_delay_s"] + 0.002
        assert wait_for(lambda: seen and not seen[-1].vss_engaged and seen[-1].frame > revert["frame"] + 5, 10)
        last = seen[-1]
        assert last.elevator.command == pytest.approx(SAFETY.elevator) and not last.heartbeat_fresh


def test_a_stalled_real_time_graph_makes_the_box_revert_on_silence(ros_env):
    """The bridge stays up (its heartbeat goes on) but the real-time graph stops sending frames: the box
    steps on its own clock after the heartbeat timeout of silence and hands over to the safety pilot."""
    r = Rig(ros_env, clock="realtime")
    try:
        r.bring_up()
        for k in range(30):
            r.send(frame_inputs(k, sequence=k + 1))
            time.sleep(0.01)
        r.wait_servo(25)
        events = _box_events(r.box, {"free_running", "reverted"}, 20.0)  # no more frames from here on
        assert set(events) == {"free_running", "reverted"}, events
        revert = events["reverted"]
        bound = r.box_ready["silence_bound_s"]
        print(
            f"box reverted {1e3 * revert['since_last_s']:.1f} ms after the last frame of a silent real-time VSS "
            f"(bound {1e3 * bound:.0f} ms, own delay {1e3 * revert['own_delay_s']:.1f} ms)"
        )
        assert revert["reason"] == "silence"
        assert revert["free_frames"] == servo.load_config("servos.yaml").heartbeat_timeout_frames
        assert zl.load_settings().heartbeat_timeout < revert["since_last_s"] <= bound + revert["own_delay_s"] + 0.002
        assert (r.client.diagnostic(BRIDGE) or {}).get("servo_link") == "up"  # the link itself is fine
    finally:
        r.close()


def test_deactivating_the_bridge_disengages_the_box_at_once(rig):
    """Leaving the active state, the bridge sends a fresh engage-enable with engage = false: the box
    disengages on that frame, driven, not after the silence, and the surfaces go to the safety pilot."""
    with BoxWatcher(rig.endpoint) as seen:
        for k in range(30):
            rig.send(frame_inputs(k, sequence=k + 1))
            rig.wait_servo(k + 1)
        assert rig.servo[-1].vss_engaged
        events: dict = {}
        watcher = threading.Thread(target=lambda: events.update(_box_events(rig.box, {"disengaged"}, 15.0)))
        watcher.start()
        assert rig.client.change_state(BRIDGE, "deactivate")
        watcher.join(20)
        assert events["disengaged"]["frame"] == 30 and events["disengaged"]["free_running"] is False
        assert wait_for(lambda: seen and seen[-1].frame >= 30, 5)
        off = next(r for r in seen if r.frame == 30)
        assert not off.vss_engaged and off.heartbeat_fresh  # a fresh "engage = false", not a stale heartbeat
        assert off.elevator.command == pytest.approx(SAFETY.elevator)


def test_killing_the_box_makes_the_bridge_report_link_loss_and_stop_forwarding(rig):
    c = rig.client
    for k in range(20):
        rig.send(frame_inputs(k, sequence=k + 1))
        rig.wait_servo(k + 1)
    rig.box.kill()  # kill -9 of the servo box
    rig.box.wait()
    killed = time.monotonic()
    k = 20

    def lost():
        nonlocal k
        rig.send(frame_inputs(k, sequence=k + 1))  # the graph goes on; nothing comes back
        k += 1
        d = c.diagnostic(BRIDGE) or {}
        return d if d.get("servo_link") == "lost" else None

    diag = wait_for(lost, 15, period=0.01)
    reported = time.monotonic() - killed
    assert diag, c.diagnostic(BRIDGE)
    assert diag["level"] == 2 and diag["message"] == "servo link lost"
    detection = float(diag["servo_link.last_detection_ms"]) / 1e3
    own = float(diag["servo_link.last_detection_own_delay_ms"]) / 1e3
    bound = float(diag["servo_link.bound_ms"]) / 1e3
    print(
        f"bridge: link lost {1e3 * detection:.1f} ms after the box's last heartbeat (bound {1e3 * bound:.0f} ms, "
        f"own delay {1e3 * own:.1f} ms); /diagnostics {1e3 * reported:.0f} ms after the kill"
    )
    # the diagnostic gives ms to 0.1 (a loss 200.04 ms after the last beat reads 200.0); the watchdog's strict
    # detection > timeout is checked unrounded in test_zenoh_link.py
    assert zl.load_settings().heartbeat_timeout <= detection <= bound + own + 0.002
    n_at_report = len(rig.servo)
    for _ in range(20):
        rig.send(frame_inputs(k, sequence=k + 1))
        k += 1
        time.sleep(0.01)
    assert len(rig.servo) == n_at_report, "no servo state is forwarded while the link is lost"
    # a new box on the same endpoint: the link comes back and the states flow again
    rig.box = rig.start_box()
    assert wait_for(lambda: link_both_ways(c.diagnostic(BRIDGE)), 20), c.diagnostic(BRIDGE)
    before = len(rig.servo)

    def flowing():  # the graph goes on sending frames, as it would, until the box's states come back
        nonlocal k
        rig.send(frame_inputs(k, sequence=k + 1))
        k += 1
        return len(rig.servo) > before

    assert wait_for(flowing, 20, period=0.02), "no servo state after the new box came up"
    assert int(c.diagnostic(BRIDGE)["servo_link.losses"]) == 1


def test_servo_box_refuses_plain_tcp_off_loopback(capsys):
    from tifs_vss.cli import main as tifs

    assert tifs(["servo-box", "--listen", "tcp/0.0.0.0:7447"]) == 2
    assert "only on loopback" in capsys.readouterr().err


def test_servo_link_plan_for_the_rig():
    from tifs_vss.nodes.zenoh_servo_bridge import servo_link_plan

    local = servo_link_plan("zenoh")
    assert local.box_command and local.endpoint.startswith("tcp/127.0.0.1:")
    assert local.bridge_parameters["endpoint"] == local.endpoint
    remote = servo_link_plan("zenoh:tls/servobox.lab:7447", certs="/etc/tifs/certs")
    assert remote.box_command is None and remote.bridge_parameters["certs"] == "/etc/tifs/certs"
    assert "certs" not in local.bridge_parameters  # nothing empty: `-p certs:=` would not parse
    with pytest.raises(zl.LinkSecurityError):
        servo_link_plan("zenoh:tcp/10.0.0.2:7447")
    with pytest.raises(ValueError):
        servo_link_plan("dds")
    assert os.path.basename(local.box_command[0]).startswith("python")


@pytest.mark.slow
@pytest.mark.long  # a benchmark for docs/zenoh.md: TIFS_LONG_TESTS=1
def test_added_latency_of_the_link_against_the_servo_emulator_node(ros_env, tmp_path):
    """Benchmark (prints, asserts no timing): engage-enable[k] published on DDS -> servo[k] received on DDS,
    through the graph's servo_emulator node, and through bridge + Zenoh + servo box (plain TCP and mTLS on
    loopback), 100 frames/s in real time, in the same run."""
    import numpy as np

    from tifs_vss.stations import certs

    certs.generate(tmp_path / "certs")
    n = 400
    results = {}
    for label, kw in (
        ("servo_emulator node (DDS only)", {"servos": "emulated"}),
        ("servo box over Zenoh, tcp", {"servos": "zenoh"}),
        ("servo box over Zenoh, mTLS", {"servos": "zenoh", "certs": str(tmp_path / "certs")}),
    ):
        r = Rig(ros_env, clock="realtime", **kw)
        try:
            r.bring_up()
            sent: dict[int, float] = {}
            t0 = time.monotonic()
            for k in range(n):
                ins = frame_inputs(k, sequence=k + 1)
                for p in ("cmd", "safety_pilot", "tifs"):
                    r.pubs[p].publish(convert.to_msg(ins[p]))
                msg = convert.to_msg(ins["enable"])
                sent[k] = time.monotonic()
                r.pubs["enable"].publish(msg)
                time.sleep(max(0.0, t0 + 0.01 * (k + 1) - time.monotonic()))
            wait_for(lambda r=r: len(r.servo) >= n, 10)
            lat = np.array([w - sent[s.frame] for s, w in zip(r.servo, r.servo_wall, strict=True) if s.frame in sent])
            results[label] = (lat * 1e3, n)
        finally:
            r.close()
    base = np.median(results["servo_emulator node (DDS only)"][0])
    print("\nenable[k] published -> servo[k] received (DDS in and out), 100 frames/s, loopback:")
    for label, (ms, sent_n) in results.items():
        print(
            f"  {label:32s} median {np.median(ms):6.3f} ms  p99 {np.percentile(ms, 99):6.3f} ms  "
            f"max {ms.max():7.3f} ms  received {ms.size}/{sent_n}  median/DDS {np.median(ms) / base:.2f}"
        )
    for ms, sent_n in results.values():
        assert ms.size >= 0.95 * sent_n


def test_the_servo_box_needs_no_ros(tmp_path):
    """Host B may have no ROS: the box starts, listens and stops with rclpy, tifs_msgs and the ament index
    made unimportable."""
    blocker = tmp_path / "sitecustomize.py"
    blocker.write_text(
        "import sys\n"
        "class _NoRos:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('rclpy', 'tifs_msgs', 'rosidl_runtime_py', 'ament_index_python'):\n"
        "            raise ImportError('no ROS on the servo host: ' + name)\n"
        "sys.meta_path.insert(0, _NoRos())\n"
    )
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    box = subprocess.Popen(
        [sys.executable, "-m", "tifs_vss.cli", "servo-box", "--listen", f"tcp/127.0.0.1:{free_port()}", "--json"],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert read_event(box, "ready")["profile"] == "loopback.json5"
    finally:
        box.send_signal(signal.SIGTERM)
        _, err = box.communicate(timeout=15)
    assert box.returncode == 0, err
    probe = subprocess.run([sys.executable, "-c", "import rclpy"], env=env, capture_output=True, text=True)
    assert probe.returncode != 0 and "no ROS on the servo host" in probe.stderr  # the blocker works


def _prefix_with_the_bridge(tmp_path) -> str | None:
    """An ament prefix in which `ros2 run tifs_vss zenoh_servo_bridge` exists: None if the package's own
    prefix has it (setup.py), else a temporary one next to it that also runs every other node."""
    from ament_index_python.packages import get_package_prefix

    real = Path(get_package_prefix("tifs_vss"))
    if os.access(real / "lib" / "tifs_vss" / BRIDGE, os.X_OK):
        return None
    prefix = tmp_path / "prefix"
    (prefix / "lib" / "tifs_vss").mkdir(parents=True)
    (prefix / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
    (prefix / "share" / "ament_index" / "resource_index" / "packages" / "tifs_vss").write_text("")
    (prefix / "share" / "tifs_vss").symlink_to(real / "share" / "tifs_vss")
    for exe in (real / "lib" / "tifs_vss").iterdir():
        (prefix / "lib" / "tifs_vss" / exe.name).symlink_to(exe)
    wrapper = prefix / "lib" / "tifs_vss" / BRIDGE
    wrapper.write_text(f'#!/bin/sh\nexec {sys.executable} -m tifs_vss.nodes.zenoh_servo_bridge "$@"\n')
    wrapper.chmod(0o755)
    return str(prefix)


@pytest.mark.slow
def test_the_rig_flies_the_elevator_step_through_the_servo_box(tmp_path, ros_env):
    """`tifs rig --servos zenoh:<endpoint>` with a `tifs servo-box` of its own: engaged at the scenario's frame,
    never tripped, the following errors within the bounds the rig meets with the graph's own servos."""
    from test_rig import FOLLOWING_BOUNDS, RigRun, needs_every_node

    if needs_every_node.args[0]:
        pytest.skip(needs_every_node.kwargs["reason"])
    from tifs_vss.core.sim import scenario

    env = dict(ros_env)
    prefix = _prefix_with_the_bridge(tmp_path)
    if prefix:  # until setup.py installs the bridge's executable
        env["AMENT_PREFIX_PATH"] = f"{prefix}{os.pathsep}{env.get('AMENT_PREFIX_PATH', '')}"
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    box = subprocess.Popen(
        [sys.executable, "-m", "tifs_vss.cli", "servo-box", "--listen", endpoint, "--json", "--status-period", "0"],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    run = None
    try:
        read_event(box, "ready")
        events: list[dict] = []
        threading.Thread(target=lambda: events.extend(json.loads(x) for x in box.stdout), daemon=True).start()
        run = RigRun(["--scenario", "elevator_step", "--duration", "6", "--servos", f"zenoh:{endpoint}"], env,
                     tmp_path / "run")  # fmt: skip
        rc, summary = run.finish()
    finally:
        if run is not None:
            run.close()
        box.send_signal(signal.SIGTERM)
        box.wait(15)
    assert rc == 0, run.output
    sc = scenario.load("elevator_step")
    fe = summary["following_errors"]
    assert fe["_frames"]["engaged"] == 600 - sc.engage_frame, "engaged at the scenario's frame, never tripped"
    assert fe["_frames"]["following"] == 600 - sc.engage_frame - 1
    for name, (bound, unit) in FOLLOWING_BOUNDS.items():
        assert fe[name]["unit"] == unit and fe[name]["max_abs"] < bound, (name, fe[name])
    assert summary["exit_codes"].get(BRIDGE) == 0 and "servo_emulator" not in summary["exit_codes"]
    names = [e["event"] for e in events]
    engaged = [e for e in events if e["event"] == "engaged"]
    assert engaged and engaged[0]["frame"] == sc.engage_frame and "reverted" not in names, names


def test_the_box_s_own_frames_during_a_long_lockstep_hold_never_reach_the_graph(rig):
    """A lockstep VSS holds frame 0 longer than ``lockstep_silence`` (the rig's pre-flight check and engage on a
    loaded machine: 3.6 s, seen between network namespaces), so the box steps on its own clock meanwhile. Its
    free frames are not frames of the graph: the bridge drops them (a lockstep airframe took their numbers
    for frames of its own and jumped ahead), and the graph's next frame is answered as usual."""
    with BoxWatcher(rig.endpoint) as seen:
        rig.send(frame_inputs(0, sequence=1))
        rig.wait_servo(1)
        assert "free_running" in _box_events(rig.box, {"free_running"}, 20.0)
        assert wait_for(lambda: any(s.frame > 5 for s in seen), 10), "the box's own frames are on the link"
        rig.send(frame_inputs(1, sequence=2))
        assert wait_for(lambda: any(s.frame == 1 for s in rig.servo), 15), rig.client.diagnostic(BRIDGE)
    assert [s.frame for s in rig.servo] == [0, 1]
    diag = wait_for(lambda: (d := rig.client.diagnostic(BRIDGE)) and int(d["servo_link.states_dropped_unasked"]), 5)
    assert diag, rig.client.diagnostic(BRIDGE)


def test_a_link_back_before_the_hand_over_lets_a_slow_lockstep_vss_drive_the_box_again():
    """Seen at 5 % packet loss between network namespaces: a TCP retransmission held the VSS's heartbeats for
    215 ms, so the box began its free run; the link was back 19 ms later, but the box ran on by its own clock
    and handed the surfaces to the safety pilot 66 ms after that, before the lockstep VSS (10 frames/s there)
    sent its next frame. The box's own logic, in this process: the link comes back as the free run begins,
    and the box waits for the VSS's next frame again, still engaged, instead of handing over."""
    from tifs_vss.stations.servo_box import ServoBox

    events: list[str] = []
    out: list = []
    box: ServoBox | None = None

    def event(name: str, **values) -> None:
        events.append(name)
        if name == "free_running":
            box.set_link(True)  # back before the first free frame is stepped

    box = ServoBox(servo.ServoEmulator(servo.load_config("servos.yaml")), dt=0.01, silence=0.2,
                   lockstep_silence=60.0, publish=out.append, event=event)  # fmt: skip
    box.set_vss_clock("lockstep")
    runner = threading.Thread(target=box.run, daemon=True)
    runner.start()

    def fly(k: int) -> None:
        ins = frame_inputs(k, sequence=k + 1)
        for prefix, name in (("cmd", "cmd"), ("safety_pilot", "safety_pilot"), ("flight_condition", "tifs")):
            box.offer(prefix, ins[name])
        box.trigger(ins["enable"])
        assert wait_for(lambda: out and out[-1].frame == k, 10), (k, events)

    try:
        for k in range(30):
            fly(k)
        assert out[-1].vss_engaged
        now = time.monotonic()
        box.set_link(False, zl.Detection(now - 0.2, now, 0.0))  # the watchdog: heartbeats 200 ms late
        assert wait_for(lambda: {"waiting", "reverted"} & set(events), 10), events
        assert "reverted" not in events and events[-1] == "waiting", events
        fly(30)
        assert out[-1].vss_engaged and box.stats.reverts == [], events
    finally:
        box.stop()
        runner.join(5)
