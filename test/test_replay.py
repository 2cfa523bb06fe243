"""``tifs replay``: a bag republished onto real DDS reaches real subscriber processes unchanged, with its
original spacing (timed mode), or frame by frame behind a consumer (lockstep mode, the frame protocol of
docs/architecture.md).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT
from data_synthetic import SyntheticFlight, write_bag

from tifs_vss.io import bag, cdr, definitions
from tifs_vss.rig import recorder as record
from tifs_vss.rig import replayer as replay

pytestmark = [pytest.mark.ros, pytest.mark.slow]


@pytest.fixture(scope="module")
def source_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "source"
    return write_bag(path, SyntheticFlight(duration=2.0), ["tifs", "err", "vss"])


def test_window_and_topic_selection(source_bag):
    msgs, info = replay.select_messages(source_bag, topics=["tifs", "/vss/following_errors"], start=0.5, end=1.0)
    assert set(info) == {"/tifs/state", "/vss/following_errors"}
    frames = sorted({m.header()[2] for m in msgs})
    assert frames == list(range(50, 100)) and len(msgs) == 100
    msgs, _ = replay.select_messages(source_bag, exclude=["vss"])
    assert {m.topic for m in msgs} == {"/tifs/state", "/vss/following_errors"}
    with pytest.raises(replay.ReplayError, match="not a topic"):
        replay.select_messages(source_bag, topics=["/nowhere"])
    groups = replay.group_by_frame(msgs)
    assert [k for k, _ in groups] == list(range(200)) and all(len(g) == 2 for _, g in groups)


def test_timed_replay_reaches_a_real_recorder_unchanged(tmp_path, ros_env, source_bag):
    out = tmp_path / "replayed"
    rec = record.start_recorder(out, topics=["tifs", "err"], env=ros_env)
    result = replay.replay(
        source_bag, topics=["tifs", "err"], rate=2.0, wait_subscribers=1, wait_subscribers_timeout=20.0
    )
    got = rec.stop()
    assert result.published == {"/tifs/state": 200, "/vss/following_errors": 200}
    assert got.stats["/tifs/state"]["written"] == 200 and got.dropped == 0
    original = bag.BagReader(source_bag)
    again = bag.BagReader(out)
    for topic in ("/tifs/state", "/vss/following_errors"):
        assert [m.data for m in original.messages([topic])] == [m.data for m in again.messages([topic])]
    # the schedule is never early: publication i goes out no sooner than (log_i - log_0) / rate
    pub = np.array(result.publish_times) - result.start_time
    want = (np.array(result.log_times) - result.log_times[0]) / 2.0
    assert np.all(pub >= want - 1e3)  # 1 us of float rounding
    # spacing as received: measured and printed, not asserted (a shared VM)
    recv = np.array([m.log_time for m in again.messages(["/tifs/state"])], dtype=float)
    err = (np.diff(recv) - 5e6) / 1e6
    print(
        f"\nreplay at rate 2: received spacing error median {np.median(err):+.2f} ms, 95th percentile "
        f"{np.percentile(np.abs(err), 95):.2f} ms (nominal 5 ms); publisher late > 5 ms: {result.late_over_5ms}"
    )


def _consumer(env, delay: float) -> subprocess.Popen:
    cmd = [
        sys.executable,
        str(ROOT / "test" / "data_nodes.py"),
        "consume",
        "--input",
        "/tifs/state",
        "--output",
        "/vss/status",
        "--field",
        "q",
        "--delay",
        str(delay),
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    assert "consumer ready" in proc.stdout.readline()
    return proc


def test_lockstep_feeds_a_slow_consumer_every_frame_in_order(ros_env, source_bag):
    """The consumer takes up to 10 ms per frame; in lockstep it still sees every frame once, in order."""
    consumer = _consumer(ros_env, 0.01)
    try:
        result = replay.replay(
            source_bag,
            topics=["tifs"],
            lockstep=True,
            wait_topic="/vss/status",
            timeout=5.0,
            wait_subscribers=1,
            wait_subscribers_timeout=20.0,
        )
    finally:
        consumer.send_signal(subprocess.signal.SIGINT)
        out, _ = consumer.communicate(timeout=30)
    consumed = json.loads(next(ln for ln in out.splitlines() if ln.startswith("consumed: "))[len("consumed: ") :])
    assert result.mode == "lockstep" and result.frames == 200 and result.published == {"/tifs/state": 200}
    assert consumed["frames"] == list(range(200))
    q = bag.read_signals(source_bag, ["tifs.q"])["tifs.q"].values
    assert consumed["sum"] == pytest.approx(float(np.sum(q)), rel=1e-12)
    print(f"\nlockstep: 200 frames in {result.wall_time:.2f} s against a 0-10 ms consumer")


def test_lockstep_without_a_consumer_says_so(source_bag):
    with pytest.raises(replay.ReplayError, match="nobody publishes"):
        replay.replay(source_bag, topics=["tifs"], lockstep=True, wait_subscribers_timeout=1.0)


def test_replay_command_line(ros_env, source_bag):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "tifs_vss.cli",
            "replay",
            str(source_bag),
            "--end",
            "0.3",
            "--rate",
            "4",
            "--topics",
            "tifs",
            "--clock",
        ],
        capture_output=True,
        text=True,
        env=ros_env,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(
        next(ln for ln in proc.stdout.splitlines() if ln.startswith(replay.SUMMARY_PREFIX))[
            len(replay.SUMMARY_PREFIX) :
        ]
    )
    assert summary["published"] == {"/tifs/state": 30} and summary["mode"] == "timed"
    bad = subprocess.run(
        [sys.executable, "-m", "tifs_vss.cli", "replay", str(source_bag), "--topics", "/x"],
        capture_output=True,
        text=True,
        env=ros_env,
        timeout=60,
    )
    assert bad.returncode == 1 and "not a topic" in bad.stderr and "Traceback" not in bad.stderr


def test_a_bag_recorded_under_an_older_definition_is_re_encoded_under_todays(tmp_path, capsys):
    """A field added to a message since the recording (here VssStatus.input_age): the recorded bytes would be
    misread by today's nodes, so the replay re-encodes them, the absent field at its default, and says so."""
    from mcap.writer import Writer

    from tifs_vss.core.contract import signals

    name = "tifs_msgs/msg/VssStatus"
    old = "\n".join(ln for ln in definitions.message_definition(name).splitlines() if "input_age" not in ln)
    rec = signals.VssStatus(stamp=1.0, frame=7, input_age=5, message="disengaged")
    data = cdr.CdrCodec(name, old).encode(rec)
    path = tmp_path / "old.mcap"
    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2")
        schema = w.register_schema(name=name, encoding=bag.SCHEMA_ENCODING, data=old.encode())
        channel = w.register_channel(topic="/vss/status", message_encoding="cdr", schema_id=schema)
        w.add_message(channel, log_time=1, publish_time=1, data=data)
        w.finish()
    (m,) = bag.BagReader(path).messages(["/vss/status"])
    assert m.record().frame == 7 and m.record().input_age == 0  # read under its own definition
    msgs, _ = replay.select_messages(path)
    assert "lacks input_age" in capsys.readouterr().err
    again = cdr.codec(name).decode(msgs[0].data)
    assert again["frame"] == 7 and again["input_age"] == 0 and again["message"] == "disengaged"
