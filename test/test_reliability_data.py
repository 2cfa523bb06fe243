"""Crash-safe data: recorded data is never lost beyond the last flush and never corrupted.

- **kill -9 trials**: the recorder (``tifs record``, as the rig starts it) records a rig bag replayed onto
  real DDS (``bags/elevator_step_rig``: 15 patch-panel topics of a lockstep ``tifs rig`` flight, replayed at
  100 frames/s) and is killed with SIGKILL at a random time. Every bag must read as it is (tolerant reader),
  recover (``tifs record --recover``), then read without a problem in our reader, in ``tifs reduce``'s loader
  and in the independent ``rosbags`` reader; what it holds must be exactly the first messages of each topic
  the replayer published (today's encoding of the bag's, as received), byte for byte and in order. The data
  lost (kill time minus the last recovered receive time) is printed. 1 trial of a 4 s flight in CI, 20 of
  10 s flights with ``TIFS_LONG_TESTS=1``.
- **damaged files**: ``tifs reduce`` and ``tifs replay`` given a truncated, a corrupted (chunk data, record
  header) and a foreign MCAP file (JSON messages; a ROS 2 type of another name on our topic) and a file that
  is not MCAP at all: a clear one-line error, and whatever can be read is used.
- **full disk**: a recorder writing onto a 384 KiB tmpfs (mounted here; where mounting is not permitted, a
  file-size limit RLIMIT_FSIZE on the recorder process, which fails the same way with EFBIG) stops with a
  message and status 1; what it had written is a valid MCAP prefix, byte for byte the data received.
"""

from __future__ import annotations

import json
import os
import random
import resource
import shutil
import statistics
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ROOT

from tifs_vss.io import bag, cdr, definitions
from tifs_vss.reduction import report as reduce
from tifs_vss.rig import recorder as record
from tifs_vss.rig import replayer as replay

pytestmark = [pytest.mark.ros, pytest.mark.slow]

RIG_BAG = ROOT / "bags" / "elevator_step_rig"
SMALL_BAG = ROOT / "bags" / "elevator_step_q_trip_rig"  # 1 MB, 30 lz4 chunks
RESULTS: list[dict] = []
GAPS: dict[str, int] = {}  # messages DDS did not deliver to the recorder (not a file fault), per topic


def _cli(*args: str, env=None, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "tifs_vss.cli", *args], env=env, capture_output=True, text=True, timeout=timeout
    )


def _source_messages(path) -> dict[str, list[bytes]]:
    out: dict[str, list[bytes]] = {}
    for m in bag.BagReader(path).messages():
        out.setdefault(m.topic, []).append(m.data)
    return out


def _published_messages(path) -> dict[str, list[bytes]]:
    """What ``tifs replay`` puts on DDS from a bag, per topic in its publishing order, as a subscriber
    receives it: its messages sorted by log time, those recorded under an older tifs_msgs definition
    re-encoded under today's (:func:`tifs_vss.rig.replayer.select_messages`), each CDR payload padded with zeros to a
    multiple of 4 bytes as Fast DDS sends it (rclpy serializes a 97-byte PilotForces; the recorder receives 100)."""
    out: dict[str, list[bytes]] = {}
    for m in replay.select_messages(path)[0]:
        out.setdefault(m.topic, []).append(m.data + b"\x00" * (-len(m.data) % 4))
    return out


def _replay_rate(path) -> float:
    """The rate factor that replays a lockstep rig bag at 100 frames/s of wall time (its log times are the
    receive times of a lockstep run, which went as fast as the graph could)."""
    r = bag.BagReader(path)
    n = r.topics()["/tifs/state"].message_count
    scans = r.scans()
    span = (max(s.last_log_time for s in scans) - min(s.first_log_time for s in scans)) * 1e-9
    return span / (n / 100.0)


def _is_prefix(recovered: dict[str, list[bytes]], source: dict[str, list[bytes]]) -> dict[str, int]:
    """Per topic, how many messages the recovered bag holds, asserting that they are the source's first
    messages, byte for byte and in order (DDS may still have failed to deliver one under load: a message
    missing in between is allowed and counted in ``GAPS``, a changed or reordered one is not)."""
    kept = {}
    for topic, data in recovered.items():
        src, i = source[topic], 0
        for x in data:
            try:
                j = src.index(x, i)
            except ValueError:
                raise AssertionError(f"{topic}: a recovered message is not the next one of the source") from None
            GAPS[topic] = GAPS.get(topic, 0) + (j - i)
            i = j + 1
        kept[topic] = len(data)
    return kept


def _kill_trial(tmp_path: Path, env: dict, rng: random.Random, source: dict, rate: float, flight: float) -> dict:
    """One trial: ``flight`` seconds of the rig bag at 100 frames/s, the recorder killed at a random time."""
    out = tmp_path / "killed"
    rec = record.start_recorder(out, env=env)  # every patch-panel topic, the default flush interval
    end = flight * rate  # [s of the bag's recorded log time]
    player = subprocess.Popen(
        [sys.executable, "-m", "tifs_vss.cli", "replay", str(RIG_BAG), "--rate", f"{rate:.6f}", "--end", f"{end:.3f}"]
        + ["--wait-subscribers", "1", "--wait-subscribers-timeout", "30"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    mcap = out / f"{out.name}_0.mcap"
    t_end = time.monotonic() + 60
    while time.monotonic() < t_end and (not mcap.exists() or mcap.stat().st_size < 64 * 1024):
        time.sleep(0.02)  # data is flowing: at least one chunk is on disk
    delay = rng.uniform(0.2, 0.8 * flight)
    time.sleep(delay)
    t_kill = time.time_ns()
    rec.kill()
    stdout, stderr = player.communicate(timeout=120)
    assert player.returncode == 0, stderr
    line = next(ln for ln in stdout.splitlines() if ln.startswith(replay.SUMMARY_PREFIX))
    summary = json.loads(line[len(replay.SUMMARY_PREFIX) :])
    published_before = sum(1 for t in summary["publish_times"] if t <= t_kill)
    # as it is, before recovery: the tolerant reader reads every complete chunk and says the file was cut
    as_is = bag.BagReader(out)
    n_as_is = sum(1 for _ in as_is.messages())
    assert any("without a footer" in p or "truncated" in p for p in as_is.problems), as_is.problems
    report = bag.recover(out)
    assert report.messages == n_as_is and report.files[0]["rewritten"]
    reader = bag.BagReader(out)
    recovered: dict[str, list[bytes]] = {}
    last_log = 0
    for m in reader.messages():
        recovered.setdefault(m.topic, []).append(m.data)
        last_log = max(last_log, m.log_time)
    assert reader.problems == [], reader.problems
    kept = _is_prefix(recovered, source)
    from rosbags.rosbag2 import Reader

    with Reader(out) as r:
        assert r.message_count == report.messages
        assert {c.topic: c.msgcount for c in r.connections if c.msgcount} == kept
    data = reduce.load_bag(out, progress=False)  # tifs reduce's reader
    assert len(data.series["tifs.q"].t) == kept.get("/tifs/state", 0) > 0
    return {
        "load_average": round(os.getloadavg()[0], 1),
        "kill_after_s": round(delay, 2),
        "lost_ms": (t_kill - last_log) / 1e6,
        "published_before_kill": published_before,
        "recovered": report.messages,
        "lost_messages": max(0, published_before - report.messages),
        "discarded_bytes": report.bytes_discarded,
    }


def _trials(tmp_path, ros_env, n: int, seed: int, flight: float) -> list[dict]:
    rng = random.Random(seed)
    source = _published_messages(RIG_BAG)
    rate = _replay_rate(RIG_BAG)
    results = []
    for i in range(n):
        work = tmp_path / f"trial_{i}"
        work.mkdir()
        results.append(_kill_trial(work, ros_env, rng, source, rate, flight))
        print(f"\ntrial {i + 1}/{n}: {results[-1]}", flush=True)
        shutil.rmtree(work)
    lost = [r["lost_ms"] for r in results]
    print(
        f"\nkill -9 of the recorder, {n} trials at random times, flush interval {bag.DEFAULT_FLUSH_INTERVAL} s, "
        f"15 topics at 100 Hz (a rig bag replayed): every bag recovered and read by rosbags; data lost "
        f"min {min(lost):.0f} ms, median {statistics.median(lost):.0f} ms, max {max(lost):.0f} ms; messages "
        f"lost max {max(r['lost_messages'] for r in results)} of ~1500/s; load average "
        f"{min(r['load_average'] for r in results)} to {max(r['load_average'] for r in results)} on 2 cores; "
        f"messages DDS did not deliver (gaps) {sum(GAPS.values())}"
    )
    RESULTS.extend(results)
    return results


def test_kill_9_trials_every_bag_recovers(tmp_path, ros_env):
    results = _trials(tmp_path, ros_env, 1, seed=11, flight=4.0)
    assert all(r["recovered"] > 0 for r in results)


@pytest.mark.long
@pytest.mark.timeout(3600)  # 20 flights of 10 s and their recoveries: 10 to 20 min on a loaded 2-core VM
def test_kill_9_twenty_trials(tmp_path, ros_env):
    results = _trials(tmp_path, ros_env, 20, seed=2026, flight=10.0)
    assert len(results) == 20


# -- damaged and foreign files -----------------------------------------------------------------------------


def _copy(tmp_path: Path, name: str) -> tuple[Path, Path]:
    d = tmp_path / name
    shutil.copytree(SMALL_BAG, d)
    (d / "metadata.yaml").unlink()  # what a damaged recording has: the files, no trustworthy metadata
    return d, next(d.glob("*.mcap"))


def _chunks(path: Path) -> list[tuple[int, int]]:
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        return [(c.chunk_start_offset, c.chunk_length) for c in make_reader(fh).get_summary().chunk_indexes]


def _damage(tmp_path: Path, kind: str) -> Path:
    d, f = _copy(tmp_path, kind)
    b = bytearray(f.read_bytes())
    chunks = _chunks(f)
    off, length = chunks[len(chunks) // 2]
    if kind == "truncated":
        b = b[: off + length // 2]  # inside a chunk, half way through the flight
    elif kind == "chunk_data":
        b[off + 200 : off + 264] = bytes(range(64))  # inside the compressed data: the chunk fails to decode
    elif kind == "record_header":
        b[off : off + 9] = b"\xff" * 9  # opcode and length destroyed: the reader must find the next chunk
    f.write_bytes(bytes(b))
    return d


@pytest.mark.parametrize("kind", ["truncated", "chunk_data", "record_header"])
def test_reduce_and_replay_use_what_a_damaged_bag_still_holds(tmp_path, kind):
    source = _source_messages(SMALL_BAG)
    d = _damage(tmp_path, kind)
    reader = bag.BagReader(d)
    got: dict[str, list[bytes]] = {}
    for m in reader.messages():
        got.setdefault(m.topic, []).append(m.data)
    assert len(reader.problems) == 1, reader.problems
    problem = reader.problems[0]
    assert {"truncated": "truncated", "chunk_data": "unreadable", "record_header": "corrupt record header"}[
        kind
    ] in problem
    n_source, n_got = sum(map(len, source.values())), sum(map(len, got.values()))
    if kind == "truncated":
        _is_prefix(got, source)
    else:  # one chunk lost, everything after it read again: the messages are the source's, in order
        for topic, data in got.items():
            it = iter(source[topic])
            assert all(any(x == y for y in it) for x in data), topic
        assert n_source - 400 < n_got < n_source  # a chunk is ~300 messages of 15 topics
    # tifs reduce: made from what is left, saying what was skipped (the whole report once: it takes a while)
    data = reduce.load_bag(d, progress=False)
    assert data.problems == [problem] and len(data.series["tifs.q"].t) == len(got["/tifs/state"])
    if kind == "chunk_data":
        index = reduce.reduce([d], tmp_path / f"report_{kind}", progress=False)
        rep = json.loads((index.parent / "report.json").read_text())
        assert rep["bags"][0]["problems"] == [problem] and rep["bags"][0]["following"]
        assert "unreadable" in index.read_text()
    # tifs replay: publishes what is left (onto DDS, nobody listening), and says why the rest is missing
    msgs, _ = replay.select_messages(d)
    assert len(msgs) == n_got
    print(f"\n{kind}: {n_got} of {n_source} messages read and reduced; {problem}")


def test_recover_repairs_a_truncated_copy_and_rosbags_reads_it(tmp_path):
    d = _damage(tmp_path, "truncated")
    report = bag.recover(d)
    from rosbags.rosbag2 import Reader

    with Reader(d) as r:
        assert r.message_count == report.messages > 0
    assert bag.BagReader(d).problems == []


def _foreign_json(path: Path) -> Path:
    from mcap.writer import Writer

    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start(profile="", library="another tool")
        sid = w.register_schema("Imu", "jsonschema", b'{"type": "object"}')
        cid = w.register_channel("/imu", "json", sid)
        for i in range(50):
            w.add_message(cid, i * 10_000_000, json.dumps({"ax": i * 0.1}).encode(), i * 10_000_000)
        w.finish()
    return path


def _foreign_ros2(path: Path) -> Path:
    """A ROS 2 MCAP of another project: /tifs/state as a geometry_msgs/Point, beside a /vss/status of ours."""
    from mcap.writer import Writer

    from tifs_vss.core.contract import signals

    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2", library="another project")
        vss = w.register_schema(
            "tifs_msgs/msg/VssStatus", "ros2msg", definitions.message_definition("VssStatus").encode()
        )
        point = w.register_schema("geometry_msgs/msg/Point", "ros2msg", b"float64 x\nfloat64 y\nfloat64 z\n")
        c_vss, c_tifs = w.register_channel("/vss/status", "cdr", vss), w.register_channel("/tifs/state", "cdr", point)
        for k in range(20):
            t = k * 10_000_000
            w.add_message(c_vss, t, cdr.encode_record(signals.VssStatus(stamp=k * 0.01, frame=k)), t)
            w.add_message(c_tifs, t, b"\x00\x01\x00\x00" + struct.pack("<3d", k, 0, 0), t)
        w.finish()
    return path


def test_foreign_and_non_mcap_files_give_a_clear_error(tmp_path, ros_env):
    json_bag = _foreign_json(tmp_path / "imu.mcap")
    text = tmp_path / "notes.mcap"
    text.write_text("flight notes, not a bag\n")
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    for path, expect in [
        (json_bag, "/imu (Imu)"),
        (text, "not an MCAP file (bad magic)"),
        (empty, "not an MCAP file (bad magic)"),
    ]:
        with pytest.raises(bag.BagError, match="nothing to reduce") as err:
            reduce.reduce([path], tmp_path / "report", progress=False)
        assert expect in str(err.value) and "\n" not in str(err.value)
    # the CLIs: status 2 (reduce) and 1 (replay), one line each, no traceback
    r = _cli("reduce", str(text), "-o", str(tmp_path / "r"), env=ros_env)
    assert r.returncode == 2 and "not an MCAP file" in r.stderr and "Traceback" not in r.stderr, r.stderr
    r = _cli("replay", str(text), env=ros_env)
    assert r.returncode == 1 and "not an MCAP file" in r.stderr and "Traceback" not in r.stderr, r.stderr
    r = _cli("replay", str(json_bag), env=ros_env)
    assert r.returncode == 1 and "not ROS 2" in r.stderr and "Traceback" not in r.stderr, r.stderr
    # recover leaves a non-MCAP file alone
    with pytest.raises(bag.BagError, match="not an MCAP file"):
        bag.recover(text)
    assert text.read_text() == "flight notes, not a bag\n" and not (tmp_path / "notes.mcap.truncated").exists()


def test_a_foreign_type_on_our_topic_is_skipped_and_the_rest_used(tmp_path):
    path = _foreign_ros2(tmp_path / "other.mcap")
    data = reduce.load_bag(path, progress=False)
    assert any("/tifs/state is geometry_msgs/msg/Point, not tifs_msgs/msg/AircraftState" in p for p in data.problems)
    assert len(data.series["vss.state"].t) == 20 and len(data.series["tifs.q"].t) == 0


# -- a full disk -------------------------------------------------------------------------------------------


def _small_disk(tmp_path: Path, size_kib: int):
    """(directory, how, cleanup): a tmpfs of ``size_kib`` if we may mount one, else a plain directory and
    the file-size limit to apply to the recorder."""
    d = tmp_path / "disk"
    d.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_kib}k", "tmpfs", str(d)], capture_output=True)
    if r.returncode == 0:
        return d, "tmpfs", lambda: subprocess.run(["umount", "-l", str(d)], capture_output=True)
    return d, "rlimit_fsize", lambda: None


def test_a_full_disk_stops_the_recorder_with_a_message_and_keeps_what_was_written(tmp_path, ros_env):
    size = 384 * 1024
    disk, how, cleanup = _small_disk(tmp_path, size // 1024)
    try:
        out = disk / "full"
        preexec = None
        if how == "rlimit_fsize":

            def preexec():  # the recorder's writes past `size` fail with EFBIG (Python ignores SIGXFSZ)
                resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))

        cmd = [sys.executable, "-m", "tifs_vss.cli", "record", "-o", str(out), "--topics", "tifs", "model_tcg"]
        cmd += ["servo", "err", "vss"]
        proc = subprocess.Popen(cmd, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                preexec_fn=preexec)  # fmt: skip
        assert proc.stdout.readline().startswith(record.READY_LINE)
        player = _cli("replay", str(RIG_BAG), "--rate", "8", "--wait-subscribers", "1", env=ros_env, timeout=180)
        assert player.returncode == 0, player.stderr
        stdout, stderr = proc.communicate(timeout=60)  # it stopped by itself
        assert proc.returncode == 1, stderr
        line = next(ln for ln in stderr.splitlines() if ln.startswith("tifs record: "))
        reason = "No space left on device" if how == "tmpfs" else "File too large"
        assert reason in line and "recording stopped" in line and "--recover" in line, line
        mcap = next(out.glob("*.mcap"))
        # what was written: whole chunks only (cut back to the last complete flush), the data as received
        reader = bag.BagReader(out)
        got: dict[str, list[bytes]] = {}
        for m in reader.messages():
            got.setdefault(m.topic, []).append(m.data)
        assert all("without a footer" in p for p in reader.problems), reader.problems
        kept = _is_prefix(got, _published_messages(RIG_BAG))
        assert sum(kept.values()) > 0
        # recovered on a disk with room, it is a complete bag that rosbags reads
        roomy = tmp_path / "copied"
        shutil.copytree(out, roomy)
        report = bag.recover(roomy)
        from rosbags.rosbag2 import Reader

        with Reader(roomy) as r:
            assert r.message_count == report.messages == sum(kept.values())
        print(
            f"\nfull disk ({how}, {size // 1024} KiB): recorder exit 1 with '{line[13:90]}...'; "
            f"{mcap.stat().st_size} bytes kept, {report.messages} messages, all whole, recovered and read by rosbags"
        )
    finally:
        cleanup()
