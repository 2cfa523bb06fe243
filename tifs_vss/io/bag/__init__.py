"""rosbag2-compatible MCAP bags, written and read without a ROS runtime (report Section VIII, data system).

A bag is a directory, as rosbag2 makes it (``metadata.yaml`` and one MCAP file per split, profile ``ros2``,
ros2msg schemas, CDR payloads), so ``ros2 bag info``, ``ros2 bag play``, the Foxglove app and the ``rosbags``
library open it. :class:`BagWriter` flushes small chunks at least every ``flush_interval`` (a ``kill -9``
loses at most that) and serves three producers: the DDS recorder (raw CDR), the batch simulator (records
encoded by :class:`CdrCodec`) and the ground station. :func:`recover` rewrites a truncated file into a valid
MCAP. :class:`BagReader` decodes from the embedded schemas and tolerates truncated or corrupt files, stating in
``problems`` what it skipped.

Design notes (the format record by record, crash safety, the producers): docs/data.md.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import json
import math
import operator
import os
import re
import struct
import threading
import time
import zlib
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import yaml
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as McapWriter

from ...core import msgdef, signals
from ...core import patch_panel as patch_panel_mod

ROS_DISTRO = "kilted"
METADATA_VERSION = 9
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
DELIMITER = "=" * 80 + "\n"
MAGIC = b"\x89MCAP0\r\n"
LIBRARY = "tifs_vss.io.bag"
DEFAULT_CHUNK_SIZE = 64 * 1024  # [bytes]; about 0.1 s of the full graph at 100 Hz
DEFAULT_FLUSH_INTERVAL = 0.1  # [s]; bounds the data lost to a kill -9
COMPRESSIONS = ("none", "lz4", "zstd")
_INFINITE_DURATION = {"sec": 9223372036, "nsec": 854775807}  # rmw's "infinite", as rosbag2 writes it

# Fallback texts for the few standard types the tifs_msgs depend on, when no ROS share directory is present.
_BUILTIN_DEFINITIONS = {
    "std_msgs/Header": (
        "# Standard metadata for higher-level stamped data types.\n"
        "# This is generally used to communicate timestamped data\n"
        "# in a particular coordinate frame.\n\n"
        "# Two-integer timestamp that is expressed as seconds and nanoseconds.\n"
        "builtin_interfaces/Time stamp\n\n"
        "# Transform frame with which this data is associated.\n"
        "string frame_id\n"
    ),
    "builtin_interfaces/Time": (
        "# This message communicates ROS Time defined here:\n"
        "# https://design.ros2.org/articles/clock_and_time.html\n\n"
        "# The seconds component, valid over all int32 values.\n"
        "int32 sec\n\n"
        "# The nanoseconds component, valid in the range [0, 1e9).\n"
        "uint32 nanosec\n"
    ),
    "rosgraph_msgs/Clock": (
        "# This message communicates the current time.\n#\n"
        "# For more information, see https://design.ros2.org/articles/clock_and_time.html.\n"
        "builtin_interfaces/Time clock\n"
    ),
}
_PRIMITIVES = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}
# rosbag2's MSG_FIELD_TYPE_REGEX (local_message_definition_source.cpp)
_MSG_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")


class BagError(Exception):
    """A bag that cannot be written or read, with the file and what is wrong, on one line."""


# -- message definitions ---------------------------------------------------------------------------------


def normalize_type(type_name: str) -> str:
    """``"AircraftState"``, ``"tifs_msgs/AircraftState"`` or ``"tifs_msgs/msg/AircraftState"`` ->
    ``"tifs_msgs/msg/AircraftState"`` (the form rosbag2 stores)."""
    parts = type_name.strip().split("/")
    if len(parts) == 1:
        return f"tifs_msgs/msg/{parts[0]}"
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3:
        return type_name.strip()
    raise BagError(f"message type {type_name!r}: expected pkg/msg/Name")


def _short(type_name: str) -> str:
    pkg, _, name = normalize_type(type_name).split("/")
    return f"{pkg}/{name}"


def _share_dirs() -> list[Path]:
    dirs = [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    venv = os.environ.get("VIRTUAL_ENV")
    if venv:
        dirs.append(Path(venv) / "share")
    dirs.append(Path(__file__).resolve().parents[1] / ".venv" / "share")
    return dirs


@functools.cache
def _definition_file(short: str, ext: str) -> Path | None:
    pkg, name = short.split("/")
    if pkg == "tifs_msgs" and ext == ".msg":
        local = msgdef.msg_dir() / f"{name}.msg"
        if local.is_file():
            return local
    for share in _share_dirs():
        candidate = share / pkg / "msg" / f"{name}{ext}"
        if candidate.is_file():
            return candidate
    return None


def _msg_text(short: str) -> str:
    path = _definition_file(short, ".msg")
    if path is not None:
        return path.read_text()
    if short in _BUILTIN_DEFINITIONS:
        return _BUILTIN_DEFINITIONS[short]
    raise BagError(f"no .msg definition found for {short} (checkout, AMENT_PREFIX_PATH or built-in)")


def _dependencies(text: str, package: str) -> list[str]:
    deps = set()
    for m in _MSG_FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in _PRIMITIVES:
            continue
        deps.add(t if "/" in t else f"{package}/{t}")
    return sorted(deps)


@functools.cache
def message_definition(type_name: str) -> str:
    """The complete ``ros2msg`` definition of a type, byte for byte as rosbag2 embeds it."""
    seen: set[str] = set()

    def full(short: str, depth: int) -> str:
        if depth <= 0:
            raise BagError(f"message definition of {type_name}: dependency depth exceeded")
        text = _msg_text(short)
        out = text
        for dep in _dependencies(text, short.split("/")[0]):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + DELIMITER + f"MSG: {dep}\n" + full(dep, depth - 1)
        return out

    return full(_short(type_name), 50)


@functools.cache
def type_hash(type_name: str) -> str:
    """The RIHS01 type hash of a type from its generated ``.json`` type description; ``""`` if not installed."""
    path = _definition_file(_short(type_name), ".json")
    if path is None:
        return ""
    try:
        for entry in json.loads(path.read_text()).get("type_hashes", []):
            if entry.get("type_name") == normalize_type(type_name):
                return str(entry.get("hash_string", ""))
    except (OSError, ValueError):
        return ""
    return ""


def qos_profile(profile: dict | None) -> dict:
    """A rosbag2 (metadata version 9) offered-QoS entry from a patch-panel QoS profile
    (``{reliability: reliable, durability: volatile, history: keep_last, depth: 100}``)."""
    p = dict(profile or {})
    return {
        "history": str(p.get("history", "keep_last")),
        "depth": int(p.get("depth", 10)),
        "reliability": str(p.get("reliability", "reliable")),
        "durability": str(p.get("durability", "volatile")),
        "deadline": dict(_INFINITE_DURATION),
        "lifespan": dict(_INFINITE_DURATION),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(_INFINITE_DURATION),
        "avoid_ros_namespace_conventions": False,
    }


# -- CDR helpers ----------------------------------------------------------------------------------------


def peek_header(data: bytes) -> tuple[int, str, int | None]:
    """``(stamp [ns], frame_id, frame)`` of a CDR message whose first fields are ``std_msgs/Header header``
    and ``uint64 frame`` (every frame-synchronous tifs_msgs type), without decoding the rest.
    ``frame`` is None if the message ends after the header. Raises :class:`BagError` if it is not such CDR.
    """
    if len(data) < 16 or data[0] != 0 or data[1] != 1:
        raise BagError("not little-endian CDR with a std_msgs/Header first")
    sec, nanosec, n = struct.unpack_from("<iII", data, 4)
    end = 16 + n
    if n == 0 or end > len(data):
        raise BagError("CDR header string runs past the message")
    frame_id = data[16 : end - 1].decode("utf-8", "replace")
    offset = 4 + ((end - 4 + 7) & ~7)
    frame = struct.unpack_from("<Q", data, offset)[0] if offset + 8 <= len(data) else None
    return sec * 1_000_000_000 + nanosec, frame_id, frame


def _has_header_and_frame(type_name: str) -> bool:
    text = message_definition(type_name).split(DELIMITER)[0]
    fields = [ln.split("#")[0].split() for ln in text.splitlines()]
    fields = [f for f in fields if len(f) >= 2 and "=" not in " ".join(f)]
    return len(fields) >= 2 and fields[0][0] == "std_msgs/Header" and fields[1] == ["uint64", "frame"]


def _time_dict(t: float) -> dict:
    # as tifs_vss.io.convert: NaN (unknown) is the zero time
    if t is None or not math.isfinite(t):
        return {"sec": 0, "nanosec": 0}
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def record_to_fields(record: Any) -> dict:
    """The nested field mapping of a :mod:`tifs_vss.core.signals` record, as mcap-ros2-support encodes it."""
    out: dict[str, Any] = {}
    for f in type(record).MSG.fields:
        if f.type == "std_msgs/Header":
            out[f.name] = {"stamp": _time_dict(record.stamp), "frame_id": record.frame_id}
            continue
        value = getattr(record, f.name)
        if f.type == "builtin_interfaces/Time":
            out[f.name] = _time_dict(value)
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
    """The :mod:`tifs_vss.core.signals` record of a decoded message (mcap-ros2-support object)."""
    name = normalize_type(type_name).split("/")[-1]
    record = signals.RECORDS[name]()
    _fill_record(record, decoded)
    return record


def _time_seconds(t: Any) -> float:
    if t.sec == 0 and t.nanosec == 0:
        return math.nan
    return t.sec + t.nanosec * 1e-9


def _fill_record(record: Any, decoded: Any) -> None:
    """A field the bag's own definition lacks (a bag recorded before the field was added) keeps the
    record's default."""
    for f in type(record).MSG.fields:
        if not hasattr(decoded, f.name):
            continue
        value = getattr(decoded, f.name)
        if f.type == "std_msgs/Header":
            record.stamp = _time_seconds(value.stamp)
            record.frame_id = value.frame_id
        elif f.type == "builtin_interfaces/Time":
            setattr(record, f.name, _time_seconds(value))
        elif f.type in signals.RECORDS:
            _fill_record(getattr(record, f.name), value)
        elif f.array:
            setattr(record, f.name, list(value))
        else:
            setattr(record, f.name, value)


_CODES = msgdef.STRUCT_CODES


def _split_definition(type_name: str, text: str) -> dict[str, msgdef.MsgDef]:
    """The message definitions in a complete ros2msg text, by ``pkg/Name``."""
    sections = text.split("\n" + DELIMITER)
    out = {_short(type_name): msgdef.parse(sections[0], type_name)}
    for sec in sections[1:]:
        head, _, body = sec.partition("\n")
        if not head.startswith("MSG: "):
            raise BagError(f"{type_name}: unexpected definition section {head!r}")
        out[_short(head[5:].strip())] = msgdef.parse(body, head[5:].strip())
    return out


class CdrCodec:
    """Little-endian CDR (XCDR1, as rmw_fastrtps writes it) for one message type, compiled from its ros2msg
    definition: every primitive field, strings, nested messages and unbounded sequences of primitives or
    strings (all the tifs_msgs use).

    :meth:`encode` writes a :mod:`tifs_vss.core.signals` record (producer b of the module docstring);
    :meth:`decode` returns the flat ``{dotted field: value}`` leaves of a message (the reduction's fast path).
    Runs of fixed-size fields are packed with one precompiled ``struct`` per alignment phase.
    """

    def __init__(self, type_name: str, definition: str | None = None):
        self.type = normalize_type(type_name)
        text = definition if definition is not None else message_definition(self.type)
        if re.search(r"\[\d+\]|<=", "\n".join(ln.split("#")[0] for ln in text.splitlines())):
            raise BagError(f"{self.type}: bounded or fixed-size arrays are not supported by the compiled codec")
        self._defs = _split_definition(self.type, text)
        self.leaves: list[tuple[str, str, str]] = []  # (kind, ros path, record expression)
        self._flatten(_short(self.type), "", "")
        self._ops = self._compile()
        self._structs: dict[tuple[int, int], struct.Struct] = {}

    def _flatten(self, short: str, ros: str, rec: str) -> None:
        """Leaves ``(kind, path in the message, attribute path in the record)``; the header's stamp and
        frame_id are the record's ``stamp`` and ``frame_id``."""
        d = self._defs.get(short)
        if d is None:
            raise BagError(f"{self.type}: no definition of {short} in the schema")
        package = short.split("/")[0]
        for f in d.fields:
            t = f.type if "/" in f.type or f.type in _CODES or f.type == "string" else f"{package}/{f.type}"
            if t in ("builtin_interfaces/Time", "builtin_interfaces/Duration") and not f.array:
                self.leaves.append(("time", f"{ros}{f.name}", f"{rec}{f.name}"))
            elif t == "std_msgs/Header" and not f.array:
                self.leaves.append(("time", f"{ros}{f.name}.stamp", f"{rec}stamp"))
                self.leaves.append(("string", f"{ros}{f.name}.frame_id", f"{rec}frame_id"))
            elif f.array and (t in _CODES or t == "string"):
                self.leaves.append(
                    ("seq_" + ("string" if t == "string" else _CODES[t]), f"{ros}{f.name}", f"{rec}{f.name}")
                )
            elif f.array:
                raise BagError(f"{self.type}: sequences of messages ({f.name}) are not supported by the codec")
            elif t in _CODES:
                self.leaves.append((_CODES[t], f"{ros}{f.name}", f"{rec}{f.name}"))
            elif t == "string":
                self.leaves.append(("string", f"{ros}{f.name}", f"{rec}{f.name}"))
            else:
                self._flatten(t, f"{ros}{f.name}.", f"{rec}{f.name}.")

    def _compile(self) -> list:
        """Group the leaves into ops: ``("run", codes, getter, paths)`` for consecutive fixed-size fields, and
        ``(kind, getter, path)`` for a time, a string or a sequence."""
        ops, codes, getters, paths = [], [], [], []

        def close():
            if codes:
                get = operator.attrgetter(*getters)
                ops.append(("run", "".join(codes), get if len(getters) > 1 else (lambda r, g=get: (g(r),)), paths[:]))
                codes.clear()
                getters.clear()
                paths.clear()

        for kind, ros, expr in self.leaves:
            if kind in _CODES.values():
                codes.append(kind)
                getters.append(expr)
                paths.append(ros)
            else:
                close()
                ops.append((kind, operator.attrgetter(expr), ros))
        close()
        return ops

    def _struct(self, i: int, codes: str, offset: int) -> struct.Struct:
        key = (i, offset % 8)
        st = self._structs.get(key)
        if st is None:
            fmt, o = "<", offset
            for c in codes:
                size = struct.calcsize("<" + c)
                pad = (-o) % size
                fmt += "x" * pad + c
                o += pad + size
            st = self._structs[key] = struct.Struct(fmt)
        return st

    def encode(self, record: Any) -> bytes:
        """CDR bytes (with the 4-byte encapsulation header) of a signals record."""
        out = bytearray(b"\x00\x01\x00\x00")
        for i, op in enumerate(self._ops):
            o = len(out) - 4
            if op[0] == "run":
                st = self._struct(i, op[1], o)
                values = op[2](record)
                try:
                    out += st.pack(*values)
                except (struct.error, TypeError):
                    raise self._pack_error(op, values) from None
                continue
            value = op[1](record)
            out += b"\x00" * ((-o) % 4)
            if op[0] == "time":
                out += struct.pack("<iI", *_time_pair(value))
            elif op[0] == "string":
                raw = str(value).encode()
                out += struct.pack("<I", len(raw) + 1) + raw + b"\x00"
            elif op[0] == "seq_string":
                out += struct.pack("<I", len(value))
                for item in value:
                    out += b"\x00" * ((-(len(out) - 4)) % 4)
                    raw = str(item).encode()
                    out += struct.pack("<I", len(raw) + 1) + raw + b"\x00"
            else:
                code = op[0][4:]
                size = struct.calcsize("<" + code)
                out += struct.pack("<I", len(value))
                if len(value):
                    out += b"\x00" * ((-(len(out) - 4)) % size)
                    out += struct.pack(f"<{len(value)}{code}", *value)
        return bytes(out)

    def _pack_error(self, op, values) -> BagError:
        for path, value, code in zip(op[3], values, op[1], strict=False):
            shape = getattr(value, "shape", ())
            if shape != ():
                return BagError(f"{self.type}.{path} is an ensemble array {shape}: a bag holds one run")
            try:
                struct.pack("<" + code, value)
            except (struct.error, TypeError):
                return BagError(f"{self.type}.{path} = {value!r} does not fit its type ({code})")
        return BagError(f"{self.type}: a field does not fit its type")

    def decode(self, data: bytes) -> dict[str, Any]:
        """The message's leaves ``{"header.stamp.sec": ..., "q": ..., "elevator.position": ...}``."""
        if len(data) < 4 or data[1] != 1:
            raise BagError(f"{self.type}: not little-endian CDR")
        out: dict[str, Any] = {}
        pos = 4
        try:
            for i, op in enumerate(self._ops):
                o = pos - 4
                if op[0] == "run":
                    st = self._struct(i, op[1], o)
                    out.update(zip(op[3], st.unpack_from(data, pos), strict=True))
                    pos += st.size
                    continue
                pos += (-o) % 4
                if op[0] == "time":
                    out[f"{op[2]}.sec"], out[f"{op[2]}.nanosec"] = struct.unpack_from("<iI", data, pos)
                    pos += 8
                    continue
                (n,) = struct.unpack_from("<I", data, pos)
                pos += 4
                if op[0] == "string":
                    out[op[2]] = data[pos : pos + n - 1].decode("utf-8", "replace")
                    pos += n
                elif op[0] == "seq_string":
                    items = []
                    for _ in range(n):
                        pos += (-(pos - 4)) % 4
                        (m,) = struct.unpack_from("<I", data, pos)
                        items.append(data[pos + 4 : pos + 3 + m].decode("utf-8", "replace"))
                        pos += 4 + m
                    out[op[2]] = items
                else:
                    code = op[0][4:]
                    size = struct.calcsize("<" + code)
                    if n:
                        pos += (-(pos - 4)) % size
                    out[op[2]] = list(struct.unpack_from(f"<{n}{code}", data, pos))
                    pos += n * size
        except struct.error as exc:
            raise BagError(f"{self.type}: message shorter than its definition ({exc})") from None
        return out


def _time_pair(t: float) -> tuple[int, int]:
    d = _time_dict(t)
    return d["sec"], d["nanosec"]


@functools.cache
def codec(type_name: str) -> CdrCodec:
    """The compiled codec of a type, from the local definition (cached)."""
    return CdrCodec(type_name)


@functools.lru_cache(maxsize=256)
def codec_for_schema(name: str, data: bytes) -> CdrCodec | None:
    """The compiled codec of a bag's embedded schema, or None if the schema needs the generic decoder."""
    try:
        return CdrCodec(name, data.decode())
    except (BagError, ValueError):
        return None


def encode_record(record: Any) -> bytes:
    """CDR bytes of a signals record (no ROS runtime), by the compiled :class:`CdrCodec`."""
    return codec(type(record).__name__).encode(record)


# -- writing -------------------------------------------------------------------------------------------


@dataclasses.dataclass
class TopicStats:
    """Counts of one topic: received by the producer, written to the bag, dropped, and frame-counter gaps.

    ``frame_gaps`` counts the frames missing between consecutive messages (lost upstream, e.g. DDS history)
    and, when the writer expects a frame range (:class:`BagWriter` ``first_frame``, ``last_frame_topic``),
    also those missing before the first message (``frames_missing_head``: a recorder that matched late) and
    after the last (``frames_missing_tail``)."""

    topic: str
    type: str
    received: int = 0
    written: int = 0
    write_errors: int = 0
    frame_gaps: int = 0
    frames_out_of_order: int = 0
    frames_missing_head: int = 0
    frames_missing_tail: int = 0
    first_frame: int | None = None
    last_frame: int | None = None
    first_log_time: int | None = None
    last_log_time: int | None = None

    @property
    def dropped(self) -> int:
        """Messages lost: received but not written, plus frames that never arrived."""
        return max(0, self.received - self.written) + self.frame_gaps

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["dropped"] = self.dropped
        return d


@dataclasses.dataclass
class _FileInfo:
    path: Path
    message_count: int = 0
    start: int | None = None
    end: int | None = None

    def entry(self) -> dict:
        start = self.start or 0
        return {
            "path": self.path.name,
            "starting_time": {"nanoseconds_since_epoch": start},
            "duration": {"nanoseconds": max(0, (self.end or start) - start)},
            "message_count": self.message_count,
        }


@dataclasses.dataclass
class _TopicDef:
    topic: str
    type: str
    qos: list[dict]
    definition: str
    hash: str
    frame_synchronous: bool


class _RecordFile:
    """The writer's output file: every write is written whole (or raises), and ``good`` is the end of the
    last complete flush, so a failed write (a full disk, a file-size limit) can be cut back to a record
    boundary: the file then ends where the last complete chunk ended, never inside a record."""

    def __init__(self, path: Path):
        self.path = path
        self.fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self.position = 0
        self.good = 0

    def write(self, data) -> int:
        view = memoryview(data).cast("B")
        while view.nbytes:
            n = os.write(self.fd, view)  # a full disk raises ENOSPC here (EFBIG past RLIMIT_FSIZE)
            self.position += n
            view = view[n:]
        return len(data)

    def tell(self) -> int:
        return self.position

    def flush(self) -> None:
        pass  # nothing is buffered here (the mcap writer builds each record batch in memory)

    def fileno(self) -> int:
        return self.fd

    def mark_good(self) -> None:
        self.good = self.position

    def cut_to_good(self) -> None:
        """Remove a partly written record batch: the file ends at the last complete flush."""
        os.ftruncate(self.fd, self.good)
        self.position = self.good

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


class BagWriter:
    """Writes a rosbag2 MCAP bag directory; thread-safe; crash-safe by small chunks and timed flushes.

    A write that fails (a full disk, a file-size limit) stops the writer for good (``failed`` says why): the
    file is cut back to its last complete flush, so what was written before stays a valid MCAP prefix that
    the tolerant reader reads and :func:`recover` completes; nothing is written after it.

    ``compression``: ``none``, ``lz4`` or ``zstd`` chunk compression (zstd needs the ``zstandard`` package,
    which the mcap writer uses). ``max_file_size`` [bytes] and ``max_file_duration`` [s] split the bag into
    ``<name>_0.mcap``, ``<name>_1.mcap``, ... like ``ros2 bag record -b / -d``. ``custom_data`` goes into
    ``metadata.yaml`` and into an MCAP metadata record (scenario, flight condition, ...).

    The expected frame range (the recorder's): with ``first_frame`` every frame topic that carried a message
    is expected from that frame on, so frames missing before its first message count as gaps; with
    ``last_frame_topic`` (the frame master's state) it is expected up to that topic's last frame, so frames
    missing after its last message count too. Both are counted when the bag is closed.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        compression: str = "none",
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        flush_interval: float = DEFAULT_FLUSH_INTERVAL,
        max_file_size: int | None = None,
        max_file_duration: float | None = None,
        custom_data: dict[str, str] | None = None,
        overwrite: bool = False,
        first_frame: int | None = None,
        last_frame_topic: str | None = None,
    ):
        self.path = Path(path)
        if compression not in COMPRESSIONS:
            raise BagError(f"{self.path}: compression {compression!r}: expected one of {COMPRESSIONS}")
        if compression == "zstd":
            try:
                import zstandard  # noqa: F401  (the mcap writer compresses zstd chunks with it)
            except ImportError:
                raise BagError(
                    f"{self.path}: zstd chunk compression needs the 'zstandard' package (not installed); "
                    "use --compression lz4 or none"
                ) from None
        if chunk_size < 1024:
            raise BagError(f"{self.path}: chunk_size {chunk_size}: expected at least 1024 bytes")
        if not flush_interval > 0:
            raise BagError(f"{self.path}: flush_interval {flush_interval}: expected a positive time [s]")
        if max_file_size is not None and max_file_size < 16 * 1024:
            raise BagError(f"{self.path}: max_file_size {max_file_size}: expected at least 16 KiB")
        if max_file_duration is not None and not max_file_duration > 0:
            raise BagError(f"{self.path}: max_file_duration {max_file_duration}: expected a positive time [s]")
        if self.path.exists():
            if not self.path.is_dir():
                raise BagError(f"{self.path}: exists and is not a bag directory")
            if any(self.path.iterdir()):
                if not overwrite:
                    raise BagError(f"{self.path}: bag directory exists and is not empty (use another name)")
                for child in self.path.iterdir():
                    if child.suffix in (".mcap", ".yaml") or child.name.endswith(".truncated"):
                        child.unlink()
        self.path.mkdir(parents=True, exist_ok=True)
        self.compression = compression
        self.chunk_size = chunk_size
        self.flush_interval = flush_interval
        self.max_file_size = max_file_size
        self.max_file_duration_ns = None if max_file_duration is None else int(max_file_duration * 1e9)
        self.custom_data: dict[str, str] = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self.first_frame, self.last_frame_topic = first_frame, last_frame_topic
        self._lock = threading.RLock()
        self._topics: dict[str, _TopicDef] = {}
        self._stats: dict[str, TopicStats] = {}
        self._files: list[_FileInfo] = []
        self._stream = None
        self._mcap: McapWriter | None = None
        self._schema_ids: dict[str, int] = {}
        self._channel_ids: dict[str, int] = {}
        self._last_flush = time.monotonic()
        self._closed = False
        self.failed: str | None = None  # why writing stopped (a full disk), or None
        self._open_file()

    # -- topics ------------------------------------------------------------------------------------------
    def add_topic(self, topic: str, type_name: str, qos: dict | list[dict] | None = None) -> None:
        """Declare a topic before writing to it. ``qos``: a patch-panel QoS profile or rosbag2 entries."""
        full = normalize_type(type_name)
        with self._lock:
            if topic in self._topics:
                if self._topics[topic].type != full:
                    raise BagError(f"{self.path}: topic {topic} already added as {self._topics[topic].type}")
                return
            entries = qos if isinstance(qos, list) else [qos_profile(qos)]
            definition = message_definition(full)
            self._topics[topic] = _TopicDef(
                topic, full, entries, definition, type_hash(full), _has_header_and_frame(full)
            )
            self._stats[topic] = TopicStats(topic, full)
            self._register(topic)

    def add_patch_panel_topics(self, prefixes: Iterable[str] | None = None, panel=None) -> list[str]:
        """Declare patch-panel topics by prefix (all of them by default); returns their topic names."""
        panel = panel or patch_panel_mod.default()
        names = []
        for prefix in prefixes if prefixes is not None else panel.topics:
            t = panel.topics[prefix]
            self.add_topic(t.topic, t.type, panel.qos[t.qos])
            names.append(t.topic)
        return names

    def _register(self, topic: str) -> None:
        d = self._topics[topic]
        assert self._mcap is not None
        if d.type not in self._schema_ids:
            self._schema_ids[d.type] = self._mcap.register_schema(d.type, SCHEMA_ENCODING, d.definition.encode())
        self._channel_ids[topic] = self._mcap.register_channel(
            topic,
            MESSAGE_ENCODING,
            self._schema_ids[d.type],
            {"offered_qos_profiles": yaml.safe_dump(d.qos, sort_keys=False).strip(), "topic_type_hash": d.hash},
        )

    # -- writing -----------------------------------------------------------------------------------------
    def count_received(self, topic: str, n: int = 1) -> None:
        """Count messages a producer received for ``topic`` (before writing them)."""
        with self._lock:
            self._stat(topic).received += n

    def _stat(self, topic: str) -> TopicStats:
        try:
            return self._stats[topic]
        except KeyError:
            raise BagError(f"{self.path}: topic {topic} was not added") from None

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None, sequence: int = 0) -> None:
        """Write one message of raw CDR bytes. Times in ns (log time: receive time; publish: source time)."""
        with self._lock:
            if self._closed:
                raise BagError(f"{self.path}: bag is closed")
            stats = self._stat(topic)
            if self.failed:
                stats.write_errors += 1
                raise BagError(self.failed)
            log_time = int(log_time)
            try:
                self._maybe_split(log_time)
                assert self._mcap is not None
                self._mcap.add_message(
                    self._channel_ids[topic],
                    log_time=log_time,
                    data=bytes(data),
                    publish_time=int(log_time if publish_time is None else publish_time),
                    sequence=int(sequence) & 0xFFFFFFFF,
                )
            except OSError as exc:
                stats.write_errors += 1
                raise self._fail(exc) from None
            except Exception:
                stats.write_errors += 1
                raise
            stats.written += 1
            if self._topics[topic].frame_synchronous:
                self._count_frame(stats, data)
            stats.first_log_time = log_time if stats.first_log_time is None else min(stats.first_log_time, log_time)
            stats.last_log_time = log_time if stats.last_log_time is None else max(stats.last_log_time, log_time)
            f = self._files[-1]
            f.message_count += 1
            f.start = log_time if f.start is None else min(f.start, log_time)
            f.end = log_time if f.end is None else max(f.end, log_time)
            if time.monotonic() - self._last_flush >= self.flush_interval:
                self._flush()

    def _fail(self, exc: OSError) -> BagError:
        """Stop writing after a failed write: cut the file back to its last complete flush and close it."""
        f = self._files[-1]
        kept = self._stream.good if self._stream is not None else 0
        reason = exc.strerror or str(exc)
        self.failed = (
            f"{f.path}: {reason} (errno {exc.errno}): recording stopped; the file keeps its first {kept} bytes, "
            f"every complete chunk up to then (tifs record --recover {self.path} completes it once there is space)"
        )
        if self._stream is not None:
            try:
                self._stream.cut_to_good()
            except OSError:
                pass  # the partial record stays; the tolerant reader and recover skip it
            self._stream.close()
        self._stream, self._mcap = None, None
        return BagError(self.failed)

    @staticmethod
    def _count_frame(stats: TopicStats, data: bytes) -> None:
        try:
            frame = peek_header(data)[2]
        except BagError:
            return
        if frame is None:
            return
        if stats.first_frame is None or frame < stats.first_frame:
            stats.first_frame = frame
        if stats.last_frame is not None:
            if frame > stats.last_frame + 1:
                stats.frame_gaps += frame - stats.last_frame - 1
            elif frame <= stats.last_frame:
                stats.frames_out_of_order += 1
                return
        stats.last_frame = frame

    def write_record(self, topic: str, record: Any, log_time: int | None = None, publish_time: int | None = None):
        """Write a :mod:`tifs_vss.core.signals` record (producer b). ``topic`` may be a patch-panel prefix.
        The log time defaults to the record's stamp [ns] (simulated time)."""
        if not topic.startswith("/"):
            t = patch_panel_mod.default().topics[topic]
            if t.topic not in self._topics:
                self.add_topic(t.topic, t.type, patch_panel_mod.default().qos[t.qos])
            topic = t.topic
        elif topic not in self._topics:
            self.add_topic(topic, type(record).__name__)
        if log_time is None:
            stamp = getattr(record, "stamp", math.nan)
            log_time = int(round(stamp * 1e9)) if math.isfinite(stamp) else time.time_ns()
        data = encode_record(record)
        with self._lock:
            self._stat(topic).received += 1
            self.write(topic, data, log_time, publish_time)

    def write_msg(self, topic: str, msg: Any, log_time: int | None = None) -> None:
        """Write an rclpy message (producer c), serialized by rclpy."""
        from rclpy.serialization import serialize_message

        if topic not in self._topics:
            module = type(msg).__module__.split(".")
            self.add_topic(topic, f"{module[0]}/msg/{type(msg).__name__}")
        with self._lock:
            self._stat(topic).received += 1
            self.write(topic, serialize_message(msg), time.time_ns() if log_time is None else log_time)

    def set_custom(self, key: str, value: Any) -> None:
        """Set a ``custom_data`` entry of ``metadata.yaml`` (string values)."""
        with self._lock:
            self.custom_data[str(key)] = value if isinstance(value, str) else json.dumps(value)

    # -- flushing, splitting, closing ----------------------------------------------------------------------
    def tick(self) -> None:
        """Flush if the flush interval has passed (call from a timer when messages may stop arriving).
        Raises :class:`BagError` when a write fails (``failed``)."""
        with self._lock:
            if not self._closed and not self.failed and time.monotonic() - self._last_flush >= self.flush_interval:
                self._flush()

    def flush(self) -> None:
        """Write the chunk in progress and flush it to the operating system now."""
        with self._lock:
            if not self._closed and not self.failed:
                self._flush()

    def _flush(self) -> None:
        assert self._mcap is not None and self._stream is not None
        try:
            self._mcap.flush()
        except OSError as exc:
            raise self._fail(exc) from None
        self._stream.mark_good()
        self._last_flush = time.monotonic()

    def _maybe_split(self, log_time: int) -> None:
        f = self._files[-1]
        if f.message_count == 0:
            return
        assert self._stream is not None
        too_big = self.max_file_size is not None and self._stream.tell() >= self.max_file_size
        start = log_time if f.start is None else f.start
        too_long = self.max_file_duration_ns is not None and log_time - start >= self.max_file_duration_ns
        if too_big or too_long:
            self._finish_file()
            self._open_file()
            for topic in self._topics:
                self._register(topic)

    def _open_file(self) -> None:
        path = self.path / f"{self.path.name}_{len(self._files)}.mcap"
        self._stream = _RecordFile(path)  # closed in _finish_file
        compression = {"none": CompressionType.NONE, "lz4": CompressionType.LZ4, "zstd": CompressionType.ZSTD}
        self._mcap = McapWriter(
            self._stream,
            chunk_size=self.chunk_size,
            compression=compression[self.compression],
            index_types=IndexType.ALL,
            repeat_channels=True,
            repeat_schemas=True,
        )
        self._mcap.start(profile="ros2", library=f"{LIBRARY} mcap-python")
        self._schema_ids, self._channel_ids = {}, {}
        self._files.append(_FileInfo(path))
        if self.custom_data:
            self._mcap.add_metadata("tifs_vss", dict(self.custom_data))
        self._flush()

    def _finish_file(self) -> None:
        assert self._mcap is not None and self._stream is not None
        self.custom_data["tifs_record_counts"] = json.dumps({t: s.as_dict() for t, s in self._stats.items()})
        self._mcap.add_metadata("tifs_vss", dict(self.custom_data))
        self._mcap.add_metadata(
            "rosbag2", {"serialized_metadata": yaml.safe_dump(self._bag_information(), sort_keys=False)}
        )
        try:
            self._mcap.finish()
            os.fsync(self._stream.fileno())
        except OSError as exc:
            raise self._fail(exc) from None
        self._stream.close()
        self._stream, self._mcap = None, None
        self._write_metadata()

    def _bag_information(self) -> dict:
        starts = [f.start for f in self._files if f.start is not None]
        ends = [f.end for f in self._files if f.end is not None]
        start = min(starts) if starts else 0
        end = max(ends) if ends else start
        return bag_information(
            [(d.topic, d.type, d.qos, d.hash, self._stats[d.topic].written) for d in self._topics.values()],
            [f.entry() for f in self._files],
            start,
            end,
            self.custom_data,
            self.compression,
        )

    def _write_metadata(self) -> None:
        write_metadata_yaml(self.path, self._bag_information())

    def stats(self) -> dict[str, TopicStats]:
        """Per-topic counts so far (copies)."""
        with self._lock:
            return {t: dataclasses.replace(s) for t, s in self._stats.items()}

    def _count_missing_ends(self) -> None:
        """Frames missing before the first and after the last message of each frame topic that carried one,
        against the expected range (``first_frame`` to the last frame of ``last_frame_topic``)."""
        clock = self._stats.get(self.last_frame_topic) if self.last_frame_topic else None
        last = clock.last_frame if clock is not None else None
        for t, s in self._stats.items():
            if not self._topics[t].frame_synchronous or s.first_frame is None:
                continue
            if self.first_frame is not None:
                s.frames_missing_head = max(0, s.first_frame - self.first_frame)
            if last is not None:
                s.frames_missing_tail = max(0, last - s.last_frame)
            s.frame_gaps += s.frames_missing_head + s.frames_missing_tail

    def close(self) -> dict[str, TopicStats]:
        """Finish the file (summary, footer), write ``metadata.yaml``; returns the per-topic counts."""
        with self._lock:
            if not self._closed:
                self._closed = True
                self._count_missing_ends()
                if not self.failed:
                    try:
                        self._finish_file()
                    except BagError:
                        pass  # self.failed says why; the file keeps every complete chunk
                # after a failure no metadata.yaml: its counts would include what never reached the disk;
                # recover() writes it from the file
            return self.stats()

    @property
    def files(self) -> list[Path]:
        return [f.path for f in self._files]

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def bag_information(
    topics: list[tuple[str, str, list[dict], str, int]],
    files: list[dict],
    start: int,
    end: int,
    custom_data: dict[str, str],
    compression: str = "none",
) -> dict:
    """The ``rosbag2_bagfile_information`` mapping (version 9). ``topics``: (name, type, qos, hash, count).
    Chunk compression is inside the MCAP, so ``compression_format``/``_mode`` stay empty as rosbag2 writes
    them for storage-level compression."""
    del compression  # recorded inside each MCAP chunk
    return {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": max(0, end - start)},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(t[4] for t in topics),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": name,
                    "type": type_name,
                    "serialization_format": MESSAGE_ENCODING,
                    "offered_qos_profiles": qos,
                    "type_description_hash": hash_,
                },
                "message_count": count,
            }
            for name, type_name, qos, hash_, count in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f["path"] for f in files],
        "files": files,
        "custom_data": dict(custom_data) or None,
        "ros_distro": ROS_DISTRO,
    }


def write_metadata_yaml(bag_dir: Path, information: dict) -> Path:
    """Write ``metadata.yaml`` atomically (temporary file, fsync, rename)."""
    path = Path(bag_dir) / "metadata.yaml"
    tmp = path.with_suffix(".yaml.tmp")
    try:
        with open(tmp, "w") as fh:
            yaml.safe_dump({"rosbag2_bagfile_information": information}, fh, sort_keys=False)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError:
        tmp.unlink(missing_ok=True)  # a full disk: the old metadata.yaml (if any) stays whole
        raise
    tmp.replace(path)
    return path


# -- tolerant reading --------------------------------------------------------------------------------------


@dataclasses.dataclass
class BagMessage:
    """One message of a bag: raw CDR, times [ns], and lazy decoding from the embedded schema."""

    topic: str
    type: str
    log_time: int
    publish_time: int
    sequence: int
    data: bytes
    schema: Schema

    def decode(self) -> Any:
        """The message decoded from the bag's own schema (mcap-ros2-support object, fields by name)."""
        return _decoder(self.schema.name, self.schema.data)(self.data)

    def record(self) -> Any:
        """The :mod:`tifs_vss.core.signals` record of a tifs_msgs message."""
        return fields_to_record(self.type, self.decode())

    def header(self) -> tuple[int, str, int | None]:
        """``(stamp [ns], frame_id, frame)`` without decoding the message (see :func:`peek_header`)."""
        return peek_header(self.data)


@functools.lru_cache(maxsize=256)
def _decoder(name: str, data: bytes) -> Callable[[bytes], Any]:
    from mcap.well_known import MessageEncoding, SchemaEncoding
    from mcap_ros2.decoder import DecoderFactory

    schema = Schema(id=1, name=name, encoding=SchemaEncoding.ROS2, data=data)
    try:
        return DecoderFactory().decoder_for(MessageEncoding.CDR, schema)
    except Exception as exc:  # a schema we cannot parse is a clear error, not a crash
        raise BagError(f"cannot build a decoder for {name} from the embedded schema: {exc}") from None


def _decompress(chunk: Chunk) -> bytes:
    if chunk.compression == "":
        return chunk.data
    if chunk.compression == "lz4":
        import lz4.frame

        return lz4.frame.decompress(chunk.data)
    if chunk.compression == "zstd":
        try:
            import zstandard

            return zstandard.decompress(chunk.data, chunk.uncompressed_size)
        except ImportError:
            try:
                from compression import zstd  # Python 3.14
            except ImportError:
                from backports import zstd
            return zstd.decompress(chunk.data)
    raise BagError(f"unsupported chunk compression {chunk.compression!r}")


@dataclasses.dataclass
class FileScan:
    """What a tolerant pass over one MCAP file found."""

    path: Path
    size: int
    complete: bool = False  # footer and closing magic present
    profile: str = ""
    library: str = ""
    schemas: dict[int, Schema] = dataclasses.field(default_factory=dict)
    channels: dict[int, Channel] = dataclasses.field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = dataclasses.field(default_factory=dict)
    message_counts: dict[int, int] = dataclasses.field(default_factory=dict)
    compressions: set[str] = dataclasses.field(default_factory=set)
    chunks: int = 0
    bytes_good: int = 0  # end offset of the last complete record
    first_log_time: int | None = None
    last_log_time: int | None = None
    problems: list[str] = dataclasses.field(default_factory=list)


_OPCODES = frozenset(range(0x01, 0x10))  # MCAP records Header (0x01) to DataEnd (0x0F)


def _records(scan: FileScan, progress: Callable[[int], None] | None) -> Iterator[Any]:
    """Top-level and in-chunk records of one file in file order; stops cleanly at truncation, and after a
    corrupt record header (an unknown opcode, a length past the end of the file with data still behind it)
    goes on from the next valid chunk (:func:`_resync`), saying what it skipped."""
    with open(scan.path, "rb") as fh:
        if fh.read(8) != MAGIC:
            scan.problems.append(f"{scan.path.name}: not an MCAP file (bad magic)")
            return
        offset = 8
        scan.bytes_good = 8
        while True:
            head = fh.read(9)
            if len(head) == 0:
                scan.problems.append(f"{scan.path.name}: ends at byte {offset} without a footer (truncated)")
                return
            if len(head) < 9:
                scan.problems.append(f"{scan.path.name}: truncated inside a record header at byte {offset}")
                return
            opcode, length = struct.unpack("<BQ", head)
            if opcode not in _OPCODES or offset + 9 + length > scan.size:
                resumed = _resync(fh, offset)
                if resumed is None:
                    if opcode in _OPCODES:
                        scan.problems.append(
                            f"{scan.path.name}: truncated at byte {scan.size}: record (opcode {opcode}) at byte "
                            f"{offset} needs {length} bytes, {scan.size - offset - 9} present; everything before "
                            "it is kept"
                        )
                    else:
                        scan.problems.append(
                            f"{scan.path.name}: corrupt record header at byte {offset} (opcode {opcode}) and no "
                            "valid chunk after it; everything before it is kept"
                        )
                    return
                scan.problems.append(
                    f"{scan.path.name}: corrupt record header at byte {offset} (opcode {opcode}, length {length}); "
                    f"skipped {resumed - offset} bytes to the next valid chunk at byte {resumed}"
                )
                fh.seek(resumed)
                offset = resumed
                continue
            body = fh.read(length)
            start, offset = offset, offset + 9 + length
            try:
                records = list(_parse(scan, opcode, body, start))
            except Exception as exc:
                scan.problems.append(f"{scan.path.name}: record (opcode {opcode}) at byte {start} unreadable: {exc}")
                records = []
            scan.bytes_good = offset
            yield from records
            if progress is not None:
                progress(offset)
            if opcode == Opcode.FOOTER:
                scan.complete = fh.read(8) == MAGIC
                if not scan.complete:
                    scan.problems.append(f"{scan.path.name}: footer without the closing magic")
                elif progress is not None:
                    progress(scan.size)
                return


def _resync(fh, offset: int) -> int | None:
    """The offset of the next whole, valid chunk after a corrupt record header at ``offset`` (its CRC checked
    when the writer stored one), or None. Reads the rest of the file once."""
    fh.seek(offset + 1)
    rest = fh.read()
    pos = 0
    while (i := rest.find(b"\x06", pos)) >= 0:
        pos = i + 1
        if i + 9 > len(rest):
            return None
        length = struct.unpack_from("<Q", rest, i + 1)[0]
        if not 32 <= length <= len(rest) - i - 9:
            continue
        try:
            chunk = Chunk.read(ReadDataStream(_BytesReader(rest[i + 9 : i + 9 + length])))
            raw = _decompress(chunk)
        except Exception:
            continue
        if len(raw) == chunk.uncompressed_size and (chunk.uncompressed_crc in (0, zlib.crc32(raw))):
            return offset + 1 + i
    return None


def _parse(scan: FileScan, opcode: int, body: bytes, offset: int) -> Iterator[Any]:
    stream = ReadDataStream(_BytesReader(body))
    if opcode == Opcode.HEADER:
        h = Header.read(stream)
        scan.profile, scan.library = h.profile, h.library
    elif opcode == Opcode.SCHEMA:
        yield Schema.read(stream)
    elif opcode == Opcode.CHANNEL:
        yield Channel.read(stream)
    elif opcode == Opcode.MESSAGE:
        yield Message.read(stream, len(body))
    elif opcode == Opcode.METADATA:
        yield Metadata.read(stream)
    elif opcode == Opcode.CHUNK:
        chunk = Chunk.read(stream)
        raw = _decompress(chunk)
        if chunk.uncompressed_crc != 0 and zlib.crc32(raw) != chunk.uncompressed_crc:
            raise BagError(f"chunk CRC mismatch ({len(raw)} bytes)")
        scan.chunks += 1
        scan.compressions.add(chunk.compression or "none")
        yield from _chunk_records(raw)
    elif opcode == Opcode.FOOTER:
        Footer.read(stream)


_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time


def _chunk_records(raw: bytes) -> Iterator[Any]:
    """The records of a decompressed chunk, as mcap's ``breakup_chunk`` gives them: a message read with one
    ``struct`` call (mcap's stream reader makes five reads a message, most of the time of reading a long bag);
    schemas and channels by mcap's own readers; other records skipped."""
    pos, end = 0, len(raw)
    unpack_len, unpack_head = struct.Struct("<Q").unpack_from, _MESSAGE_HEAD.unpack_from
    while pos + 9 <= end:
        opcode = raw[pos]
        (length,) = unpack_len(raw, pos + 1)
        body = pos + 9
        pos = body + length
        if pos > end:
            raise BagError(f"chunk record (opcode {opcode}) runs past the chunk's end")
        if opcode == Opcode.MESSAGE:
            channel_id, sequence, log_time, publish_time = unpack_head(raw, body)
            yield Message(channel_id, log_time, raw[body + 22 : pos], publish_time, sequence)
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            stream = ReadDataStream(_BytesReader(raw[body:pos]))
            yield Schema.read(stream) if opcode == Opcode.SCHEMA else Channel.read(stream)


class _BytesReader:
    """Minimal readable over bytes for mcap's ReadDataStream (faster than BytesIO for small records)."""

    def __init__(self, data: bytes):
        self._data = memoryview(data)
        self._pos = 0

    def read(self, n: int = -1) -> bytes:
        end = len(self._data) if n < 0 else min(len(self._data), self._pos + n)
        out = bytes(self._data[self._pos : end])
        self._pos = end
        return out


def _messages(scan: FileScan, progress: Callable[[int], None] | None) -> Iterator[Message]:
    """The messages of one file in file order; schemas, channels, metadata and counts go into ``scan``."""
    counts = scan.message_counts
    first = last = None
    try:
        for rec in _records(scan, progress):
            if type(rec) is Message:  # nearly every record: tested first
                counts[rec.channel_id] = counts.get(rec.channel_id, 0) + 1
                t = rec.log_time
                if first is None or t < first:
                    first = t
                if last is None or t > last:
                    last = t
                yield rec
            elif isinstance(rec, Schema):
                scan.schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                scan.channels[rec.id] = rec
            elif isinstance(rec, Metadata):
                scan.metadata[rec.name] = dict(rec.metadata)
    finally:  # also when the consumer stops early
        if first is not None:
            scan.first_log_time = first if scan.first_log_time is None else min(scan.first_log_time, first)
            scan.last_log_time = last if scan.last_log_time is None else max(scan.last_log_time, last)


def _route(scan: FileScan, channel_id: int, wanted: set[str] | None) -> tuple[str, Schema] | None | bool:
    """A channel's topic and schema when its messages are wanted, None when they are not, False while the
    channel or its schema is not yet known (a later record may name it)."""
    ch = scan.channels.get(channel_id)
    if ch is None:
        return False
    if wanted is not None and ch.topic not in wanted:
        return None
    schema = scan.schemas.get(ch.schema_id)
    return False if schema is None else (ch.topic, schema)


def scan_file(
    path: str | os.PathLike, messages: Callable[[Message, FileScan], None] | None = None, progress=None
) -> FileScan:
    """Read one MCAP file record by record without its summary, tolerating truncation and corrupt chunks.
    ``messages`` is called with every message found; ``progress`` with the byte offset reached."""
    path = Path(path)
    scan = FileScan(path, path.stat().st_size)
    for rec in _messages(scan, progress):
        if messages is not None:
            messages(rec, scan)
    return scan


def summary_scan(path: str | os.PathLike) -> FileScan | None:
    """A :class:`FileScan` from the summary section of a complete MCAP (no pass over the data); None when the
    file has no usable summary (truncated, written without statistics)."""
    from mcap.reader import make_reader

    path = Path(path)
    scan = FileScan(path, path.stat().st_size)
    try:
        with open(path, "rb") as fh:
            fh.seek(-8, os.SEEK_END)
            if fh.read(8) != MAGIC:
                return None
            fh.seek(0)
            reader = make_reader(fh)
            header = reader.get_header()
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                return None
            scan.profile, scan.library = header.profile, header.library
            scan.schemas = dict(summary.schemas)
            scan.channels = dict(summary.channels)
            scan.message_counts = dict(summary.statistics.channel_message_counts)
            scan.chunks = len(summary.chunk_indexes)
            scan.compressions = {c.compression or "none" for c in summary.chunk_indexes}
            if summary.statistics.message_count:
                scan.first_log_time = summary.statistics.message_start_time
                scan.last_log_time = summary.statistics.message_end_time
            for md in reader.iter_metadata():
                scan.metadata[md.name] = dict(md.metadata)
    except Exception:
        return None
    scan.complete = True
    scan.bytes_good = scan.size
    return scan


@dataclasses.dataclass(frozen=True)
class TopicInfo:
    topic: str
    type: str
    message_count: int
    qos: list[dict]


class Progress:
    """Progress of a long read on stderr: ``reading flight_042: 45% of 120.3 MB``, at most twice a second."""

    def __init__(self, label: str, total: int, stream=None, interval: float = 0.5):
        import sys

        self.label, self.total, self.stream, self.interval = label, max(1, total), stream or sys.stderr, interval
        self._last = 0.0
        self._done = 0

    def __call__(self, done: int) -> None:
        self._done = done
        now = time.monotonic()
        if now - self._last >= self.interval:
            self._last = now
            self.stream.write(f"\rreading {self.label}: {100 * done / self.total:3.0f}% of {self.total / 1e6:.1f} MB")
            self.stream.flush()

    def finish(self) -> None:
        if self._last:
            self.stream.write(f"\rreading {self.label}: 100% of {self.total / 1e6:.1f} MB\n")
            self.stream.flush()


class BagReader:
    """Reads a bag directory (or one ``.mcap`` file) without ROS, decoding from the embedded schemas.

    Tolerates truncated and corrupt files: every complete record is used, and ``problems`` lists, one line
    each, what was skipped (``strict=True`` raises :class:`BagError` instead). ``progress``: ``True`` prints
    progress on stderr for bags over ``progress_min_bytes``; or a callable ``(bytes_done, bytes_total)``.
    """

    def __init__(self, path: str | os.PathLike, *, strict: bool = False, progress: Any = False):
        self.path = Path(path)
        self.strict = strict
        self._progress = progress
        self.problems: list[str] = []
        self.metadata: dict | None = None
        if not self.path.exists():
            raise BagError(f"{self.path}: no such bag")
        if self.path.is_dir():
            meta = self.path / "metadata.yaml"
            if meta.is_file():
                try:
                    info = yaml.safe_load(meta.read_text()) or {}
                    self.metadata = info.get("rosbag2_bagfile_information")
                except yaml.YAMLError as exc:
                    self.problems.append(f"{meta}: unreadable metadata.yaml ({str(exc).splitlines()[0]})")
            names = (self.metadata or {}).get("relative_file_paths") or []
            files = [self.path / Path(n).name for n in names if (self.path / Path(n).name).is_file()]
            if len(files) < len(names):
                self.problems.append(f"{self.path}: metadata.yaml lists files that are missing; reading *.mcap")
                files = []
            self.files = files or sorted(self.path.glob("*.mcap"), key=_split_index)
        else:
            self.files = [self.path]
        if not self.files:
            raise BagError(f"{self.path}: no .mcap file in the bag")
        self._scans: list[FileScan] | None = None

    @property
    def name(self) -> str:
        return self.path.name if self.path.is_dir() else self.path.stem

    @property
    def size(self) -> int:
        return sum(f.stat().st_size for f in self.files)

    def _make_progress(self):
        if callable(self._progress):
            total = self.size
            return lambda base: lambda done: self._progress(base + done, total), None
        if self._progress and self.size >= 2_000_000:
            p = Progress(self.name, self.size)
            return lambda base: lambda done: p(base + done), p
        return lambda base: None, None

    def _note(self, scan: FileScan) -> None:
        for problem in scan.problems:
            if problem not in self.problems:
                self.problems.append(problem)
        if self.strict and scan.problems:
            raise BagError(scan.problems[0])

    def scans(self) -> list[FileScan]:
        """Schemas, channels, counts, metadata and problems of every file (cached): from the MCAP summary of
        a complete file, else from one tolerant pass over it."""
        if self._scans is None:
            make, bar = self._make_progress()
            scans, base = [], 0
            for f in self.files:
                scan = summary_scan(f) or scan_file(f, progress=make(base))
                base += scan.size
                self._note(scan)
                scans.append(scan)
            if bar:
                bar.finish()
            self._scans = scans
        return self._scans

    @property
    def custom_data(self) -> dict[str, str]:
        """``custom_data`` of metadata.yaml, completed from the MCAP ``tifs_vss`` metadata records."""
        out: dict[str, str] = {}
        for scan in self.scans():
            out.update(scan.metadata.get("tifs_vss", {}))
        out.update((self.metadata or {}).get("custom_data") or {})
        return out

    def describe(self, key: str, default: str | None = None) -> str | None:
        """A descriptive ``custom_data`` entry (``scenario``, ``flight_condition``, ``label``,
        ``gust_alleviation``), written as ``tifs.<key>`` (``tifs record``) or ``<key>`` (``tifs rig``)."""
        custom = self.custom_data
        return custom.get(f"tifs.{key}") or custom.get(key) or default

    def topics(self) -> dict[str, TopicInfo]:
        """Topics with their types, message counts (as found in the files) and offered QoS."""
        out: dict[str, TopicInfo] = {}
        for scan in self.scans():
            for cid, ch in scan.channels.items():
                schema = scan.schemas.get(ch.schema_id)
                type_name = schema.name if schema else ""
                qos = yaml.safe_load(ch.metadata.get("offered_qos_profiles", "") or "[]") or []
                prev = out.get(ch.topic)
                count = scan.message_counts.get(cid, 0) + (prev.message_count if prev else 0)
                out[ch.topic] = TopicInfo(ch.topic, type_name, count, qos if isinstance(qos, list) else [])
        return out

    def messages(
        self,
        topics: Iterable[str] | None = None,
        start: int | None = None,
        end: int | None = None,
    ) -> Iterator[BagMessage]:
        """Messages in file order (log-time order for a bag from one writer), optionally for some topics and
        a log-time window ``[start, end)`` [ns]. Reads each file once; no summary needed."""
        wanted = None if topics is None else set(topics)
        make, bar = self._make_progress()
        base = 0
        for f in self.files:
            scan = FileScan(f, f.stat().st_size)
            summary = summary_scan(f)  # a complete file's summary names every channel, even one whose
            if summary is not None:  # first chunk is damaged
                scan.schemas.update(summary.schemas)
                scan.channels.update(summary.channels)
            route: dict[int, tuple[str, Schema] | None] = {}  # channel id -> (topic, schema); None: not wanted
            for rec in _messages(scan, make(base)):
                r = route.get(rec.channel_id, False)
                if r is False:
                    r = _route(scan, rec.channel_id, wanted)
                    if r is not False:  # decided once the channel and its schema are known
                        route[rec.channel_id] = r
                if not r:
                    continue
                if (start is not None and rec.log_time < start) or (end is not None and rec.log_time >= end):
                    continue
                yield BagMessage(r[0], r[1].name, rec.log_time, rec.publish_time, rec.sequence, rec.data, r[1])
            base += scan.size
            self._note(scan)
        if bar:
            bar.finish()

    def records(self, topic: str, **kw: Any) -> list[Any]:
        """Every message of ``topic`` as a :mod:`tifs_vss.core.signals` record."""
        return [m.record() for m in self.messages([topic], **kw)]


def copy_bag(
    source: str | os.PathLike,
    output: str | os.PathLike,
    *,
    topics: Iterable[str] | None = None,
    compression: str = "lz4",
    custom_data: dict[str, str] | None = None,
    overwrite: bool = False,
) -> dict[str, TopicStats]:
    """Copy a bag (a selection of its topics) into a new one, recompressed, with extra ``custom_data``.

    The CDR bytes, times, sequence numbers, QoS and the source's custom data are kept as they are; the
    recorder's counts of the source stay under ``tifs_record_counts_source``. Used to make the sample bags
    small (lz4, fewer topics) from what the rig's recorder wrote."""
    reader = BagReader(source)
    info = reader.topics()
    wanted = list(info) if topics is None else [t for t in info if t in set(topics)]
    if topics is not None and not wanted:
        raise BagError(f"{source}: none of {sorted(topics)} is a topic of the bag ({sorted(info)})")
    custom = dict(reader.custom_data)
    if "tifs_record_counts" in custom:
        custom["tifs_record_counts_source"] = custom.pop("tifs_record_counts")
    custom.update(custom_data or {})
    with BagWriter(output, compression=compression, custom_data=custom, overwrite=overwrite) as writer:
        for t in wanted:
            writer.add_topic(t, info[t].type, info[t].qos or None)
        for m in reader.messages(wanted):
            writer.count_received(m.topic)
            writer.write(m.topic, m.data, m.log_time, m.publish_time, m.sequence)
    if reader.problems:
        writer.set_custom("tifs_copy_problems", reader.problems)
    return writer.stats()


def _split_index(path: Path) -> tuple[int, str]:
    m = re.search(r"_(\d+)\.mcap$", path.name)
    return (int(m.group(1)) if m else 0, path.name)


# -- recovery --------------------------------------------------------------------------------------------


@dataclasses.dataclass
class RecoveryReport:
    """What :func:`recover` did: per file, whether it was rewritten, and what was kept and lost."""

    bag: Path
    files: list[dict]
    messages_per_topic: dict[str, int]
    last_log_time: int | None
    problems: list[str]

    @property
    def messages(self) -> int:
        return sum(self.messages_per_topic.values())

    @property
    def bytes_discarded(self) -> int:
        return sum(f["bytes_discarded"] for f in self.files)

    def summary(self) -> str:
        rewritten = [f["path"] for f in self.files if f["rewritten"]]
        return (
            f"{self.bag}: {self.messages} messages on {len(self.messages_per_topic)} topics kept; "
            f"{self.bytes_discarded} bytes of incomplete data discarded; "
            + (f"rewrote {', '.join(rewritten)}" if rewritten else "every file was already complete")
        )


def recover(path: str | os.PathLike, *, keep_original: bool = True) -> RecoveryReport:
    """Make a bag whose writer died (kill -9, power loss) valid again.

    Each ``.mcap`` that lacks its footer is rewritten with every complete chunk and message, with a summary
    and indexes; the original is kept as ``<file>.truncated`` (``keep_original``). ``metadata.yaml`` is then
    rebuilt from the files (topics, QoS, counts, custom data). A complete bag is left as it is, apart from
    ``metadata.yaml``, which is rewritten from the files.
    """
    path = Path(path)
    bag_dir = path if path.is_dir() else path.parent
    files = sorted(bag_dir.glob("*.mcap"), key=_split_index) if path.is_dir() else [path]
    if not files:
        raise BagError(f"{path}: no .mcap file to recover")
    file_reports: list[dict] = []
    counts: dict[str, int] = {}
    topic_meta: dict[str, tuple[str, list[dict], str]] = {}
    custom: dict[str, str] = {}
    problems: list[str] = []
    file_entries: list[dict] = []
    last_time = None
    for f in files:
        scan = scan_file(f)
        problems += scan.problems
        if scan.bytes_good == 0:  # not an MCAP file at all: nothing to recover, and nothing to overwrite
            raise BagError(f"{f}: not an MCAP file (bad magic); left as it is")
        custom.update(scan.metadata.get("tifs_vss", {}))
        rewritten = False
        if not scan.complete:
            rewritten = True
            _rewrite(f, scan, keep_original)
        per_topic: dict[str, int] = {}
        for cid, ch in scan.channels.items():
            n = scan.message_counts.get(cid, 0)
            per_topic[ch.topic] = per_topic.get(ch.topic, 0) + n
            counts[ch.topic] = counts.get(ch.topic, 0) + n
            schema = scan.schemas.get(ch.schema_id)
            qos = yaml.safe_load(ch.metadata.get("offered_qos_profiles", "") or "[]") or []
            topic_meta.setdefault(
                ch.topic, (schema.name if schema else "", qos, ch.metadata.get("topic_type_hash", ""))
            )
        if scan.last_log_time is not None:
            last_time = scan.last_log_time if last_time is None else max(last_time, scan.last_log_time)
        file_reports.append(
            {
                "path": f.name,
                "rewritten": rewritten,
                "bytes": scan.size,
                "bytes_discarded": scan.size - scan.bytes_good if rewritten else 0,
                "chunks": scan.chunks,
                "messages": per_topic,
            }
        )
        start = scan.first_log_time or 0
        file_entries.append(
            {
                "path": f.name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": max(0, (scan.last_log_time or start) - start)},
                "message_count": sum(per_topic.values()),
            }
        )
    starts = [e["starting_time"]["nanoseconds_since_epoch"] for e in file_entries if e["message_count"]]
    start = min(starts) if starts else 0
    custom["tifs_recovered"] = "true"
    info = bag_information(
        [(t, m[0], m[1], m[2], counts.get(t, 0)) for t, m in topic_meta.items()],
        file_entries,
        start,
        last_time or start,
        custom,
    )
    write_metadata_yaml(bag_dir, info)
    return RecoveryReport(bag_dir, file_reports, counts, last_time, problems)


def _rewrite(path: Path, scan: FileScan, keep_original: bool) -> None:
    """Rewrite a truncated file: same schemas, channels, messages and metadata, with a summary."""
    tmp = path.with_suffix(".mcap.recovering")
    compression = CompressionType.LZ4 if scan.compressions == {"lz4"} else CompressionType.NONE
    with open(tmp, "wb") as out:
        w = McapWriter(out, chunk_size=DEFAULT_CHUNK_SIZE * 16, compression=compression)
        w.start(profile=scan.profile or "ros2", library=f"{LIBRARY} recover")
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}

        def on_message(msg: Message, s: FileScan) -> None:
            ch = s.channels[msg.channel_id]
            if ch.schema_id not in schema_ids:
                sc = s.schemas[ch.schema_id]
                schema_ids[ch.schema_id] = w.register_schema(sc.name, sc.encoding, sc.data)
            if msg.channel_id not in channel_ids:
                channel_ids[msg.channel_id] = w.register_channel(
                    ch.topic, ch.message_encoding, schema_ids[ch.schema_id], dict(ch.metadata)
                )
            w.add_message(channel_ids[msg.channel_id], msg.log_time, msg.data, msg.publish_time, msg.sequence)

        scan_file(path, messages=on_message)
        for ch_id, ch in scan.channels.items():  # channels without messages keep their declaration
            if ch_id not in channel_ids and ch.schema_id in scan.schemas:
                if ch.schema_id not in schema_ids:
                    sc = scan.schemas[ch.schema_id]
                    schema_ids[ch.schema_id] = w.register_schema(sc.name, sc.encoding, sc.data)
                channel_ids[ch_id] = w.register_channel(
                    ch.topic, ch.message_encoding, schema_ids[ch.schema_id], dict(ch.metadata)
                )
        for name, data in scan.metadata.items():
            if name != "rosbag2":
                w.add_metadata(name, data)
        w.finish()
        out.flush()
        os.fsync(out.fileno())
    if keep_original:
        path.replace(path.with_name(path.name + ".truncated"))
    tmp.replace(path)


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


def _resolve_signal(name: str, panel) -> tuple[str, str, str, str]:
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
    import numpy as np

    reader = bag if isinstance(bag, BagReader) else BagReader(bag, progress=progress)
    panel = panel or patch_panel_mod.default()
    names = list(dict.fromkeys(names))
    plan: dict[str, list[tuple[str, list[str]]]] = {}
    meta: dict[str, tuple[str, str, str, str]] = {}
    for name in names:
        if name.startswith("fdr:"):
            from ...core.fdr import FDR_TOPIC

            topic, field, unit, desc = FDR_TOPIC, name[4:], panel.signal(name[4:]).unit, "FDR channel"
        else:
            topic, field, unit, desc = _resolve_signal(name, panel)
        meta[name] = (topic, field, unit, desc)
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
        # the header stamp (sample time, sim time in lockstep; zero is frame 0's time, not "unknown" here,
        # so one time base holds); the log time only for a type without a header
        sec = leaves.get("header.stamp.sec")
        t = sec + leaves["header.stamp.nanosec"] * 1e-9 if sec is not None else msg.log_time * 1e-9
        if (start is not None and t < start) or (end is not None and t >= end):
            continue
        frame = leaves.get("frame", -1)
        for name, path in plan[msg.topic]:
            if name.startswith("fdr:"):
                try:
                    value = leaves["values"][leaves["names"].index(meta[name][1])]
                except (ValueError, KeyError, IndexError):
                    continue
            else:
                value = leaves.get(".".join(path))
                if value is None:
                    raise BagError(f"{reader.path}: {msg.topic} ({msg.type}) has no field {'.'.join(path)}")
                if not isinstance(value, (int, float)):
                    raise BagError(f"{reader.path}: {msg.topic} ({msg.type}) field {'.'.join(path)} is not a number")
            ts, vs, fs = cols[name]
            ts.append(t)
            vs.append(float(value))
            fs.append(frame)
    for topic, n in undecodable.items():
        reader.problems.append(f"{reader.path}: {n} message(s) of {topic} could not be decoded: skipped")
    out = {}
    for name in names:
        ts, vs, fs = cols[name]
        t = np.asarray(ts, dtype=float)
        order = np.argsort(t, kind="stable")
        topic, field, unit, desc = meta[name]
        out[name] = Series(
            name,
            unit,
            t[order],
            np.asarray(vs, dtype=float)[order],
            np.asarray(fs, dtype=np.int64)[order],
            topic,
            field,
            desc,
        )
    return out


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


def message_class(type_name: str):
    """The rclpy message class of ``pkg/msg/Name`` (needs the ROS runtime)."""
    pkg, _, name = normalize_type(type_name).split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)
