"""CDR"""

from __future__ import annotations

import functools
import math
import operator
import re
import struct
from typing import Any

from ..core import msgdef
from .definitions import DELIMITER, BagError, message_definition, normalize_type, short_name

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


def time_fields(t: float) -> dict:
    # as tifs_vss.io.convert: NaN (unknown) is the zero time
    if t is None or not math.isfinite(t):
        return {"sec": 0, "nanosec": 0}
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


_CODES = msgdef.STRUCT_CODES


def _split_definition(type_name: str, text: str) -> dict[str, msgdef.MsgDef]:
    """The message definitions in a complete ros2msg text, by ``pkg/Name``."""
    sections = text.split("\n" + DELIMITER)
    out = {short_name(type_name): msgdef.parse(sections[0], type_name)}
    for sec in sections[1:]:
        head, _, body = sec.partition("\n")
        if not head.startswith("MSG: "):
            raise BagError(f"{type_name}: unexpected definition section {head!r}")
        out[short_name(head[5:].strip())] = msgdef.parse(body, head[5:].strip())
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
        self._flatten(short_name(self.type), "", "")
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
    d = time_fields(t)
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
