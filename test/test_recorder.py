"""``tifs record`` against a real publisher process over real DDS (loopback, this session's domain).

Real processes, real signals: a publisher of the synthetic flight (data_nodes.py), the recorder as the rig
runs it (tifs_vss.rig.recorder.start_recorder), SIGINT and SIGTERM for clean stops, and SIGKILL for the crash that
tifs_vss.io.bag.recover must repair. The kill -9 loss is measured and printed (it goes in docs/data.md).
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pytest
from conftest import ROOT

from tifs_vss.io import bag
from tifs_vss.rig import recorder as record

pytestmark = [pytest.mark.ros, pytest.mark.slow]
TOPICS = ["tifs", "model_tcg", "err", "gust", "vss"]
TOPIC_NAMES = ["/tifs/state", "/model/state_tcg", "/vss/following_errors", "/gust/estimate", "/vss/status"]


def _publisher(env, duration: float, *extra: str) -> subprocess.Popen:
    cmd = [
        sys.executable,
        str(ROOT / "test" / "data_nodes.py"),
        "publish",
        "--duration",
        str(duration),
        "--wait-subscribers",
        "1",
        "--topics",
        *TOPICS,
        *extra,
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    line = proc.stdout.readline()
    assert "publisher ready" in line, line + proc.stdout.read()
    return proc


def _published(proc: subprocess.Popen) -> dict:
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, out
    line = next(ln for ln in out.splitlines() if ln.startswith("published: "))
    return json.loads(line[len("published: ") :])


def test_records_every_message_of_a_real_publisher(tmp_path, ros_env):
    out = tmp_path / "flight"
    rec = record.start_recorder(
        out, topics=TOPICS, fdr=True, env=ros_env, custom={"tifs.scenario": "synthetic step and doublet"}
    )
    pub = _publisher(ros_env, 3.0)
    published = _published(pub)
    result = rec.stop()
    assert result.returncode == 0
    n = published["frames"]["tifs"]
    for topic in TOPIC_NAMES:
        s = result.stats[topic]
        assert (s["received"], s["written"], s["frame_gaps"], s["dropped"]) == (n, n, 0, 0), (topic, s)
    assert result.dropped == 0
    from rosbags.highlevel import AnyReader

    with AnyReader([out]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        frames = [
            reader.deserialize(raw, c.msgtype).frame for c, _, raw in reader.messages() if c.topic == "/tifs/state"
        ]
    assert all(counts[t] == n for t in TOPIC_NAMES) and frames == list(range(n))
    assert counts["/fdr/channels"] == n  # 100 samples/s from 100 Hz frames
    reader = bag.BagReader(out)
    assert reader.custom_data["tifs.scenario"] == "synthetic step and doublet"
    fdr = json.loads(reader.custom_data["tifs_fdr"])
    assert fdr["samples"] == n and fdr["incomplete_frames"] == 0
    q = bag.read_signals(reader, ["fdr:tifs.q", "tifs.q"])
    assert len(q["fdr:tifs.q"].values) == n
    # and the reduction reads the recorder's bag like any other
    from tifs_vss.reduction import report as reduce

    index = reduce.reduce([out], tmp_path / "report", progress=False)
    rep = json.loads((index.parent / "report.json").read_text())
    assert rep["bags"][0]["record_counts"]["dropped"] == 0 and rep["bags"][0]["following"]


def test_sigterm_closes_the_bag_cleanly(tmp_path, ros_env):
    out = tmp_path / "term"
    rec = record.start_recorder(out, topics=["tifs"], env=ros_env)
    published = _published(_publisher(ros_env, 1.0, "--topics", "tifs"))
    rec.popen.send_signal(signal.SIGTERM)
    result = rec.stop()
    assert result.returncode == 0 and result.stats["/tifs/state"]["written"] == published["frames"]["tifs"]
    mcap = next(out.glob("*.mcap"))
    assert bag.summary_scan(mcap) is not None  # footer and summary written
    assert (out / "metadata.yaml").exists()


def test_kill_9_mid_flight_then_recover(tmp_path, ros_env):
    """SIGKILL the recorder 2 s into a 5 s flight; recover the bag; measure what was lost."""
    out = tmp_path / "killed"
    flush = bag.DEFAULT_FLUSH_INTERVAL
    rec = record.start_recorder(out, topics=TOPICS, env=ros_env, flush_interval=flush)
    pub = _publisher(ros_env, 5.0)
    time.sleep(2.0)
    t_kill = time.time_ns()
    rec.kill()
    published = _published(pub)
    before = bag.BagReader(out)
    assert any("truncated" in p or "without a footer" in p for p in before.scans()[0].problems)
    report = bag.recover(out)
    assert report.files[0]["rewritten"]
    from rosbags.rosbag2 import Reader

    with Reader(out) as r:
        assert r.message_count == report.messages > 0
    reader = bag.BagReader(out)
    assert reader.problems == []
    last_log = 0
    frames_at_kill = (t_kill - published["wall_first"]) // 10_000_000 + 1
    lost = {}
    for topic in TOPIC_NAMES:
        frames = [m.header()[2] for m in reader.messages([topic])]
        # every complete chunk kept, in order, nothing skipped (the status topic's publisher keeps a history of
        # one sample, so DDS itself may drop one of its frames under load: strictly increasing is what holds)
        assert frames and frames == sorted(set(frames)), topic
        if topic != "/vss/status":
            assert frames == list(range(len(frames))), topic
        lost[topic] = frames_at_kill - (frames[-1] + 1)
        last_log = max(last_log, max(m.log_time for m in reader.messages([topic])))
    loss_ms = (t_kill - last_log) / 1e6
    print(
        f"\nkill -9 loss (flush interval {flush * 1000:.0f} ms, {len(TOPICS)} topics at 100 Hz): "
        f"{loss_ms:.0f} ms of data; {max(lost.values())} frames per topic "
        f"({sum(lost.values())} messages) of the {frames_at_kill} published before the kill; "
        f"{report.messages} messages recovered, {report.bytes_discarded} bytes of an incomplete chunk discarded"
    )


def test_a_recorder_started_late_counts_the_head_and_tail_it_missed(tmp_path, ros_env):
    """This process publishes frames 0 to 39 with no subscriber, then starts the recorder, waits until the recorder
    reports that it matched both publishers, and publishes 40 to 99 (/tifs/state) and 40 to 94 (/tifs/air_data). The
    bag lacks the head of both topics and the tail of one; the recorder counts them as lost (every frame from 0 to
    the frame master's last is expected) instead of counting only the gaps between the messages it received."""
    from data_synthetic import SyntheticFlight
    from rclpy.duration import Duration

    from tifs_vss.core.contract import patch_panel
    from tifs_vss.io import convert
    from tifs_vss.nodes.framework import message_type, topic_qos
    from tifs_vss.rig.graph_client import GraphClient, wait_for

    flight = SyntheticFlight(duration=1.0)
    panel = patch_panel.default()
    client = GraphClient("test_late_recorder")
    pubs = {p: client.publisher(panel.topics[p].topic, message_type(p), topic_qos(p)) for p in ("tifs", "air")}
    last = {"tifs": 99, "air": 94}
    rec = None
    try:
        for k in range(40):  # nobody listens yet: these frames are lost
            for p, pub in pubs.items():
                pub.publish(convert.to_msg(flight.records(k)[p]))
        rec = record.start_recorder(tmp_path / "late", topics=["tifs", "air"], env=ros_env)
        heard = wait_for(lambda: not rec.unmatched({"/tifs/state": 1, "/tifs/air_data": 1}), 30)
        assert heard, f"the recorder did not report matching both publishers: {rec.graph}"
        assert wait_for(lambda: all(pub.get_subscription_count() >= 1 for pub in pubs.values()), 30)
        for k in range(40, 100):
            for p, pub in pubs.items():
                if k <= last[p]:
                    pub.publish(convert.to_msg(flight.records(k)[p]))
        for pub in pubs.values():  # every frame published since the match is in the recorder's hands
            assert pub.wait_for_all_acked(Duration(seconds=30))
        result = rec.stop()
        rec = None
    finally:
        if rec is not None:
            rec.kill()
        client.close()
    assert result.returncode == 0
    state, air = result.stats["/tifs/state"], result.stats["/tifs/air_data"]
    assert (state["first_frame"], state["frames_missing_head"], state["frames_missing_tail"]) == (40, 40, 0)
    assert (air["first_frame"], air["frames_missing_head"], air["frames_missing_tail"]) == (40, 40, 5)
    assert (state["written"], state["dropped"], air["written"], air["dropped"]) == (60, 40, 55, 45)
    got = bag.BagReader(tmp_path / "late")
    assert [m.header()[2] for m in got.messages(["/tifs/state"])] == list(range(40, 100))
    assert result.losses() == [
        "/tifs/state: 40 lost (frames 0 to 39 missing before its first message)",
        "/tifs/air_data: 45 lost (frames 0 to 39 missing before its first message; "
        "frames 95 to 99 missing after its last)",
    ]
