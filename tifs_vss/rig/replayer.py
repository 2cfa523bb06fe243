"""``tifs replay <bag>``: republish recorded topics onto DDS, so nodes can be re-run against recorded data.

Timed (the recorded spacing over ``--rate``, the recorded CDR bytes and QoS, ``/clock`` on request) or lockstep
(frame k, then wait for the consumer's output of frame k on ``--wait-topic``: the frame protocol of
docs/architecture.md). ``--vss-requests`` calls the flight's engage, dump and reset requests again between the
same frames, read back from the recorded ``/vss/status`` (:func:`recorded_requests`). In code, :func:`replay`
returns a :class:`ReplayResult`. Both modes and what was measured: docs/data.md, Replay.

rclpy, the ROS message packages and the recorder's QoS (2 s with the recorder's data system) are imported where
a replay needs them: ``tifs replay --help`` starts without them, and without a ROS runtime.
"""

from __future__ import annotations

import dataclasses
import sys
import threading
import time
from collections import defaultdict
from collections.abc import Iterable, Sequence

from ..core.contract import patch_panel as patch_panel_mod
from ..core.contract import signals
from ..io import bag, cdr, definitions

SUMMARY_PREFIX = "tifs-replay-summary: "


class ReplayError(Exception):
    """Replay cannot go on (no consumer, a consumer that stopped answering, a bad selection)."""


@dataclasses.dataclass
class ReplayResult:
    """What a replay published, and how closely it kept the schedule."""

    mode: str
    published: dict[str, int]
    frames: int
    wall_time: float  # [s]
    recorded_span: float  # [s] between the first and last message replayed
    late_max: float  # [s] worst lateness against the schedule (timed mode)
    late_over_5ms: int  # publications more than 5 ms late (timed mode)
    publish_times: list[int] = dataclasses.field(default_factory=list, repr=False)  # [ns], wall clock
    log_times: list[int] = dataclasses.field(default_factory=list, repr=False)  # [ns], as recorded
    start_time: int = 0  # [ns], wall clock of the schedule's origin (timed mode)
    requests: list[dict] = dataclasses.field(default_factory=list)  # re-issued VSS requests and the answers

    def as_dict(self, with_times: bool = False) -> dict:
        d = dataclasses.asdict(self)
        if not with_times:
            d.pop("publish_times")
            d.pop("log_times")
        return d


def select_messages(
    bag_path,
    topics: Iterable[str] | None = None,
    exclude: Iterable[str] = (),
    start: float | None = None,
    end: float | None = None,
    panel=None,
) -> tuple[list[bag.BagMessage], dict[str, bag.TopicInfo]]:
    """Messages to replay, sorted by log time: topic selection (names or patch-panel prefixes) and a window
    ``[start, end)`` in seconds from the bag's first message."""
    panel = panel or patch_panel_mod.default()
    reader = bag.BagReader(bag_path, progress=True)
    info = reader.topics()

    def resolve(items, strict=True):
        out = set()
        for item in items:
            if item in info:
                out.add(item)
            elif item in panel.topics:
                out.add(panel.topics[item].topic)
            elif strict:
                raise ReplayError(f"{item!r} is not a topic of {reader.path} ({sorted(info)})")
        return out

    chosen = resolve(topics) if topics else set(info)
    chosen -= resolve(exclude, strict=False)
    msgs = sorted(reader.messages(chosen), key=lambda m: m.log_time)
    for problem in reader.problems:
        print(f"tifs replay: {problem}", file=sys.stderr)
    foreign = sorted({m.topic for m in msgs if m.schema.encoding != bag.SCHEMA_ENCODING})
    for t in foreign:  # only ROS 2 messages (ros2msg schema, CDR) can go onto DDS
        enc = next(m.schema.encoding for m in msgs if m.topic == t)
        print(f"tifs replay: {t}: schema encoding {enc!r}, not ROS 2 (ros2msg/CDR): not replayed", file=sys.stderr)
    if foreign:
        msgs = [m for m in msgs if m.topic not in foreign]
        chosen -= set(foreign)
    msgs = _current_definitions(msgs)
    if not msgs and reader.problems:
        raise ReplayError(f"{reader.path}: nothing readable to replay: {'; '.join(reader.problems)}")
    if msgs and (start is not None or end is not None):
        t0 = msgs[0].log_time
        lo = t0 + int((start or 0.0) * 1e9)
        hi = None if end is None else t0 + int(end * 1e9)
        msgs = [m for m in msgs if m.log_time >= lo and (hi is None or m.log_time < hi)]
    return msgs, {t: info[t] for t in chosen}


def _current_definitions(msgs: list[bag.BagMessage]) -> list[bag.BagMessage]:
    """Messages recorded under an older definition of their tifs_msgs type, re-encoded under today's (a field
    the recording lacks at its default, said once per topic): their raw bytes would be misread by the nodes."""
    stale: dict[str, str] = {}
    for m in msgs:
        if m.topic in stale or m.type.split("/")[0] != "tifs_msgs":
            continue
        if m.schema.data.decode().strip() != definitions.message_definition(m.type).strip():
            stale[m.topic] = m.type
    if not stale:
        return msgs
    for topic, type_name in sorted(stale.items()):
        recorded_codec = cdr.codec_for_schema(type_name, _schema_of(msgs, topic))
        recorded = {leaf[1] for leaf in recorded_codec.leaves} if recorded_codec else set()
        current = [leaf[1] for leaf in cdr.codec(type_name).leaves]
        missing = [n for n in current if n not in recorded] or ["(same fields, other layout)"]
        print(
            f"tifs replay: {topic}: recorded under an older {type_name} (lacks {', '.join(missing)}): "
            "re-encoded under today's definition, absent fields at their defaults",
            file=sys.stderr,
        )
    return [dataclasses.replace(m, data=cdr.encode_record(m.record())) if m.topic in stale else m for m in msgs]


def _schema_of(msgs: list[bag.BagMessage], topic: str) -> bytes:
    return next(m.schema.data for m in msgs if m.topic == topic)


@dataclasses.dataclass(frozen=True)
class VssRequest:
    """A service request of the recorded flight: ``service`` (engage, disengage, reset_trip) called between
    frames ``frame - 1`` and ``frame``; an engage asks for ``at_frame``."""

    frame: int
    service: str
    at_frame: int = 0


def recorded_requests(bag_path, status_topic: str = "/vss/status") -> list[VssRequest]:
    """The engage, dump and reset requests that the recorded VSS status shows (module docstring).

    An engage becomes a request for its engaged frame, issued before frame 1 (the node refuses one before it
    has computed a frame); a dump (``CAUSE_DUMP`` latched at frame D) a Disengage before frame D; a latch that
    clears at frame R a ResetTrip before frame R."""
    S = signals.VssStatus
    reader = bag.BagReader(bag_path)
    if status_topic not in reader.topics():
        raise ReplayError(f"{bag_path}: no {status_topic} recorded, so no VSS requests to re-issue")
    first: dict[int, object] = {}
    for m in reader.messages([status_topic]):
        rec = m.record()
        first.setdefault(int(rec.frame), rec)
    out: list[VssRequest] = []
    prev = S.STATE_DISENGAGED
    for k in sorted(first):
        st = first[k]
        if st.state == S.STATE_ENGAGED and prev != S.STATE_ENGAGED:
            out.append(VssRequest(1, "engage", k))
        elif st.state == S.STATE_TRIPPED and prev != S.STATE_TRIPPED and st.cause == S.CAUSE_DUMP:
            out.append(VssRequest(k, "disengage"))
        elif prev == S.STATE_TRIPPED and st.state == S.STATE_DISENGAGED:
            out.append(VssRequest(k, "reset_trip"))
        prev = st.state
    return out


def _qos(entries: list[dict]):
    from .recorder import qos_from_profile

    return qos_from_profile(entries[0] if entries else {})


class Replayer:
    """Publishes bag messages on an rclpy node (raw CDR). Topics may be remapped ``{from: to}``."""

    def __init__(
        self,
        node,
        messages: Sequence[bag.BagMessage],
        topics: dict[str, bag.TopicInfo],
        remap: dict[str, str] | None = None,
        clock: bool = False,
    ):
        self.node, self.messages = node, list(messages)
        self.remap = dict(remap or {})
        self.pubs = {}
        for topic, info in topics.items():
            if not any(m.topic == topic for m in self.messages):
                continue
            try:
                cls = definitions.message_class(info.type)
            except (ImportError, AttributeError, ValueError, bag.BagError) as exc:
                print(
                    f"tifs replay: {topic}: no message type {info.type!r} here ({exc}): not replayed", file=sys.stderr
                )
                continue
            self.pubs[topic] = node.create_publisher(cls, self.remap.get(topic, topic), _qos(info.qos))
        self.messages = [m for m in self.messages if m.topic in self.pubs]
        if not self.messages:
            raise ReplayError("no topic of the selection can be published (see above)")
        self.clock_pub = None
        if clock:
            from rclpy.qos import QoSProfile
            from rosgraph_msgs.msg import Clock

            self._clock_cls = Clock
            self.clock_pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=10))
        self.published: dict[str, int] = defaultdict(int)

    def wait_for_subscribers(self, count: int = 1, timeout: float = 10.0, executor=None) -> bool:
        """Wait until every publisher has ``count`` matched subscriptions; False on timeout."""
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            if all(p.get_subscription_count() >= count for p in self.pubs.values()):
                return True
            if executor is not None:
                executor.spin_once(timeout_sec=0.05)
            else:
                time.sleep(0.05)
        return False

    def _publish(self, m: bag.BagMessage) -> None:
        self.pubs[m.topic].publish(m.data)
        self.published[m.topic] += 1

    def _publish_clock(self, stamp_ns: int) -> None:
        if self.clock_pub is None or stamp_ns <= 0:
            return
        msg = self._clock_cls()
        msg.clock.sec, msg.clock.nanosec = divmod(int(stamp_ns), 1_000_000_000)
        self.clock_pub.publish(msg)

    def play_timed(self, rate: float = 1.0, stop: threading.Event | None = None) -> ReplayResult:
        """Publish with the recorded log-time spacing divided by ``rate``. Never early; lateness measured."""
        if not rate > 0:
            raise ReplayError(f"rate {rate}: expected a positive factor")
        stop = stop or threading.Event()
        msgs = self.messages
        if not msgs:
            return ReplayResult("timed", {}, 0, 0.0, 0.0, 0.0, 0)
        first = msgs[0].log_time
        t0 = time.perf_counter()
        wall0 = time.time_ns()
        late_max, late_n = 0.0, 0
        pub_times, log_times = [], []
        last_clock = -1
        for m in msgs:
            if stop.is_set():
                break
            target = (m.log_time - first) * 1e-9 / rate
            while True:
                now = time.perf_counter() - t0
                if now >= target:
                    break
                time.sleep(min(target - now, 0.01))
            late = (time.perf_counter() - t0) - target
            late_max = max(late_max, late)
            late_n += late > 0.005
            if self.clock_pub is not None:
                stamp = _stamp_or_log(m)
                if stamp > last_clock:
                    self._publish_clock(stamp)
                    last_clock = stamp
            self._publish(m)
            pub_times.append(wall0 + int((time.perf_counter() - t0) * 1e9))
            log_times.append(m.log_time)
        return ReplayResult(
            "timed",
            dict(self.published),
            len({_frame(m) for m in msgs}),
            time.perf_counter() - t0,
            (msgs[-1].log_time - first) * 1e-9,
            late_max,
            int(late_n),
            pub_times,
            log_times,
            wall0,
        )

    def play_lockstep(
        self,
        executor,
        wait_topic: str,
        wait_type: str,
        timeout: float = 2.0,
        stop: threading.Event | None = None,
        qos=None,
        requests: Sequence[VssRequest] = (),
    ) -> ReplayResult:
        """Publish frame by frame; before frame k+1, wait for the consumer's ``wait_topic`` output of frame k.
        ``requests`` are called before the frame they name (see :func:`recorded_requests`)."""
        stop = stop or threading.Event()
        acked = [-1]
        pending = sorted(requests, key=lambda r: r.frame)
        answers: list[dict] = []

        def on_ack(data: bytes) -> None:
            k = cdr.peek_frame(data)
            if k is not None:
                acked[0] = max(acked[0], int(k))

        from .recorder import qos_from_profile

        panel = patch_panel_mod.default()
        ack_qos = qos or qos_from_profile(
            next((panel.qos[t.qos] for t in panel.topics.values() if t.topic == wait_topic), {"depth": 100})
        )
        sub = self.node.create_subscription(definitions.message_class(wait_type), wait_topic, on_ack, ack_qos, raw=True)
        frames = group_by_frame(self.messages)
        t0 = time.perf_counter()
        first = self.messages[0].log_time if self.messages else 0
        try:
            for k, group in frames:
                if stop.is_set():
                    break
                while pending and pending[0].frame <= k and acked[0] >= 0:
                    answers.append(self._call(executor, pending.pop(0), k, timeout))
                self._publish_clock(_stamp_or_log(group[0]))
                for m in group:
                    self._publish(m)
                acked[0] = min(acked[0], k - 1)  # an answer to an older frame does not count
                t_end = time.monotonic() + timeout
                while acked[0] < k:
                    if stop.is_set():
                        break
                    if time.monotonic() > t_end:
                        raise ReplayError(
                            f"lockstep: no {wait_topic} output of frame {k} within {timeout} s; is the consumer "
                            "running, subscribed and publishing frame counters?"
                        )
                    executor.spin_once(timeout_sec=0.01)
        finally:
            self.node.destroy_subscription(sub)
        return ReplayResult(
            "lockstep",
            dict(self.published),
            len(frames),
            time.perf_counter() - t0,
            (self.messages[-1].log_time - first) * 1e-9 if self.messages else 0.0,
            0.0,
            0,
            requests=answers,
        )

    def _call(self, executor, req: VssRequest, k: int, timeout: float) -> dict:
        """Call one VSS service of the consumer and wait for the answer (before frame ``k`` goes out)."""
        from tifs_msgs import srv

        panel = patch_panel_mod.default()
        spec = panel.services[req.service]
        cls = getattr(srv, spec["type"])
        client = self.node.create_client(cls, spec["name"])
        try:
            if not client.wait_for_service(timeout_sec=max(timeout, 5.0)):
                raise ReplayError(f"{spec['name']}: no service (is the safety trip running?)")
            request = cls.Request(station="test_engineer")
            if req.service == "engage":
                request.at_frame = int(req.at_frame)
            future = client.call_async(request)
            executor.spin_until_future_complete(future, timeout_sec=max(timeout, 5.0))
            resp = future.result()
            if resp is None:
                raise ReplayError(f"{spec['name']}: no answer before frame {k}")
        finally:
            self.node.destroy_client(client)
        answer = {"before_frame": k, "service": req.service, "at_frame": req.at_frame}
        answer.update(accepted=bool(resp.accepted), reason=str(resp.reason))
        if not resp.accepted:
            print(f"tifs replay: {req.service} before frame {k} refused: {resp.reason}", file=sys.stderr)
        return answer


def _frame(m: bag.BagMessage) -> int | None:
    return cdr.peek_frame(m.data)


def _stamp_or_log(m: bag.BagMessage) -> int:
    try:
        stamp = cdr.peek_header(m.data)[0]
    except bag.BagError:
        stamp = 0
    return stamp or m.log_time


def group_by_frame(messages: Sequence[bag.BagMessage]) -> list[tuple[int, list[bag.BagMessage]]]:
    """``[(frame, messages)]`` in frame order; a message without a frame counter joins the frame of the
    framed message before it (by log time)."""
    groups: dict[int, list[bag.BagMessage]] = defaultdict(list)
    current = 0
    for m in messages:
        k = _frame(m)
        if k is not None:
            current = k
        groups[current].append(m)
    return sorted(groups.items())


def replay(
    bag_path,
    *,
    topics: Iterable[str] | None = None,
    exclude: Iterable[str] = (),
    start: float | None = None,
    end: float | None = None,
    rate: float = 1.0,
    lockstep: bool = False,
    wait_topic: str = "/vss/status",
    timeout: float = 2.0,
    remap: dict[str, str] | None = None,
    clock: bool = False,
    wait_subscribers: int = 0,
    wait_subscribers_timeout: float = 10.0,
    stop: threading.Event | None = None,
    vss_requests: bool = False,
) -> ReplayResult:
    """Replay a bag in this process (its own rclpy context). See the module docstring for the modes;
    ``vss_requests`` (lockstep) re-issues the recorded engage, dump and reset requests."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    exclude = list(exclude)
    if lockstep and wait_topic not in exclude:
        exclude.append(wait_topic)
    msgs, info = select_messages(bag_path, topics, exclude, start, end)
    if vss_requests and not lockstep:
        raise ReplayError("--vss-requests needs --lockstep (the requests go between frames)")
    requests = recorded_requests(bag_path) if vss_requests else []
    if not msgs:
        raise ReplayError(f"{bag_path}: nothing to replay in the selection")
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("tifs_replay", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        player = Replayer(node, msgs, info, remap=remap, clock=clock)
        if wait_subscribers and not player.wait_for_subscribers(wait_subscribers, wait_subscribers_timeout, executor):
            print(
                f"tifs replay: not every topic has {wait_subscribers} subscriber(s); replaying anyway", file=sys.stderr
            )
        if lockstep:
            panel = patch_panel_mod.default()
            wtype = next((t.type for t in panel.topics.values() if t.topic == wait_topic), None)
            if wtype is None:
                raise ReplayError(f"--wait-topic {wait_topic} is not a patch-panel topic")
            t_end = time.monotonic() + wait_subscribers_timeout
            while node.count_publishers(wait_topic) < 1 and time.monotonic() < t_end:
                executor.spin_once(timeout_sec=0.05)
            if node.count_publishers(wait_topic) < 1:
                raise ReplayError(f"lockstep: nobody publishes {wait_topic}; start the consumer first")
            return player.play_lockstep(
                executor, wait_topic, definitions.normalize_type(wtype), timeout, stop, requests=requests
            )
        return player.play_timed(rate, stop)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
