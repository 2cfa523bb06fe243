"""The bag writer: a rosbag2 directory (``metadata.yaml`` and one MCAP file per split, profile ``ros2``), flushed
in small chunks at least every ``flush_interval`` so that a ``kill -9`` loses at most that (docs/data.md).

rclpy is imported only to write an rclpy message, and zstandard only to check for zstd chunks: the writer
runs without a ROS runtime.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import threading
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as McapWriter

from ...core.contract import patch_panel as patch_panel_mod
from ..cdr import encode_record, peek_frame
from ..definitions import DELIMITER, BagError, message_definition, normalize_type, type_hash

ROS_DISTRO = "kilted"
METADATA_VERSION = 9
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"


LIBRARY = "tifs_vss.io.bag"
DEFAULT_CHUNK_SIZE = 64 * 1024  # [bytes]; about 0.1 s of the full graph at 100 Hz
DEFAULT_FLUSH_INTERVAL = 0.1  # [s]; bounds the data lost to a kill -9
COMPRESSIONS = ("none", "lz4", "zstd")
_INFINITE_DURATION = {"sec": 9223372036, "nsec": 854775807}  # rmw's "infinite", as rosbag2 writes it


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


def _has_header_and_frame(type_name: str) -> bool:
    text = message_definition(type_name).split(DELIMITER)[0]
    fields = [ln.split("#")[0].split() for ln in text.splitlines()]
    fields = [f for f in fields if len(f) >= 2 and "=" not in " ".join(f)]
    return len(fields) >= 2 and fields[0][0] == "std_msgs/Header" and fields[1] == ["uint64", "frame"]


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
        frame = peek_frame(data)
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
        """Write a :mod:`tifs_vss.core.contract.signals` record (producer b). ``topic`` may be a patch-panel prefix.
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
