"""``tifs record``: record patch-panel topics to a rosbag2 MCAP bag, crash-safe, with the flight-data-recorder
channel table of report Section VIII (``--fdr``, :mod:`tifs_vss.core.data.fdr`).

An rclpy node with one raw subscription per topic: it writes the CDR bytes as they arrived, counts the frames
missing on every frame topic, reports what it has matched (the rig flies no frame before it hears every topic)
and closes the bag on SIGINT or SIGTERM. For the rig, :func:`start_recorder` runs it as a process and returns a
:class:`RecorderProcess`. Its counts, its output lines, log times in sim time and recovery after a kill -9:
docs/data.md, Recording.

rclpy is imported where the recorder node or a QoS profile is made (0.1 s): the rig imports this module to start
the recorder as a process.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.contract import patch_panel as patch_panel_mod
from ..core.contract import signals
from ..core.data import fdr as fdr_core
from ..io import bag, cdr, definitions

SUMMARY_PREFIX = "tifs-record-summary: "
GRAPH_PREFIX = "tifs-record-graph: "
READY_LINE = "tifs record: recording"
RECORDER_DEPTH = 1000  # history depth of the recorder's subscriptions [messages]
GRAPH_PERIOD = 0.1  # [s] between looks at the matched publishers and the graph's nodes
FIRST_FRAME = 0  # the first frame of a flight, expected on every frame topic
RECORDER_BATCH = 0.002  # [s] after a message wakes it, the recorder waits this long, then takes all that waits


# -- topic selection and QoS --------------------------------------------------------------------------


def select_topics(selection: Iterable[str] | None = None, exclude: Iterable[str] = (), panel=None):
    """``[(topic, type, qos profile dict)]`` for patch-panel prefixes or topic names (all by default)."""
    panel = panel or patch_panel_mod.default()
    by_topic = {t.topic: t for t in panel.topics.values()}
    chosen = []
    for item in selection if selection else list(panel.topics):
        t = panel.topics.get(item) or by_topic.get(item)
        if t is None:
            raise SystemExit(
                f"tifs record: {item!r} is neither a patch-panel prefix nor a topic ({sorted(panel.topics)})"
            )
        chosen.append(t)
    skip = set(exclude)
    out, seen = [], set()
    for t in chosen:
        if t.topic in seen or t.prefix in skip or t.topic in skip:
            continue
        seen.add(t.topic)
        out.append((t.topic, definitions.normalize_type(t.type), dict(panel.qos[t.qos])))
    return out


def qos_from_profile(profile: dict):
    """An rclpy QoSProfile from a patch-panel QoS profile mapping."""
    from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy

    return QoSProfile(
        history=QoSHistoryPolicy.KEEP_ALL if profile.get("history") == "keep_all" else QoSHistoryPolicy.KEEP_LAST,
        depth=int(profile.get("depth", 10)),
        reliability=(
            QoSReliabilityPolicy.BEST_EFFORT
            if profile.get("reliability") == "best_effort"
            else QoSReliabilityPolicy.RELIABLE
        ),
        durability=(
            QoSDurabilityPolicy.TRANSIENT_LOCAL
            if profile.get("durability") == "transient_local"
            else QoSDurabilityPolicy.VOLATILE
        ),
    )


# -- the FDR channel table ----------------------------------------------------------------------------


class FdrTable:
    """Assembles FDR channels frame by frame from decoded messages and writes SignalSample records.

    Frames are assembled across topics with :class:`tifs_vss.core.data.fdr.FrameAssembler`, so a frame's channels
    all come from that frame, whatever order the topics arrive in.
    """

    def __init__(
        self,
        writer: bag.BagWriter,
        config: fdr_core.FdrConfig,
        frame_rate: float = 100.0,
        panel=None,
        max_lag: int = 5,
        topics: Iterable[str] | None = None,
    ):
        panel = panel or patch_panel_mod.default()
        self.writer, self.config = writer, config
        self.block = fdr_core.FlightDataRecorder(config, frame_rate)
        self.paths: dict[str, list[tuple[str, list[str]]]] = {}
        available = None if topics is None else set(topics)
        self.absent: list[str] = []  # channels whose topic is not recorded: NaN in the table
        for name in config.names:
            s = panel.signal(name)
            if available is not None and s.topic not in available:
                self.absent.append(name)
                continue
            self.paths.setdefault(s.topic, []).append((name, s.field.split(".")))
        self.assembler = fdr_core.FrameAssembler(
            config.names, {t: [n for n, _ in p] for t, p in self.paths.items()}, max_lag
        )
        self.stamps: dict[int, float] = {}
        self.started = False
        writer.add_topic(fdr_core.FDR_TOPIC, "tifs_msgs/msg/SignalSample", panel.qos["frame"])

    @property
    def topics(self) -> list[str]:
        return list(self.paths)

    def add(self, topic: str, decoded: Any, log_time: int | None = None) -> None:
        """One decoded message (rclpy or mcap-ros2-support object) of a source topic."""
        if topic not in self.paths:
            return
        frame = int(decoded.frame)
        stamp = decoded.header.stamp
        self.stamps.setdefault(frame, stamp.sec + stamp.nanosec * 1e-9)
        values = {}
        for name, path in self.paths[topic]:
            v = decoded
            for part in path:
                v = getattr(v, part)
            values[name] = float(v)
        for k, vector in self.assembler.add(topic, frame, values):
            self._step(k, vector, log_time)

    def _step(self, frame: int, vector: np.ndarray, log_time: int | None) -> None:
        if not self.started:
            self.block.reset(vector)
            self.started = True
        sample = self.block.step(frame, vector)
        stamp = self.stamps.pop(frame, float("nan"))
        for old in [f for f in self.stamps if f < frame]:
            del self.stamps[old]
        if sample is None:
            return
        rec = signals.SignalSample(stamp=stamp, frame=frame, names=self.config.names, values=sample.values.tolist())
        self.writer.write_record(fdr_core.FDR_TOPIC, rec, log_time=log_time if log_time is not None else time.time_ns())

    def finish(self) -> dict:
        for k, vector in self.assembler.flush():
            self._step(k, vector, None)
        return {
            "samples": self.block.samples,
            "incomplete_frames": self.assembler.incomplete,
            "channels_not_recorded": self.absent,
            "saturated": {n: int(c) for n, c in zip(self.config.names, self.block.saturation_counts, strict=True) if c},
        }


def fdr_from_bag(source: str | os.PathLike, output: str | os.PathLike, config=None, frame_rate=None) -> dict:
    """Copy a bag and add the FDR channel table computed from its full-rate topics (time-ordered)."""
    config = config or fdr_core.load_config()
    reader = bag.BagReader(source, progress=True)
    topics = reader.topics()
    if frame_rate is None:
        frame_rate = _frame_rate(reader)
    msgs = sorted(reader.messages(), key=lambda m: m.log_time)
    with bag.BagWriter(output, custom_data=reader.custom_data) as writer:
        for t, info in topics.items():
            writer.add_topic(t, info.type, info.qos or None)
        table = FdrTable(writer, config, frame_rate, topics=topics)
        for m in msgs:
            writer.count_received(m.topic)
            writer.write(m.topic, m.data, m.log_time, m.publish_time, m.sequence)
            if m.topic in table.paths:
                table.add(m.topic, m.decode(), m.log_time)
        result = table.finish()
        writer.set_custom("tifs_fdr", result)
    return result


def _frame_rate(reader: bag.BagReader) -> float:
    """The frame rate [Hz] of a bag from the stamps and frame counters of its busiest frame topic."""
    topics = sorted(reader.topics().values(), key=lambda t: -t.message_count)
    for info in topics:
        stamps, frames = [], []
        for m in reader.messages([info.topic]):
            try:
                s, _, k = m.header()
            except bag.BagError:
                break
            if k is not None and s:
                stamps.append(s)
                frames.append(k)
            if len(stamps) >= 200:
                break
        if len(stamps) >= 2 and frames[-1] > frames[0]:
            return float(round((frames[-1] - frames[0]) / ((stamps[-1] - stamps[0]) * 1e-9), 3))
    return 100.0


# -- the node -----------------------------------------------------------------------------------------


class RecordingStopped(bag.BagError):
    """Writing failed (a full disk): the recorder stopped; ``stats`` are the counts up to then."""

    def __init__(self, message: str, stats: dict[str, bag.TopicStats]):
        super().__init__(message)
        self.stats = stats


class Recorder:
    """The recording node: raw subscriptions into a :class:`tifs_vss.io.bag.BagWriter`.

    A write that fails for good (``writer.failed``: a full disk) sets ``stop``: recording ends with the message
    rather than going on losing every message."""

    def __init__(
        self,
        node,
        writer: bag.BagWriter,
        topics,
        fdr_table: FdrTable | None = None,
        stop: threading.Event | None = None,
        use_sim_time: bool = False,
        on_graph=None,
    ):
        self.node, self.writer, self.fdr = node, writer, fdr_table
        self.sim_time = SimTime() if use_sim_time else None
        self.stop = stop or threading.Event()
        self.errors: dict[str, str] = {}
        self._subs = {}
        self._classes: dict[str, type] = {}
        self._handlers: list[tuple[Any, type, Callable[[bytes, dict], None]]] = []  # (subscription, class, handler)
        self._draining = False
        for topic, type_name, qos in topics:
            writer.add_topic(topic, type_name, qos)
            cls = definitions.message_class(type_name)
            self._classes[topic] = cls
            # the publisher's reliability and durability, but a deep history of our own: a burst while we
            # write is queued, not overwritten (a depth-1 status topic would otherwise lose frames)
            sub_qos = qos_from_profile({**qos, "depth": max(int(qos.get("depth", 10)), RECORDER_DEPTH)})
            handler = self._callback(topic)
            self._subs[topic] = node.create_subscription(cls, topic, self._drained(handler), sub_qos, raw=True)
            self._handlers.append((self._subs[topic], cls, handler))
        self._timer = node.create_timer(max(0.01, writer.flush_interval / 2), self._tick)
        self._on_graph, self._graph = on_graph, None
        if on_graph is not None:
            self._graph_timer = node.create_timer(GRAPH_PERIOD, self.report_graph)

    def graph(self) -> dict:
        """``{"matched": {topic: publishers matched}, "nodes": [node names in the graph]}``."""
        return {
            "matched": {t: sub.get_publisher_count() for t, sub in self._subs.items()},
            "nodes": sorted(set(self.node.get_node_names())),
        }

    def report_graph(self) -> None:
        """Call ``on_graph`` with :meth:`graph` if it changed since the last report (every GRAPH_PERIOD)."""
        if self._on_graph is None:
            return
        now = self.graph()
        if now != self._graph:
            self._graph = now
            self._on_graph(now)

    def _drained(self, handler: Callable[[bytes, dict], None]) -> Callable[[bytes, dict], None]:
        """The executor's callback: this message, then every message waiting on any topic. The executor builds
        its wait set anew for every callback (most of the recorder's CPU, about 70 us a message, went there);
        taken in one pass, RECORDER_BATCH after the first, a frame's fifteen messages cost one wait, not fifteen."""

        def on_message(data: bytes, info: dict) -> None:
            handler(data, info)
            if not self._draining:
                self._draining = True
                try:
                    time.sleep(RECORDER_BATCH)  # the rest of the frame's messages arrive meanwhile
                    self.drain()
                finally:
                    self._draining = False

        return on_message

    def drain(self) -> int:
        """Take and write every message already waiting on the subscriptions; returns how many."""
        n, more = 0, True
        while more and not self.stop.is_set():
            more = False
            for sub, cls, handler in self._handlers:
                with sub.handle:  # rclpy's own take, as its executor calls it (raw: the CDR bytes and their info)
                    taken = sub.handle.take_message(cls, True)
                if taken is not None:
                    handler(*taken)
                    n += 1
                    more = True
        return n

    def _tick(self) -> None:
        try:
            self.writer.tick()
        except bag.BagError as exc:
            self._failed("flush", exc)

    def _failed(self, topic: str, exc: Exception) -> None:
        if topic not in self.errors:
            self.errors[topic] = str(exc)
            self.node.get_logger().error(f"cannot write {topic}: {exc}")
        if self.writer.failed:
            self.stop.set()

    def _callback(self, topic: str):
        writer = self.writer

        def on_message(data: bytes, info: dict) -> None:
            writer.count_received(topic)
            log_time = info.get("received_timestamp") or time.time_ns()
            if self.sim_time is not None:
                log_time = self.sim_time.log_time(data)
            try:
                writer.write(
                    topic,
                    data,
                    log_time,
                    info.get("source_timestamp") or log_time,
                    info.get("publication_sequence_number") or 0,
                )
            except Exception as exc:  # never silently: counted, logged; a full disk stops the recording
                self._failed(topic, exc)
                return
            if self.fdr is not None and topic in self.fdr.paths:
                from rclpy.serialization import deserialize_message

                self.fdr.add(topic, deserialize_message(data, self._classes[topic]), log_time)

        return on_message


class SimTime:
    """Log times in simulated time: a message's own sample stamp, else the newest stamp seen (0 before any)."""

    def __init__(self) -> None:
        self.now = 0

    def log_time(self, data: bytes) -> int:
        try:
            stamp = cdr.peek_header(data)[0]
        except bag.BagError:
            return self.now
        if stamp > 0:
            self.now = max(self.now, stamp)
            return stamp
        return self.now


def summary_table(stats: dict[str, bag.TopicStats]) -> str:
    """Human-readable counts per topic (received, written, frame gaps, dropped), where frames went missing,
    and the topics that carried no message."""
    lines = [f"{'topic':34s} {'received':>9s} {'written':>9s} {'gaps':>6s} {'dropped':>8s}"]
    for t, s in stats.items():
        lines.append(f"{t:34s} {s.received:9d} {s.written:9d} {s.frame_gaps:6d} {s.dropped:8d}")
    for t, s in stats.items():
        if s.frames_missing_head or s.frames_missing_tail:
            lines.append(f"  {t}: {missing_ends(s.as_dict())}")
    silent = [t for t, s in stats.items() if s.received == 0]
    if silent:
        lines.append(f"no message on {', '.join(silent)}")
    total_d = sum(s.dropped for s in stats.values())
    lines.append(
        f"{'total':34s} {sum(s.received for s in stats.values()):9d} "
        f"{sum(s.written for s in stats.values()):9d} {sum(s.frame_gaps for s in stats.values()):6d} "
        f"{total_d:8d}"
    )
    lines.append("no drops" if total_d == 0 else f"DROPS: {total_d} messages lost")
    return "\n".join(lines)


def missing_ends(s: dict) -> str:
    """Where the frames missing before a topic's first message and after its last were (TopicStats dict)."""
    out = []
    head, tail = s.get("frames_missing_head", 0), s.get("frames_missing_tail", 0)
    if head:
        out.append(f"frames {FIRST_FRAME} to {s['first_frame'] - 1} missing before its first message")
    if tail:
        out.append(f"frames {s['last_frame'] + 1} to {s['last_frame'] + tail} missing after its last")
    return "; ".join(out)


def record(
    output: str | os.PathLike,
    topics,
    *,
    duration: float | None = None,
    compression: str = "none",
    chunk_size: int = bag.DEFAULT_CHUNK_SIZE,
    flush_interval: float = bag.DEFAULT_FLUSH_INTERVAL,
    max_file_size: int | None = None,
    max_file_duration: float | None = None,
    custom_data: dict[str, str] | None = None,
    fdr_config: fdr_core.FdrConfig | None = None,
    frame_rate: float = 100.0,
    stop: threading.Event | None = None,
    ready=None,
    use_sim_time: bool = False,
    on_graph=None,
) -> dict[str, bag.TopicStats]:
    """Record until ``stop`` is set, SIGINT/SIGTERM, or ``duration`` [s] passes; returns per-topic counts.

    ``ready(writer)`` is called once every subscription exists; ``on_graph(report)`` then, and again whenever
    the publishers matched or the graph's nodes change (:meth:`Recorder.graph`)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    stop = stop or threading.Event()
    clock = patch_panel_mod.default().topics["tifs"].topic  # the frame master's state: its last frame ends the flight
    writer = bag.BagWriter(
        output,
        compression=compression,
        chunk_size=chunk_size,
        flush_interval=flush_interval,
        max_file_size=max_file_size,
        max_file_duration=max_file_duration,
        custom_data=custom_data,
        first_frame=FIRST_FRAME,
        last_frame_topic=clock if any(t == clock for t, _, _ in topics) else None,
    )
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, lambda *_: stop.set())
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("tifs_recorder", context=context)
    executor = SingleThreadedExecutor(context=context)
    try:
        table = None
        if fdr_config is not None:
            table = FdrTable(writer, fdr_config, frame_rate, topics=[t for t, _, _ in topics])
        recorder = Recorder(node, writer, topics, table, stop, use_sim_time, on_graph)
        executor.add_node(node)
        if ready is not None:
            ready(writer)
        recorder.report_graph()  # the first graph report after the ready line, at once
        t_end = None if duration is None else time.monotonic() + duration
        while not stop.is_set() and (t_end is None or time.monotonic() < t_end):
            executor.spin_once(timeout_sec=0.05)
        # take what DDS still holds for us before closing
        t_drain = time.monotonic() + 0.2
        while time.monotonic() < t_drain:
            executor.spin_once(timeout_sec=0.02)
        if table is not None and not writer.failed:
            writer.set_custom("tifs_fdr", table.finish())
        if recorder.errors:
            writer.set_custom("tifs_record_errors", recorder.errors)
    finally:
        stats = writer.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if writer.failed:
        raise RecordingStopped(writer.failed, stats)
    return stats


# -- the rig's hook ------------------------------------------------------------------------------------


@dataclass
class RecordResult:
    """What a finished recorder process reported."""

    bag: Path
    returncode: int
    stats: dict[str, dict]

    @property
    def dropped(self) -> int:
        return sum(s["dropped"] for s in self.stats.values())

    def losses(self) -> list[str]:
        """One line per way the bag lost data (empty: the bag is complete)."""
        if self.returncode != 0 or not self.stats:
            return [
                f"the recorder ended with {'no counts' if not self.stats else 'an error'} "
                f"(status {self.returncode}; tifs record --recover {self.bag} makes the bag readable)"
            ]
        out = []
        for t, s in self.stats.items():
            if s["dropped"]:
                where = missing_ends(s)
                out.append(f"{t}: {s['dropped']} lost" + (f" ({where})" if where else ""))
        return out


class RecorderProcess:
    """A ``tifs record`` child process (started by :func:`start_recorder`); a thread reads its stdout.

    ``graph`` is its latest report of the publishers each subscription matched and the nodes it sees
    (:meth:`Recorder.graph`; empty until the first)."""

    def __init__(self, popen: subprocess.Popen, output: Path):
        self.popen, self.output = popen, Path(output)
        self._lines: list[str] = []
        self.graph: dict = {}
        self._ready = threading.Event()
        self._ended = threading.Event()
        self._reader = threading.Thread(target=self._read, name="tifs-record-stdout", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.popen.stdout is not None
        for line in self.popen.stdout:
            if line.startswith(GRAPH_PREFIX):
                self.graph = json.loads(line[len(GRAPH_PREFIX) :])
                continue
            self._lines.append(line)
            if line.startswith(READY_LINE):
                self._ready.set()
        self._ended.set()

    @property
    def pid(self) -> int:
        return self.popen.pid

    def poll(self) -> int | None:
        return self.popen.poll()

    def wait_ready(self, timeout: float = 30.0) -> None:
        """Block until the recorder's subscriptions exist (its ready line)."""
        t_end = time.monotonic() + timeout
        while not self._ready.is_set() and time.monotonic() < t_end:
            if self._ended.wait(0.05) and not self._ready.is_set():
                raise RuntimeError(f"tifs record exited early (status {self.popen.poll()}): {''.join(self._lines)}")
        if not self._ready.is_set():
            raise TimeoutError("tifs record did not become ready")

    def unmatched(self, publishers: dict[str, int], nodes: Iterable[str] = ()) -> list[str]:
        """What the recorder does not hear yet: topics whose publishers it has not all matched
        (``publishers``: how many each topic has) and nodes it does not see; empty once it hears them all."""
        matched = self.graph.get("matched", {})
        seen = set(self.graph.get("nodes", []))
        out = [f"{t} ({matched.get(t, 0)} of {n} publishers)" for t, n in publishers.items() if matched.get(t, 0) < n]
        return out + [f"node {n}" for n in nodes if n not in seen]

    def stop(self, timeout: float = 20.0) -> RecordResult:
        """SIGINT, wait, and read the summary it printed."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
        self.popen.wait(timeout=timeout)
        self._reader.join(timeout=timeout)
        stats = {}
        for line in self._lines:
            if line.startswith(SUMMARY_PREFIX):
                stats = json.loads(line[len(SUMMARY_PREFIX) :])
        return RecordResult(self.output, self.popen.returncode, stats)

    def kill(self) -> None:
        """SIGKILL (the crash case); :func:`tifs_vss.io.bag.recover` makes the bag valid afterwards."""
        if self.popen.poll() is None:
            self.popen.kill()
        self.popen.wait(timeout=10)
        self._reader.join(timeout=10)


def start_recorder(
    output: str | os.PathLike,
    *,
    topics: Sequence[str] | None = None,
    fdr: bool = False,
    compression: str = "none",
    flush_interval: float = bag.DEFAULT_FLUSH_INTERVAL,
    custom: dict[str, str] | None = None,
    extra_args: Sequence[str] = (),
    env: dict[str, str] | None = None,
    wait_ready: bool = True,
    new_session: bool = True,
    preexec_fn: Any = None,
) -> RecorderProcess:
    """Run ``tifs record`` as a child process (the rig's recorder). Its stderr goes to the parent's.
    In a session of its own (``new_session``), so a Ctrl-C at the terminal reaches the rig, which then stops
    the recorder after the nodes; :meth:`RecorderProcess.stop` sends the SIGINT."""
    cmd = [
        sys.executable,
        "-m",
        "tifs_vss.cli",
        "record",
        "-o",
        str(output),
        "--compression",
        compression,
        "--flush-interval",
        str(flush_interval),
    ]
    if topics:
        cmd += ["--topics", *topics]
    if fdr:
        cmd.append("--fdr")
    for k, v in (custom or {}).items():
        cmd += ["--custom", f"{k}={v}"]
    cmd += list(extra_args)
    popen = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, text=True, env=env, start_new_session=new_session, preexec_fn=preexec_fn
    )
    proc = RecorderProcess(popen, Path(output))
    if wait_ready:
        proc.wait_ready()
    return proc
