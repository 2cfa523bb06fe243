"""Columns of many CDR messages of one type at once: the messages that share the first one's layout (the same
string and sequence lengths, so every field at the same offset) are read as numpy columns straight from their
bytes, one strided view per field; the others are left to the per-message decoder
(:class:`tifs_vss.io.cdr.CdrCodec`). The reduction's fast path (docs/data.md)."""

from __future__ import annotations

import struct

import numpy as np

from ...core.contract import patch_panel as patch_panel_mod
from .. import cdr
from ..cdr import CdrCodec
from ..definitions import BagError
from . import series
from .reader import BagReader
from .scanner import BagMessage

_DTYPES = {"d": "<f8", "f": "<f4", "q": "<i8", "Q": "<u8", "i": "<i4", "I": "<u4", "h": "<i2", "H": "<u2"}
_DTYPES.update({"b": "i1", "B": "u1", "?": "?"})
LAYOUTS = 8  # layouts of one topic read as columns before the rest is decoded one by one


def layout(codec: CdrCodec, data: bytes) -> tuple[dict[str, tuple[int, str]], list[tuple[int, int]]]:
    """Where each scalar leaf of ``data`` lies: ``{path: (byte offset, numpy dtype)}``, and the
    ``(offset, value)`` of every string or sequence length that fixes the offsets after it."""
    fields: dict[str, tuple[int, str]] = {}
    checks: list[tuple[int, int]] = []
    pos = 4
    try:
        for op in codec._ops:
            if op[0] == "run":
                for code, path in zip(op[1], op[3], strict=True):
                    size = struct.calcsize("<" + code)
                    pos += (-(pos - 4)) % size
                    fields[path] = (pos, _DTYPES[code])
                    pos += size
                continue
            pos += (-(pos - 4)) % 4
            if op[0] == "time":
                fields[f"{op[2]}.sec"], fields[f"{op[2]}.nanosec"] = (pos, "<i4"), (pos + 4, "<u4")
                pos += 8
                continue
            (n,) = struct.unpack_from("<I", data, pos)
            checks.append((pos, n))
            pos += 4
            if op[0] == "string":
                pos += n
            elif op[0] == "seq_string":
                for _ in range(n):
                    pos += (-(pos - 4)) % 4
                    (m,) = struct.unpack_from("<I", data, pos)
                    checks.append((pos, m))
                    pos += 4 + m
            else:
                size = struct.calcsize("<" + op[0][4:])
                pos += ((-(pos - 4)) % size if n else 0) + n * size
    except struct.error as exc:
        raise BagError(f"{codec.type}: message shorter than its definition ({exc})") from None
    return fields, checks


def columns(codec: CdrCodec, payloads: list[bytes], paths: list[str]) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """``({path: float column}, matched)``: the columns of the messages whose layout is the first one's
    (``matched``, a boolean mask over ``payloads``); a path that is not a scalar leaf raises KeyError."""
    if not payloads:
        return {p: np.empty(0) for p in paths}, np.zeros(0, bool)
    if len(payloads[0]) < 4 or payloads[0][1] != 1:
        raise BagError(f"{codec.type}: not little-endian CDR")
    fields, checks = layout(codec, payloads[0])
    size = len(payloads[0])
    lengths = np.fromiter(map(len, payloads), dtype=np.int64, count=len(payloads))
    matched = lengths == size
    rows = [p for p, ok in zip(payloads, matched, strict=True) if ok] if not matched.all() else payloads
    joined = b"".join(rows)
    n = len(rows)

    def view(offset: int, dtype: str) -> np.ndarray:
        return np.ndarray(shape=(n,), dtype=dtype, buffer=joined, offset=offset, strides=(size,))

    same = view(1, "u1") == 1  # little-endian CDR
    for offset, value in checks:
        same &= view(offset, "<u4") == value
    out = {p: view(*fields[p]).astype(float)[same] for p in paths}
    idx = np.flatnonzero(matched)
    matched[idx[~same]] = False
    return out, matched


def read_signals(reader: BagReader, names: list[str]) -> dict[str, series.Series]:
    """:func:`tifs_vss.io.bag.series.read_signals` of patch-panel names, decoded by columns: the bag is read once, each
    topic's messages gathered, then decoded at once (:func:`columns`), the rare message of another layout one by
    one. Same series, same read problems; a topic whose schema the compiled codec does not cover, and FDR
    channels, go through :func:`tifs_vss.io.bag.series.read_signals`."""
    panel = patch_panel_mod.default()
    meta = {n: series.resolve_signal(n, panel) for n in names if not n.startswith("fdr:")}
    by_topic: dict[str, list[str]] = {}
    for n, (topic, *_rest) in meta.items():
        by_topic.setdefault(topic, []).append(n)
    foreign = series.ForeignTopics(reader, panel)
    gathered: dict[str, tuple[list[bytes], BagMessage]] = {}
    for msg in reader.messages(by_topic.keys()):
        got = gathered.get(msg.topic)
        if got is not None:
            got[0].append(msg.data)
            continue
        if foreign.refuses(msg):
            continue
        gathered[msg.topic] = ([msg.data], msg)
    out: dict[str, series.Series] = {}
    generic: list[str] = [n for n in names if n.startswith("fdr:")]
    for topic, topic_names in by_topic.items():
        if topic not in gathered:
            out.update({n: _series(n, meta[n], np.empty(0), np.empty(0), np.empty(0, np.int64)) for n in topic_names})
            continue
        payloads, first = gathered[topic]
        codec = cdr.codec_for_schema(first.schema.name, first.schema.data)
        if codec is None:
            generic += topic_names
            continue
        out.update(_topic_series(reader, codec, topic, payloads, {n: meta[n] for n in topic_names}))
    if generic:
        out.update(series.read_signals(reader, generic, panel=panel))
    return {n: out[n] for n in names}


def _topic_series(reader, codec: CdrCodec, topic: str, payloads: list[bytes], meta: dict) -> dict[str, series.Series]:
    fields = [m[1] for m in meta.values()]
    have = {path for kind, path, _ in codec.leaves}
    stamped = "header.stamp" in have
    frame = "frame" in have
    paths = list(dict.fromkeys(fields + (["header.stamp.sec", "header.stamp.nanosec"] if stamped else [])
                               + (["frame"] if frame else [])))  # fmt: skip
    for f in fields:
        if f not in have and f not in ("header.stamp.sec", "header.stamp.nanosec"):
            raise BagError(f"{reader.path}: {topic} ({codec.type}) has no field {f}")
    parts, rest = [], payloads
    for _ in range(LAYOUTS):  # a status topic has a few layouts (no reason, a reason, a trip's message)
        if not rest:
            break
        cols, matched = columns(codec, rest, paths)
        parts.append(cols)
        rest = [p for p, ok in zip(rest, matched, strict=True) if not ok]
    extra: dict[str, list[float]] = {p: [] for p in paths}
    bad = 0
    for data in rest:  # another layout (a longer string): one by one
        try:
            leaves = codec.decode(data)
        except BagError:
            bad += 1
            continue
        for p in paths:
            extra[p].append(float(leaves[p]))
    if bad:
        reader.problems.append(f"{reader.path}: {bad} message(s) of {topic} could not be decoded: skipped")
    cols = {p: np.concatenate([c[p] for c in parts] + [np.asarray(extra[p], float)]) for p in paths}
    t = cols["header.stamp.sec"] + cols["header.stamp.nanosec"] * 1e-9 if stamped else np.zeros(cols[paths[0]].size)
    k = cols["frame"].astype(np.int64) if frame else np.full(t.size, -1, np.int64)
    order = np.argsort(t, kind="stable")
    return {n: _series(n, m, t[order], cols[m[1]][order], k[order]) for n, m in meta.items()}


def _series(name: str, meta: tuple, t, values, frame) -> series.Series:
    topic, field, unit, desc = meta
    return series.Series(name, unit, t, values, frame, topic, field, desc)
