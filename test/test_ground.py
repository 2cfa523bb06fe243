"""The ground telemetry: the downlink node (tifs_vss/nodes/telemetry_downlink.py) and the ground station
(tifs_vss/stations/ground.py), each in its own process; this process is the flight loop, publishing frames over DDS.

A ground station joins, is killed (kill -9), another joins, is frozen (SIGSTOP: its TCP window fills like a
radio link that fades) and thawed, and leaves. Through all of it the downlink samples every frame it should,
drops nothing from its queue and the flight loop's frame sequence is untouched; what the stations receive
is in frame order, and what they record is a bag the independent reader (rosbags) reads, with the values
the flight loop published. Timing is printed (lateness of the flight loop's frames per phase), never asserted.
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import threading
import time
import urllib.request

import numpy as np
import pytest
from conftest import ROOT
from test_zenoh_link import free_port, read_event

from tifs_vss.core.contract import patch_panel, signals
from tifs_vss.io import bag, convert
from tifs_vss.io import zenoh_link as zl
from tifs_vss.nodes.framework import message_type, topic_qos
from tifs_vss.nodes.telemetry_downlink import resolve_channels, sample_value
from tifs_vss.rig.graph_client import GraphClient, wait_for

pytestmark = pytest.mark.ros
DOWNLINK = "telemetry_downlink"
CHANNELS = "tifs.q,tifs.alpha,tifs.n_z,servo.elevator.position"
DECIMATION = 2


def q_of(k: int) -> float:
    return 0.01 * math.sin(0.05 * k) + 1e-6 * k  # distinct per frame, so a value names its frame


class FlightLoop:
    """Publishes /tifs/state and /vss/servo_states for frame k every 10 ms (absolute schedule) in a thread,
    and keeps each frame's lateness behind its deadline."""

    def __init__(self, client: GraphClient):
        panel = patch_panel.default()
        self.pub_tifs = client.publisher(panel.topics["tifs"].topic, message_type("tifs"), topic_qos("tifs"))
        self.pub_servo = client.publisher(panel.topics["servo"].topic, message_type("servo"), topic_qos("servo"))
        self.k = 0
        self.lateness: list[float] = []
        self.phase: list[str] = []
        self.now_phase = "alone"
        self.running = True
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        t0 = time.monotonic()
        while self.running:
            k = self.k
            state = signals.AircraftState(frame=k, stamp=0.01 * k, q=q_of(k), alpha=0.05, n_z=-1.0)
            servo = signals.ServoStates(frame=k, stamp=0.01 * k)
            servo.elevator.position = -q_of(k)
            self.pub_tifs.publish(convert.to_msg(state))
            self.pub_servo.publish(convert.to_msg(servo))
            self.lateness.append(time.monotonic() - (t0 + 0.01 * k))
            self.phase.append(self.now_phase)
            self.k += 1
            time.sleep(max(0.0, t0 + 0.01 * self.k - time.monotonic()))


def ground_cmd(endpoint: str, *extra: str) -> list[str]:
    return [sys.executable, "-m", "tifs_vss.cli", "ground", "--connect", endpoint, "--json", *extra]


def start_downlink(endpoint: str, env: dict) -> subprocess.Popen:
    """The telemetry downlink node in its own process, listening on ``endpoint``, in real time."""
    params = {
        "listen": endpoint,
        "clock_mode": "realtime",
        "channels": CHANNELS,
        "decimation": DECIMATION,
        "diagnostics_period": 0.2,
    }
    args = [sys.executable, "-m", "tifs_vss.nodes.telemetry_downlink", "--ros-args"]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    return subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def stop_everything(loop: FlightLoop, grounds: list[subprocess.Popen], downlink: subprocess.Popen) -> str:
    """Stop the flight loop, kill the stations still running (thawed first), stop the downlink by SIGINT
    (killed if it does not stop); the downlink's output."""
    loop.running = False
    for g in grounds:
        if g.poll() is None:
            g.send_signal(signal.SIGCONT)
            g.kill()
            g.wait()
    if downlink.poll() is None:
        downlink.send_signal(signal.SIGINT)
    try:
        return downlink.communicate(timeout=15)[0]
    except subprocess.TimeoutExpired:
        downlink.kill()
        return downlink.communicate()[0]


def check_downlink_counts(diag: dict, frames: int) -> None:
    """The flight loop and the downlink: every frame, every sample, nothing dropped."""
    assert diag["tifs.missing"] == "0" and diag["tifs.out_of_order"] == "0"
    assert int(diag["tifs.received"]) == frames
    first = int(diag["frame"]) - int(diag["frames_computed"]) + 1
    sampled = len([k for k in range(first, int(diag["frame"]) + 1) if k % DECIMATION == 0])
    assert int(diag["downlink.queued"]) == sampled
    assert diag["downlink.dropped_queue_full"] == "0" and diag["downlink.send_errors"] == "0"
    assert int(diag["downlink.sent"]) == sampled


def check_station_bags(tmp_path, stopped: dict) -> None:
    """Station B: in frame order, gaps only while it was frozen, its bag read by rosbags with the published
    values; station A died without closing its bag: recovered, then read."""
    from rosbags.highlevel import AnyReader

    assert stopped["samples"] > 0 and stopped["recorded"] == stopped["samples"]
    with AnyReader([tmp_path / "bag_b"]) as reader:
        got = [reader.deserialize(raw, c.msgtype) for c, _t, raw in reader.messages()]
    assert len(got) == stopped["samples"]
    ks = [m.frame for m in got]
    assert ks == sorted(ks) and len(set(ks)) == len(ks) and all(k % DECIMATION == 0 for k in ks)
    for m in got:
        assert list(m.names) == CHANNELS.split(",")
        assert m.values[0] == q_of(m.frame) and m.values[2] == -1.0
        assert m.values[3] == -q_of(m.frame) or m.values[3] == -q_of(m.frame - 1)  # servo latest <= k
    bag.recover(tmp_path / "bag_a")
    with AnyReader([tmp_path / "bag_a"]) as reader:
        got_a = [reader.deserialize(raw, c.msgtype).frame for c, _t, raw in reader.messages()]
    assert len(got_a) > 0 and got_a == sorted(got_a)


def print_lateness(loop: FlightLoop, diag: dict) -> None:
    """The flight loop's frame lateness per phase, printed, never asserted."""
    lat = np.array(loop.lateness) * 1e3
    phases = np.array(loop.phase)
    print("\nflight-loop frame lateness by phase [ms] (p50 / p99 / max, frames):")
    for ph in ("alone", "ground A", "ground B", "ground B frozen"):
        x = lat[phases == ph]
        if x.size:
            print(f"  {ph:16s} {np.median(x):6.3f} / {np.percentile(x, 99):6.3f} / {x.max():6.3f}  ({x.size})")
    print(f"downlink: {diag['downlink.sent']} samples sent, longest put {diag['downlink.put_ms_max']} ms")


def test_ground_joins_leaves_and_freezes_without_effect_on_the_flight_loop(ros_env, tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    client = GraphClient("test_ground")
    downlink = start_downlink(endpoint, ros_env)
    loop = FlightLoop(client)
    grounds: list[subprocess.Popen] = []

    def ground(*extra: str) -> subprocess.Popen:
        g = subprocess.Popen(
            ground_cmd(endpoint, *extra),
            cwd=ROOT,
            env=ros_env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        grounds.append(g)
        return g

    try:
        assert wait_for(lambda: downlink.poll() is not None or client.get_state(DOWNLINK, 0.5) == "unconfigured", 30)
        assert downlink.poll() is None, downlink.stdout.read()
        assert client.change_state(DOWNLINK, "configure"), (client.diagnostic(DOWNLINK) or {}).get("message")
        assert client.change_state(DOWNLINK, "activate")
        assert wait_for(lambda: loop.pub_tifs.get_subscription_count() >= 1, 30)
        loop.thread.start()
        time.sleep(1.0)

        loop.now_phase = "ground A"
        a = ground("--record", str(tmp_path / "bag_a"))
        read_event(a, "ready")
        time.sleep(1.5)
        a.kill()  # the first station vanishes (kill -9)
        a.wait()
        loop.now_phase = "alone"
        time.sleep(0.5)

        loop.now_phase = "ground B"
        b = ground("--record", str(tmp_path / "bag_b"), "--web", "0")
        ready = read_event(b, "ready")
        time.sleep(1.0)
        page = urllib.request.urlopen(ready["web"], timeout=10).read().decode()
        assert "<canvas" in page and "/data.json" in page and "http" not in page.split("<script>")[1].split("fetch")[0]
        data = json.loads(urllib.request.urlopen(ready["web"] + "data.json?since=0", timeout=10).read())
        assert [c["name"] for c in data["channels"]] == CHANNELS.split(",")
        assert data["channels"][0]["unit"] == "rad/s" and len(data["t"]) > 10
        loop.now_phase = "ground B frozen"
        b.send_signal(signal.SIGSTOP)  # the link fades: the station stops reading, its TCP window fills
        time.sleep(1.5)
        b.send_signal(signal.SIGCONT)
        loop.now_phase = "ground B"
        time.sleep(1.0)
        b.send_signal(signal.SIGTERM)  # and leaves cleanly
        stopped = read_event(b, "stopped")
        b.wait(15)
        loop.now_phase = "alone"
        time.sleep(0.5)
        loop.running = False
        loop.thread.join()

        def settled():  # a report made after the last frame arrived and the queue emptied, not an earlier one
            d = client.diagnostic(DOWNLINK) or {}
            return d if d.get("tifs.received") == str(loop.k) and d.get("downlink.queue_depth") == "0" else None

        diag = wait_for(settled, 15) or client.diagnostic(DOWNLINK) or {}
    finally:
        out = stop_everything(loop, grounds, downlink)
        client.close()
    assert downlink.returncode == 0, out
    check_downlink_counts(diag, loop.k)
    check_station_bags(tmp_path, stopped)
    print_lateness(loop, diag)


def test_channels_are_checked_and_sampled():
    panel = patch_panel.default()
    chans = resolve_channels(["tifs.q", "servo.elevator.position"], panel)
    assert chans == [("tifs.q", "tifs", "q"), ("servo.elevator.position", "servo", "elevator.position")]
    from tifs_vss.core.contract.config import ConfigError

    for bad in (
        ["nope.q"],
        [f"tifs.{f}" for f in ("q", "p", "r", "u", "v", "w", "phi", "theta", "psi")],
        [],
        ["tifs.q", "tifs.q"],
    ):
        with pytest.raises(ConfigError):
            resolve_channels(bad, panel)
    s = signals.ServoStates()
    s.elevator.position = 0.25
    assert sample_value(s, "elevator.position") == 0.25 and math.isnan(sample_value(None, "q"))
    assert sample_value(signals.ServoStates(vss_engaged=True), "vss_engaged") == 1.0


def test_strip_chart_counts_gaps_and_keeps_its_history():
    from tifs_vss.stations.ground import StripChart

    chart = StripChart(history=1.0, units={"a": "rad"})
    for k in list(range(0, 100, 2)) + list(range(120, 300, 2)):  # the samples of frames 100..118 lost
        chart.add(signals.SignalSample(frame=k, stamp=0.01 * k, names=["a"], values=[float(k)]))
    assert chart.samples == 140 and chart.gaps == 10
    c = chart.channels[0]
    assert c.unit == "rad" and c.t[0] >= 2.98 - 1.0 - 1e-9 and c.v[-1] == 298.0
    rows = chart.render(80)
    assert rows[0].startswith("frame 298") and rows[1].startswith("a ")
    assert chart.since(chart.seq - 3)["t"] == pytest.approx([2.94, 2.96, 2.98])


def test_ground_refuses_plain_tcp_off_loopback_and_tls_without_certificates(capsys, monkeypatch):
    from tifs_vss.cli import main as tifs

    assert tifs(["ground", "--connect", "tcp/192.168.1.20:7448", "--json"]) == 2
    assert "only on loopback" in capsys.readouterr().err
    monkeypatch.delenv(zl.CERTS_ENV, raising=False)
    assert tifs(["ground", "--connect", "tls/vss.lab:7448", "--json"]) == 2
    assert "certificate directory" in capsys.readouterr().err
