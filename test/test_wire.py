"""The nodes' compiled wire codec (tifs_vss/io/wire.py) against rclpy's own serialization and the intake
checks of tifs_vss.io.convert.received, for every tifs_msgs type a node reads or writes."""

from __future__ import annotations

import dataclasses
import math
import random

import pytest
from node_harness import same
from rclpy.serialization import deserialize_message, serialize_message

from tifs_vss.core.contract import signals
from tifs_vss.io import convert, wire

TYPES = [n for n in signals.RECORDS if n != "SignalSample"]  # SignalSample (sequences) stays on rclpy's path


def _filled(cls, rng: random.Random):
    """A record with every field set: floats (some NaN), ints, bools, short strings, a stamp."""
    rec = cls()

    def fill(r):
        for f in dataclasses.fields(r):
            v = getattr(r, f.name)
            if dataclasses.is_dataclass(v):
                fill(v)
            elif isinstance(v, bool):
                setattr(r, f.name, rng.random() < 0.5)
            elif isinstance(v, int):
                setattr(r, f.name, rng.randrange(0, 200))
            elif isinstance(v, float):
                setattr(r, f.name, math.nan if rng.random() < 0.1 else rng.uniform(-1e3, 1e3))
            elif isinstance(v, str) and f.name != "frame_id":
                setattr(r, f.name, "abc" * rng.randrange(0, 5))

    fill(rec)
    if hasattr(rec, "stamp"):
        rec.stamp = rng.uniform(0.0, 2e9)
    return rec


@pytest.mark.parametrize("name", TYPES)
def test_encode_and_decode_agree_with_rclpy_bit_for_bit(name):
    c = wire.codec(name)
    assert c is not None
    rng = random.Random(name)
    for _ in range(50):
        rec = _filled(signals.RECORDS[name], rng)
        msg = convert.to_msg(rec)
        ours, theirs = c.encode(rec), serialize_message(msg)
        assert len(ours) == len(theirs)
        # rclpy reads our bytes as the message it would have written (the padding alone differs: zeros here)
        assert same(convert.from_msg(deserialize_message(ours, type(msg))), convert.from_msg(msg)) == []
        fid = getattr(rec, "frame_id", None)
        decoded = c.decode(theirs, fid)
        expected = convert.received(msg, fid) if hasattr(msg, "header") else convert.from_msg(msg)
        assert decoded is not None and same(decoded, expected) == []
        for f in ("stamp", "frame"):  # exact: stamps by the same formula, counters as integers
            if hasattr(rec, f):
                assert getattr(decoded, f) == getattr(expected, f)


def _floats(rec):
    return [
        f.name for f in dataclasses.fields(rec) if isinstance(getattr(rec, f.name), float) and "stamp" not in f.name
    ]


@pytest.mark.parametrize("name", [n for n in TYPES if n != "ServoState"])
def test_every_intake_check_refuses_what_convert_received_refuses(name):
    c = wire.codec(name)
    rng = random.Random(1)
    rec = _filled(signals.RECORDS[name], rng)
    fid = rec.frame_id
    cases = {"wrong frame id": lambda r: setattr(r, "frame_id", "base_link"), "corrupt counter": None}
    if hasattr(rec, "frame"):
        cases["corrupt counter"] = lambda r: setattr(r, "frame", convert.MAX_FRAME + 1)
    else:
        del cases["corrupt counter"]
    if _floats(rec):
        cases["infinite value"] = lambda r: setattr(r, _floats(r)[-1], math.inf)
    strings = [
        f.name for f in dataclasses.fields(rec) if isinstance(getattr(rec, f.name), str) and f.name != "frame_id"
    ]
    if strings:
        cases["oversized string"] = lambda r: setattr(r, strings[0], "x" * (convert.MAX_STRING + 1))
    for what, poison in cases.items():
        bad = _filled(signals.RECORDS[name], random.Random(1))
        poison(bad)
        msg = convert.to_msg(bad)
        with pytest.raises(convert.InputRejectedError):
            convert.received(msg, fid)
        assert c.decode(serialize_message(msg), fid) is None, what
    # a stamp that is no time, and bytes that are no message of the type
    msg = convert.to_msg(rec)
    msg.header.stamp.nanosec = 10**9
    assert c.decode(serialize_message(msg), fid) is None
    assert c.decode(b"\x00\x01\x00\x00\x07", fid) is None
    assert c.decode(b"", fid) is None


def test_numpy_values_encode_as_their_floats():
    import numpy as np

    rec = signals.EngageEnable(frame=np.int64(7), stamp=np.float64(1.25), engage=np.bool_(True), sequence=3)
    c = wire.codec("EngageEnable")
    plain = signals.EngageEnable(frame=7, stamp=1.25, engage=True, sequence=3)
    assert c.encode(rec) == c.encode(plain)


def test_a_type_with_sequences_is_left_to_rclpy():
    assert wire.codec("SignalSample") is None
