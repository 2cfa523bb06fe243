"""Common machinery of the VSS nodes: lifecycle, parameters, the frame synchronizer, diagnostics.

A node of the graph is a :class:`VssNode` (an rclpy ``LifecycleNode``) that declares its ``INPUTS``,
``OUTPUTS`` and ``PARAMETERS`` in the patch panel's vocabulary (``config/patch_panel.yaml``), builds its core
block in ``configure_block`` and computes a frame in ``step``. The base class declares the parameters with
unit and range (:class:`ParamSpec`; a bad value stops the process with one line, exit status 2), runs the
lifecycle (subscriptions at configure, publishers at activate, :meth:`VssNode.leave_disengaged` on every way
down), turns arriving samples into frames (:class:`FrameSync`, lockstep or real time, the frame protocol of
docs/architecture.md) and publishes health and timing on ``/diagnostics``.

Design notes (an example node, each lifecycle step, the synchronizer's rules): docs/nodes_and_rig.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..core.contract import patch_panel as pp
from ..core.contract import signals
from ..core.contract.config import ConfigError

LOCKSTEP = "lockstep"
REALTIME = "realtime"
CLOCK_MODES = (LOCKSTEP, REALTIME)


# ----------------------------------------------------------------------------------------------------------
# Parameters
# ----------------------------------------------------------------------------------------------------------
class ParameterError(Exception):
    """A parameter value rejected at start-up: one line with the node, parameter, value and allowed range."""

    exit_status = 2


@dataclass(frozen=True)
class ParamSpec:
    """One ROS parameter of a node: default, unit, range or choices, and what it means.

    The type is the default's type (float, int, bool or str). ``low``/``high`` bound numbers (inclusive),
    ``choices`` bound strings. ``dynamic`` parameters may change while the node runs; all others are
    read-only after start-up, because a frame rate or a config file that changes mid-run has no meaning.
    """

    name: str
    default: float | int | bool | str
    unit: str = ""
    description: str = ""
    low: float | int | None = None
    high: float | int | None = None
    choices: tuple[str, ...] = ()
    dynamic: bool = False

    @property
    def kind(self) -> type:
        return type(self.default)

    def expected(self) -> str:
        """The allowed values, for messages: ``a value in [1, 1000] Hz``."""
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        if self.choices:
            return f"one of {list(self.choices)}"
        if self.low is not None or self.high is not None:
            lo = "-inf" if self.low is None else f"{self.low:g}"
            hi = "inf" if self.high is None else f"{self.high:g}"
            what = "an integer" if self.kind is int else "a value"
            return f"{what} in [{lo}, {hi}]{unit}"
        return {float: "a number", int: "an integer", bool: "true or false", str: "a string"}[self.kind] + unit

    def check(self, value: Any) -> str | None:
        """None if ``value`` is acceptable, else the reason."""
        kind = self.kind
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is bool:
            ok = isinstance(value, bool)
        elif kind is int:
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif kind is float:
            ok = isinstance(value, float) and math.isfinite(value)
        else:
            ok = isinstance(value, str)
        if not ok:
            return self.expected()
        if self.choices and value not in self.choices:
            return self.expected()
        if kind in (int, float):
            if (self.low is not None and value < self.low) or (self.high is not None and value > self.high):
                return self.expected()
        return None

    def descriptor(self):
        from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

        unit = f" [{self.unit}]" if self.unit else ""
        constraints = f"{self.expected()}"
        d = ParameterDescriptor(
            name=self.name,
            description=f"{self.description}{unit}",
            additional_constraints=constraints,
            read_only=not self.dynamic,
        )
        if self.kind is float and (self.low is not None or self.high is not None):
            d.floating_point_range = [
                FloatingPointRange(
                    from_value=float(-1e308 if self.low is None else self.low),
                    to_value=float(1e308 if self.high is None else self.high),
                    step=0.0,
                )
            ]
        if self.kind is int and (self.low is not None or self.high is not None):
            d.integer_range = [
                IntegerRange(
                    from_value=int(-(2**62) if self.low is None else self.low),
                    to_value=int(2**62 if self.high is None else self.high),
                    step=0,
                )
            ]
        return d


COMMON_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "clock_mode",
        LOCKSTEP,
        description="lockstep: compute frame k when all its inputs are in (sim time); realtime: wall clock",
        choices=CLOCK_MODES,
    ),
    ParamSpec("frame_rate", 100.0, "Hz", "VSS frame rate 1/dt (Section VIII: the data system's 100/s)", 1.0, 1000.0),
    ParamSpec("scenario", "elevator_step", description="scenario name in config/scenarios/ (model, condition, seed)"),
    ParamSpec(
        "stall_timeout",
        1.0,
        "s",
        "lockstep: wall time a started frame waits for a missing input before that input is declared lost",
        0.05,
        600.0,
    ),
    ParamSpec("diagnostics_period", 1.0, "s", "period of the /diagnostics report", 0.05, 60.0),
    ParamSpec(
        "executor",
        "events",
        description="rclpy executor: events (rclpy.experimental.EventsExecutor, about 3x less latency per hop "
        "here) or single (SingleThreadedExecutor)",
        choices=("single", "events"),
    ),
    ParamSpec("stale_warn_frames", 3, "frames", "input age that turns this node's diagnostics to WARN", 1, 100000),
    ParamSpec(
        "realtime_queue_depth",
        1,
        "samples",
        "real time: reader queue of each input (keep-last); a node that falls behind works off at most this "
        "many frames, then takes the newest, never a backlog of old frames (lockstep keeps the patch panel's "
        "depth: every frame counts; so do the links, see VssNode.EVERY_FRAME)",
        1,
        100,
    ),
    ParamSpec(
        "trigger_timeout_frames",
        10,
        "frames",
        "real time: a trigger this far behind the frame master's tifs is waited for no longer (a dead source; "
        "a merely late one is the safety trip's business, by data age)",
        1,
        100000,
    ),
)


# ----------------------------------------------------------------------------------------------------------
# The frame synchronizer (pure Python: no rclpy, so it is tested directly as well as in real nodes)
# ----------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Input:
    """One input of a node, by patch-panel prefix (``"tifs"``, ``"servo"``, ...).

    ``previous``: the k-1 feedback of docs/architecture.md. ``trigger``: in real time its arrival computes
    the frame (exactly one input of a node is the trigger; choose the one its source publishes last, as
    nodes publish in the order of their OUTPUTS). ``optional``: may be switched off by
    configuration (e.g. the model's gust input when the patch panel connects it to nothing). ``stall_timeouts``:
    in lockstep, how many stall timeouts a started frame waits for this input before it is lost; 2 for an input
    whose source waits out a stall of its own on the same frame's data first (the engage-enable heartbeat: the
    safety trip decides frame k, a dump or a trip included, only after its stall, and a servo stepping on
    without that decision would disengage frames later, or never if the frames have stopped).
    """

    prefix: str
    previous: bool = False
    trigger: bool = False
    optional: bool = False
    stall_timeouts: int = 1

    @property
    def offset(self) -> int:
        return 1 if self.previous else 0


class RingStats:
    """The last ``n`` values of a quantity, for p50/p99/max without unbounded memory."""

    def __init__(self, n: int = 2048):
        self._buf = np.full(n, np.nan)
        self._i = 0
        self.count = 0
        self.max = -math.inf

    def add(self, x: float) -> None:
        self._buf[self._i] = x
        self._i = (self._i + 1) % self._buf.size
        self.count += 1
        if x > self.max:
            self.max = x

    def values(self) -> np.ndarray:
        return self._buf[: min(self.count, self._buf.size)] if self.count < self._buf.size else self._buf.copy()

    def percentile(self, q: float) -> float:
        v = self.values()
        return float(np.percentile(v, q)) if v.size else math.nan


@dataclass
class InputStats:
    """Counters of one input, as reported on /diagnostics."""

    received: int = 0
    duplicates: int = 0  # a frame already received on this input
    out_of_order: int = 0  # older than the newest received frame (and not a duplicate)
    missing: int = 0  # frames skipped in the received sequence (net of late fills)
    late: int = 0  # frames computed with a sample older than the frame needed / arrived after use
    ahead: int = 0  # lockstep: samples more than FrameSync.window frames beyond the pending frame, dropped
    lost: int = 0  # lockstep: times this input was declared lost after a stall
    rejected: int = 0  # messages refused at intake (convert.received: Inf, bad stamp or counter, size, frame id)
    rejected_reason: str = ""  # the last one's reason
    last_frame: int = -1
    age: int = 0  # frames, at the last computed frame (0: fresh)
    age_max: int = 0
    latency: RingStats = field(default_factory=RingStats)  # receive time - stamp [s], real time only


@dataclass(frozen=True)
class Frame:
    """A frame ready to compute: its number, stamp and one record per input.

    ``ages[prefix]`` is how many frames older than needed the input's sample is (0 fresh; -1 never received,
    the initial record stands in). ``input_age``: what the outputs carry in their ``input_age`` field (the
    largest age here or upstream in the frame, :meth:`FrameSync.input_age`). ``resend``: the trigger repeated a
    computed frame; re-publish its outputs.
    """

    k: int
    stamp: float
    inputs: dict[str, Any]
    ages: dict[str, int]
    resend: bool = False
    input_age: int = 0

    @property
    def stale(self) -> dict[str, int]:
        return {p: a for p, a in self.ages.items() if a != 0}


class FrameSync:
    """Turns samples arriving on a node's inputs into the frames it computes, in either clock mode.

    :param inputs: the node's inputs (one of them the trigger).
    :param mode: ``"lockstep"`` or ``"realtime"``.
    :param stall_timeout: lockstep only: wall time [s] a started frame waits before a missing input is lost.
    :param initial: record per input used before that input's first sample (the k-1 feedback of the first
        frame, or a lost input never heard from). Records must have ``frame`` and ``stamp``.
    """

    def __init__(
        self,
        inputs: Sequence[Input],
        mode: str,
        stall_timeout: float = 1.0,
        initial: Mapping[str, Any] | None = None,
        history: int = 16,
        clock: str | None = None,
        trigger_timeout: int = 3,
        rejoin_rate: float | None = None,
        upstream_ages: bool = True,
    ):
        if mode not in CLOCK_MODES:
            raise ValueError(f"clock mode {mode!r}: expected one of {CLOCK_MODES}")
        triggers = [i.prefix for i in inputs if i.trigger]
        if len(triggers) != 1:
            raise ValueError(f"exactly one trigger input expected, got {triggers}")
        self.inputs = {i.prefix: i for i in inputs}
        self.trigger = triggers[0]
        self.mode = mode
        self.stall_timeout = float(stall_timeout)
        self.initial = dict(initial or {})
        self.history = history
        self.window = 1000  # lockstep: frames beyond the pending one an input may be buffered (10 s at 100 Hz)
        self.resync_frames = 10  # lockstep: a node this far behind a stream of a current input jumps to it
        # lockstep: the fastest the graph can fly without this node [frames/s], for rejoining beyond the window
        self.rejoin_rate = rejoin_rate
        # real time: when the trigger falls more than trigger_timeout frames behind the clock input (the frame
        # master's tifs), the frame is computed on the clock with the trigger's latest sample -- a dead trigger
        # source must not silence this node (the safety trip must still trip, the servos still revert)
        self.clock = clock if clock in self.inputs and clock != self.trigger else None
        self.trigger_timeout = int(trigger_timeout)
        self.clock_frames = 0
        self._on_clock = False
        self.stats: dict[str, InputStats] = {p: InputStats() for p in self.inputs}
        self.upstream_ages = upstream_ages  # False: the outputs are the next frame's (the frame master)
        self.reset()

    def reset(self) -> None:
        """Forget every sample and start again at the next trigger (counters are kept; what describes one flight,
        the last frame seen and the ages, starts again: a new flight's frame 0 is not out of order, and its
        ``age_frames_max`` is its own)."""
        for st in getattr(self, "stats", {}).values():
            st.last_frame, st.age, st.age_max = -1, 0, 0
        self._buf: dict[str, dict[int, Any]] = {p: {} for p in self.inputs}
        self._recent: dict[str, deque] = {p: deque(maxlen=self.history) for p in self.inputs}
        self._newest: dict[str, Any] = {}
        self._lost: set[str] = set()
        self._ahead: dict[str, tuple[int, int]] = {}  # lockstep: last frame beyond the window, and its run
        self._behind: dict[str, tuple[int, int]] = {}  # lockstep: last frame behind the pending one, and its run
        self.next_k: int | None = None
        self.first_k: int | None = None
        self.last_k: int | None = None
        self.frames = 0
        self.skipped = 0  # real time: trigger frames that never arrived
        self.stalls = 0
        self.warmup = 0  # real time: trigger frames before every input had been heard from
        self.resyncs = 0  # lockstep: jumps ahead to the graph's frames after falling behind (see _resync)
        self.frames_jumped = 0
        self._started_at: float | None = None  # wall time the pending frame received its first input
        self._stalled_k: int | None = None  # the last frame a stall lost inputs of
        self.last_compute_wall = math.nan
        self.last_arrival_wall = math.nan  # wall time the last computed frame began (its first current input)

    # -- intake --------------------------------------------------------------------------------------------
    def _intake(self, prefix: str, record: Any) -> bool:
        """Count one sample; False if it is a duplicate."""
        if prefix not in self.inputs:
            raise KeyError(f"not an input of this node: {prefix!r}")
        k = int(record.frame)
        st = self.stats[prefix]
        st.received += 1
        recent = self._recent[prefix]
        if k in recent:
            st.duplicates += 1
            return False
        if st.last_frame >= 0 and k < st.last_frame:
            st.out_of_order += 1
            st.missing = max(0, st.missing - 1)
        elif st.last_frame >= 0 and k > st.last_frame + 1:
            st.missing += k - st.last_frame - 1
        recent.append(k)
        st.last_frame = max(st.last_frame, k)
        newest = self._newest.get(prefix)
        if newest is None or k >= int(newest.frame):
            self._newest[prefix] = record
        return True

    def offer(self, prefix: str, record: Any, now: float | None = None) -> list[Frame]:
        """Take one sample; return the frames now ready (lockstep may release several, real time one)."""
        now = time.monotonic() if now is None else now
        k = int(record.frame)
        if not self._intake(prefix, record):
            if prefix == self.trigger and self.last_k is not None and k <= self.last_k:
                return [self._resend(k)]
            if prefix == self.trigger and self.mode == REALTIME:
                return self._offer_realtime(prefix, k, record, now)  # a resend of a frame not computed yet
            return []
        if self.mode == LOCKSTEP:
            return self._offer_lockstep(prefix, k, record, now)
        return self._offer_realtime(prefix, k, record, now)

    def store(self, prefix: str, record: Any) -> None:
        """Count and keep a sample without computing anything (the real-time frame master reads them)."""
        if self._intake(prefix, record):
            hist = self._buf[prefix]
            hist[int(record.frame)] = record
            if len(hist) > self.history:
                for f in sorted(hist)[: len(hist) - self.history]:
                    del hist[f]

    def latest(self, k: int) -> Frame:
        """Frame k from the latest samples not newer than it needs (the real-time frame master)."""
        return self._compute_realtime(k, math.nan, time.monotonic())[0]

    def has(self, prefix: str, k: int) -> bool:
        return k in self._buf[prefix]

    def _resend(self, k: int) -> Frame:
        return Frame(k, math.nan, {}, {}, resend=True)

    # -- lockstep ------------------------------------------------------------------------------------------
    def _offer_lockstep(self, prefix: str, k: int, record: Any, now: float) -> list[Frame]:
        spec = self.inputs[prefix]
        if self.next_k is None:
            self._buf[prefix][k] = record
            if prefix != self.trigger:
                return []
            self.next_k = self.first_k = k
        else:
            if prefix in self._lost and self.next_k - 1 <= k + spec.offset <= self.next_k:
                # a lost input delivering for the frame just computed or the pending one is back: wait for it
                # again (one that is still catching up, or ahead after a gap, stays lost until it is in step)
                self._lost.discard(prefix)
            if k + spec.offset < self.next_k:
                # arrived after its frame was computed (a lost input coming back, or a stray). But a run of
                # resync_frames consecutive trigger frames back there, while this node has computed nothing for
                # two stall timeouts (a stall would have released its frame), is the graph, and the frame it
                # waits for a wrong counter's (a stray later frame before frame 0 of a new run): it rejoins the
                # graph back there
                run = self._run_of(self._behind, prefix, k)
                idle = self.idle_time(now)
                if prefix != self.trigger or run < self.resync_frames or idle < 2 * self.stall_timeout:
                    self.stats[prefix].late += 1
                    return []
                self._rejoin_back(k)
                return []  # at the graph's next frame: this one's other inputs came (and went) as late ones
            if k + spec.offset > self.next_k + self.window:
                # far beyond any frame this node can be waiting for (a babbling or corrupt source): bounded buffers.
                # But a run of resync_frames consecutive frames of a current input out there, no further ahead than
                # the graph can have flown while this node computed nothing (rejoin_rate frames per second of its
                # idle time), is the graph's present: this node was frozen for longer than the window (10 s at
                # 100 Hz). It rejoins there (as _resync, below), or it could never compute a frame again.
                run = self._run_of(self._ahead, prefix, k)
                flown = self.rejoin_rate is not None and k - self.next_k <= self.rejoin_rate * self.idle_time(now)
                if spec.previous or run < self.resync_frames or not flown:
                    self.stats[prefix].ahead += 1
                    return []
                self._buf[prefix][k] = record
                self._resync(k, now)
                return self._release(now)
        self._buf[prefix][k] = record
        if not spec.previous and k - self.next_k > self.resync_frames and k - 1 in self._buf[prefix]:
            self._resync(k, now)
        if self._started_at is None and self._has_current(self.next_k):
            self._started_at = now
        return self._release(now)

    def _resync(self, k: int, now: float) -> None:
        """Jump to frame k: this node has fallen behind a stream of one of its current inputs.

        After a fault the graph flies on without the inputs it declared lost, and a node that comes back (a
        thawed or restarted node, or one whose own inputs were lost while it was frozen) is then behind the
        frame master by as many frames as the fault lasted. Computing each of those frames with stale inputs
        would keep it behind for good (the frame master no longer waits for it); instead it drops them
        (``frames_jumped``) and takes up the graph's current frame, so that its outputs are fresh again and the
        others wait for it again. Two consecutive frames are required, so one corrupt frame counter cannot make
        a node jump."""
        self.resyncs += 1
        self.frames_jumped += k - self.next_k
        self.next_k = self.first_k = k  # k-1 feedbacks of frame k are not waited for, as on a first frame
        if self._started_at is None:  # a frame already waiting keeps its stall clock: jumps must not hold it off
            self._started_at = now
        for p, buf in self._buf.items():
            need = self._need(p, k)
            for f in sorted(f for f in buf if f < need)[:-1]:  # the newest older sample stays, as a fallback
                del buf[f]

    @staticmethod
    def _run_of(runs: dict[str, tuple[int, int]], prefix: str, k: int) -> int:
        """Consecutive frames of ``prefix`` ending at k, kept in ``runs`` (the rejoin rules of _offer_lockstep)."""
        last, run = runs.get(prefix, (None, 0))
        run = run + 1 if last == k - 1 else 1
        runs[prefix] = (k, run)
        return run

    def _rejoin_back(self, k: int) -> None:
        """Jump back to frame k + 1 (see _offer_lockstep): every sample after k is the wrong counter's, dropped."""
        self.resyncs += 1
        self.next_k = self.first_k = k + 1
        self._started_at = None
        self._lost.clear()
        self._ahead.clear()
        for p, buf in self._buf.items():
            for f in [f for f in buf if f > k]:
                del buf[f]
            newest = self._newest.get(p)
            if newest is not None and int(newest.frame) > k:
                del self._newest[p]
        for st in self.stats.values():
            st.last_frame = min(st.last_frame, k)

    def start_frame(self, k: int, now: float | None = None) -> None:
        """Mark frame k as begun without a current input (the frame master publishing frame k)."""
        now = time.monotonic() if now is None else now
        if self.next_k is None:
            self.next_k = self.first_k = k
        if k == self.next_k and self._started_at is None:
            self._started_at = now

    def _has_current(self, k: int) -> bool:
        """Frame k has begun: a current input holds a sample of frame k or later. A later one counts too, so a
        frame whose every current sample was lost (dropped from a full queue while this node was frozen) still
        starts the stall clock instead of waiting for ever."""
        return any(f >= k for p, s in self.inputs.items() if not s.previous for f in self._buf[p])

    def _need(self, prefix: str, k: int) -> int:
        return k - self.inputs[prefix].offset

    def _available(self, prefix: str, k: int) -> bool:
        need = self._need(prefix, k)
        if need in self._buf[prefix]:
            return True
        # the k-1 feedback of the first frame this node computes: the initial record stands in
        return self.inputs[prefix].previous and self.first_k is not None and need < self.first_k

    def _release(self, now: float) -> list[Frame]:
        out = []
        while self.next_k is not None:
            k = self.next_k
            missing = [p for p in self.inputs if not self._available(p, k)]
            if any(p not in self._lost for p in missing):
                break
            if missing and self._started_at is None:
                break  # only lost inputs are missing, but nothing of frame k has begun: wait for it
            out.append(self._compute(k, now))
        return out

    def _latest_until(self, prefix: str, need: int) -> Any | None:
        """The newest sample of an input whose frame is not after ``need``."""
        frames = [f for f in self._buf[prefix] if f <= need]
        if frames:
            return self._buf[prefix][max(frames)]
        newest = self._newest.get(prefix)
        return newest if newest is not None and int(newest.frame) <= need else None

    def _fallback(self, prefix: str, need: int) -> tuple[Any, int]:
        """The sample standing in for a missing one, and its age in frames (-1: never received)."""
        rec = self._latest_until(prefix, need)
        if rec is not None:
            return rec, need - int(rec.frame)
        if prefix not in self.initial:
            raise KeyError(f"no sample and no initial record for input {prefix!r}")
        rec = self.initial[prefix]  # may be None: "no such input yet", as a core block takes it
        spec = self.inputs[prefix]
        first = self.first_k if self.first_k is not None else need + 1
        return rec, (0 if spec.previous and need < first else -1)

    def _compute(self, k: int, now: float) -> Frame:
        inputs, ages = {}, {}
        for p in self.inputs:
            need = self._need(p, k)
            st = self.stats[p]
            if need in self._buf[p]:
                rec, age = self._buf[p][need], 0
                self._lost.discard(p)
            else:
                rec, age = self._fallback(p, need)
                if p in self._lost:
                    st.late += 1
            inputs[p], ages[p] = rec, age
            st.age = age if age >= 0 else k - (self.first_k or k) + 1
            st.age_max = max(st.age_max, st.age)
        stamp = self._frame_stamp(k, inputs, ages)
        input_age = self.input_age(k, inputs, ages)
        # keep what the next frames can still need, and the newest sample older than that (the fallback of a
        # frame whose own sample never comes, when later ones are already here)
        for p in self.inputs:
            need_next = self._need(p, k + 1)
            buf = self._buf[p]
            older = sorted(f for f in buf if f < need_next)
            for f in older[:-1]:
                del buf[f]
        self.next_k = k + 1
        self.last_k = k
        self.frames += 1
        self.last_arrival_wall = now if self._started_at is None else self._started_at
        self._started_at = now if self._has_current(k + 1) else None
        self.last_compute_wall = now
        return Frame(k, stamp, inputs, ages, input_age=input_age)

    def input_age(self, k: int, inputs: Mapping[str, Any], ages: Mapping[str, int]) -> int:
        """The ``input_age`` of this frame's outputs: the largest age of an input here (one never received: the
        frames since this node's first) or the ``input_age`` a current input carries from upstream. A k-1
        feedback adds only its own age: every loop of the graph runs through one, so an age cannot circulate.
        The frame master's outputs are of the next frame, so its inputs all count as feedbacks."""
        first = self.first_k if self.first_k is not None else k
        worst = 0
        for p, a in ages.items():
            worst = max(worst, a if a >= 0 else k - first + 1)
            rec = inputs.get(p)
            if rec is not None and self.upstream_ages and not self.inputs[p].previous:
                worst = max(worst, int(getattr(rec, "input_age", 0)))
        return worst

    def _frame_stamp(self, k: int, inputs: dict[str, Any], ages: dict[str, int]) -> float:
        """The stamp of frame k: the trigger's, else any fresh input of frame k (all carry t_k)."""
        order = [self.trigger] + [p for p in self.inputs if p != self.trigger]
        for p in order:
            if ages.get(p) == 0 and not self.inputs[p].previous:
                return float(inputs[p].stamp)
        return math.nan

    def poll(self, now: float | None = None) -> list[Frame]:
        """Lockstep stall handling, from a wall-clock timer: lose inputs a started frame waits for too long.

        A current input not yet heard from in this flight is never lost: no sample of it exists to stand in, only
        the initial record, and a frame computed from that is no frame of this flight (the first frame after a
        restart, while the new endpoints are still matching, failed or started the flight wrong this way). The
        node waits for it; the frame master re-sends its frame until the graph has it, and if the source is dead
        this node's own silence ages its outputs downstream, which trips. A k-1 feedback may be lost as before (a
        missed one is never sent again, and its wait would close the loop)."""
        now = time.monotonic() if now is None else now
        if self.mode != LOCKSTEP or self.next_k is None or self._started_at is None:
            return []
        waited = now - self._started_at
        if waited < self.stall_timeout:
            return self._release(now) if self._lost else []
        k = self.next_k
        missing = [
            p
            for p, spec in self.inputs.items()
            if not self._available(p, k)
            and p not in self._lost
            and self._heard(p)
            and waited >= spec.stall_timeouts * self.stall_timeout
        ]
        if missing:
            if self._stalled_k != k:  # one stall of frame k, however many timeouts its inputs wait
                self._stalled_k = k
                self.stalls += 1
            for p in missing:
                self._lost.add(p)
                self.stats[p].lost += 1
        return self._release(now)

    def _heard(self, prefix: str) -> bool:
        """The input delivered a sample in this flight, or is a k-1 feedback (see poll)."""
        return prefix in self._newest or self.inputs[prefix].previous

    def restart_stall_clock(self, now: float | None = None) -> None:
        """A started frame's wait begins again now (the frame master held at its frame waits for nothing)."""
        if self._started_at is not None:
            self._started_at = time.monotonic() if now is None else now

    @property
    def lost(self) -> frozenset[str]:
        return frozenset(self._lost)

    def idle_time(self, now: float | None = None) -> float:
        """Wall time since the last computed frame [s] (inf before the first)."""
        now = time.monotonic() if now is None else now
        return math.inf if math.isnan(self.last_compute_wall) else now - self.last_compute_wall

    def frame_idle_time(self, now: float | None = None) -> float:
        """Wall time since the newest frame reached this node [s] (inf before the first): since the pending
        frame began, else since the last computed one began. A frame computed on a stall counts from its
        arrival, not from the stall's end, so frames that stop mid-frame are seen as stopped from then."""
        now = time.monotonic() if now is None else now
        began = self._started_at if self._started_at is not None else self.last_arrival_wall
        return math.inf if began is None or math.isnan(began) else now - began

    def waiting_for(self) -> list[str]:
        """Lockstep: the inputs the pending frame still lacks (for diagnostics)."""
        if self.next_k is None:
            return [self.trigger]
        return [p for p in self.inputs if not self._available(p, self.next_k)]

    # -- real time -----------------------------------------------------------------------------------------
    def _offer_realtime(self, prefix: str, k: int, record: Any, now: float) -> list[Frame]:
        hist = self._buf[prefix]
        hist[k] = record
        if len(hist) > self.history:
            for f in sorted(hist)[: len(hist) - self.history]:
                del hist[f]
        if prefix != self.trigger:
            if prefix == self.clock and self.last_k is not None and k > self.last_k:
                if self._on_clock or k - self.last_k > self.trigger_timeout:
                    self._on_clock = True  # until the trigger comes back
                    self.clock_frames += 1
                    return self._compute_realtime(k, float(record.stamp), now)
            return []
        if self.last_k is not None:
            if k <= self.last_k:
                return []  # out of order: counted already, never computed twice
            self.skipped += k - self.last_k - 1
        elif any(p not in self._newest for p, s in self.inputs.items() if not s.previous):
            self.warmup += 1  # real time starts once every input of the frame has been heard from
            return []
        self._on_clock = False
        return self._compute_realtime(k, float(record.stamp), now)

    def _compute_realtime(self, k: int, stamp: float, now: float) -> list[Frame]:
        if self.first_k is None:
            self.first_k = k
        inputs, ages = {}, {}
        for p in self.inputs:
            need = self._need(p, k)
            if need in self._buf[p]:
                rec, age = self._buf[p][need], 0
            else:
                rec, age = self._fallback(p, need)
            st = self.stats[p]
            if age != 0:
                st.late += 1
            inputs[p], ages[p] = rec, age
            st.age = age if age >= 0 else k - self.first_k + 1
            st.age_max = max(st.age_max, st.age)
        self.last_k = k
        self.next_k = k + 1
        self.frames += 1
        self.last_compute_wall = self.last_arrival_wall = now
        return [Frame(k, stamp, inputs, ages, input_age=self.input_age(k, inputs, ages))]


# ----------------------------------------------------------------------------------------------------------
# QoS and topics from the patch panel
# ----------------------------------------------------------------------------------------------------------
def qos_profile(name: str, panel: pp.PatchPanel | None = None):
    """The rclpy QoSProfile of a patch-panel profile name (``frame``, ``status``, ``heartbeat``)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    panel = panel or pp.default()
    spec = panel.qos[name]
    return QoSProfile(
        reliability={"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT}[
            spec.get("reliability", "reliable")
        ],
        durability={"volatile": DurabilityPolicy.VOLATILE, "transient_local": DurabilityPolicy.TRANSIENT_LOCAL}[
            spec.get("durability", "volatile")
        ],
        history={"keep_last": HistoryPolicy.KEEP_LAST, "keep_all": HistoryPolicy.KEEP_ALL}[
            spec.get("history", "keep_last")
        ],
        depth=int(spec.get("depth", 10)),
    )


def topic_qos(prefix: str, panel: pp.PatchPanel | None = None):
    panel = panel or pp.default()
    return qos_profile(panel.topics[prefix].qos, panel)


def message_type(prefix: str, panel: pp.PatchPanel | None = None):
    from ..io import convert

    panel = panel or pp.default()
    return convert.message_class(panel.topics[prefix].type)


def record_type(prefix: str, panel: pp.PatchPanel | None = None) -> type:
    panel = panel or pp.default()
    return signals.RECORDS[panel.topics[prefix].type]


def plain(value: Any) -> Any:
    """numpy scalars to Python scalars, so a record converts to a message (rosidl checks exact types)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value.item()
    return value


def plain_record(record: Any) -> Any:
    """Make every field of a record (recursively) a plain Python value, in place; returns the record."""
    for f in dataclasses.fields(record):
        v = getattr(record, f.name)
        if dataclasses.is_dataclass(v):
            plain_record(v)
        elif isinstance(v, (np.generic, np.ndarray)):
            setattr(record, f.name, plain(v))
    return record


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
            import traceback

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
            upstream_ages=not isinstance(self, FrameMasterNode),
        )
        from ..io import convert, wire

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
        if not isinstance(self, FrameMasterNode) and not all(t in bus.topics for t in current):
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
        from ..io import convert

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
        from ..io import convert, wire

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

    from ..io import convert

    try:
        return deserialize_message(data, cls)
    except Exception as exc:  # rclpy raises its own error types for bytes that are no message of the type
        raise convert.InputRejectedError(f"{len(data)} bytes that are no {cls.__name__} message ({exc})") from None


def _ms(x: float) -> float | str:
    return "nan" if not math.isfinite(x) else round(1e3 * x, 3)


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
        from . import realtime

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


# ----------------------------------------------------------------------------------------------------------
# main(): init, construct, spin; --help; clean exit on SIGINT/SIGTERM
# ----------------------------------------------------------------------------------------------------------
def usage(cls: type[VssNode]) -> str:
    """The --help text of a node: what it does, its topics and its parameters with unit and range."""
    panel = pp.default()
    lines = [
        f"usage: ros2 run tifs_vss {cls.NAME} [--help] [--ros-args -p name:=value --params-file FILE -r from:=to]",
        "",
        f"{cls.NAME}: {cls.DESCRIPTION}",
        "A lifecycle (managed) node: configure and activate it through its lifecycle services",
        f"(/{cls.NAME}/change_state), as `tifs rig` does.",
        "",
        "inputs:",
    ]
    for i in cls.INPUTS:
        t = panel.topics[i.prefix]
        tags = ", ".join(
            x for x, on in (("frame k-1", i.previous), ("trigger", i.trigger), ("optional", i.optional)) if on
        )
        lines.append(f"  {t.topic:28s} tifs_msgs/{t.type:16s} {i.prefix}{f' ({tags})' if tags else ''}")
    lines.append("outputs:")
    for prefix in cls.OUTPUTS:
        t = panel.topics[prefix]
        lines.append(f"  {t.topic:28s} tifs_msgs/{t.type:16s} {prefix} (QoS {t.qos})")
    lines.append(f"  {'/diagnostics':28s} diagnostic_msgs/DiagnosticArray")
    lines.append("parameters:")
    for spec in cls.all_parameters():
        unit = f" [{spec.unit}]" if spec.unit else ""
        lines.append(f"  {spec.name} = {spec.default!r}{unit}: {spec.description}; {spec.expected()}")
    return "\n".join(lines)


def edit_distance(a: str, b: str) -> int:
    """Levenshtein distance, for 'did you mean'."""
    prev = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        cur = [i]
        for j, cb in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (ca != cb)))
        prev = cur
    return prev[-1]


def _params_files(argv: Sequence[str]) -> list[str]:
    """The ``--params-file`` arguments of a ROS command line (named in a parameter error)."""
    return [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--params-file"]


def _bad_arguments(argv: Sequence[str], exc: Exception) -> str:
    """Why ROS could not parse the command line: the params file's YAML error with its line, else rcl's text."""
    import yaml

    for path in _params_files(argv):
        try:
            with open(path) as f:
                text = f.read()
            yaml.safe_load(text)
        except OSError as err:
            return f"{path}: {err.strerror}, expected a readable ROS parameter file"
        except yaml.YAMLError as err:
            mark = getattr(err, "context_mark", None) or getattr(err, "problem_mark", None)  # where it began
            if mark is None:
                return f"{path}: {err}, expected well-formed YAML"
            line = text.splitlines()[mark.line].strip() if mark.line < len(text.splitlines()) else ""
            problem = getattr(err, "problem", None) or "not YAML"
            return (
                f"{path}: line {mark.line + 1}: {line!r}: {problem}, expected well-formed YAML (a ROS parameter file)"
            )
    return f"{' '.join(str(exc).split())[:300]}, expected well-formed ROS arguments and parameter files"


def _cannot_start(name: str, exc: Exception) -> str:
    """One line for a node that ROS refused to create, with the DDS-security settings when they are the cause."""
    text = " ".join(str(exc).split())
    if os.environ.get("ROS_SECURITY_ENABLE", "").lower() == "true":
        strategy = os.environ.get("ROS_SECURITY_STRATEGY", "Permissive")
        keystore = os.environ.get("ROS_SECURITY_KEYSTORE", "")
        text += (
            f" [DDS security requested: ROS_SECURITY_ENABLE=true, ROS_SECURITY_STRATEGY={strategy}, "
            f"ROS_SECURITY_KEYSTORE={keystore!r}; see docs/reliability.md, DDS security]"
        )
    return f"{name}: cannot start: {text}"


def run_node(cls: type[VssNode], argv: Sequence[str] | None = None, executor_factory=None) -> int:
    """The ``main()`` of every node: --help, init, construct, spin; exits 0 on SIGINT/SIGTERM."""
    return run_nodes([(cls, None)], argv, executor_factory, prog=cls.NAME, help_text=lambda: usage(cls))


def run_nodes(
    nodes: Sequence[tuple[type[VssNode], str | None]],
    argv: Sequence[str] | None = None,
    executor_factory=None,
    *,
    prog: str,
    help_text: Callable[[], str],
    compose: Callable[[list[VssNode]], Any] | None = None,
) -> int:
    """The ``main()`` of a node process: --help, init, construct every node (class, name or None for its
    own), add them all to one executor, spin; on SIGINT/SIGTERM every node shuts down through its lifecycle
    and the process exits 0. One node is ``ros2 run tifs_vss <node>``; several are a composed process
    (:mod:`tifs_vss.nodes.container`), whose ``compose`` hook connects them before any is configured."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from rclpy.utilities import remove_ros_args

    from . import realtime

    argv = list(sys.argv if argv is None else argv)
    parser = argparse.ArgumentParser(prog=prog, add_help=False)
    parser.add_argument("--help", "-h", action="store_true")
    try:
        known, _ = parser.parse_known_args(remove_ros_args(argv)[1:])
    except Exception as exc:  # RCLInvalidROSArgsError: a params file or remapping that does not parse
        print(f"{prog}: config error: {_bad_arguments(argv, exc)}", file=sys.stderr)
        return ConfigError.exit_status
    if known.help:
        print(help_text())
        return 0
    realtime.setup_process(prog)  # memory locked, when the rig asks for it (before any thread starts)
    # Our own handlers: a signal stops the spin loop, then the node shuts down through its lifecycle
    # (leaving the VSS disengaged and saying so on the wire) before the context goes away.
    stop = threading.Event()

    def on_signal(signum, _frame):
        stop.set()

    from rclpy._rclpy_pybind11 import RCLError

    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as exc:  # e.g. ROS_SECURITY_STRATEGY=Enforce without the node's enclave in the keystore
        print(_cannot_start(prog, exc), file=sys.stderr)
        return ConfigError.exit_status
    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    made: list[VssNode] = []
    try:
        for cls, name in nodes:
            try:
                made.append(cls(name) if name else cls())
            except ParameterError as exc:
                files = _params_files(argv)
                print(str(exc) + (f" (from {', '.join(files)})" if files else ""), file=sys.stderr)
                return ParameterError.exit_status
            except ConfigError as exc:
                print(f"{name or cls.NAME}: config error: {exc}", file=sys.stderr)
                return ConfigError.exit_status
            except RCLError as exc:  # the middleware refused the participant (security requested but unavailable)
                print(_cannot_start(name or cls.NAME, exc), file=sys.stderr)
                return ConfigError.exit_status
        if compose is not None:
            compose(made)
        if executor_factory is None and all(n.params.get("executor") == "events" for n in made):
            from rclpy.experimental import EventsExecutor

            executor_factory = EventsExecutor
        executor = (executor_factory or SingleThreadedExecutor)()
        for node in made:
            executor.add_node(node)
        try:
            while not stop.is_set() and rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        for node in reversed(made):  # the frame master (brought up last) first: no frame starts as the others leave
            if node.state_label in ("finalized",):
                continue
            try:
                node.trigger_shutdown()
            except Exception as exc:  # never leave without saying why
                print(f"{node.get_name()}: shutdown: {exc}", file=sys.stderr)
        # let the last messages (the disengaged status) leave before the context goes
        end = time.monotonic() + 0.2
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.02)
        executor.shutdown(timeout_sec=1.0)
        return 0
    finally:
        for node in made:
            node.destroy_node()
        rclpy.try_shutdown()
        for s, h in old.items():
            signal.signal(s, h)
