"""Records of :mod:`tifs_vss.core.contract.signals` to and from tifs_msgs messages, field by field by name.

The header carries the record's ``stamp`` (time the sample represents) and ``frame_id``. Float64 values
pass unchanged, so a message round trip is exact and the graph reproduces the batch simulator.

:func:`received` is the node's intake: the record of a message, or :class:`InputRejectedError` with the reason when the
message must not be used (the node counts it per input on /diagnostics and the frame goes on without it).
"""

from __future__ import annotations

import dataclasses
import importlib
import math
from functools import cache
from typing import Any

from ..core.contract import signals
from .cdr import time_fields
from .definitions import BagError, normalize_type

MAX_STRING = 256  # [characters] of any string field: names, sources and one-line messages are far shorter
MAX_FRAME = 2**40  # frame counters beyond this (348 years at 100 Hz) are corrupt
# header.frame_id by patch-panel prefix, as the graph writes them (tifs_vss.core.contract.signals defaults; the model's
# own state and controls are in the model's axes). Unknown prefixes are not checked.
FRAME_IDS = {
    **dict.fromkeys(("tifs", "air", "gust", "model_gust", "canned_gust", "model_tcg", "cmd", "err"), "tifs/body_frd"),
    **dict.fromkeys(("servo", "safety_pilot"), "tifs/body_frd"),
    **dict.fromkeys(("pilot", "cockpit"), "evaluation_cockpit"),
    **dict.fromkeys(("auto", "model_ctl", "model"), "model"),
    **dict.fromkeys(("vss", "enable"), "vss"),
}


class InputRejectedError(ValueError):
    """A received message that must not be used; the text says why (field, value, what was expected)."""


def expected_frame_id(prefix: str) -> str | None:
    """The header frame id of a topic's messages (None: not checked)."""
    return FRAME_IDS.get(prefix)


@cache
def message_class(record_type_name: str):
    """The tifs_msgs class of a record type name, e.g. ``"AircraftState"``."""
    return getattr(importlib.import_module("tifs_msgs.msg"), record_type_name)


def _time_to_msg(t: float, stamp) -> None:
    if t is None or not math.isfinite(t):
        stamp.sec, stamp.nanosec = 0, 0
        return
    ns = int(round(t * 1e9))
    stamp.sec, stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000


def _time_from_msg(stamp) -> float:
    # A zero stamp is t = 0 (frame 0 in lockstep), not "unknown": every published record has a stamp.
    return stamp.sec + stamp.nanosec * 1e-9


@cache
def _plan(record_type: type) -> tuple[tuple[str, str], ...]:
    """(field, kind) pairs: kind is 'value', 'record', 'time' or 'array'."""
    msg_fields = message_class(record_type.__name__).get_fields_and_field_types()
    plan = []
    for f in dataclasses.fields(record_type):
        if f.name in ("stamp", "frame_id"):
            continue
        ftype = msg_fields[f.name]
        if ftype == "builtin_interfaces/Time":
            plan.append((f.name, "time"))
        elif ftype.startswith("sequence<"):
            plan.append((f.name, "array"))
        elif "/" in ftype:
            plan.append((f.name, "record"))
        else:
            plan.append((f.name, "value"))
    return tuple(plan)


def _fill_msg(record: Any, msg: Any) -> Any:
    for name, kind in _plan(type(record)):
        value = getattr(record, name)
        if kind == "value":
            setattr(msg, name, value)
        elif kind == "record":
            _fill_msg(value, getattr(msg, name))
        elif kind == "time":
            _time_to_msg(value, getattr(msg, name))
        else:
            setattr(msg, name, list(value))
    return msg


def to_msg(record: Any) -> Any:
    """The tifs_msgs message of a record."""
    msg = message_class(type(record).__name__)()
    if hasattr(msg, "header"):
        _time_to_msg(record.stamp, msg.header.stamp)
        msg.header.frame_id = record.frame_id
    return _fill_msg(record, msg)


def _fill_record(msg: Any, record: Any) -> Any:
    for name, kind in _plan(type(record)):
        value = getattr(msg, name)
        if kind == "value":
            setattr(record, name, value)
        elif kind == "record":
            _fill_record(value, getattr(record, name))
        elif kind == "time":
            setattr(record, name, _time_from_msg(value))
        else:
            setattr(record, name, list(value))
    return record


def from_msg(msg: Any) -> Any:
    """The record of a tifs_msgs message."""
    record = signals.RECORDS[type(msg).__name__]()
    if hasattr(msg, "header"):
        record.stamp = _time_from_msg(msg.header.stamp)
        record.frame_id = msg.header.frame_id
    return _fill_record(msg, record)


def _check_stamp(stamp: Any, name: str) -> None:
    if stamp.nanosec >= 1_000_000_000 or stamp.sec < 0:
        raise InputRejectedError(
            f"{name}: sec {stamp.sec}, nanosec {stamp.nanosec}: not a time (nanosec < 10^9, sec >= 0)"
        )


def _check_fields(record: Any, prefix: str = "") -> None:
    for name, kind in _plan(type(record)):
        value = getattr(record, name)
        if kind == "value":
            if isinstance(value, float) and math.isinf(value):
                raise InputRejectedError(f"{prefix}{name} = {value}: expected a finite number or NaN (unknown)")
            if isinstance(value, str) and len(value) > MAX_STRING:
                n = len(value)
                raise InputRejectedError(f"{prefix}{name}: a string of {n} characters, expected at most {MAX_STRING}")
        elif kind == "record":
            _check_fields(value, f"{prefix}{name}.")
        elif kind == "array" and len(value) > MAX_STRING:
            raise InputRejectedError(f"{prefix}{name}: {len(value)} elements, expected at most {MAX_STRING}")
        elif kind == "array" and any(isinstance(v, float) and math.isinf(v) for v in value):
            raise InputRejectedError(f"{prefix}{name}: an infinite element, expected finite numbers or NaN (unknown)")


def received(msg: Any, frame_id: str | None = None) -> Any:
    """The record of a received message, checked; :class:`InputRejectedError` if unusable. It refuses:

    * an infinite value in any float field -- the messages define NaN as "unknown" (AircraftState.msg, AirData.msg,
      GustEstimate.msg, SurfaceCommands.msg: "no command on this channel"), so NaN passes, and a block that reads
      it propagates it to the safety trip, which trips on it (CAUSE_NON_FINITE); no message gives Inf a meaning;
    * a header stamp that is no time (nanoseconds of 10^9 or more, negative seconds);
    * a frame counter beyond :data:`MAX_FRAME` (a corrupt counter would otherwise capture a node's frame sequence);
    * a string longer than :data:`MAX_STRING` characters (every string the graph writes is a name or one line);
    * a header frame id other than the topic's (:func:`expected_frame_id`): data in another axis system.

    :param frame_id: the header frame id the topic carries (:func:`expected_frame_id`); None: not checked."""
    header = getattr(msg, "header", None)
    if header is not None:
        _check_stamp(header.stamp, "header.stamp")
        if len(header.frame_id) > MAX_STRING:
            raise InputRejectedError(
                f"header.frame_id: {len(header.frame_id)} characters, expected at most {MAX_STRING}"
            )
        if frame_id is not None and header.frame_id != frame_id:
            raise InputRejectedError(f"header.frame_id = {header.frame_id!r}: expected {frame_id!r}")
    frame = getattr(msg, "frame", 0)
    if frame > MAX_FRAME:
        raise InputRejectedError(f"frame = {frame}: a corrupt counter (expected at most 2^40)")
    record = from_msg(msg)
    _check_fields(record)
    return record


def record_to_fields(record: Any) -> dict:
    """The nested field mapping of a :mod:`tifs_vss.core.contract.signals` record, as mcap-ros2-support encodes it."""
    out: dict[str, Any] = {}
    for f in type(record).MSG.fields:
        if f.type == "std_msgs/Header":
            out[f.name] = {"stamp": time_fields(record.stamp), "frame_id": record.frame_id}
            continue
        value = getattr(record, f.name)
        if f.type == "builtin_interfaces/Time":
            out[f.name] = time_fields(value)
        elif f.type in signals.RECORDS:
            out[f.name] = record_to_fields(value)
        elif f.array:
            out[f.name] = [v.item() if hasattr(v, "item") else v for v in value]
        else:
            if hasattr(value, "shape") and getattr(value, "shape", ()) != ():
                raise BagError(f"{type(record).__name__}.{f.name}: an ensemble array cannot go into a bag")
            out[f.name] = value.item() if hasattr(value, "item") else value
    return out


def fields_to_record(type_name: str, decoded: Any) -> Any:
    """The :mod:`tifs_vss.core.contract.signals` record of a decoded message (mcap-ros2-support object)."""
    name = normalize_type(type_name).split("/")[-1]
    record = signals.RECORDS[name]()
    _fill_from_fields(record, decoded)
    return record


def _fields_time(t: Any) -> float:
    if t.sec == 0 and t.nanosec == 0:
        return math.nan
    return t.sec + t.nanosec * 1e-9


def _fill_from_fields(record: Any, decoded: Any) -> None:
    """A field the bag's own definition lacks (a bag recorded before the field was added) keeps the
    record's default."""
    for f in type(record).MSG.fields:
        if not hasattr(decoded, f.name):
            continue
        value = getattr(decoded, f.name)
        if f.type == "std_msgs/Header":
            record.stamp = _fields_time(value.stamp)
            record.frame_id = value.frame_id
        elif f.type == "builtin_interfaces/Time":
            setattr(record, f.name, _fields_time(value))
        elif f.type in signals.RECORDS:
            _fill_from_fields(getattr(record, f.name), value)
        elif f.array:
            setattr(record, f.name, list(value))
        else:
            setattr(record, f.name, value)
