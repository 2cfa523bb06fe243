"""The frame master (:class:`FrameMasterNode`): owns simulated time and publishes frame k.

rosgraph_msgs is imported where /clock is published, so that the framework imports without a ROS runtime.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterable
from typing import Any

from .. import realtime
from .frame_sync import Frame, RingStats
from .node import VssNode, _ms
from .params import COMMON_PARAMETERS, ParamSpec

# ----------------------------------------------------------------------------------------------------------
# The frame master
# ----------------------------------------------------------------------------------------------------------
MASTER_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "hold_frame",
        0,
        "frames",
        "hold (do not integrate) past this frame; -1 runs free. The rig releases it after engaging",
        -1,
        2**62,
        dynamic=True,
    ),
    ParamSpec("resend_period", 0.5, "s", "while waiting or held, re-publish the current frame this often", 0.05, 60.0),
    ParamSpec(
        "max_catchup_frames", 5, "frames", "real time: frames published in one catch-up after a late wake-up", 1, 1000
    ),
)


class FrameMasterNode(VssNode):
    """The frame master (the airframe, docs/architecture.md): owns simulated time and publishes frame k.

    Subclass hooks: :meth:`start_plant` (the outputs of the first frame) and :meth:`advance` (integrate
    frame k -> k+1 from the inputs of frame k; return the outputs of frame k+1).

    * **Lockstep**: publish frame k (and ``/clock`` = t_k = k dt), wait for every input of frame k (the
      servo states), integrate, publish k+1. Until the servo states of frame k are in, frame k is published
      again every ``resend_period`` (a subscriber that matched late, a message lost before matching);
      downstream nodes answer a duplicate by re-sending their own outputs of frame k. An input lost after
      ``stall_timeout`` is no longer waited for: the frames then advance at the wall-clock frame rate with its
      latest sample.
    * **Real time**: a deadline loop in a thread of its own. Frame k is due at t0 + k dt of the monotonic
      clock; the loop sleeps until the next deadline and then integrates every frame that is due with the
      latest inputs it holds (as physics would), so a late wake-up never slows simulated time. The frames of
      one catch-up beyond ``max_catchup_frames`` are integrated but not published (``frames_overrun``). Each
      published frame's lateness (publish time minus deadline) is kept; one later than a frame period counts
      in ``frames_late``. Stamps are wall-clock (system) time of each frame's deadline.
    * **Hold**: the master does not integrate past ``hold_frame`` (>= 0). It starts held at frame 0, so the
      graph can be brought up, checked and engaged before simulated time moves; the rig then sets the hold
      at the scenario's last frame. A held frame waits for nothing, so no input of it is lost while held (its
      stall clock runs from the release) and it is integrated with the servo states that answer it.
    """

    FRAME_MASTER = True

    @classmethod
    def all_parameters(cls) -> tuple[ParamSpec, ...]:
        return (*COMMON_PARAMETERS, *MASTER_PARAMETERS, *cls.PARAMETERS)

    def __init__(self, node_name: str | None = None, **kwargs: Any):
        super().__init__(node_name, **kwargs)
        self.k = -1
        self.frames_late = 0
        self.frames_overrun = 0
        self.resends = 0
        self.lateness = RingStats()
        self.wakeup = RingStats()  # real time: the deadline loop's wake-up minus the deadline [s]
        self.loop_priority: int | None = None
        self._pending: Frame | None = None
        self._published_at = math.nan
        self._outputs: dict[str, Any] | None = None
        self._clock_pub = None
        self._thread: threading.Thread | None = None
        self._running = threading.Event()
        self._wake = threading.Event()
        self._resend_timer = None

    # -- hooks -------------------------------------------------------------------------------------------
    def start_plant(self) -> dict[str, Any]:
        """Reset the plant; return the output records of the first frame (frame numbers are set here)."""
        raise NotImplementedError

    def advance(self, frame: Frame) -> dict[str, Any]:
        """Integrate frame k -> k+1 with the inputs of frame k; return the output records of frame k+1."""
        raise NotImplementedError

    # -- lifecycle ---------------------------------------------------------------------------------------
    def _activate(self) -> None:
        super()._activate()
        if self._poll_timer is not None:  # the master polls its own way
            self.destroy_timer(self._poll_timer)
            self._poll_timer = None
        if self.lockstep:
            from rosgraph_msgs.msg import Clock

            self._clock_pub = self.create_publisher(Clock, "/clock", 10)
        self.k = 0
        self._pending = None
        outputs = self.start_plant()
        self._emit(0, 0.0 if self.lockstep else time.time(), outputs)
        if self.lockstep:
            self.sync.start_frame(0)
            # paces the frames when an input is lost, and re-sends an incomplete frame
            self._resend_timer = self.create_timer(min(self.dt, 0.05), self._lockstep_tick, clock=self.steady_clock)
        else:
            self._running.set()
            self._thread = threading.Thread(target=self._realtime_loop, name="frame-master", daemon=True)
            self._thread.start()

    def _deactivate(self, reason: str) -> None:
        self._running.clear()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        if self._resend_timer is not None:
            self.destroy_timer(self._resend_timer)
            self._resend_timer = None
        if self._clock_pub is not None:
            self.destroy_publisher(self._clock_pub)
            self._clock_pub = None
        super()._deactivate(reason)

    def on_parameter(self, name: str, value: Any) -> None:
        if name == "hold_frame":
            self._wake.set()
            if self.lockstep and self.active:
                self._lockstep_release()

    def held(self, k: int) -> bool:
        h = self.params["hold_frame"]
        return h >= 0 and k >= h

    # -- publishing --------------------------------------------------------------------------------------
    def _emit(self, k: int, stamp: float, outputs: dict[str, Any], deliver: bool = True) -> None:
        for rec in outputs.values():
            rec.frame = k
            rec.stamp = stamp
        self._outputs = outputs
        self._last_outputs = (k, outputs)
        self._published_at = time.monotonic()
        if self._clock_pub is not None:
            from rosgraph_msgs.msg import Clock

            msg = Clock()
            ns = int(round(stamp * 1e9))
            msg.clock.sec, msg.clock.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
            self._clock_pub.publish(msg)
        self._publish_records(outputs, deliver)

    # -- lockstep ----------------------------------------------------------------------------------------
    def _on_input(self, prefix: str, msg: Any) -> None:
        if self.lockstep:
            return super()._on_input(prefix, msg)
        if not self.active or self.sync is None:
            return
        record = self._receive(prefix, msg)
        if record is None:
            return
        lat = time.time() - float(record.stamp)
        with self._lock:
            if math.isfinite(lat):
                self.sync.stats[prefix].latency.add(lat)
            self.sync.store(prefix, record)

    def _run(self, frames: Iterable[Frame]) -> None:
        for frame in frames:
            if not frame.resend and frame.k == self.k:
                self._pending = frame
        self._lockstep_release()

    def _lockstep_release(self) -> None:
        if self._pending is None or self.held(self._pending.k):
            return
        if self.sync.lost and time.monotonic() - self._published_at < self.dt:
            return  # degraded (an input lost): the tick paces the frames at the wall-clock rate
        frame, self._pending = self._pending, None
        outputs = self._advance_safely(frame)
        if outputs is None:
            return
        self.k = frame.k + 1
        self._emit(self.k, self.k * self.dt, outputs)
        self.sync.start_frame(self.k)

    def _lockstep_tick(self) -> None:
        if not self.active or self.sync is None:
            return
        now = time.monotonic()
        with self._lock:
            if self.held(self.k):
                # held, frame k waits for nothing: no input of it is lost (its frame would integrate without the
                # servo states on release), and its stall clock runs from the release
                self.sync.restart_stall_clock(now)
                frames = []
            else:
                frames = self.sync.poll(now)
        for f in frames:
            if f.k == self.k and not f.resend:
                self._pending = f
        self._lockstep_release()
        if not self._complete() and now - self._published_at >= self.params["resend_period"]:
            # the graph has not answered frame k (servo[k] not in): a subscriber may have missed it, as every
            # subscriber of a new publisher (an activation, a restarted node) does until the endpoints match
            self.resends += 1
            self._emit(self.k, self.k * self.dt, self._outputs)

    def _complete(self) -> bool:
        """Frame k's trigger input (servo[k]) is in: every node upstream of it has computed frame k."""
        p = self._pending
        return p is not None and p.k == self.k and p.ages.get(self.sync.trigger) == 0

    # -- real time ---------------------------------------------------------------------------------------
    def _realtime_loop(self) -> None:
        self.loop_priority = realtime.boost_thread()  # the graph's clock above its process (rig.yaml realtime)
        period = self.dt
        trigger = self.sync.trigger
        while self._running.is_set() and self.held(self.k):  # held at the start
            self._wake.wait(self.params["resend_period"])
            self._wake.clear()
            with self._lock:
                complete = self.sync.has(trigger, self.k)
            if self._running.is_set() and self.held(self.k) and not complete:
                self.resends += 1
                self._emit(self.k, self._outputs_stamp(), self._outputs)
        t0, k0, wall0 = time.monotonic(), self.k, time.time()
        while self._running.is_set():
            if self.held(self.k):
                self._wake.wait(0.1)
                self._wake.clear()
                t0, k0, wall0 = time.monotonic() - period, self.k, time.time() - period
                continue
            deadline = t0 + (self.k + 1 - k0) * period
            delay = deadline - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            woke = time.monotonic()
            self.wakeup.add(woke - deadline)  # timer jitter: the wake-up against the deadline, before any work
            due = k0 + int((woke - t0) / period)
            hold = self.params["hold_frame"]
            if hold >= 0:
                due = min(due, hold)  # the frame it stops at is always published
            while self.k < due and not self.held(self.k) and self._running.is_set():
                with self._lock:
                    frame = self.sync.latest(self.k)
                outputs = self._advance_safely(frame)
                if outputs is None:
                    self._running.clear()
                    return
                self.k += 1
                if due - self.k < self.params["max_catchup_frames"]:
                    self._emit(self.k, wall0 + (self.k - k0) * period, outputs, deliver=False)
                    late = time.monotonic() - (t0 + (self.k - k0) * period)
                    self.lateness.add(late)
                    if late > period:
                        self.frames_late += 1
                    if self.local_bus is not None:  # the frame chain of this process, on this thread
                        self.local_bus.drain()
                else:
                    self.frames_overrun += 1

    def _advance_safely(self, frame: Frame) -> dict[str, Any] | None:
        """advance(), timed; an exception stops simulated time (said on /diagnostics; the rig trips on it)."""
        t0 = time.perf_counter()
        try:
            outputs = self.advance(frame)
        except Exception as exc:
            self.step_errors += 1
            self.error_message = f"frame {frame.k}: {type(exc).__name__}: {exc}: simulated time stopped"
            self.get_logger().error(self.error_message)
            return None
        self.compute_time.add(time.perf_counter() - t0)
        for rec in outputs.values():
            rec.input_age = frame.input_age
        return outputs

    def _outputs_stamp(self) -> float:
        rec = next(iter(self._outputs.values()))
        return float(rec.stamp)

    def extra_diagnostics(self) -> dict[str, Any]:
        out = {
            "frame": self.k,  # the master's frame is the one it published last
            "master_frame": self.k,
            "hold_frame": self.params["hold_frame"],
            "held": self.held(self.k),
            "resends": self.resends,
        }
        if not self.lockstep:
            out.update(
                frames_late=self.frames_late,
                frames_overrun=self.frames_overrun,
                lateness_ms_p50=_ms(self.lateness.percentile(50)),
                lateness_ms_p99=_ms(self.lateness.percentile(99)),
                lateness_ms_max=_ms(self.lateness.max if self.lateness.count else math.nan),
                wakeup_ms_p50=_ms(self.wakeup.percentile(50)),
                wakeup_ms_p99=_ms(self.wakeup.percentile(99)),
                wakeup_ms_max=_ms(self.wakeup.max if self.wakeup.count else math.nan),
                loop_priority=self.loop_priority or "normal",
            )
        return out
