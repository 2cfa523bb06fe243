"""The core signal records mirror tifs_msgs field for field, and convert to messages exactly."""

from __future__ import annotations

import dataclasses
import math

import pytest
from helpers.msg_samples import as_dict, message_class, populate

from tifs_vss.core.contract import msgdef, signals

NAMES = msgdef.all_names()


@pytest.mark.parametrize("name", NAMES)
def test_record_fields_match_message(name):
    record_fields = [f.name for f in dataclasses.fields(signals.RECORDS[name]) if f.name not in ("stamp", "frame_id")]
    msg_fields = [f for f in message_class(f"tifs_msgs/{name}").get_fields_and_field_types() if f != "header"]
    assert record_fields == msg_fields


def test_constants_are_class_attributes():
    assert signals.VssStatus.STATE_TRIPPED == 2
    assert signals.ServoState.FAILURE_HARDOVER == 2
    assert signals.AircraftState.REFERENCE_MODEL_AT_TIFS_CG == 1


def test_defaults_are_unknown():
    s = signals.AircraftState()
    assert math.isnan(s.q) and s.frame == 0 and s.frame_id == "tifs/body_frd"


@pytest.mark.parametrize("name", NAMES)
def test_message_round_trip_is_exact(name):
    from tifs_vss.io import convert

    msg = populate(message_class(f"tifs_msgs/{name}")())
    if hasattr(msg, "header"):
        msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345_000_000
    record = convert.from_msg(msg)
    back = convert.to_msg(record)
    assert as_dict(back) == as_dict(msg)
    if hasattr(msg, "header"):
        assert record.stamp == pytest.approx(12.345)
