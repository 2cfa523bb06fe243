"""``tifs_vss.io.bag.columns``: the reduction's column decoder gives the same series as the per-message reader
(``tifs_vss.io.bag.read_signals``) on the shipped bags, including the safety trip's status messages, whose strings
change length at the trip (fields after a string then move: the other layout is decoded one by one)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tifs_vss.io import bag, cdr
from tifs_vss.io.bag import columns as bag_columns
from tifs_vss.reduction import data as reduce_data

BAGS = Path(__file__).resolve().parents[1] / "bags"
AFTER_STRINGS = ["vss.state", "/vss/status:value", "/vss/status:limit", "/vss/status:trip_frame"]


@pytest.mark.parametrize("name", ["elevator_step_rig", "elevator_step_q_trip_rig", "turbulence_alleviation_on_sim"])
def test_columns_equal_the_per_message_reader(name):
    names = reduce_data.needed_signals() + AFTER_STRINGS
    names = list(dict.fromkeys(names))
    slow = bag.read_signals(bag.BagReader(BAGS / name), names)
    reader = bag.BagReader(BAGS / name)
    fast = bag_columns.read_signals(reader, names)
    assert not reader.problems
    for n in names:
        a, b = slow[n], fast[n]
        assert np.array_equal(a.t, b.t) and np.array_equal(a.frame, b.frame), n
        assert np.array_equal(a.values, b.values, equal_nan=True), n
        assert (a.unit, a.topic, a.field) == (b.unit, b.topic, b.field), n


def test_a_trip_message_is_another_layout_read_one_by_one():
    """The q-limit trip at frame 487 (bags/README.md): its status carries the signal and the crew's line, so
    its value and limit lie further on; the columns give them as the per-message decoder does."""
    reader = bag.BagReader(BAGS / "elevator_step_q_trip_rig")
    msgs = [m.data for m in reader.messages(["/vss/status"])]
    codec = cdr.codec_for_schema(*(lambda m: (m.schema.name, m.schema.data))(next(reader.messages(["/vss/status"]))))
    cols, matched = bag_columns.columns(codec, msgs, ["state", "value", "limit"])
    assert 0 < (~matched).sum() < len(msgs)  # the tripped statuses have another layout
    tripped = [codec.decode(d) for d, ok in zip(msgs, matched, strict=True) if not ok]
    assert 2 in {int(t["state"]) for t in tripped}
    assert all(t["signal"] == "tifs.q" for t in tripped if int(t["state"]) == 2)
