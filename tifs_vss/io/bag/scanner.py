"""The raw MCAP scanner: every record of a file, complete or cut by a crash, resynchronized past corrupt bytes
and said in ``problems``; :func:`recover` rewrites a truncated file into a valid MCAP.

The decompressors (lz4, and zstd from whichever package is installed) are imported by the chunks that need them.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import re
import struct
import zlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import yaml
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from mcap_ros2.decoder import DecoderFactory

from ..cdr import peek_header
from ..convert import fields_to_record
from ..definitions import BagError
from .writer import DEFAULT_CHUNK_SIZE, LIBRARY, bag_information, write_metadata_yaml

MAGIC = b"\x89MCAP0\r\n"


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
        """The :mod:`tifs_vss.core.contract.signals` record of a tifs_msgs message."""
        return fields_to_record(self.type, self.decode())

    def header(self) -> tuple[int, str, int | None]:
        """``(stamp [ns], frame_id, frame)`` without decoding the message (see :func:`peek_header`)."""
        return peek_header(self.data)


@functools.lru_cache(maxsize=256)
def _decoder(name: str, data: bytes) -> Callable[[bytes], Any]:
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


def scan_messages(scan: FileScan, progress: Callable[[int], None] | None) -> Iterator[Message]:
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


def route_channel(scan: FileScan, channel_id: int, wanted: set[str] | None) -> tuple[str, Schema] | None | bool:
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
    for rec in scan_messages(scan, progress):
        if messages is not None:
            messages(rec, scan)
    return scan


def summary_scan(path: str | os.PathLike) -> FileScan | None:
    """A :class:`FileScan` from the summary section of a complete MCAP (no pass over the data); None when the
    file has no usable summary (truncated, written without statistics)."""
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


def split_index(path: Path) -> tuple[int, str]:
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
    files = sorted(bag_dir.glob("*.mcap"), key=split_index) if path.is_dir() else [path]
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
