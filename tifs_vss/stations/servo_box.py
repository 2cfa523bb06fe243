"""`tifs servo-box`: the servo emulation as a process of its own on the servo host, talking over Zenoh only.

The box steps the graph's own servo block (:class:`tifs_vss.core.blocks.servo.ServoEmulator`, Table 4.1, from
the same factory, through :func:`tifs_vss.core.sim.batch.servo_emulator_step`) once per ``servo/enable`` of
frame k and sends ``servo/state`` of frame k back. Without the VSS link it steps on its own clock with no
engage-enable, so the block's own heartbeat logic hands the surfaces to the safety pilot. Order of effects and
fail-safe times: docs/zenoh.md, Design notes.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..core.blocks import servo
from ..core.sim import batch

DEFAULT_LISTEN = "tcp/127.0.0.1:7447"
INPUTS = ("cmd", "safety_pilot", "flight_condition")
ATTACHMENT_NAMES = (*INPUTS, "enable")  # the frames named by servo/enable's attachment
_HISTORY = 16  # frames of each input kept to pair inputs of the same frame


@dataclass
class BoxStats:
    frames_driven: int = 0
    frames_free: int = 0
    resent: int = 0
    stale_frames: int = 0  # a frame older than one already stepped
    unpaired_inputs: int = 0  # an input of the stepped frame had not arrived; an older one stood in
    free_runs: int = 0
    reverts: list = field(default_factory=list)  # one dict per hand-over to the safety pilot


class ServoBox:
    """The box's logic: VSS inputs in, one :class:`ServoEmulator` step per frame, ServoStates out.

    ``publish(record)`` sends a ServoStates; ``event(name, **values)`` reports. The box steps by itself at
    ``dt`` [s] when the VSS link is lost (:meth:`set_link`), or when no frame has come for ``silence`` [s]
    from a VSS in real time, or for ``lockstep_silence`` [s] from a VSS in lockstep (whose frames may be slow
    while it is alive: its own stall handling then sends frames without an engage-enable). :meth:`run` is
    the box's thread.
    """

    def __init__(
        self,
        emulator: servo.ServoEmulator,
        *,
        dt: float,
        silence: float,
        lockstep_silence: float,
        publish: Callable[[Any], None],
        event: Callable[..., None] = lambda name, **values: None,
    ):
        if not 0 < dt < silence <= lockstep_silence:
            raise ValueError(
                f"dt {dt} s, silences {silence}, {lockstep_silence} s: expected 0 < dt < silence <= lockstep"
            )
        self.emulator = emulator
        self.dt, self.silence, self.lockstep_silence = dt, silence, lockstep_silence
        self.pair_wait = 4 * dt  # how long a frame waits for the inputs its trigger names
        self.publish, self.event = publish, event
        self.stats = BoxStats()
        self._inputs: dict[str, dict[int, Any]] = {p: {} for p in INPUTS}
        self._newest: dict[str, Any] = dict.fromkeys(INPUTS)
        self._triggers: deque = deque()
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self.started = False
        self.last_k: int | None = None  # last frame stepped
        self.last_vss_frame = math.nan  # monotonic time of the last frame from the VSS
        self.vss_clock = "realtime"  # what the VSS's heartbeat says (realtime unless told otherwise)
        self.link_lost_at: float | None = None  # monotonic time the watchdog reported the VSS lost
        self.link_delay = 0.0  # the watchdog's own scheduling delay in that report [s]
        self.last_heartbeat = math.nan  # monotonic time of the VSS's last fresh heartbeat, when lost
        self._reason = ""
        self.free_running = False
        self._last_out: tuple[int, Any] | None = None
        self.engaged = False
        self._free_delay = 0.0  # the box's own scheduling delay over the present free run [s]
        self._free_frames_before = 0

    # -- intake (Zenoh threads) --------------------------------------------------------------------------
    def offer(self, prefix: str, record: Any) -> None:
        """A cmd, safety_pilot or flight_condition record."""
        with self._cond:
            hist = self._inputs[prefix]
            hist[int(record.frame)] = record
            if len(hist) > _HISTORY:
                del hist[min(hist)]
            newest = self._newest[prefix]
            if newest is None or record.frame >= newest.frame:
                self._newest[prefix] = record

    def trigger(self, enable: Any, wanted: dict[str, int | None] | None = None) -> None:
        """The engage-enable of frame k: step frame k with the input frames ``wanted`` (the VSS's attachment,
        :func:`tifs_vss.io.zenoh_link.frames_attachment`, ``"enable": null`` for a missing heartbeat; None:
        the inputs of frame k and the engage-enable as received)."""
        with self._cond:
            self._triggers.append((enable, wanted, time.monotonic()))
            self._cond.notify()

    def set_link(self, up: bool, detection: Any = None) -> None:
        """The link's state from the watchdog (``detection``: a :class:`~tifs_vss.io.zenoh_link.Detection`)."""
        with self._cond:
            self.link_lost_at = None if up else time.monotonic()
            self.link_delay = 0.0 if up or detection is None else detection.own_delay
            self.last_heartbeat = math.nan if up or detection is None else detection.last_heartbeat
            self._cond.notify()

    def set_vss_clock(self, clock: str) -> None:
        if clock in ("lockstep", "realtime"):
            self.vss_clock = clock

    # -- the box's thread --------------------------------------------------------------------------------
    def stop(self) -> None:
        self._stop.set()
        with self._cond:
            self._cond.notify()

    def _wanted(self, enable: Any, wanted: dict | None) -> dict[str, int | None]:
        if wanted is not None:
            return {p: wanted[p] for p in INPUTS}
        return dict.fromkeys(INPUTS, int(enable.frame))

    def _ready(self, trigger: tuple, now: float) -> bool:
        """Every input frame the trigger names has arrived, or the pairing wait is over."""
        enable, wanted, received = trigger
        w = self._wanted(enable, wanted)
        return all(f is None or f in self._inputs[p] for p, f in w.items()) or now - received >= self.pair_wait

    def free_deadline(self) -> tuple[float, str]:
        """When the box starts stepping by itself, and why (NaN: not while nothing came from a VSS)."""
        if math.isnan(self.last_vss_frame):
            return math.nan, ""
        quiet = self.silence if self.vss_clock == "realtime" else self.lockstep_silence
        deadline, reason = self.last_vss_frame + quiet, "silence"
        if self.link_lost_at is not None and self.link_lost_at < deadline:
            deadline, reason = max(self.link_lost_at, self.last_vss_frame), "vss link lost"
        return deadline, reason

    def run(self) -> None:
        next_free = first_due = math.nan
        link_delay = 0.0
        while not self._stop.is_set():
            with self._cond:
                now = time.monotonic()
                reason = ""
                if self._triggers:
                    head = self._triggers[0]
                    if not self._ready(head, now):
                        self._cond.wait(max(1e-4, head[2] + self.pair_wait - now))
                        continue
                    wait = 0.0
                elif self.free_running:
                    if self._link_back(now):
                        continue
                    wait = next_free - now
                else:
                    deadline, reason = self.free_deadline()
                    wait = 0.1 if math.isnan(deadline) else deadline - now
                    if math.isnan(deadline):  # no VSS yet: the surfaces stay where the safety pilot holds them
                        self._cond.wait(wait)
                        continue
                if wait > 0:
                    self._cond.wait(wait)
                    continue
                trigger = self._triggers.popleft() if self._triggers else None
            now = time.monotonic()
            if trigger is not None:
                self._driven(*trigger)
                next_free = math.nan
                continue
            if not self.free_running:
                self.free_running = True
                self.stats.free_runs += 1
                next_free, _ = self.free_deadline()  # when this first free frame was due
                first_due = next_free
                link_delay = self.link_delay if reason == "vss link lost" else 0.0
                self._reason = reason
                self._free_frames_before = self.stats.frames_free
                self.event(
                    "free_running", reason=reason, since_last_frame_s=now - self.last_vss_frame, frame=self.last_k
                )
            # own delay: behind the nominal schedule of this free run (scheduling and starved computing alike)
            i = self.stats.frames_free - self._free_frames_before
            self._free_delay = link_delay + max(0.0, now - (first_due + i * self.dt))
            self._free(now)
            next_free += self.dt
            if next_free < time.monotonic() - self.dt:  # far behind (stalled): do not burst
                next_free = time.monotonic() + self.dt

    def _link_back(self, now: float) -> bool:
        """End a free run for a lost link when the link is back before the hand-over and the VSS's own silence
        rule has not run out (a lockstep VSS may be slow while alive): the box waits for the VSS's next frame
        again, its block still counting the frames it stepped without an engage-enable. After the hand-over
        the box runs on, so that the surfaces finish their travel to the safety pilot's positions.
        Called with the lock held."""
        if self._reason != "vss link lost" or self.link_lost_at is not None or not self.engaged:
            return False
        deadline, _ = self.free_deadline()
        if not deadline > now:
            return False
        self.free_running = False
        frames = self.stats.frames_free - self._free_frames_before
        self.event("waiting", reason="vss link back", free_frames=frames, frame=self.last_k)
        return True

    def _inputs_for(self, enable: Any, wanted: dict | None) -> dict[str, Any]:
        out = {}
        with self._cond:
            for p, f in self._wanted(enable, wanted).items():
                if f is None:
                    out[p] = None  # the VSS had none either
                    continue
                rec = self._inputs[p].get(f)
                if rec is None:
                    older = [g for g in self._inputs[p] if g <= f]
                    rec = self._inputs[p][max(older)] if older else None
                    self.stats.unpaired_inputs += 1
                out[p] = rec
        return out

    def _driven(self, enable: Any, wanted: dict | None, received: float) -> None:
        k = int(enable.frame)
        if self.free_running:
            self.free_running = False
            self.event("driven", frame=k, free_frames=self.stats.frames_free - self._free_frames_before)
        elif self.last_k is not None and k <= self.last_k:
            if self._last_out is not None and self._last_out[0] == k:
                self.stats.resent += 1
                self.publish(self._last_out[1])
            else:
                self.stats.stale_frames += 1
            return
        self.last_vss_frame = received
        fresh = wanted is None or wanted.get("enable") is not None
        self._step(k, enable if fresh else None, self._inputs_for(enable, wanted))
        self.stats.frames_driven += 1

    def _free(self, now: float) -> None:
        k = 0 if self.last_k is None else self.last_k + 1
        with self._cond:
            ins = dict(self._newest)
        was = self.engaged
        self._step(k, None, ins)
        self.stats.frames_free += 1
        if was and not self.engaged:
            link = self._reason == "vss link lost" and math.isfinite(self.last_heartbeat)
            # the VSS's last sign of life: its last heartbeat when the link was lost, else its last frame
            since = now - (self.last_heartbeat if link else self.last_vss_frame)
            revert = {
                "reason": self._reason,
                "since_last_s": since,
                "since_last_frame_s": now - self.last_vss_frame,
                "free_frames": self.stats.frames_free - self._free_frames_before,
                "own_delay_s": self._free_delay,
                "frame": k,
                "vss_clock": self.vss_clock,  # which silence applied
            }
            self.stats.reverts.append(revert)
            self.event("reverted", **revert)

    def _step(self, k: int, enable: Any, ins: dict[str, Any]) -> None:
        """One frame of the block, through the batch simulator's own step 7 (what the servo_emulator node calls)."""
        sp = ins["safety_pilot"]
        if not self.started:
            self.emulator.reset(sp)  # the surfaces start at the safety pilot's positions (the trim)
            self.started = True
        out = batch.servo_emulator_step(self.emulator, self.dt, k, ins["cmd"], enable, sp, ins["flight_condition"])
        engaged = bool(out.vss_engaged)
        if engaged != self.engaged:
            self.event("engaged" if engaged else "disengaged", frame=k, free_running=self.free_running)
        self.engaged = engaged
        self.last_k = k
        self._last_out = (k, out)
        self.publish(out)
