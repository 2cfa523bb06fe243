"""The bag reader: the topics and messages of a bag directory (or one MCAP file), decoded from the embedded
schemas, tolerant of truncated or corrupt files; :func:`copy_bag` rewrites a bag with the same bytes."""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import yaml
from mcap.records import Schema

from ..definitions import BagError
from .scanner import BagMessage, FileScan, route_channel, scan_file, scan_messages, split_index, summary_scan
from .writer import BagWriter, TopicStats


@dataclasses.dataclass(frozen=True)
class TopicInfo:
    topic: str
    type: str
    message_count: int
    qos: list[dict]


class Progress:
    """Progress of a long read on stderr: ``reading flight_042: 45% of 120.3 MB``, at most twice a second."""

    def __init__(self, label: str, total: int, stream=None, interval: float = 0.5):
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
            self.files = files or sorted(self.path.glob("*.mcap"), key=split_index)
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
            for rec in scan_messages(scan, make(base)):
                r = route.get(rec.channel_id, False)
                if r is False:
                    r = route_channel(scan, rec.channel_id, wanted)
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
        """Every message of ``topic`` as a :mod:`tifs_vss.core.contract.signals` record."""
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
