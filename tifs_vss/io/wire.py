"""The nodes' wire path: signal records to CDR bytes and back, without rclpy's Python message objects.

Each tifs_msgs type is compiled once, from its ``.msg`` definition, into two plain functions over :mod:`struct`:
``encode(record) -> bytes`` (XCDR1 little endian, as rmw_fastrtps writes it) and ``decode(data, frame_id) ->
record | None``, with every intake check of :func:`tifs_vss.io.convert.received`. A record crosses a topic bit for
bit. Why, and the types left to rclpy: docs/data.md, Design notes: records on the wire.
"""

from __future__ import annotations

import math
import struct
from functools import cache
from typing import Any

from ..core.contract import msgdef, signals
from . import cdr, convert
from .cdr import CdrError

_FLOAT_CODES = {"d", "f"}


class _UnsupportedError(Exception):
    pass


def _leaves(name: str) -> list[tuple[str, str]]:
    """(kind, record path) in CDR order -- a struct code, ``time`` (sec, nanosec) or ``string`` -- from the one CDR
    codec's layout of the type (:class:`tifs_vss.io.cdr.CdrCodec`)."""
    try:
        leaves = cdr.codec(f"tifs_msgs/msg/{name}").leaves
    except CdrError as exc:
        raise _UnsupportedError(str(exc)) from None
    bad = [ros for kind, ros, _ in leaves if kind.startswith("seq_")]
    if bad:
        raise _UnsupportedError(f"{name}.{bad[0]}: a sequence")
    return [(kind, expr) for kind, _, expr in leaves]


def _variants(codes: str) -> list[struct.Struct]:
    """One Struct per start offset modulo 8."""
    return [cdr.aligned_struct(codes, start) for start in range(8)]


class _Source:
    """The generated encode and decode functions of one record type."""

    def __init__(self, name: str):
        self.name = name
        self.env: dict[str, Any] = {"_math": math, "_INF": math.inf, "_NINF": -math.inf}
        self.runs: list[list[tuple[str, str]]] = [[]]  # fixed-size leaves between strings
        self.strings: list[str] = []  # the string after each run but the last
        for kind, path in _leaves(name):
            if kind == "string":
                self.runs[-1].append(("I", path + "#len"))
                self.strings.append(path)
                self.runs.append([])
            else:
                self.runs[-1].append((kind, path))

    @staticmethod
    def _codes(run: list[tuple[str, str]]) -> str:
        return "".join("iI" if k == "time" else k for k, _ in run)

    def encode_source(self) -> str:
        lines = ["def encode(r):", "    out = [b'\\x00\\x01\\x00\\x00']", "    p = 0"]
        for i, run in enumerate(self.runs):
            if i < len(self.strings):
                lines.append(f"    s{i} = r.{self.strings[i]}.encode()")
            args = []
            for kind, path in run:
                if kind == "time":
                    lines.append(f"    t = _time(r.{path})")
                    lines.append(f"    sec{len(args)}, nsec{len(args)} = t")
                    args += [f"sec{len(args)}", f"nsec{len(args)}"]
                elif path.endswith("#len"):
                    args.append(f"len(s{i}) + 1")
                else:
                    args.append(f"r.{path}")
            if not run:
                continue
            self.env[f"_R{i}"] = _variants(self._codes(run))
            lines.append(f"    st = _R{i}[p & 7]")
            lines.append(f"    out.append(st.pack({', '.join(args)}))")
            lines.append("    p += st.size")
            if i < len(self.strings):
                lines.append(f"    out.append(s{i} + b'\\x00')")
                lines.append(f"    p += len(s{i}) + 1")
        lines.append("    return b''.join(out)")
        return "\n".join(lines) + "\n"

    def decode_source(self) -> str:
        """Unpack every run, check, then build the record (nested records positionally, in field order)."""
        lines = ["def decode(d, fid):", "    if d[1] != 1: return None", "    p = 4"]
        where: dict[str, str] = {}
        for i, run in enumerate(self.runs):
            if run:
                lines.append(f"    st = _R{i}[(p - 4) & 7]")
                lines.append(f"    v{i} = st.unpack_from(d, p)")
                lines.append("    p += st.size")
                j = 0
                for kind, path in run:
                    if kind == "time":
                        where[path] = f"(v{i}[{j}] + v{i}[{j + 1}] * 1e-9)"
                        if path == "stamp":
                            lines.append(f"    if v{i}[{j + 1}] >= 1000000000 or v{i}[{j}] < 0: return None")
                        j += 2
                    else:
                        where[path] = f"v{i}[{j}]"
                        j += 1
                if any(k in _FLOAT_CODES for k, _ in run):
                    lines.append(f"    if _INF in v{i} or _NINF in v{i}: return None")
            if i < len(self.strings):
                path = self.strings[i]
                n = where[path + "#len"]
                lines.append(f"    s{i} = d[p:p + {n} - 1].decode()")
                lines.append(f"    p += {n}")
                lines.append(f"    if len(s{i}) > {convert.MAX_STRING}: return None")
                where[path] = f"s{i}"
        if "frame_id" in where:
            lines.append(f"    if fid is not None and {where['frame_id']} != fid: return None")
        if "frame" in where:
            lines.append(f"    if {where['frame']} > {convert.MAX_FRAME}: return None")
        lines.append(f"    return {self._construct(self.name, '', where)}")
        return "\n".join(lines) + "\n"

    def _construct(self, name: str, prefix: str, where: dict[str, str]) -> str:
        cls = signals.RECORDS[name]
        self.env[f"_C_{name}"] = cls
        args = []
        nested = {f.name: f.type for f in msgdef.load(name).fields}
        for field in cls.__dataclass_fields__:
            path = prefix + field
            if path in where:
                args.append(where[path])
            else:  # a nested record of this package
                args.append(self._construct(nested[field], path + ".", where))
        return f"_C_{name}({', '.join(args)})"


class Codec:
    """The compiled encode/decode of one record type (see the module docstring)."""

    def __init__(self, name: str):
        src = _Source(name)
        src.env["_time"] = cdr.time_pair
        self.name = name
        self.encode_text, self.decode_text = src.encode_source(), src.decode_source()
        exec(compile(self.encode_text + self.decode_text, f"<wire {name}>", "exec"), src.env)
        self._encode, self._decode = src.env["encode"], src.env["decode"]

    def encode(self, record: Any) -> bytes:
        """CDR bytes; raises TypeError/struct.error/AttributeError/OverflowError on a value that does not fit."""
        return self._encode(record)

    def decode(self, data: bytes, frame_id: str | None = None) -> Any | None:
        """The checked record, or None (refused or unparsable: take the slow path for the reason)."""
        try:
            return self._decode(data, frame_id)
        except (struct.error, IndexError, UnicodeDecodeError, TypeError, ValueError):
            return None


@cache
def codec(name: str) -> Codec | None:
    """The codec of a record type name (``"AircraftState"``), None if the type is not compiled (sequences)."""
    try:
        return Codec(name)
    except _UnsupportedError:
        return None


ENCODE_ERRORS = (TypeError, struct.error, AttributeError, OverflowError, ValueError)
