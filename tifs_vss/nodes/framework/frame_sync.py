"""The frame synchronizer (:class:`FrameSync`): samples into frames, lockstep or real time (the frame protocol
of docs/architecture.md). Pure Python, no rclpy: tested directly as well as in real nodes."""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .params import CLOCK_MODES, LOCKSTEP, REALTIME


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
