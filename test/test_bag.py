"""rosbag2 MCAP bags without ROS (tifs_vss/io/bag/): format, round trip, independent reader, split, compression,
drop counting, truncation and recovery.

The independent reader is the ``rosbags`` library (conventions: "An independent reader, rosbags, must read the
project's files too"); the definition format is rosbag2's (rosbag2_cpp LocalMessageDefinitionSource).
"""

from __future__ import annotations

import io
import json
import math
import time

import pytest
import yaml
from data_synthetic import SyntheticFlight, write_bag

from tifs_vss.core.contract import patch_panel, signals
from tifs_vss.io import bag, cdr, definitions

PREFIXES = ["tifs", "model_tcg", "err", "servo", "vss", "gust", "air", "auto"]


def _equal(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    return a == b


def _records_equal(r1, r2) -> bool:
    """Field by field; values exact, times to the nanosecond a ROS time carries."""
    d1, d2 = signals.to_dict(r1), signals.to_dict(r2)
    if d1.keys() != d2.keys():
        return False
    for k in d1:
        if k.endswith("stamp") and math.isfinite(d1[k]) and math.isfinite(d2[k]):
            if abs(d1[k] - d2[k]) > 1e-9:
                return False
        elif not _equal(d1[k], d2[k]):
            return False
    return True


@pytest.fixture(scope="module")
def flight():
    return SyntheticFlight(duration=2.0)


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory, flight):
    path = tmp_path_factory.mktemp("bags") / "small"
    return write_bag(path, flight, PREFIXES, custom={"tifs.scenario": "unit test"})


# -- message definitions ---------------------------------------------------------------------------------


def test_message_definition_is_rosbag2s_concatenation():
    """Top-level .msg text first, then each dependency once, sorted, after 80 '=' and 'MSG: pkg/Type'."""
    text = definitions.message_definition("tifs_msgs/msg/ServoStates")
    parts = text.split("\n" + "=" * 80 + "\n")
    assert parts[0] == (patch_panel.msgdef.msg_dir() / "ServoStates.msg").read_text()
    names = [p.splitlines()[0] for p in parts[1:]]
    assert names == ["MSG: std_msgs/Header", "MSG: builtin_interfaces/Time", "MSG: tifs_msgs/ServoState"]
    # the nested ServoState appears once although eight fields use it
    assert text.count("MSG: tifs_msgs/ServoState") == 1


def test_every_definition_parses_in_both_independent_parsers():
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.typesys import get_types_from_msg

    for i, name in enumerate(patch_panel.msgdef.all_names()):
        full = definitions.normalize_type(name)
        text = definitions.message_definition(full)
        assert DecoderFactory().decoder_for("cdr", Schema(id=i + 1, name=full, encoding="ros2msg", data=text.encode()))
        assert full in get_types_from_msg(text.split("\n" + "=" * 80)[0], full)


def test_type_hash_is_the_generated_rihs01():
    h = definitions.type_hash("tifs_msgs/msg/AircraftState")
    assert h.startswith("RIHS01_") and len(h) == 7 + 64


# -- CDR ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("prefix", PREFIXES)
def test_compiled_codec_agrees_with_rclpy_both_ways(flight, prefix):
    """Producer (b) encodes without ROS; rclpy decodes our bytes to the same message as its own encoding,
    and our decoder reads rclpy's bytes to the same leaves as rclpy's own decoder."""
    from rclpy.serialization import deserialize_message, serialize_message

    from tifs_vss.io import convert

    rec = flight.records(17)[prefix]
    cls = convert.message_class(type(rec).__name__)
    ours = cdr.encode_record(rec)
    theirs = serialize_message(convert.to_msg(rec))
    assert len(ours) == len(theirs)  # same layout; only padding bytes may differ
    assert _records_equal(
        convert.from_msg(deserialize_message(ours, cls)), convert.from_msg(deserialize_message(theirs, cls))
    )
    leaves = cdr.codec(type(rec).__name__).decode(theirs)
    for name, value in signals.to_dict(rec).items():
        if name not in ("stamp", "frame_id", "trip_stamp"):  # times are (sec, nanosec) leaves
            assert _equal(leaves[name], value if not isinstance(value, float) else float(value)), name


def test_codec_handles_sequences_strings_and_times():
    from rclpy.serialization import deserialize_message

    from tifs_msgs.msg import SignalSample, VssStatus

    s = signals.SignalSample(stamp=1.5, frame=3, names=["tifs.q", "", "servo.elevator.position"], values=[1.0, -2.5])
    msg = deserialize_message(cdr.encode_record(s), SignalSample)
    assert list(msg.names) == s.names and list(msg.values) == s.values and msg.header.stamp.nanosec == 500_000_000
    v = signals.VssStatus(stamp=2.0, frame=9, state=2, signal="servo.rudder.hinge_moment", trip_stamp=1.25, message="é")
    msg = deserialize_message(cdr.encode_record(v), VssStatus)
    assert (msg.trip_stamp.sec, msg.trip_stamp.nanosec, msg.message, msg.signal) == (1, 250_000_000, "é", v.signal)
    back = cdr.codec("VssStatus").decode(cdr.encode_record(v))
    assert back["trip_stamp.nanosec"] == 250_000_000 and back["message"] == "é"
    with pytest.raises(bag.BagError, match="shorter"):
        cdr.codec("VssStatus").decode(cdr.encode_record(v)[:30])


def test_peek_header_reads_stamp_frame_id_and_frame(flight):
    rec = flight.records(123)["tifs"]
    stamp, frame_id, frame = cdr.peek_header(cdr.encode_record(rec))
    assert (stamp, frame_id, frame) == (1_230_000_000, "tifs/body_frd", 123)
    with pytest.raises(bag.BagError):
        cdr.peek_header(b"\x00\x00\x00\x00garbage")


def test_encoding_speed_is_measured(flight):
    """Producer (b)'s choice, measured (printed, not asserted: a shared VM): compiled codec, rclpy,
    mcap-ros2-support's encoder from the schema."""
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer
    from rclpy.serialization import serialize_message

    from tifs_vss.io import convert

    rec = flight.records(3)["tifs"]
    name = "tifs_msgs/msg/AircraftState"
    generic = Writer(io.BytesIO(), compression=CompressionType.NONE)  # its encoder from the schema, into memory
    schema = generic.register_msgdef(name, definitions.message_definition(name))
    paths = {
        "compiled codec": lambda: cdr.encode_record(rec),
        "rclpy (record -> msg -> serialize)": lambda: serialize_message(convert.to_msg(rec)),
        "mcap-ros2-support Writer (encode + write into memory)": lambda: generic.write_message(
            "/tifs/state", schema, convert.record_to_fields(rec)
        ),
    }
    times = {}
    for label, fn in paths.items():
        best = math.inf
        for _ in range(3):
            t = time.perf_counter()
            for _ in range(200):
                fn()
            best = min(best, (time.perf_counter() - t) / 200)
        times[label] = best
    base = times["compiled codec"]
    print(
        "\nAircraftState encode, best of 3x200: "
        + ", ".join(f"{k} {v * 1e6:.1f} us ({v / base:.1f}x)" for k, v in times.items())
    )


# -- round trip and the independent reader ----------------------------------------------------------------


def test_round_trip_every_record(small_bag, flight):
    reader = bag.BagReader(small_bag)
    assert reader.problems == []
    panel = patch_panel.default()
    for prefix in PREFIXES:
        got = reader.records(panel.topics[prefix].topic)
        assert len(got) == flight.n
        for k in (0, 1, flight.n // 2, flight.n - 1):
            want = flight.records(k)[prefix]
            if k == 0:
                want.stamp = math.nan  # a zero time is "unknown" (tifs_vss.io.convert)
            assert _records_equal(got[k], want), (prefix, k)


def test_rosbags_reads_every_message_with_counts(small_bag, flight):
    from rosbags.highlevel import AnyReader

    panel = patch_panel.default()
    with AnyReader([small_bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert {panel.topics[p].topic: flight.n for p in PREFIXES}.items() <= counts.items()
        seen = {}
        for conn, _t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            seen[conn.topic] = seen.get(conn.topic, 0) + 1
            if conn.topic == "/tifs/state" and msg.frame == 42:
                assert msg.q == pytest.approx(flight.records(42)["tifs"].q, abs=0)
        assert seen == {panel.topics[p].topic: flight.n for p in PREFIXES}


def test_metadata_yaml_is_rosbag2_version_9(small_bag, flight):
    info = yaml.safe_load((small_bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == ["small_0.mcap"]
    assert info["message_count"] == flight.n * len(PREFIXES)
    assert info["duration"]["nanoseconds"] == (flight.n - 1) * 10_000_000
    assert info["custom_data"]["tifs.scenario"] == "unit test"
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    tifs = topics["/tifs/state"]
    assert tifs["topic_metadata"]["type"] == "tifs_msgs/msg/AircraftState"
    assert tifs["topic_metadata"]["serialization_format"] == "cdr"
    assert tifs["topic_metadata"]["offered_qos_profiles"][0]["reliability"] == "reliable"
    assert topics["/vss/status"]["topic_metadata"]["offered_qos_profiles"][0]["durability"] == "transient_local"
    from rosbags.rosbag2 import Reader

    with Reader(small_bag) as r:
        assert r.message_count == flight.n * len(PREFIXES)
        assert r.duration == (flight.n - 1) * 10_000_000 + 1


def test_summary_and_tolerant_scans_agree(small_bag):
    mcap = next(small_bag.glob("*.mcap"))
    fast, slow = bag.summary_scan(mcap), bag.scan_file(mcap)
    assert fast is not None and fast.complete and slow.complete
    assert fast.message_counts == slow.message_counts
    assert fast.metadata["tifs_vss"] == slow.metadata["tifs_vss"]


def test_progress_is_reported(small_bag):
    seen = []
    reader = bag.BagReader(small_bag, progress=lambda done, total: seen.append((done, total)))
    n = sum(1 for _ in reader.messages())
    assert (
        n > 0
        and seen
        and seen[-1][0] == seen[-1][1]
        and all(a[0] <= b[0] for a, b in zip(seen, seen[1:], strict=False))
    )


# -- split, compression, drops -------------------------------------------------------------------------


def test_split_by_size_and_duration(tmp_path, flight):
    from rosbags.rosbag2 import Reader

    by_size = write_bag(tmp_path / "size", flight, ["tifs", "servo"], max_file_size=64 * 1024, chunk_size=8192)
    by_time = write_bag(tmp_path / "time", flight, ["tifs", "servo"], max_file_duration=0.5)
    for path, expect in ((by_size, 3), (by_time, 4)):
        files = sorted(path.glob("*.mcap"))
        assert len(files) >= expect, files
        info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        assert info["relative_file_paths"] == [f"{path.name}_{i}.mcap" for i in range(len(files))]
        assert sum(f["message_count"] for f in info["files"]) == 2 * flight.n
        with Reader(path) as r:
            assert sum(1 for _ in r.messages()) == 2 * flight.n
        assert len(bag.BagReader(path).records("/tifs/state")) == flight.n
    durations = [
        f["duration"]["nanoseconds"]
        for f in yaml.safe_load((by_time / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["files"]
    ]
    assert max(durations) < 500_000_000


def test_lz4_compression_and_zstd_availability(tmp_path, flight):
    from rosbags.rosbag2 import Reader

    path = write_bag(tmp_path / "lz4", flight, ["tifs"], compression="lz4")
    scan = bag.scan_file(next(path.glob("*.mcap")))
    assert scan.compressions == {"lz4"} and scan.complete
    with Reader(path) as r:
        assert sum(1 for _ in r.messages()) == flight.n
    plain = write_bag(tmp_path / "plain", flight, ["tifs"])
    assert next(path.glob("*.mcap")).stat().st_size < 0.6 * next(plain.glob("*.mcap")).stat().st_size
    try:
        import zstandard  # noqa: F401
    except ImportError:
        with pytest.raises(bag.BagError, match="zstandard"):
            bag.BagWriter(tmp_path / "zstd", compression="zstd")
    else:
        zpath = write_bag(tmp_path / "zstd", flight, ["tifs"], compression="zstd")
        with Reader(zpath) as r:
            assert sum(1 for _ in r.messages()) == flight.n


def test_drop_counting_from_received_and_frame_gaps(tmp_path, flight):
    w = bag.BagWriter(tmp_path / "drops")
    w.add_patch_panel_topics(["tifs"])
    for k in [*range(10), *range(15, 20)]:  # frames 10..14 never arrive
        w.count_received("/tifs/state")
        w.write("/tifs/state", cdr.encode_record(flight.records(k)["tifs"]), log_time=k * 10_000_000)
    w.count_received("/tifs/state", 2)  # received, never written (e.g. a write error)
    stats = w.close()["/tifs/state"]
    assert (stats.received, stats.written, stats.frame_gaps, stats.dropped) == (17, 15, 5, 7)


def test_a_missing_head_or_tail_counts_against_the_expected_frame_range(tmp_path, flight):
    """The recorder's range: every frame from 0 to the frame master's last is expected on every frame topic that
    carried a message. Here /tifs/air_data lacks frames 0..3 (a late match) and 18..19, /model/state_tcg frame
    9 in between; /vss/status carries a frame after the last (a node's farewell): not a gap, not expected."""
    w = bag.BagWriter(tmp_path / "ends", first_frame=0, last_frame_topic="/tifs/state")
    w.add_patch_panel_topics(["tifs", "air", "model_tcg", "vss", "gust"])
    frames = {"tifs": range(20), "air": range(4, 18), "model_tcg": [k for k in range(20) if k != 9], "vss": range(21)}
    for prefix, ks in frames.items():
        topic = patch_panel.default().topics[prefix].topic
        for k in ks:
            rec = flight.records(min(k, flight.n - 1))[prefix]
            rec.frame = k
            w.count_received(topic)
            w.write(topic, cdr.encode_record(rec), log_time=k * 10_000_000)
    stats = w.close()
    s = stats["/tifs/air_data"]
    assert (s.first_frame, s.last_frame, s.frames_missing_head, s.frames_missing_tail) == (4, 17, 4, 2)
    assert (s.frame_gaps, s.dropped) == (6, 6)
    assert (stats["/model/state_tcg"].frame_gaps, stats["/model/state_tcg"].frames_missing_head) == (1, 0)
    assert stats["/tifs/state"].dropped == 0 and stats["/vss/status"].dropped == 0
    assert stats["/gust/estimate"].received == 0 and stats["/gust/estimate"].dropped == 0  # silent: not expected
    counts = json.loads(bag.BagReader(tmp_path / "ends").custom_data["tifs_record_counts"])
    assert counts["/tifs/air_data"]["frames_missing_head"] == 4 and counts["/tifs/air_data"]["dropped"] == 6


# -- bad input -----------------------------------------------------------------------------------------


def test_bad_input_gives_clear_errors(tmp_path, flight):
    with pytest.raises(bag.BagError, match="compression"):
        bag.BagWriter(tmp_path / "a", compression="gzip")
    w = bag.BagWriter(tmp_path / "b")
    with pytest.raises(bag.BagError, match="not added"):
        w.write("/nowhere", b"\x00\x01\x00\x00", 0)
    import numpy as np

    rec = flight.records(0)["tifs"]
    rec.q = np.zeros(3)
    with pytest.raises(bag.BagError, match="ensemble"):
        w.write_record("tifs", rec)
    w.close()
    with pytest.raises(bag.BagError, match="not empty"):
        bag.BagWriter(tmp_path / "b")
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "x.mcap").write_bytes(b"not an mcap at all")
    reader = bag.BagReader(tmp_path / "c")
    assert list(reader.messages()) == [] and "bad magic" in reader.problems[0]
    with pytest.raises(bag.BagError, match="no such bag"):
        bag.BagReader(tmp_path / "missing")


# -- truncation, corruption and recovery ---------------------------------------------------------------


def _unfinished_bag(path, flight, frames, cut_fraction=None):
    """A bag whose writer stopped without closing (as after kill -9): flushed chunks only."""
    w = bag.BagWriter(path, chunk_size=4096, flush_interval=1e6)
    w.add_patch_panel_topics(["tifs", "vss"])
    for k in range(frames):
        w.write_record("tifs", flight.records(k)["tifs"])
        w.write_record("vss", flight.records(k)["vss"])
    w._mcap.flush()  # what the timed flush would have written
    w._stream.flush()
    mcap = w.files[0]
    if cut_fraction is not None:
        data = mcap.read_bytes()
        mcap.write_bytes(data[: int(len(data) * cut_fraction)])
    return mcap


def test_truncated_bag_is_read_up_to_the_cut(tmp_path, flight):
    mcap = _unfinished_bag(tmp_path / "cut", flight, flight.n, cut_fraction=0.55)
    reader = bag.BagReader(mcap)
    frames = [m.header()[2] for m in reader.messages(["/tifs/state"])]
    assert 0 < len(frames) < flight.n
    assert frames == list(range(len(frames)))  # everything before the cut, nothing skipped
    assert any("truncated" in p for p in reader.problems)
    with pytest.raises(bag.BagError, match="truncated"):
        list(bag.BagReader(mcap, strict=True).messages())


def test_corrupt_chunk_is_skipped_and_the_rest_read(tmp_path, flight):
    path = write_bag(tmp_path / "corrupt", flight, ["tifs"], chunk_size=4096)
    mcap = next(path.glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 8] = b"\xff" * 8
    mcap.write_bytes(bytes(data))
    reader = bag.BagReader(mcap)
    n = sum(1 for _ in reader.messages())
    assert 0.5 * flight.n < n < flight.n
    assert any("CRC" in p or "unreadable" in p for p in reader.problems), reader.problems


def test_recover_rewrites_a_valid_bag_that_rosbags_reads(tmp_path, flight):
    from rosbags.rosbag2 import Reader

    path = tmp_path / "killed"
    mcap = _unfinished_bag(path, flight, flight.n, cut_fraction=0.7)
    tolerant = sum(1 for _ in bag.BagReader(mcap).messages())
    report = bag.recover(path)
    assert report.messages == tolerant > 0
    assert report.files[0]["rewritten"] and report.bytes_discarded > 0
    assert (path / "killed_0.mcap.truncated").exists()
    assert bag.scan_file(mcap).complete and bag.summary_scan(mcap) is not None
    with Reader(path) as r:
        assert sum(1 for _ in r.messages()) == tolerant
        assert r.message_count == tolerant
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["custom_data"]["tifs_recovered"] == "true"
    again = bag.recover(path)  # idempotent on a complete bag
    assert not again.files[0]["rewritten"] and again.messages == tolerant
