"""The lifecycle node of the VSS graph (:class:`VssNode`): parameters, subscriptions, publishers, frames and
diagnostics.

rclpy's parts and the ROS message packages are imported where they are used, so that the framework's pure
parts (parameters, the frame synchronizer) import without a ROS runtime.
"""

from __future__ import annotations

import math
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from ...core.contract import patch_panel as pp
from ...core.contract.config import ConfigError
from ...io import convert, wire
from .frame_sync import Frame, FrameSync, Input, RingStats
from .params import COMMON_PARAMETERS, LOCKSTEP, ParameterError, ParamSpec, edit_distance
from .topics import message_type, plain_record, record_type, topic_qos

# ----------------------------------------------------------------------------------------------------------
# The lifecycle node
# ----------------------------------------------------------------------------------------------------------
try:  # the node layer needs rclpy; the pure parts above do not
    from rclpy.lifecycle import LifecycleNode as _LifecycleNode
    from rclpy.lifecycle import LifecycleState, TransitionCallbackReturn
except ImportError:  # pragma: no cover - rclpy is part of the environment
    _LifecycleNode = object  # type: ignore[assignment,misc]
    LifecycleState = Any  # type: ignore[assignment,misc]
    TransitionCallbackReturn = None  # type: ignore[assignment]


class VssNode(_LifecycleNode):  # type: ignore[misc,valid-type]
    """Base of every node of the VSS graph. Subclasses set the class attributes and override the hooks.

    Class attributes: ``NAME`` (node name and executable), ``DESCRIPTION`` (one line for --help),
    ``INPUTS`` (tuple of :class:`Input`), ``OUTPUTS`` (patch-panel prefixes), ``PARAMETERS`` (tuple of
    :class:`ParamSpec`, on top of :data:`COMMON_PARAMETERS`).

    Hooks: :meth:`configure_block` (build the core block; raise ConfigError), :meth:`activate_block`,
    :meth:`initial_inputs`, :meth:`active_inputs`, :meth:`step` (one core call per frame),
    :meth:`leave_disengaged`, :meth:`extra_diagnostics`, :meth:`on_parameter` (dynamic parameters).
    """

    NAME = "vss_node"
    DESCRIPTION = "a VSS node"
    RESEND_INTERVAL = 0.1  # [s] shortest time between two re-sends of one frame (the master re-sends every 0.5 s)
    INPUTS: tuple[Input, ...] = ()
    OUTPUTS: tuple[str, ...] = ()
    PARAMETERS: tuple[ParamSpec, ...] = ()
    EVERY_FRAME = False  # real time: True keeps the patch panel's queue depth (a link passing on every frame)
    REJOIN_SPEEDUP = 50.0  # lockstep: the graph flies at most this many times real time (FrameSync.rejoin_rate)
    FRAME_MASTER = False  # the frame master's outputs are of the next frame (FrameMasterNode)

    @classmethod
    def all_parameters(cls) -> tuple[ParamSpec, ...]:
        return (*COMMON_PARAMETERS, *cls.PARAMETERS)

    def __init__(self, node_name: str | None = None, **kwargs: Any):
        super().__init__(node_name or self.NAME, **kwargs)
        self.panel = pp.default()
        self.specs: dict[str, ParamSpec] = {s.name: s for s in self.all_parameters()}
        self.params: dict[str, Any] = {}
        self._declare_all()
        self.clock_mode: str = self.params["clock_mode"]
        self.lockstep = self.clock_mode == LOCKSTEP
        self.frame_rate: float = self.params["frame_rate"]
        self.dt = 1.0 / self.frame_rate
        self.state_label = "unconfigured"
        self.error_message = ""
        self.sync: FrameSync | None = None
        self._subs: list = []
        self._intake: dict[str, tuple[Any, str | None, type]] = {}  # prefix -> (wire codec, frame id, class)
        self._pubs: dict[str, Any] = {}
        self.local_bus: Any = None  # local_bus.LocalBus of a composed process (set by the container)
        self._local_subs: list = []
        self._pub_topics: dict[str, str] = {}  # prefix -> resolved topic name of its publisher
        self._last_outputs: tuple[int, dict[str, Any]] | None = None
        self._resent: tuple[int, float] | None = None  # (frame, monotonic time) of the last re-send
        self.resends_suppressed = 0
        self.compute_time = RingStats()
        self.output_age = RingStats()  # real time: publish time minus the frame's stamp [s]
        self.publish_errors = 0
        self.step_errors = 0
        self._lock = threading.RLock()
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.clock import Clock, ClockType

        self.wall_clock = Clock(clock_type=ClockType.SYSTEM_TIME)  # stamps of /diagnostics
        # Timers run on the steady clock: on the system clock a step back (NTP, a GPS re-lock) would hold every
        # timer until the clock caught up again -- the lockstep stall watchdog and /diagnostics with them.
        self.steady_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._diag_timer = self.create_timer(
            self.params["diagnostics_period"], self.publish_diagnostics, clock=self.steady_clock
        )
        self._poll_timer = None

    # -- parameters --------------------------------------------------------------------------------------
    def _declare_all(self) -> None:
        from rcl_interfaces.msg import SetParametersResult
        from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
        from rclpy.parameter import Parameter

        def on_set(params):
            for p in params:
                spec = self.specs.get(p.name)
                if spec is None:
                    continue
                reason = spec.check(p.value)
                if reason:
                    return SetParametersResult(successful=False, reason=f"{p.name}: got {p.value!r}, expected {reason}")
            return SetParametersResult(successful=True)

        def post_set(params):
            for p in params:
                if p.name in self.specs:
                    self.params[p.name] = p.value
                    if self.specs[p.name].dynamic and hasattr(self, "clock_mode"):
                        self.on_parameter(p.name, p.value)

        self.add_on_set_parameters_callback(on_set)
        self.add_post_set_parameters_callback(post_set)
        overrides = getattr(self, "_parameter_overrides", {})
        for spec in self.specs.values():
            value = spec.default
            override = overrides.get(spec.name)
            if override is not None:
                value = override.value
                # YAML and -p write 100 for 100.0: accept an integer for a float parameter
                if spec.kind is float and isinstance(value, int) and not isinstance(value, bool):
                    overrides[spec.name] = Parameter(spec.name, value=float(value))
                    value = float(value)
            reason = spec.check(value)
            if reason:
                raise ParameterError(f"{self.get_name()}: parameter {spec.name!r}: got {value!r}, expected {reason}")
            try:
                p = self.declare_parameter(spec.name, spec.default, spec.descriptor())
            except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
                raise ParameterError(
                    f"{self.get_name()}: parameter {spec.name!r}: got {value!r}, expected {spec.expected()} ({exc})"
                ) from None
            self.params[spec.name] = p.value
        # a parameter no spec declares (a misspelt `stall_timout` in a params file) would be ignored by ROS
        # without a word, and the node would run on the default: refuse it
        known = set(self.specs) | {"use_sim_time", "start_type_description_service"}
        unknown = sorted(n for n in overrides if n not in known and not n.startswith("qos_overrides."))
        if unknown:
            close = sorted(self.specs, key=lambda s: edit_distance(s, unknown[0]))[:3]
            raise ParameterError(
                f"{self.get_name()}: parameter {unknown[0]!r}: no such parameter, expected a declared one "
                f"(did you mean one of {close}? `--help` lists them)"
            )

    def on_parameter(self, name: str, value: Any) -> None:
        """A dynamic parameter changed (validated already)."""

    # -- hooks for subclasses ----------------------------------------------------------------------------
    def configure_block(self) -> None:
        """Read parameters and config files and build the core block. Raise ConfigError on a bad value."""

    def activate_block(self) -> None:
        """Reset the block for a new run (called on activate)."""

    def active_inputs(self) -> tuple[Input, ...]:
        """The inputs in use under the present configuration (default: all of INPUTS)."""
        return self.INPUTS

    def initial_inputs(self) -> dict[str, Any]:
        """Records standing in for inputs before their first sample (the k-1 feedbacks of the first frame)."""
        out = {}
        for i in self.active_inputs():
            rec = record_type(i.prefix, self.panel)()
            rec.frame = 0
            rec.stamp = 0.0
            out[i.prefix] = rec
        return out

    def step(self, frame: Frame) -> dict[str, Any]:
        """Compute one frame: one core call; return the output records by prefix."""
        raise NotImplementedError

    def outputs_input_age(self, frame: Frame) -> int:
        """The ``input_age`` of this frame's outputs: the frame's (:meth:`FrameSync.input_age`); a node whose block
        reads a device outside the frame protocol (the browser cockpit) adds that device's age."""
        return frame.input_age

    def leave_disengaged(self, reason: str) -> None:
        """Put this node's part of the VSS in the disengaged state (deactivate, cleanup, shutdown, error)."""

    def extra_diagnostics(self) -> dict[str, Any]:
        """Node-specific key/values for /diagnostics."""
        return {}

    # -- lifecycle ---------------------------------------------------------------------------------------
    def _transition(self, label: str, body: Callable[[], None], after: str):
        try:
            body()
        except ConfigError as exc:
            self.error_message = str(exc)
            self.get_logger().error(f"{label} failed: {exc}")
            self.publish_diagnostics()
            return TransitionCallbackReturn.FAILURE
        except Exception as exc:  # a transition must never die silently: say what and where
            self.error_message = f"{type(exc).__name__}: {exc}"
            self.get_logger().error(f"{label} failed: {self.error_message}\n{traceback.format_exc()}")
            self.publish_diagnostics()
            return TransitionCallbackReturn.FAILURE
        self.state_label = after
        self.error_message = ""
        self.publish_diagnostics()
        return TransitionCallbackReturn.SUCCESS

    def on_configure(self, state: LifecycleState):
        return self._transition("configure", self._configure, "inactive")

    def _configure(self) -> None:
        self.configure_block()
        inputs = self.active_inputs()
        self.sync = FrameSync(
            inputs,
            self.clock_mode,
            self.params["stall_timeout"],
            self.initial_inputs(),
            clock="tifs",
            trigger_timeout=self.params["trigger_timeout_frames"],
            rejoin_rate=self.REJOIN_SPEEDUP * self.params["frame_rate"],
            upstream_ages=not self.FRAME_MASTER,
        )
        local = self._local_topics(inputs)
        for i in inputs:
            t = self.panel.topics[i.prefix]
            qos = topic_qos(i.prefix, self.panel)
            if not self.lockstep and not self.EVERY_FRAME:  # no backlog: a late frame is skipped (FrameSync.skipped)
                qos.depth = min(qos.depth, self.params["realtime_queue_depth"])
            codec = wire.codec(t.type)
            self._intake[i.prefix] = (codec, convert.expected_frame_id(i.prefix), message_type(i.prefix, self.panel))
            topic = self.resolve_topic_name(t.topic)
            if topic in local:  # published in this process: delivered by the local bus
                cb = lambda payload, p=i.prefix: self._on_input(p, payload)  # noqa: E731
                self._local_subs.append(self.local_bus.subscribe(topic, cb))
                continue
            sub = self.create_subscription(  # raw: the CDR bytes, decoded by the compiled codec (io/wire.py)
                message_type(i.prefix, self.panel),
                t.topic,
                lambda msg, p=i.prefix: self._on_input(p, msg),
                qos,
                raw=codec is not None,
            )
            self._subs.append(sub)
        self.configure_extra()

    def _local_topics(self, inputs: Sequence[Input]) -> frozenset[str]:
        """The input topics this node takes from its process's local bus: all of those published in the process,
        if every input of the current frame is (the frame master, which reads its inputs at its deadlines: always),
        else none. A node fed partly by the bus and partly by DDS would compute on the bus's trigger before the
        executor had delivered its DDS inputs of the same frame, and fly every frame on their previous samples."""
        bus = self.local_bus
        if bus is None:
            return frozenset()
        topics = {i.prefix: self.resolve_topic_name(self.panel.topics[i.prefix].topic) for i in inputs}
        current = [topics[i.prefix] for i in inputs if not i.previous]
        if not self.FRAME_MASTER and not all(t in bus.topics for t in current):
            return frozenset()
        return frozenset(t for t in topics.values() if t in bus.topics)

    def configure_extra(self) -> None:
        """Services, extra subscriptions (called at the end of configure)."""

    def on_activate(self, state: LifecycleState):
        return self._transition("activate", self._activate, "active")

    def _activate(self) -> None:
        for prefix in self.OUTPUTS:
            t = self.panel.topics[prefix]
            self._pubs[prefix] = self.create_publisher(
                message_type(prefix, self.panel), t.topic, topic_qos(prefix, self.panel)
            )
            self._pub_topics[prefix] = self._pubs[prefix].topic_name
        self.activate_block()
        if self.sync is not None:
            self.sync.reset()
        self._last_outputs = None
        if self.lockstep and self._poll_timer is None:
            period = max(0.02, min(0.25, self.params["stall_timeout"] / 4))
            self._poll_timer = self.create_timer(period, self._poll, clock=self.steady_clock)

    def on_deactivate(self, state: LifecycleState):
        return self._transition("deactivate", lambda: self._deactivate("deactivated"), "inactive")

    def _deactivate(self, reason: str) -> None:
        self.leave_disengaged(reason)
        if self._poll_timer is not None:
            self.destroy_timer(self._poll_timer)
            self._poll_timer = None
        for pub in self._pubs.values():
            self.destroy_publisher(pub)
        self._pubs.clear()
        self._pub_topics.clear()

    def on_cleanup(self, state: LifecycleState):
        return self._transition("cleanup", lambda: self._cleanup("cleaned up"), "unconfigured")

    def _cleanup(self, reason: str) -> None:
        self.leave_disengaged(reason)
        for sub in self._subs:
            self.destroy_subscription(sub)
        self._subs.clear()
        for handle in self._local_subs:
            self.local_bus.unsubscribe(handle)
        self._local_subs.clear()
        self.cleanup_extra()
        self.sync = None

    def cleanup_extra(self) -> None:
        """Undo configure_extra."""

    def on_shutdown(self, state: LifecycleState):
        def body():
            if self._pubs:
                self._deactivate("shut down")
            self._cleanup("shut down")

        return self._transition("shutdown", body, "finalized")

    def on_error(self, state: LifecycleState):
        def body():
            try:
                self.leave_disengaged("error")
            finally:
                if self._pubs:
                    self._deactivate("error")
                self._cleanup("error")

        return self._transition("error processing", body, "unconfigured")

    @property
    def active(self) -> bool:
        return self.state_label == "active"

    # -- frames ------------------------------------------------------------------------------------------
    def _receive(self, prefix: str, msg: Any) -> Any | None:
        """The checked record of a message (its CDR bytes, or an rclpy message), or None: refused (counted per
        input, the last reason on /diagnostics). An unusable message never reaches the block: the frame goes on
        without it (its age grows, and the safety trip trips on the age), so bad input is neither a crash nor
        silent. Bytes the compiled codec refuses take rclpy's path, which gives the reason."""
        codec, frame_id, cls = self._intake[prefix]
        try:
            if isinstance(msg, bytes):
                record = codec.decode(msg, frame_id)
                if record is not None:
                    return record
                msg = _deserialize(msg, cls)
            return convert.received(msg, frame_id)
        except convert.InputRejectedError as exc:
            st = self.sync.stats[prefix]
            st.rejected += 1
            st.rejected_reason = str(exc)[:200]
            if st.rejected <= 3 or st.rejected % 1000 == 0:
                self.get_logger().warning(f"{prefix}: message refused ({st.rejected} so far): {exc}")
            return None

    def _on_input(self, prefix: str, msg: Any) -> None:
        if not self.active or self.sync is None:
            return
        record = self._receive(prefix, msg)
        if record is None:
            return
        if not self.lockstep:
            lat = time.time() - float(record.stamp)
            if math.isfinite(lat):
                self.sync.stats[prefix].latency.add(lat)
        self.on_sample(prefix, record)
        with self._lock:  # held while computing: a composed node's inputs may arrive on two threads
            frames = self.sync.offer(prefix, record)
            self._run(frames)

    def on_sample(self, prefix: str, record: Any) -> None:
        """Every sample as it arrives, before the synchronizer (e.g. for age monitoring)."""

    def _poll(self) -> None:
        if not self.active or self.sync is None:
            return
        with self._lock:
            frames = self.sync.poll()
            if frames:
                lost = sorted(self.sync.lost)
                self.get_logger().warning(f"frame {frames[0].k}: inputs {lost} lost after {self.sync.stall_timeout} s")
            self._run(frames)
        self.on_poll()

    def on_poll(self) -> None:
        """Called from the lockstep stall timer (wall clock), for watchdogs."""

    def _run(self, frames: Iterable[Frame]) -> None:
        for frame in frames:
            if frame.resend:
                if self._last_outputs is not None and self._last_outputs[0] == frame.k:
                    # at most one re-send of a frame per RESEND_INTERVAL: a babbling upstream node (a flood of
                    # one sample) must not be passed on, multiplied down the graph
                    now = time.monotonic()
                    if (
                        self._resent is not None
                        and self._resent[0] == frame.k
                        and now - self._resent[1] < (self.RESEND_INTERVAL)
                    ):
                        self.resends_suppressed += 1
                        continue
                    self._resent = (frame.k, now)
                    self._publish_safely(frame.k, self._last_outputs[1])
                continue
            t0 = time.perf_counter()
            try:
                outputs = self.step(frame)
            except Exception as exc:  # bad input must not kill the node: say so, publish nothing (stale downstream)
                self.step_errors += 1
                self.error_message = f"frame {frame.k}: {type(exc).__name__}: {exc}"
                if self.step_errors <= 3 or self.step_errors % 1000 == 0:
                    self.get_logger().error(f"{self.error_message} ({self.step_errors} frames failed)")
                continue
            self.compute_time.add(time.perf_counter() - t0)
            if outputs:
                age = self.outputs_input_age(frame)
                for rec in outputs.values():
                    rec.frame = frame.k
                    rec.stamp = frame.stamp
                    rec.input_age = age
                self._last_outputs = (frame.k, outputs)
                self._publish_safely(frame.k, outputs)
                if not self.lockstep:
                    self.output_age.add(time.time() - frame.stamp)  # the frame's age as it leaves this node

    def _publish_safely(self, k: int, outputs: Mapping[str, Any]) -> None:
        """Publish a frame's outputs; one that cannot be a message is counted and said, never raised (an exception
        in a subscription callback would kill the node)."""
        try:
            self._publish_records(outputs)
        except Exception as exc:  # an output that cannot be a message: count it, never die
            self.publish_errors += 1
            self.error_message = f"frame {k}: publish: {type(exc).__name__}: {exc}"
            self.get_logger().error(self.error_message)

    def _publish_records(self, outputs: Mapping[str, Any], deliver: bool = True) -> None:
        """Publish in the order of OUTPUTS: a downstream node triggers on the last one (real time). In a composed
        process the same bytes go to the local subscribers (local_bus), delivered once every output is published
        (``deliver``; the frame master delivers after it has timed its own publication)."""
        order = [p for p in self.OUTPUTS if p in outputs] + [p for p in outputs if p not in self.OUTPUTS]
        for prefix in order:
            rec = outputs[prefix]
            pub = self._pubs.get(prefix)
            if pub is None:
                continue
            codec = wire.codec(type(rec).__name__)
            try:
                msg = codec.encode(rec)  # CDR bytes (io/wire.py)
            except wire.ENCODE_ERRORS:
                try:
                    msg = convert.to_msg(rec)
                except (TypeError, AssertionError, ValueError):
                    msg = convert.to_msg(plain_record(rec))
            pub.publish(msg)
            if self.local_bus is not None:
                self.local_bus.post(self._pub_topics[prefix], msg)
        if deliver and self.local_bus is not None:
            self.local_bus.drain()

    def publish(self, prefix: str, record: Any) -> None:
        """Publish one record now (outside the frame flow: e.g. a status after a service call)."""
        self._publish_records({prefix: record})

    # -- diagnostics -------------------------------------------------------------------------------------
    def diagnostic_status(self):
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

        st = DiagnosticStatus()
        st.name = f"tifs_vss/{self.get_name()}"
        st.hardware_id = "tifs_vss"
        values: dict[str, Any] = {"lifecycle_state": self.state_label, "clock_mode": self.clock_mode}
        level, message = DiagnosticStatus.OK, self.state_label
        if self.error_message:
            level, message = DiagnosticStatus.ERROR, self.error_message
        elif not self.active:
            level = DiagnosticStatus.WARN
        sync = self.sync
        if sync is not None:
            values.update(
                frame=-1 if sync.last_k is None else sync.last_k,
                frames_computed=sync.frames,
                frames_skipped=sync.skipped,
                frames_failed=self.step_errors,
                publish_errors=self.publish_errors,
                resends_suppressed=self.resends_suppressed,
                resyncs=sync.resyncs,
                frames_jumped=sync.frames_jumped,
                warmup_frames=sync.warmup,
                clock_frames=sync.clock_frames,
                stalls=sync.stalls,
                idle_s=round(sync.idle_time(), 3) if math.isfinite(sync.idle_time()) else "inf",
                compute_ms_p50=_ms(self.compute_time.percentile(50)),
                compute_ms_p99=_ms(self.compute_time.percentile(99)),
                compute_ms_max=_ms(self.compute_time.max if self.compute_time.count else math.nan),
            )
            if self.output_age.count:
                values.update(
                    output_age_ms_p50=_ms(self.output_age.percentile(50)),
                    output_age_ms_p99=_ms(self.output_age.percentile(99)),
                    output_age_ms_max=_ms(self.output_age.max),
                )
            if self.lockstep:
                values["waiting_for"] = ",".join(sync.waiting_for())
            worst = 0
            for p, s in sync.stats.items():
                values[f"{p}.received"] = s.received
                values[f"{p}.late"] = s.late
                values[f"{p}.ahead"] = s.ahead
                values[f"{p}.missing"] = s.missing
                values[f"{p}.duplicates"] = s.duplicates
                values[f"{p}.out_of_order"] = s.out_of_order
                values[f"{p}.lost"] = s.lost
                values[f"{p}.rejected"] = s.rejected
                if s.rejected_reason:
                    values[f"{p}.rejected_reason"] = s.rejected_reason
                values[f"{p}.age_frames"] = s.age
                values[f"{p}.age_frames_max"] = s.age_max
                if s.latency.count:
                    values[f"{p}.latency_ms_p50"] = _ms(s.latency.percentile(50))
                    values[f"{p}.latency_ms_p99"] = _ms(s.latency.percentile(99))
                    values[f"{p}.latency_ms_max"] = _ms(s.latency.max)
                worst = max(worst, s.age)
            if self.active and not self.error_message:
                if sync.lost:
                    level, message = DiagnosticStatus.ERROR, f"inputs lost: {','.join(sorted(sync.lost))}"
                elif worst >= self.params["stale_warn_frames"]:
                    level, message = DiagnosticStatus.WARN, f"input age {worst} frames"
                else:
                    message = f"active, frame {values['frame']}"
        values.update(self.extra_diagnostics())
        st.level = level
        st.message = message
        st.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
        return st

    def publish_diagnostics(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        arr = DiagnosticArray()
        arr.header.stamp = self.wall_clock.now().to_msg()
        arr.status = [self.diagnostic_status()]
        try:
            self._diag_pub.publish(arr)
        except Exception:  # the context may be shutting down
            self.publish_errors += 1


def _deserialize(data: bytes, cls: type) -> Any:
    """rclpy's message of CDR bytes; InputRejectedError if they are not one."""
    from rclpy.serialization import deserialize_message

    try:
        return deserialize_message(data, cls)
    except Exception as exc:  # rclpy raises its own error types for bytes that are no message of the type
        raise convert.InputRejectedError(f"{len(data)} bytes that are no {cls.__name__} message ({exc})") from None


def _ms(x: float) -> float | str:
    return "nan" if not math.isfinite(x) else round(1e3 * x, 3)
