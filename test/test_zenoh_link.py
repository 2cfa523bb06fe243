"""The Zenoh link layer (tifs_vss/io/zenoh_link.py): CDR byte-compatible with rclpy.serialization, strict decoding
of untrusted payloads, key expressions, settings, the heartbeat logic, and real sessions in separate processes
(plain TCP on 127.0.0.1, random free ports, scouting off).

Timing: the watchdog tests check the detection bound as the watchdog's logic defines it (timeout + period after
the peer's last fresh beat, plus the watchdog's own measured scheduling delay), never a wall-clock figure of
this noisy machine. The round-trip benchmark prints its figures and asserts nothing about time.
"""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest
from conftest import ROOT
from helpers.msg_samples import as_dict, message_class, populate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tifs_vss.core.contract import msgdef, signals
from tifs_vss.core.contract.config import ConfigError
from tifs_vss.io import cdr, convert
from tifs_vss.io import zenoh_link as zl
from tifs_vss.rig.graph_client import wait_for

TYPES = msgdef.all_names()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def link_cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "tifs_vss.stations.link_check", *args]


def spawn(args: list[str], env: dict | None = None) -> subprocess.Popen:
    return subprocess.Popen(
        args, cwd=ROOT, env=env or dict(os.environ), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def read_event(proc: subprocess.Popen, event: str, timeout: float = 20.0) -> dict:
    """The first JSON line of ``proc`` whose event is ``event`` (a reader thread keeps the pipe drained)."""
    box: dict = {}
    done = threading.Event()

    def reader():
        for line in proc.stdout:
            try:
                msg = json.loads(line)
            except json.JSONDecodeError:
                continue
            if msg.get("event") == event:
                box.update(msg)
                done.set()
                return

    threading.Thread(target=reader, daemon=True).start()
    if not done.wait(timeout):
        proc.kill()
        raise AssertionError(f"no {event!r} from {proc.args}: {proc.stderr.read()}")
    return box


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


# ---------------------------------------------------------------------------------------------------------
# CDR
# ---------------------------------------------------------------------------------------------------------
def _mask(pads, n):
    m = bytearray(n)
    for off, length in pads:
        m[off : off + length] = b"\x01" * length
    return m


@pytest.mark.parametrize("type_name", TYPES)
def test_cdr_is_byte_compatible_with_rclpy_serialization(type_name):
    """Same bytes as rclpy (Fast CDR) but for alignment padding, which Fast CDR leaves as it found it in
    memory and the link writes as zeros; each side decodes the other's bytes to the same message."""
    from rclpy.serialization import deserialize_message, serialize_message

    cls = message_class(f"tifs_msgs/{type_name}")
    msg = populate(cls())
    theirs = serialize_message(msg)
    ours = cdr.encode_record(convert.from_msg(msg))
    pads: list = []
    record = cdr.decode_record(type_name, theirs, padding=pads)
    assert len(ours) == len(theirs)
    mask = _mask(pads, len(ours))
    assert [i for i in range(len(ours)) if not mask[i] and ours[i] != theirs[i]] == []
    assert all(ours[i] == 0 for i in range(len(ours)) if mask[i]), "padding must be zero (no memory on the wire)"
    assert as_dict(convert.to_msg(record)) == as_dict(msg)
    assert as_dict(deserialize_message(ours, cls)) == as_dict(msg)


def test_cdr_special_values_round_trip():
    from rclpy.serialization import deserialize_message

    s = signals.SignalSample(stamp=12.5, frame=2**64 - 1, names=["tifs.q", "é✈", ""], values=[math.inf, -0.0, 1e-308])
    back = cdr.decode_record("SignalSample", cdr.encode_record(s))
    assert back.names == s.names and back.frame == 2**64 - 1 and back.stamp == 12.5
    assert back.values[0] == math.inf and math.copysign(1.0, back.values[1]) < 0
    empty = signals.SignalSample()
    assert cdr.decode_record("SignalSample", cdr.encode_record(empty)).names == []
    cmd = signals.SurfaceCommands(elevator=math.nan, source="model_following")
    msg = deserialize_message(cdr.encode_record(cmd), message_class("tifs_msgs/SurfaceCommands"))
    assert math.isnan(msg.elevator) and msg.source == "model_following"
    assert (
        cdr.decode_record("SurfaceCommands", cdr.encode_record(cmd)).stamp == 0.0
    )  # as tifs_vss.io.convert reads a zero stamp


_floats = st.floats(allow_nan=False, width=64)
_text = st.text(st.characters(blacklist_characters="\x00", blacklist_categories=("Cs",)), max_size=20)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    names=st.lists(_text, max_size=8),
    values=st.lists(_floats, max_size=8),
    frame=st.integers(0, 2**64 - 1),
    frame_id=_text,
)
def test_cdr_round_trip_property(names, values, frame, frame_id):
    from rclpy.serialization import deserialize_message

    rec = signals.SignalSample(stamp=frame % 1000 * 0.01, frame_id=frame_id, frame=frame, names=names, values=values)
    data = cdr.encode_record(rec)
    back = cdr.decode_record("SignalSample", data)
    assert (back.names, back.values, back.frame, back.frame_id) == (names, values, frame, frame_id)
    msg = deserialize_message(data, message_class("tifs_msgs/SignalSample"))
    assert list(msg.names) == names and list(msg.values) == values


def test_decode_refuses_bad_payloads():
    good = cdr.encode_record(signals.EngageEnable(stamp=1.0, frame=3, engage=True, sequence=9))
    off = cdr.encode_record(signals.EngageEnable(stamp=1.0, frame=3, engage=False, sequence=9))
    at = next(i for i, (a, b) in enumerate(zip(good, off, strict=True)) if a != b)  # the bool's byte
    bad = {
        "empty": b"",
        "header only": good[:2],
        "parameter-list encapsulation": b"\x00\x03\x00\x00" + good[4:],
        "bool byte 2": good[:at] + b"\x02" + good[at + 1 :],
    }
    for what, data in bad.items():
        with pytest.raises(cdr.CdrError):
            cdr.decode_record("EngageEnable", data)
            pytest.fail(what)
    for n in range(len(good)):  # every truncation
        with pytest.raises(cdr.CdrError):
            cdr.decode_record("EngageEnable", good[:n])
    with pytest.raises(cdr.CdrError, match="left over"):  # another type's bytes
        cdr.decode_record("EngageEnable", cdr.encode_record(signals.ServoStates()))
    s = bytearray(cdr.encode_record(signals.SurfaceCommands(source="abc")))
    s[-1] = ord("x")  # string no longer NUL-terminated
    with pytest.raises(cdr.CdrError, match="NUL"):
        cdr.decode_record("SurfaceCommands", bytes(s))
    s[-1], s[-2] = 0, 0xFF  # not UTF-8
    with pytest.raises(cdr.CdrError, match="UTF-8"):
        cdr.decode_record("SurfaceCommands", bytes(s))
    huge = bytearray(cdr.encode_record(signals.SignalSample()))
    huge[-8:-4] = (10**9).to_bytes(4, "little")  # a billion names in a few bytes
    with pytest.raises(cdr.CdrError, match="truncated"):
        cdr.decode_record("SignalSample", bytes(huge))


@settings(max_examples=300, deadline=None)
@given(data=st.binary(max_size=400), type_name=st.sampled_from(TYPES))
def test_decode_of_arbitrary_bytes_never_raises_anything_but_cdr_error(data, type_name):
    try:
        cdr.decode_record(type_name, b"\x00\x01\x00\x00" + data)
    except cdr.CdrError:
        pass


def test_encode_refuses_values_that_do_not_fit_their_field():
    with pytest.raises(cdr.CdrError):
        cdr.encode_record(signals.EngageEnable(sequence=-1))
    with pytest.raises(cdr.CdrError):
        cdr.encode_record(signals.AircraftState(reference=300))


# ---------------------------------------------------------------------------------------------------------
# Key expressions, profiles and settings
# ---------------------------------------------------------------------------------------------------------
def test_key_expressions_and_rig_names():
    assert zl.key_expr("rig_1", "servo/cmd") == "tifs/rig_1/servo/cmd"
    assert zl.key_type("servo/state") == "ServoStates"
    assert {t for t, _, _ in zl.KEYS.values()} <= set(signals.RECORDS)
    for bad in ("a/b", "*", "**", "$*", "", "x" * 65, "a b", "r?x", "r#1"):
        with pytest.raises(ValueError):
            zl.key_expr(bad, "servo/cmd")
    with pytest.raises(KeyError):
        zl.key_expr("tifs", "servo/everything")


def _profile(name: str) -> dict:
    import zenoh

    return json.loads(str(zenoh.Config.from_file(str(zl.profile_path(name)))))


@pytest.mark.parametrize("name", zl.PROFILES)
def test_profiles_allow_only_the_project_keys(name):
    """Every allow rule names only keys of the link table, and the loopback profile allows all of them."""
    acl = _profile(name)["access_control"]
    assert acl["enabled"] is True and acl["default_permission"] == "deny"
    project = {f"tifs/*/{suffix}" for suffix in zl.KEYS}
    allowed = {k for r in acl["rules"] if r["permission"] == "allow" for k in r["key_exprs"]}
    assert allowed <= project
    if name == "loopback":
        assert allowed == project
    for rule in acl["rules"]:
        assert set(rule["messages"]) <= {"put", "declare_subscriber"}


def test_station_profiles_give_each_peer_only_its_own_keys():
    """The servo box talks to tifs-vss only; the ground station may only subscribe to the downlink."""

    def grants(name: str) -> dict[str, set]:
        acl = _profile(name)["access_control"]
        subjects = {s["id"]: tuple(s.get("cert_common_names", [])) for s in acl["subjects"]}
        rules = {r["id"]: r for r in acl["rules"]}
        out: dict[str, set] = {}
        for pol in acl["policies"]:
            for sid in pol["subjects"]:
                for cn in subjects[sid]:
                    for rid in pol["rules"]:
                        r = rules[rid]
                        out.setdefault(cn, set()).update(
                            (m, f, k) for m in r["messages"] for f in r["flows"] for k in r["key_exprs"]
                        )
        return out

    box = grants("servo_box")
    assert set(box) == {"tifs-vss"}
    assert ("put", "ingress", "tifs/*/servo/cmd") in box["tifs-vss"]
    assert ("put", "egress", "tifs/*/servo/cmd") not in box["tifs-vss"]
    vss = grants("vss")
    assert set(vss) == {"tifs-servo-box", "tifs-ground"}
    assert {g for g in vss["tifs-ground"] if g[1] == "ingress"} == {
        ("declare_subscriber", "ingress", "tifs/*/telemetry")
    }
    assert grants("ground") == {
        "tifs-vss": {("put", "ingress", "tifs/*/telemetry"), ("declare_subscriber", "egress", "tifs/*/telemetry")}
    }


def test_settings_load_and_refuse_bad_values(tmp_path):
    s = zl.load_settings()
    assert s.heartbeat_timeout >= 3 * s.heartbeat_period
    assert s.detection_bound == pytest.approx(s.heartbeat_timeout + s.heartbeat_period)
    assert 1 <= len(s.downlink_channels) <= 8
    text = (ROOT / "config" / "zenoh_link.yaml").read_text()
    bad = tmp_path / "link.yaml"
    bad.write_text(text.replace("timeout: {value: 200, unit: ms", "timeout: {value: 30, unit: ms"))
    with pytest.raises(ConfigError, match=r"heartbeat\.timeout"):
        zl.load_settings(bad)
    bad.write_text(text.replace("rig: {value: tifs", "rig: {value: 'a/b'"))
    with pytest.raises(ConfigError, match="rig"):
        zl.load_settings(bad)
    bad.write_text(text.replace("channels: [tifs.q,", "channels: [a, b, c, d, e, f, g, h, tifs.q,"))
    with pytest.raises(ConfigError, match="channels"):
        zl.load_settings(bad)


# ---------------------------------------------------------------------------------------------------------
# Heartbeat logic (pure, clock passed in)
# ---------------------------------------------------------------------------------------------------------
def test_heartbeat_monitor_fresh_frozen_restarted_lost():
    m = zl.HeartbeatMonitor(timeout=0.2)
    assert m.check(0.0) is None and not m.up  # never heard
    assert m.receive(1, 0.0) and m.check(0.0) == "up"
    assert m.receive(2, 0.1) and m.check(0.29) is None  # 0.19 s old: fresh
    assert not m.receive(2, 0.25), "a repeated sequence is a frozen sender"
    assert m.check(0.30) is None  # exactly at the timeout: still fresh
    assert m.check(0.3001) == "lost" and m.losses == 1
    assert m.check(5.0) is None  # reported once
    assert m.receive(1, 5.0) and m.restarts == 1  # a restarted peer counts
    assert m.check(5.0) == "up"


# ---------------------------------------------------------------------------------------------------------
# Real sessions in separate processes
# ---------------------------------------------------------------------------------------------------------
def test_cdr_over_zenoh_with_rclpy_in_the_other_process():
    """The peer decodes our payloads with rclpy.serialization and answers with rclpy's bytes, which we decode."""
    port = free_port()
    echo = spawn(link_cmd("echo", "--listen", f"tcp/127.0.0.1:{port}", "--codec", "rclpy"))
    link = None
    try:
        read_event(echo, "ready")
        link = zl.open_session("loopback", connect=[f"tcp/127.0.0.1:{port}"], warn=lambda w: None)
        got: dict[int, object] = {}
        event = threading.Event()

        def on_state(record, raw):
            got[record.frame] = (record, raw)
            event.set()

        sub = zl.subscribe_records(link.session, zl.key_expr("tifs", "servo/state"), "ServoStates", on_state)
        pub = zl.declare_publisher(link.session, zl.key_expr("tifs", "servo/cmd"))

        def send(k):
            pub.put(
                cdr.encode_record(signals.SurfaceCommands(stamp=0.01 * k, frame=k, elevator=-0.0123 * k, source="t"))
            )

        # matched both ways: our publisher sees the echo's subscriber, and (no API shows the echo's publisher
        # matching ours) frame 1 is sent until its answer comes back; then every frame is answered
        assert wait_for(lambda: pub.matching_status.matching, 15), "the echo's subscriber was never matched"
        assert wait_for(lambda: send(1) or 1 in got, 15, period=0.05), "no answer from the echo"
        for k in range(2, 21):
            send(k)
            event.wait(0.05)  # paced: the echo answers each in turn
            event.clear()
        assert wait_for(lambda: len(got) == 20, 15), f"{len(got)} of frames 1 to 20 answered"
        for frame, (record, raw) in got.items():
            assert record.elevator.command == pytest.approx(-0.0123 * frame, abs=0, rel=0)
            assert record.stamp == pytest.approx(0.01 * frame, abs=1e-9)
            assert cdr.decode_record("ServoStates", raw).frame == frame
        sub.undeclare()
        pub.undeclare()
    finally:
        if link:
            link.close()
        stop(echo)


def _watchdog_settings():
    s = zl.load_settings()
    return s.heartbeat_period, s.heartbeat_timeout


def test_watchdog_detects_a_killed_and_a_frozen_peer_within_the_bound():
    """kill -9 and SIGSTOP of the servo-box side; the VSS-side watchdog (this process) reports each loss no
    earlier than the timeout and no later than the bound plus its own measured scheduling delay."""
    period, timeout = _watchdog_settings()
    port = free_port()
    events: list[tuple[str, zl.Detection | None]] = []
    changed = threading.Event()

    def on_change(state, detection):
        events.append((state, detection))
        changed.set()

    def wait_events(state: str, n: int) -> None:
        deadline = time.monotonic() + 15
        while sum(e[0] == state for e in events) < n and time.monotonic() < deadline:
            changed.wait(0.1)
            changed.clear()
        assert sum(e[0] == state for e in events) >= n, events

    link = zl.open_session("loopback", connect=[f"tcp/127.0.0.1:{port}"], warn=lambda w: None)
    wd = zl.LinkWatchdog(link.session, "tifs", "vss", "box", period=period, timeout=timeout, on_change=on_change)
    wd.start()
    box = spawn(link_cmd("heartbeat", "--own", "box", "--listen", f"tcp/127.0.0.1:{port}"))
    try:
        wait_events("up", 1)
        box.send_signal(signal.SIGSTOP)  # frozen: the process and its sockets stay, the beats stop
        wait_events("lost", 1)
        box.send_signal(signal.SIGCONT)
        wait_events("up", 2)
        box.kill()  # kill -9
        box.wait()
        wait_events("lost", 2)
    finally:
        if box.poll() is None:
            box.send_signal(signal.SIGCONT)
            stop(box)
        wd.stop()
        link.close()
    detections = [d for s, d in events if s == "lost"]
    for d in detections:
        print(
            f"detection {1e3 * d.detection_time:.1f} ms (bound {1e3 * wd.detection_bound:.0f} ms, "
            f"own delay {1e3 * d.own_delay:.1f} ms)"
        )
        assert d.detection_time > timeout
        assert d.detection_time <= wd.detection_bound + d.own_delay + 0.002


def test_servo_box_side_watchdog_detects_a_killed_vss(tmp_path):
    """The same watchdog on the box side, both ends in child processes: kill -9 the VSS end."""
    port = free_port()
    box = spawn(link_cmd("heartbeat", "--own", "box", "--listen", f"tcp/127.0.0.1:{port}"))
    vss = spawn(link_cmd("heartbeat", "--own", "vss", "--connect", f"tcp/127.0.0.1:{port}"))
    try:
        read_event(box, "ready")
        up = read_event(box, "up")
        vss.kill()
        vss.wait()
        lost = read_event(box, "lost")
    finally:
        stop(vss)
        stop(box)
    assert lost["t"] > up["t"]
    _, timeout = _watchdog_settings()
    assert timeout < lost["detection_s"] <= lost["bound_s"] + lost["own_delay_s"] + 0.002


@pytest.mark.slow
@pytest.mark.long  # a benchmark for docs/zenoh.md: TIFS_LONG_TESTS=1
def test_round_trip_latency_zenoh_against_dds(tmp_path):
    """Benchmark (prints, asserts no timing): cmd -> state round trips between two processes over Zenoh
    (plain TCP and mutual TLS on loopback) and over DDS (Fast DDS, loopback), in the same run."""
    from tifs_vss.stations import certs

    certs.generate(tmp_path / "certs")
    count, rate = "400", "200"
    results = {}
    for label, proto, extra in (
        ("zenoh tcp", "tcp", []),
        ("zenoh tls (mTLS)", "tls", ["--certs", str(tmp_path / "certs")]),
    ):
        port = free_port()
        echo = spawn(link_cmd("echo", "--listen", f"{proto}/127.0.0.1:{port}", *extra))
        try:
            read_event(echo, "ready")
            out = subprocess.run(
                link_cmd("ping", "--connect", f"{proto}/127.0.0.1:{port}", "--count", count, "--rate", rate, *extra),
                cwd=ROOT,
                capture_output=True,
                text=True,
                timeout=120,
            )
            assert out.returncode == 0, out.stderr
            results[label] = json.loads(out.stdout.strip().splitlines()[-1])
        finally:
            stop(echo)
    echo = spawn(link_cmd("dds-echo"))
    try:
        read_event(echo, "ready")
        out = subprocess.run(
            link_cmd("dds-ping", "--count", count, "--rate", rate),
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert out.returncode == 0, out.stderr
        results["dds (fast dds)"] = json.loads(out.stdout.strip().splitlines()[-1])
    finally:
        stop(echo)
    base = results["dds (fast dds)"]["median_ms"]
    print("\nround trip SurfaceCommands -> ServoStates, two processes on loopback:")
    for label, r in results.items():
        print(
            f"  {label:18s} median {r['median_ms']:.3f} ms  p99 {r['p99_ms']:.3f} ms  max {r['max_ms']:.3f} ms  "
            f"lost {r['lost']}/{r['sent']}  median/DDS {r['median_ms'] / base:.2f}"
        )
    for r in results.values():
        assert r["received"] >= 0.95 * r["sent"]
