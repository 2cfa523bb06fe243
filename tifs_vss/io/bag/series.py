"""Signals from bags by their patch-panel names (``tifs.q``, ``model.alpha``): one :class:`Series` per signal,
with times, values, frames and units, read by the per-message decoder.

numpy and the recorder's channel table (:mod:`tifs_vss.core.data.fdr`, with scipy.signal: 1.3 s) are imported
where signals are read: writing and scanning a bag need neither (the ground station records without them).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterable
from typing import Any

from ...core.contract import patch_panel as patch_panel_mod
from ..cdr import codec_for_schema
from ..definitions import BagError, normalize_type
from .reader import BagReader
from .scanner import BagMessage

# -- signals from bags (the patch panel's names) -----------------------------------------------------------


@dataclasses.dataclass
class Series:
    """One signal from a bag: time [s] (the sample's header stamp), values in its SI unit, frames."""

    name: str
    unit: str
    t: Any  # numpy array [s]
    values: Any  # numpy array [unit]
    frame: Any  # numpy array of frame counters (-1 where the type has none)
    topic: str
    field: str
    description: str = ""


def resolve_signal(name: str, panel) -> tuple[str, str, str, str]:
    """(topic, field path, unit, description) of a patch-panel name or ``/topic:field``."""
    if name.startswith("/"):
        topic, _, field = name.partition(":")
        if not field:
            raise BagError(f"signal {name!r}: expected /topic:field")
        known = next((s for s in panel.signals.values() if s.topic == topic and s.field == field), None)
        return topic, field, known.unit if known else "", known.description if known else ""
    s = panel.signal(name)
    return s.topic, s.field, s.unit, s.description


class ForeignTopics:
    """A foreign bag's topic of a patch-panel name but another type: refused once, said as a read problem."""

    def __init__(self, reader: BagReader, panel: Any):
        self.reader = reader
        self.expected = {t.topic: normalize_type(t.type) for t in panel.topics.values()}
        self.wrong: set[str] = set()

    def refuses(self, msg: BagMessage) -> bool:
        if msg.topic in self.wrong:
            return True
        want = self.expected.get(msg.topic)
        if want is None or msg.type == want:
            return False
        self.wrong.add(msg.topic)
        self.reader.problems.append(f"{self.reader.path}: {msg.topic} is {msg.type}, not {want}: not read")
        return True


def read_signals(
    bag: str | os.PathLike | BagReader,
    names: Iterable[str],
    *,
    panel=None,
    start: float | None = None,
    end: float | None = None,
    progress: Any = False,
) -> dict[str, Series]:
    """Extract signals by patch-panel name (``tifs.q``, ``servo.elevator.position``) or ``/topic:field``.

    Time is the header stamp (time the sample represents), or the log time for a type without a header.
    ``start``/``end`` [s] select by that time. A name whose topic is not in the bag gives an empty series.
    FDR channels are read with names ``fdr:<signal>`` from the ``/fdr/channels`` table.
    """
    reader = bag if isinstance(bag, BagReader) else BagReader(bag, progress=progress)
    panel = panel or patch_panel_mod.default()
    names = list(dict.fromkeys(names))
    meta = {name: _signal_meta(name, panel) for name in names}
    plan: dict[str, list[tuple[str, list[str]]]] = {}
    for name, (topic, field, _unit, _desc) in meta.items():
        plan.setdefault(topic, []).append((name, field.split(".")))
    cols: dict[str, tuple[list, list, list]] = {n: ([], [], []) for n in names}
    foreign = ForeignTopics(reader, panel)
    undecodable: dict[str, int] = {}
    for msg in reader.messages(plan.keys()):
        if foreign.refuses(msg):
            continue
        try:
            leaves = _leaves(msg)
        except Exception:  # a damaged payload (CDR) in an intact record: skipped and counted
            undecodable[msg.topic] = undecodable.get(msg.topic, 0) + 1
            continue
        t = _sample_time(leaves, msg)
        if (start is not None and t < start) or (end is not None and t >= end):
            continue
        frame = leaves.get("frame", -1)
        for name, path in plan[msg.topic]:
            value = _value(leaves, name, path, meta[name][1], reader, msg)
            if value is None:
                continue
            ts, vs, fs = cols[name]
            ts.append(t)
            vs.append(float(value))
            fs.append(frame)
    for topic, n in undecodable.items():
        reader.problems.append(f"{reader.path}: {n} message(s) of {topic} could not be decoded: skipped")
    return {name: _series(name, cols[name], meta[name]) for name in names}


def _signal_meta(name: str, panel: Any) -> tuple[str, str, str, str]:
    """(topic, field, unit, description) of a signal name, an ``fdr:<signal>`` channel included."""
    if name.startswith("fdr:"):
        from ...core.data.fdr import FDR_TOPIC

        return FDR_TOPIC, name[4:], panel.signal(name[4:]).unit, "FDR channel"
    return resolve_signal(name, panel)


def _sample_time(leaves: dict[str, Any], msg: BagMessage) -> float:
    """The header stamp [s] (sample time, sim time in lockstep; zero is frame 0's time, not "unknown" here, so
    one time base holds); the log time only for a type without a header."""
    sec = leaves.get("header.stamp.sec")
    return sec + leaves["header.stamp.nanosec"] * 1e-9 if sec is not None else msg.log_time * 1e-9


def _value(leaves: dict[str, Any], name: str, path: list[str], field: str, reader: BagReader, msg: BagMessage):
    """The number of signal ``name`` in a decoded message; None for an FDR channel the table does not carry
    (BagError for a field the type lacks or one that is not a number)."""
    if name.startswith("fdr:"):
        try:
            return leaves["values"][leaves["names"].index(field)]
        except (ValueError, KeyError, IndexError):
            return None
    value = leaves.get(".".join(path))
    if value is None:
        raise BagError(f"{reader.path}: {msg.topic} ({msg.type}) has no field {'.'.join(path)}")
    if not isinstance(value, (int, float)):
        raise BagError(f"{reader.path}: {msg.topic} ({msg.type}) field {'.'.join(path)} is not a number")
    return value


def _series(name: str, col: tuple[list, list, list], meta: tuple[str, str, str, str]) -> Series:
    """One signal's collected samples as a :class:`Series`, in time order (stable for equal times)."""
    import numpy as np

    ts, vs, fs = col
    t = np.asarray(ts, dtype=float)
    order = np.argsort(t, kind="stable")
    topic, field, unit, desc = meta
    return Series(
        name,
        unit,
        t[order],
        np.asarray(vs, dtype=float)[order],
        np.asarray(fs, dtype=np.int64)[order],
        topic,
        field,
        desc,
    )


def _leaves(msg: BagMessage) -> dict[str, Any]:
    """Flat fields of a message: the compiled codec of its embedded schema, else mcap-ros2-support."""
    c = codec_for_schema(msg.schema.name, msg.schema.data)
    if c is not None:
        return c.decode(msg.data)
    out: dict[str, Any] = {}

    def walk(obj: Any, prefix: str) -> None:
        for name in getattr(obj, "__slots__", ()):
            v = getattr(obj, name)
            if hasattr(v, "__slots__") and not isinstance(v, (str, bytes)):
                walk(v, f"{prefix}{name}.")
            else:
                out[f"{prefix}{name}"] = list(v) if isinstance(v, (list, tuple)) else v

    walk(msg.decode(), "")
    return out
