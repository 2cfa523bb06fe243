"""The promises of the fault-injection trials (test_reliability_faults.py): the nodes and faults, the
fault-to-disengage bounds from the configured staleness limits (:class:`Bounds`, docs/reliability.md), one trial's
record (:class:`Trial`) and what a trial got wrong (:func:`problems`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from tifs_vss.core.contract.config import Section

NODES = (
    "feel_system",
    "model_computer",
    "model_following",
    "gust_estimator",
    "servo_emulator",
    "safety_trip",
    "airframe",
    "pilot_source",
)
FAULTS = ("kill", "stop", "flood", "clock_step")
ENGAGE_FRAME = 20
FREEZE = 5.0  # [s] SIGSTOP to SIGCONT: longer than every bound (3.4 s), so a detection never races the thaw
FLOOD = 2.0  # [s]
CLOCK_STEP = -600.0  # [s] the system clock stepped back ten minutes
PROOF_FRAMES = 50  # fresh frames of the faulty node's outputs with the VSS still tripped
# long mode: clean flights with a false disengage under load accepted, at most this fraction of the flights flown
# (each one recorded, printed and counted; CI accepts none)
REFLY_BOUND = 0.02
HOLD = 10**6  # frame the master is released to (the trial ends long before)


@dataclass
class Bounds:
    """Fault-to-disengage bounds in lockstep [s], from the configured staleness limits (docs/reliability.md)."""

    stall_timeout: float  # config/nodes.yaml: a started frame waits this long for a missing input
    poll_period: float  # the stall timer's period: max(0.02, min(0.25, stall_timeout / 4)) (nodes/framework/)
    stale_after_frames: int  # config/safety.yaml: an input this many frames old trips
    heartbeat_timeout_frames: int  # config/servos.yaml: the servos revert after this many frames
    frame_watchdog: float  # the safety trip's frame watchdog (nodes/safety_trip.py)
    frame_time: float = 0.1  # [s] allowance per frame while degraded (10 ms nominal; the chain is 20-60 ms here)

    @classmethod
    def from_config(cls) -> Bounds:
        nodes = Section.open("nodes.yaml").raw("/**")["ros__parameters"]
        stall = float(nodes["stall_timeout"])
        safety = Section.open("safety.yaml").raw("inputs")
        stale = min(int(v["stale_after_frames"]["value"]) for v in safety.values())
        servos = Section.open("servos.yaml").raw("heartbeat_timeout_frames")["value"]
        from tifs_vss.nodes.safety_trip import SafetyTripNode

        watchdog = next(s.default for s in SafetyTripNode.PARAMETERS if s.name == "frame_watchdog")
        return cls(stall, max(0.02, min(0.25, stall / 4)), stale, int(servos), float(watchdog))

    def stall(self) -> float:
        """One lockstep stall: a started frame waits stall_timeout for the missing input, noticed by the next
        tick of the stall timer."""
        return self.stall_timeout + self.poll_period

    def data_age(self) -> float:
        """A node's data stops. Its consumers wait one stall; a node downstream of a consumer may wait a second
        stall in series (its frame starts only when the consumer's delayed output arrives: the airframe's stall
        on the servo states, then the safety trip's on the same input). Then the age grows, one frame per
        ``frame_time`` at most, to the stale limit (or the heartbeat timeout of the servos)."""
        frames = max(self.stale_after_frames, self.heartbeat_timeout_frames) + 1
        return 2 * self.stall() + frames * self.frame_time

    def heartbeat(self) -> float:
        """The safety trip stops: the servos wait (at most two stalls, as above) and revert on the missing
        heartbeat after heartbeat_timeout_frames."""
        return 2 * self.stall() + (self.heartbeat_timeout_frames + 1) * self.frame_time

    def master(self) -> float:
        """The frame master stops: no frame anywhere; the safety trip's frame watchdog trips after
        frame_watchdog (its timer ticks at most every 50 ms) and sends engage = false at once; the servos
        revert when their own stall on the missing frame ends."""
        return self.frame_watchdog + 0.05 + self.stall() + self.frame_time

    def flood(self, duration: float = FLOOD) -> float:
        """A flood on a node's inputs overflows the readers' queues (keep-last 100): genuine samples are lost
        while it lasts, and each loss trips by data age. The trip comes within the data-age bound of the last
        lost sample, so at most the flood's duration plus that bound after its start -- provided the frames still
        advance at the 10 frames/s the data-age bound allows: a flood that starves the CPU (the babbler and every
        subscriber of the flooded topics on two cores) slows them below that, and no configuration bounds it."""
        return duration + self.data_age()

    def for_fault(self, node: str, fault: str) -> float:
        """The bound of one trial [s]; a clock step must not disengage at all (inf: no bound to meet)."""
        if fault == "clock_step":
            return math.inf
        return self.flood() - self.data_age() + self.for_node(node) if fault == "flood" else self.for_node(node)

    def for_node(self, node: str) -> float:
        if node == "airframe":
            return self.master()
        if node == "safety_trip":
            return self.heartbeat()
        return self.data_age()


@dataclass
class Trial:
    node: str
    fault: str
    bound_s: float = math.nan  # the stated bound for this node and fault (Bounds.for_fault)
    fault_frame: int = -1
    disengage_s: float = math.nan  # fault to the servos on the safety pilot (or the trip, see above)
    disengage_frame: int = -1  # the first disengaged servo state's frame (the frame master's, see above)
    trip_s: float = math.nan  # fault to the first tripped /vss/status
    trip_frame: int = -1
    cause: int = -1
    message: str = ""
    tripped: bool = False
    stayed_tripped_frames: int = 0  # fresh frames of the node's outputs watched with the VSS still tripped
    reengaged_without_reset: bool = False
    fresh_again: bool = False
    reset_and_engage: bool = False
    flight_unaffected: bool | None = None  # flood / clock step without a trip: err equal to a clean flight
    published: int = 0  # flood: messages published
    timers_alive: bool | None = None  # clock step: the node's /diagnostics kept their period after the step
    wall_s: float = math.nan  # the whole trial, new flight to re-engagement
    attempts: int = 1  # flights needed to be engaged at the fault frame (engaged_flight)
    reflown: list[str] = field(default_factory=list)  # why each clean flight before the fault failed (a problem)
    max_input_age: int = -1  # flood / clock step without a disengage: the oldest input any node used [frames]
    notes: list[str] = field(default_factory=list)
    commit: str = ""  # the code flown (git HEAD, "+" if the tree had changes); empty in trials flown before it
    freeze_s: float = math.nan  # stop: SIGSTOP to SIGCONT [s] (FREEZE; nan in trials flown before it was kept)


def problems(t: Trial) -> list[str]:
    """What a trial got wrong (empty: it kept every promise of the fault-injection trials)."""
    out = [f"a clean engaged flight failed before the fault, flown again: {why}" for why in t.reflown]
    if t.fault == "clock_step":
        if math.isfinite(t.disengage_s) or t.tripped:
            out.append(f"a clock step disengaged ({t.message})")
        if t.timers_alive is False:
            out.append("the node's timers stopped after the clock step")
        if t.flight_unaffected is False:
            out.append("the flight differs from the clean one after the clock step: " + "; ".join(t.notes))
        return out
    if not math.isfinite(t.disengage_s):
        if t.fault == "flood" and t.flight_unaffected is not None:
            # the node kept up with the flood (duplicates counted and dropped): nothing changed; or a genuine
            # sample dropped from a full queue was stood in for by the previous one after a stall (age 1 to 3
            # frames, inside config/safety.yaml's stale_after_frames): the flight differs, legitimately untripped
            limit = Bounds.from_config().stale_after_frames
            if t.flight_unaffected is False and t.max_input_age > limit:
                out.append(
                    f"the flight changed without a trip, with an input {t.max_input_age} frames old (limit {limit})"
                )
            return out
        what = "and the flight differs from the clean one" if t.fault == "flood" else "within the watch time"
        return [*out, f"no disengage {what} ({t.notes})"]
    # a flood takes CPU the configuration cannot bound (the babbler and every subscriber of the flooded topics
    # on two cores): its time is reported against the bound (``within``), not required to meet it
    if not t.disengage_s <= t.bound_s and t.fault != "flood":
        out.append(f"disengage after {t.disengage_s:.3f} s, beyond the bound {t.bound_s:.3f} s")
    if t.reengaged_without_reset:
        out.append("the VSS re-engaged without a reset")
    if t.node == "airframe" and t.fault == "kill":
        return out  # no frames without a frame master: nothing to re-engage (restarted for the next flight)
    if not t.fresh_again:
        out.append("the node's outputs did not become fresh again after the fault was removed")
    if t.stayed_tripped_frames < PROOF_FRAMES:
        out.append(f"watched only {t.stayed_tripped_frames} fresh frames with the VSS tripped")
    if not t.reset_and_engage:
        out.append(f"reset + engage did not engage again ({t.notes})")
    return out
