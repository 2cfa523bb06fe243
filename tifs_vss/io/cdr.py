"""The one CDR codec of the project: XCDR1, as rmw_fastrtps writes it, for bags, the Zenoh links and the nodes.

:class:`CdrCodec` is compiled once per type from its ros2msg definition (the local tifs_msgs, or a bag's embedded
schema). It encodes a :mod:`tifs_vss.core.contract.signals` record (zero padding, no memory on the wire), decodes to the
flat leaves the reduction reads, and decodes to a record, strictly where the input is untrusted (a link's
payload): every length against the bytes left, a bool 0 or 1, strings NUL-terminated UTF-8, nothing but end
padding after the message. :func:`peek_header` reads a frame record's stamp and frame without decoding the rest.
"""

from __future__ import annotations

import functools
import math
import operator
import re
import struct
from collections.abc import Callable
from typing import Any

from ..core.contract import msgdef, signals
from .definitions import DELIMITER, BagError, message_definition, normalize_type, short_name

CDR_LE = b"\x00\x01\x00\x00"  # encapsulation: CDR, little endian, no options
_ENDIAN = {b"\x00\x01": "<", b"\x00\x00": ">"}  # plain CDR, little or big endian
_U32 = {e: struct.Struct(e + "I") for e in "<>"}
_TIME = {e: struct.Struct(e + "iI") for e in "<>"}  # builtin_interfaces/Time: int32 sec, uint32 nanosec


class CdrError(BagError, ValueError):
    """Bytes that are not a valid CDR encoding of the expected type, or a record that does not fit its type."""


def peek_header(data: bytes) -> tuple[int, str, int | None]:
    """``(stamp [ns], frame_id, frame)`` of a CDR message whose first fields are ``std_msgs/Header header``
    and ``uint64 frame`` (every frame-synchronous tifs_msgs type), without decoding the rest.
    ``frame`` is None if the message ends after the header. Raises :class:`CdrError` if it is not such CDR.
    """
    if len(data) < 16 or data[0] != 0 or data[1] != 1:
        raise CdrError("not little-endian CDR with a std_msgs/Header first")
    sec, nanosec, n = struct.unpack_from("<iII", data, 4)
    end = 16 + n
    if n == 0 or end > len(data):
        raise CdrError("CDR header string runs past the message")
    frame_id = data[16 : end - 1].decode("utf-8", "replace")
    offset = 4 + ((end - 4 + 7) & ~7)
    frame = struct.unpack_from("<Q", data, offset)[0] if offset + 8 <= len(data) else None
    return sec * 1_000_000_000 + nanosec, frame_id, frame


def peek_frame(data: bytes) -> int | None:
    """The ``frame`` of :func:`peek_header`, or None if the message has none or is not such CDR."""
    try:
        return peek_header(data)[2]
    except CdrError:
        return None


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
            raise CdrError(f"{type_name}: unexpected definition section {head!r}")
        out[short_name(head[5:].strip())] = msgdef.parse(body, head[5:].strip())
    return out


class CdrCodec:
    """Little-endian CDR (XCDR1, as rmw_fastrtps writes it) for one message type, compiled from its ros2msg
    definition: every primitive field, strings, nested messages and unbounded sequences of primitives or
    strings (all the tifs_msgs use).

    :meth:`encode` writes a :mod:`tifs_vss.core.contract.signals` record;
    :meth:`decode` returns the flat ``{dotted field: value}`` leaves of a message (the reduction's fast path).
    Runs of fixed-size fields are packed with one precompiled ``struct`` per alignment phase.
    """

    def __init__(self, type_name: str, definition: str | None = None):
        self.type = normalize_type(type_name)
        text = definition if definition is not None else message_definition(self.type)
        if re.search(r"\[\d+\]|<=", "\n".join(ln.split("#")[0] for ln in text.splitlines())):
            raise CdrError(f"{self.type}: bounded or fixed-size arrays are not supported by the compiled codec")
        self._defs = _split_definition(self.type, text)
        self.leaves: list[tuple[str, str, str]] = []  # (kind, ros path, record expression)
        self._flatten(short_name(self.type), "", "")
        self._ops = self._compile()
        self._structs: dict[tuple[int, int], struct.Struct] = {}
        self._record_structs: dict[tuple[int, int, str], tuple[struct.Struct, tuple, tuple]] = {}
        self._setters: dict[str, Callable[[Any, Any], None]] = {}

    def _flatten(self, short: str, ros: str, rec: str) -> None:
        """Leaves ``(kind, path in the message, attribute path in the record)``; the header's stamp and
        frame_id are the record's ``stamp`` and ``frame_id``."""
        d = self._defs.get(short)
        if d is None:
            raise CdrError(f"{self.type}: no definition of {short} in the schema")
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
                raise CdrError(f"{self.type}: sequences of messages ({f.name}) are not supported by the codec")
            elif t in _CODES:
                self.leaves.append((_CODES[t], f"{ros}{f.name}", f"{rec}{f.name}"))
            elif t == "string":
                self.leaves.append(("string", f"{ros}{f.name}", f"{rec}{f.name}"))
            else:
                self._flatten(t, f"{ros}{f.name}.", f"{rec}{f.name}.")

    def _compile(self) -> list:
        """Group the leaves into ops: ``("run", codes, getter, paths, record paths)`` for consecutive fixed-size
        fields, and ``(kind, getter, path, record path)`` for a time, a string or a sequence."""
        ops, codes, getters, paths = [], [], [], []

        def close():
            if codes:
                get = operator.attrgetter(*getters)
                run = get if len(getters) > 1 else (lambda r, g=get: (g(r),))
                ops.append(("run", "".join(codes), run, paths[:], getters[:]))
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
                ops.append((kind, operator.attrgetter(expr), ros, expr))
        close()
        return ops

    def _struct(self, i: int, codes: str, offset: int) -> struct.Struct:
        key = (i, offset % 8)
        st = self._structs.get(key)
        if st is None:
            st = self._structs[key] = aligned_struct(codes, offset)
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
            try:
                self._encode_op(out, op, op[1](record), o)
            except (struct.error, TypeError, OverflowError) as exc:
                raise CdrError(f"{self.type}.{op[2]}: {exc}") from None
        return bytes(out)

    @staticmethod
    def _encode_op(out: bytearray, op: tuple, value: Any, o: int) -> None:
        """Append a time, a string or a sequence at body offset ``o``."""
        out += b"\x00" * ((-o) % 4)
        if op[0] == "time":
            out += struct.pack("<iI", *time_pair(value))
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

    def _pack_error(self, op, values) -> CdrError:
        for path, value, code in zip(op[3], values, op[1], strict=False):
            shape = getattr(value, "shape", ())
            if shape != ():
                return CdrError(f"{self.type}.{path} is an ensemble array {shape}: a bag holds one run")
            try:
                struct.pack("<" + code, value)
            except (struct.error, TypeError):
                return CdrError(f"{self.type}.{path} = {value!r} does not fit its type ({code})")
        return CdrError(f"{self.type}: a field does not fit its type")

    def decode(self, data: bytes) -> dict[str, Any]:
        """The message's leaves ``{"header.stamp.sec": ..., "q": ..., "elevator.position": ...}``."""
        if len(data) < 4 or data[1] != 1:
            raise CdrError(f"{self.type}: not little-endian CDR")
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
            raise CdrError(f"{self.type}: message shorter than its definition ({exc})") from None
        return out

    def decode_record(self, data: bytes, *, strict: bool = True, padding: list | None = None) -> Any:
        """The signals record of the bytes (a codec of a tifs_msgs type); :class:`CdrError` if they are not that.

        Plain CDR of either byte order. ``strict`` (the default, for untrusted input such as a link's payload):
        a bool byte must be 0 or 1, strings NUL-terminated UTF-8, and nothing but end padding (at most 3 bytes)
        may follow the message. Every length is checked against the bytes left in any case. ``padding``, if
        given, receives the (offset, length) of every alignment gap skipped. A stamp is sec + nanosec * 1e-9.
        """
        record = signals.RECORDS[self.type.rsplit("/", 1)[1]]()
        r = _Cursor(data, self.type, strict, padding)
        try:
            for i, op in enumerate(self._ops):
                if op[0] == "run":
                    self._read_run(r, i, op, record)
                else:
                    self._setter(op[3])(record, r.read(op[0]))
        except struct.error as exc:
            raise CdrError(f"{self.type}: {exc}") from None
        trailing = len(data) - r.pos
        if strict and trailing > 3:  # serializers may pad the end to 4 bytes; more is not this type
            raise CdrError(f"{self.type}: {trailing} bytes left over after the message (another type?)")
        return record

    def _read_run(self, r: _Cursor, i: int, op: tuple, record: Any) -> None:
        key = (i, (r.pos - 4) % 8, r.endian)
        hit = self._record_structs.get(key)
        if hit is None:  # bools read as their byte, so that 2..255 can be refused
            fmt, o, start, pads = [r.endian], key[1], key[1], []
            for c in op[1]:
                size = struct.calcsize("<" + c)
                pad = (-o) % size
                if pad:
                    fmt.append("x" * pad)
                    pads.append((o - start, pad))
                fmt.append("B" if c == "?" else c)
                o += pad + size
            bools = tuple(j for j, c in enumerate(op[1]) if c == "?")
            hit = self._record_structs[key] = (struct.Struct("".join(fmt)), tuple(pads), bools)
        st, pads, bools = hit
        if r.pads is not None:
            r.pads.extend((r.pos + a, n) for a, n in pads)
        values = list(r.unpack(st))
        for j in bools:
            if r.strict and values[j] > 1:
                raise CdrError(f"{self.type}.{op[3][j]}: bool byte {values[j]} is neither 0 nor 1")
            values[j] = bool(values[j])
        for expr, v in zip(op[4], values, strict=True):
            self._setter(expr)(record, v)

    def _setter(self, expr: str) -> Callable[[Any, Any], None]:
        """Set the record attribute at a dotted path (``elevator.position``)."""
        fn = self._setters.get(expr)
        if fn is None:
            parent, _, name = expr.rpartition(".")
            if parent:
                get = operator.attrgetter(parent)
                fn = self._setters[expr] = lambda rec, v: setattr(get(rec), name, v)
            else:
                fn = self._setters[expr] = lambda rec, v: setattr(rec, name, v)
        return fn


class _Cursor:
    """Where :meth:`CdrCodec.decode_record` is in the bytes, with the checks of a record decode."""

    __slots__ = ("data", "pos", "endian", "type_name", "strict", "pads")

    def __init__(self, data: bytes, type_name: str, strict: bool, pads: list | None):
        if len(data) < 4:
            raise CdrError(f"{type_name}: {len(data)} bytes, shorter than the encapsulation header")
        self.endian = _ENDIAN.get(bytes(data[:2]))
        if self.endian is None:
            raise CdrError(f"{type_name}: encapsulation {bytes(data[:2]).hex()} is not plain CDR (0000 or 0001)")
        self.data = memoryview(data)
        self.pos = 4
        self.type_name = type_name
        self.strict = strict
        self.pads = pads

    def need(self, n: int) -> None:
        if self.pos + n > len(self.data):
            raise CdrError(f"{self.type_name}: truncated at byte {self.pos} (need {n} more of {len(self.data)})")

    def align(self, n: int) -> None:
        pad = -(self.pos - 4) % n
        if pad and self.pads is not None:
            self.pads.append((self.pos, pad))
        self.pos += pad

    def unpack(self, st: struct.Struct) -> tuple:
        self.need(st.size)
        out = st.unpack_from(self.data, self.pos)
        self.pos += st.size
        return out

    def uint32(self) -> int:
        self.align(4)
        return self.unpack(_U32[self.endian])[0]

    def string(self) -> str:
        n = self.uint32()
        if n == 0:
            return ""
        self.need(n)
        raw = bytes(self.data[self.pos : self.pos + n])
        self.pos += n
        if self.strict and raw[-1] != 0:
            raise CdrError(f"{self.type_name}: string not NUL-terminated at byte {self.pos}")
        try:
            return raw[:-1].decode("utf-8", "strict" if self.strict else "replace")
        except UnicodeDecodeError:
            raise CdrError(f"{self.type_name}: string is not UTF-8 at byte {self.pos - n}") from None

    def read(self, kind: str) -> Any:
        """A time [s], a string or a sequence."""
        if kind == "time":
            self.align(4)
            sec, nanosec = self.unpack(_TIME[self.endian])
            return sec + nanosec * 1e-9
        if kind == "string":
            return self.string()
        n = self.uint32()
        if kind == "seq_string":
            self.need(n * 5)  # every string takes at least its length and a NUL
            return [self.string() for _ in range(n)]
        code = kind[4:]
        size = struct.calcsize("<" + code)
        if not n:
            return []
        self.align(size)
        self.need(n * size)
        values = struct.unpack_from(f"{self.endian}{n}{code}", self.data, self.pos)
        self.pos += n * size
        return list(values)


def time_pair(t: float) -> tuple[int, int]:
    """(sec, nanosec) of a stamp [s], as :func:`time_fields`."""
    d = time_fields(t)
    return d["sec"], d["nanosec"]


def aligned_struct(codes: str, offset: int) -> struct.Struct:
    """The struct of consecutive primitives ``codes`` starting at body ``offset``: CDR aligns each primitive to
    its size, from the body's start (only ``offset`` modulo 8 matters)."""
    fmt, o = "<", offset
    for c in codes:
        size = struct.calcsize("<" + c)
        pad = (-o) % size
        fmt += "x" * pad + c
        o += pad + size
    return struct.Struct(fmt)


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


def decode_record(type_name: str, data: bytes, *, strict: bool = True, padding: list | None = None) -> Any:
    """The signals record of CDR bytes of ``tifs_msgs/<type_name>`` (:meth:`CdrCodec.decode_record`)."""
    name = normalize_type(type_name).rsplit("/", 1)[1]
    if name not in signals.RECORDS:
        raise KeyError(f"no tifs_msgs type {type_name!r}")
    return codec(type_name).decode_record(data, strict=strict, padding=padding)
