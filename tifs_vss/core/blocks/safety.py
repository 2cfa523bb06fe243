"""The VSS safety trip: engage, trip and reset as an explicit state machine (report Sections IV.3.1, VIII, IX).

States DISENGAGED, ENGAGE_PENDING, ENGAGED and TRIPPED (``State``); a trip or a dump latches with its cause and
clears only through reset. Each ``step`` (docs/architecture.md step 6) returns VssStatus and the EngageEnable
heartbeat, so a dump or a limit exceedance disengages the servos within one frame (Section VIII). Arrays over
``batch_shape``; SI. Its checks: :mod:`.safety_checks`; its configuration: :mod:`.safety_config`.
Design notes (transitions, engage conditions, order of effects): docs/servo_feel_safety.md.
"""

from __future__ import annotations

import copy
import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..contract import patch_panel, signals
from ..contract.config import ConfigError
from ..contract.signals import EngageEnable, VssStatus
from ..contract.values import record_value
from ..physics.aircraft import load_aircraft
from .safety_checks import (
    CAUSE_DUMP,
    CAUSE_LINK_LOST,
    CAUSE_NODE_LOST,
    CAUSE_NON_FINITE,
    CAUSE_NONE,
    CAUSE_STALE,
    NAN_ALLOWED,
    VSS_CHANNELS,
    Frame,
    build_checks,
)
from .safety_config import SafetyConfig, load_config
from .servo import HYDRAULIC_CHANNELS, ServoConfig
from .servo import load_config as load_servo_config


class State(enum.IntEnum):
    """Safety-trip states. The first three are VssStatus.STATE_*; ENGAGE_PENDING is internal."""

    DISENGAGED = VssStatus.STATE_DISENGAGED
    ENGAGED = VssStatus.STATE_ENGAGED
    TRIPPED = VssStatus.STATE_TRIPPED
    ENGAGE_PENDING = 3


_DISENGAGED, _ENGAGED, _TRIPPED, _PENDING = (int(s) for s in State)  # plain ints: enum lookups are slow per frame
PENDING_MESSAGE = "engage pending from frame"  # VssStatus.message of a pending engage (published DISENGAGED)


def pending_engage_frame(status: Any) -> Any:
    """The frame an engage request pending in ``status`` (a VssStatus record) is for, -1 if none; per member
    for an ensemble. The request is internal to the safety trip; its status says it in ``message``."""
    if isinstance(status.message, str):
        return _pending_frame(status.message)
    message = np.asarray(status.message, dtype=object)
    if not message.ndim:
        return _pending_frame(str(message.item()))
    return np.frompyfunc(lambda m: _pending_frame(str(m)), 1, 1)(message).astype(np.int64)


def _pending_frame(message: str) -> int:
    if not message.startswith(PENDING_MESSAGE):
        return -1
    head = message[len(PENDING_MESSAGE) :].split(":", 1)[0].strip()
    return int(head) if head.isdigit() else -1


@dataclass
class TripRecord:
    """A latched trip, as VssStatus reports it."""

    cause: int
    signal: str
    value: float
    limit: float
    frame: int
    stamp: float
    message: str


# ---------------------------------------------------------------------------------------------------------
# The block
# ---------------------------------------------------------------------------------------------------------
def _fmt(value: float, unit: str) -> str:
    if not math.isfinite(value):
        return f"{value}"
    if unit == "rad":
        return f"{value:.4g} rad ({math.degrees(value):.3g} deg)"
    if unit == "rad/s":
        return f"{value:.4g} rad/s ({math.degrees(value):.3g} deg/s)"
    return f"{value:.4g} {unit}".rstrip()


class SafetyTrip:
    """The safety-trip block (docs/architecture.md step 6). See docs/servo_feel_safety.md for states and order.

    ``config``: a SafetyConfig or a path (default ``config/safety.yaml``); ``servo_config`` for travel and
    hinge-moment limits (default ``config/servos.yaml``); ``aircraft``: the TIFS AircraftModel for the
    weight and wing area of the C_L estimate (default ``config/tifs.yaml``); ``batch_shape``: ensemble.

    Public state after each step: ``state`` (State per member), ``ready``, ``not_ready_reason``,
    ``violations`` (every (signal, cause) violated this frame), ``trip_log`` (every trip, in order).
    """

    def __init__(
        self,
        config: SafetyConfig | str | Path | None = None,
        *,
        servo_config: ServoConfig | str | Path | None = None,
        aircraft: Any = None,
        batch_shape: tuple[int, ...] = (),
    ):
        self.panel = patch_panel.default()
        self.config = config if isinstance(config, SafetyConfig) else load_config(config or "safety.yaml")
        self.servo_config = (
            servo_config if isinstance(servo_config, ServoConfig) else load_servo_config(servo_config or "servos.yaml")
        )
        self.batch_shape = tuple(batch_shape)
        self._aircraft = aircraft
        self.checks = build_checks(
            self.config, self.servo_config, panel=self.panel, weight_and_area=self._weight_and_area, rate=self._rate
        )
        for c in self.checks:
            for sig in c.uses:
                prefix = sig.split(".", 1)[0]
                if prefix not in self.config.inputs:
                    raise ConfigError(
                        self.config.file, "inputs", prefix, f"an inputs entry for {prefix!r} (used by {c.name})"
                    )
        self._used = tuple(dict.fromkeys(sig for c in self.checks for sig in c.uses if sig not in NAN_ALLOWED))
        self._persistence = np.array([c.persistence for c in self.checks], dtype=np.int64)
        self._engaged_only = np.array([c.when_engaged_only for c in self.checks], dtype=bool)
        self._check_prefixes = [tuple(dict.fromkeys(sig.split(".", 1)[0] for sig in c.uses)) for c in self.checks]
        self._prefixes = tuple(dict.fromkeys([*self.config.inputs, *(p for ps in self._check_prefixes for p in ps)]))
        self._present_cache: dict[tuple, tuple] = {}
        self.names: list[str] = [""]
        self._index: dict[str, int] = {"": 0}
        self.initialize()

    def _name(self, name: str) -> int:
        i = self._index.get(name)
        if i is None:
            i = self._index[name] = len(self.names)
            self.names.append(name)
        return i

    # -- checks ------------------------------------------------------------------------------------------
    def _weight_and_area(self) -> tuple[float, float]:
        ac = self._aircraft
        if ac is None:
            ac = self._aircraft = load_aircraft("tifs.yaml")
        return float(ac.weight), float(ac.wing_area)

    def _rate(self, name: str, f: Frame):
        """Backward difference of a signal over the time since its last sample (a gap widens the interval)."""
        v = f.get(name)
        prev = self._previous.get(name)
        self._next_previous[name] = (self.t, v)
        if prev is None or not self.t > prev[0]:
            return np.zeros(self.batch_shape)
        return (v - prev[1]) / (self.t - prev[0])

    # -- state -------------------------------------------------------------------------------------------
    def initialize(self) -> None:
        """Power-up: DISENGAGED, nothing latched, no input seen, heartbeat sequence at zero.

        This block's ``reset(station)`` is the ResetTrip service of Section VIII, so the power-up that other
        blocks call ``reset()`` is named ``initialize`` here.
        """
        shape = self.batch_shape
        self.state = np.full(shape, _DISENGAGED, dtype=np.int64)
        self.sequence = 0
        self.frame: int | None = None
        self.t: float | None = None
        self.pending_at = np.zeros(shape, dtype=np.int64)
        self.engaged_frame = np.full(shape, -1, dtype=np.int64)
        self._dump_pending = np.zeros(shape, dtype=bool)
        self._dump_station = ""
        self.status: VssStatus | None = None  # the last frame's
        self.trip_cause = np.zeros(shape, dtype=np.uint8)
        self.trip_index = np.zeros(shape, dtype=np.int64)
        self.trip_value = np.full(shape, np.nan)
        self.trip_limit = np.full(shape, np.nan)
        self.trip_frame = np.zeros(shape, dtype=np.int64)
        self.trip_stamp = np.full(shape, np.nan)
        self.trip_message = np.full(shape, "", dtype=object)
        self.trip_log: list[TripRecord] = []
        self._counters = np.zeros((len(self.checks), *shape), dtype=np.int64)
        self._last_seen: dict[str, int | None] = dict.fromkeys(self.config.inputs)
        self._previous: dict[str, tuple[float, Any]] = {}  # signal -> (time, value) of its last sample
        self._next_previous: dict[str, tuple[float, Any]] = {}
        self.ready = np.zeros(shape, dtype=bool)
        self.violation_present = np.zeros(shape, dtype=bool)
        self.violation_reason = np.full(shape, "", dtype=object)
        self.not_ready_reason = np.full(shape, "no frame yet", dtype=object)
        self.violations: list[tuple[str, int]] = []

    def _members(self, members) -> np.ndarray:
        mask = np.zeros(self.batch_shape, dtype=bool)
        mask[() if members is None else members] = True
        return mask

    # -- requests (between frames) -----------------------------------------------------------------------
    def request_engage(self, at_frame: int = 0, station: str = "rig", *, members=None) -> tuple[bool, str]:
        """Engage.srv: engage at the first frame >= ``at_frame`` (0: the next frame) where ready."""
        if station not in self.config.engage_stations:
            return False, f"station {station!r} may not engage (allowed: {', '.join(self.config.engage_stations)})"
        m = self._members(members)
        if np.any(m & (self.state == _TRIPPED)):
            return False, "trip latched: reset it first"
        if np.all(self.state[m] == _ENGAGED):
            return False, "already engaged"
        target = max(int(at_frame), 0 if self.frame is None else self.frame + 1)
        sel = m & ((self.state == _DISENGAGED) | (self.state == _PENDING))
        self.state = np.where(sel, _PENDING, self.state)
        self.pending_at = np.where(sel, target, self.pending_at)
        return True, f"engage pending at frame {target}"

    def dump(self, station: str = "test_engineer", *, members=None) -> tuple[bool, str]:
        """Disengage.srv, the dump button: accepted from any station, latched like a trip, acts next frame."""
        m = self._members(members)
        new = m & (self.state != _TRIPPED)  # a trip already latched keeps its first cause
        self._dump_pending |= new
        self._dump_station = station or "unknown station"
        self.state = np.where(m, _TRIPPED, self.state)
        if not np.any(new):
            return True, f"dump from {self._dump_station}: already disengaged by a latched trip"
        return True, f"dump from {self._dump_station}: disengage, latched until reset"

    @property
    def pending_dump_station(self) -> str | None:
        """The station of a dump accepted that no frame has processed yet, else None."""
        if not np.any(self._dump_pending):
            return None
        return self._dump_station or "unknown station"

    def reset(self, station: str, *, members=None) -> tuple[bool, str]:
        """ResetTrip.srv: clear a latched trip if no trip condition is present now. Never re-engages."""
        if station not in self.config.reset_stations:
            return False, f"station {station!r} may not reset (allowed: {', '.join(self.config.reset_stations)})"
        tripped = self._members(members) & (self.state == _TRIPPED)
        if not np.any(tripped):
            return False, "no trip latched"
        if np.any(tripped & self._dump_pending):
            return False, "dump not yet processed (reset after the next frame)"
        blocked = tripped & self.violation_present
        if np.any(blocked):
            return False, f"cause still present: {np.ravel(self.violation_reason[blocked])[0]}"
        self.state = np.where(tripped, _DISENGAGED, self.state)
        return True, "trip reset; engaging again takes a new engage request"

    # -- one frame ---------------------------------------------------------------------------------------
    def step(
        self,
        frame: int,
        t: float,
        *,
        cmd=None,
        tifs=None,
        air=None,
        err=None,
        servo=None,
        others: Mapping[str, Any] | None = None,
        input_ages: Mapping[str, int] | None = None,
        nodes_active: Mapping[str, bool] | None = None,
    ) -> tuple[Any, Any]:
        """One frame (docs/architecture.md step 6): ``cmd[k]``, ``tifs[k]``, ``air[k]``, ``err[k]``,
        ``servo[k-1]`` (None where missing), ``others`` by patch-panel prefix, ``input_ages`` in frames by
        prefix (from the node; default: from the records' frame counters), ``nodes_active`` by node name
        (None: no node supervision). Returns ``(VssStatus, EngageEnable)`` of frame ``frame``."""
        shape = self.batch_shape
        self.frame, self.t = int(frame), float(t)
        records = {"cmd": cmd, "tifs": tifs, "air": air, "err": err, "servo": servo, **(others or {})}
        f = Frame(records, shape)
        self._next_previous = {}
        self.violations = []
        # per member: the first failing condition of this frame (name index, cause, value, limit, text)
        fail = _Failures(shape)
        engaged = self.state == _ENGAGED
        not_fresh = self._check_input_ages(records, input_ages, fail)  # 2. input ages
        not_fresh = self._check_upstream_ages(records, fail, not_fresh)  # 2b. carried in the records
        self._check_nodes(nodes_active, fail)
        present = self._check_finite(f, records, fail)  # 3a.
        self._check_servo_link(servo, engaged, fail)
        self._evaluate_checks(f, present, engaged, fail)  # 3b.
        self._previous.update(self._next_previous)
        self.violation_present = fail.index > 0
        self.violation_reason = fail.text.copy()
        reason = self._not_ready_reason(f, records, fail, not_fresh)
        state, ready, waiting, timeout = self._advance(fail, reason)  # 4. state machine
        # 5. outputs
        self.sequence += 1
        status = self._status(state, ready, reason, waiting, timeout)
        enable = EngageEnable(
            frame=self.frame, stamp=self.t, engage=record_value(state == _ENGAGED), sequence=self.sequence
        )
        self.status = status
        return status, enable

    def _check_input_ages(self, records: Mapping[str, Any], input_ages: Mapping[str, int] | None, fail) -> str:
        """Each monitored input's age in frames, from the node or from the records' frame counters: stale at
        its ``stale_after_frames``. Returns the first not-fresh input's text ("" if every input is fresh)."""
        not_fresh = ""
        for prefix, spec in self.config.inputs.items():
            rec = records.get(prefix)
            if rec is not None:
                rf = int(np.max(np.asarray(rec.frame)))
                last = self._last_seen[prefix]
                self._last_seen[prefix] = rf if last is None else max(last, rf)
            if input_ages is not None and prefix in input_ages:
                age = int(input_ages[prefix])
            else:
                last = self._last_seen[prefix]
                age = 10**9 if last is None else self.frame - last - spec.lag_frames
            if age >= spec.stale_after_frames:
                text = f"{prefix} stale: {'never received' if age >= 10**9 else f'{age} frames old'}"
                fail.add(True, self._name(prefix), CAUSE_STALE, float(age), float(spec.stale_after_frames), text)
                self.violations.append((prefix, CAUSE_STALE))
            elif age > 0 and not not_fresh:
                not_fresh = f"{prefix} not fresh ({age} frames old)"
        return not_fresh

    def _check_upstream_ages(self, records: Mapping[str, Any], fail, not_fresh: str) -> str:
        """The ages of every other node's inputs, carried in the records (``input_age``)."""
        limit = self.config.upstream_stale_after_frames
        for prefix, rec in records.items():
            upstream = None if rec is None else getattr(rec, "input_age", None)
            if upstream is None:
                continue
            old = np.asarray(upstream) >= limit
            if np.any(old):
                a = int(np.max(upstream))
                text = f"{prefix} computed from an input {a} frames old"
                fail.add(old, self._name(f"{prefix}.input_age"), CAUSE_STALE, upstream, float(limit), text)
                self.violations.append((f"{prefix}.input_age", CAUSE_STALE))
            elif np.any(np.asarray(upstream) > 0) and not not_fresh:
                not_fresh = f"{prefix} computed from an input {int(np.max(upstream))} frames old"
        return not_fresh

    def _check_nodes(self, nodes_active: Mapping[str, bool] | None, fail) -> None:
        if nodes_active is not None:
            lost = [n for n in self.config.required_nodes if not nodes_active.get(n, False)]
            if lost:
                text = f"node not active: {', '.join(lost)}"
                fail.add(True, self._name("nodes"), CAUSE_NODE_LOST, np.nan, np.nan, text)
                self.violations.append(("nodes", CAUSE_NODE_LOST))

    def _check_finite(self, f: Frame, records: Mapping[str, Any], fail) -> np.ndarray:
        """Non-finite values of every signal a check reads. Returns, per check, whether all its records are here."""
        key = tuple(records.get(p) is not None for p in self._prefixes)
        cached = self._present_cache.get(key)
        if cached is None:
            have = {p for p, k in zip(self._prefixes, key, strict=True) if k}
            cached = self._present_cache[key] = (
                [s for s in self._used if s.split(".", 1)[0] in have],
                np.array([all(p in have for p in ps) for ps in self._check_prefixes], dtype=bool),
            )
        present_used, present = cached
        if present_used:
            vals = _stack([f.get(s) for s in present_used], self.batch_shape)
            bad = ~np.isfinite(vals)
            if bad.any():
                for j in np.flatnonzero(bad.reshape(len(present_used), -1).any(axis=1)):
                    s = present_used[j]
                    fail.add(bad[j], self._name(s), CAUSE_NON_FINITE, vals[j], np.nan, f"{s} is not finite")
                    self.violations.append((s, CAUSE_NON_FINITE))
        return present

    def _check_servo_link(self, servo, engaged: np.ndarray, fail) -> None:
        """The servos must obey the heartbeat from the frame of engagement on."""
        if servo is not None and self.config.builtin["servo_link"]["enabled"]:
            sf = int(np.max(np.asarray(servo.frame)))
            lost = engaged & (sf >= self.engaged_frame) & ~np.asarray(servo.vss_engaged, dtype=bool)
            if np.any(lost):
                text = "servos not engaged while the VSS is engaged (heartbeat lost)"
                fail.add(lost, self._name("servo.vss_engaged"), CAUSE_LINK_LOST, 0.0, 1.0, text)
                self.violations.append(("servo.vss_engaged", CAUSE_LINK_LOST))

    def _evaluate_checks(self, f: Frame, present: np.ndarray, engaged: np.ndarray, fail) -> None:
        """The checks, vectorized: a violation held for its persistence fails the member."""
        n = len(self.checks)
        if not n:
            return
        shape = self.batch_shape
        nan3 = (np.nan, -np.inf, np.inf)
        with np.errstate(invalid="ignore", divide="ignore"):
            res = [c.evaluate(f) if ok else nan3 for c, ok in zip(self.checks, present, strict=True)]
            value = _stack([r[0] for r in res], shape)
            lo = _stack([r[1] for r in res], shape)
            hi = _stack([r[2] for r in res], shape)
            tol = 1e-9 * np.maximum(1.0, np.abs(np.where(np.isfinite(hi), hi, 0.0)))
            below, above = value < lo - tol, value > hi + tol
        armed = engaged & (self.frame - self.engaged_frame >= self.config.following_error["arm_delay_frames"])
        viol = (below | above) & np.isfinite(value)
        viol &= np.where(_expand(self._engaged_only, value.ndim), armed, True)
        self._counters = np.where(viol, self._counters + 1, 0)
        hit = self._counters >= _expand(self._persistence, value.ndim)
        if hit.any():
            limit = np.where(below, lo, hi)
            for i in np.flatnonzero(hit.reshape(n, -1).any(axis=1)):
                c = self.checks[i]
                sel = hit[i]
                v0 = float(np.asarray(value[i])[np.asarray(sel)].ravel()[0])
                l0 = float(np.asarray(limit[i])[np.asarray(sel)].ravel()[0])
                text = f"{c.name} = {_fmt(v0, c.unit)} beyond {_fmt(l0, c.unit)} [{c.description}]"
                fail.add(sel, self._name(c.name), c.cause, value[i], limit[i], text)
                self.violations.append((c.name, c.cause))

    def _not_ready_reason(self, f: Frame, records: Mapping[str, Any], fail, not_fresh: str) -> np.ndarray:
        """Readiness: no violation, every input fresh, the engage conditions. "" where ready."""
        shape = self.batch_shape
        reason = fail.text.copy()
        if not_fresh:
            reason[reason == ""] = not_fresh
        if not np.all(self.state == _ENGAGED):  # an engaged member's readiness is its single run's (no conditions)
            for text, mask in self._engage_conditions(f, records):
                if not shape:
                    if bool(mask) and reason[()] == "":
                        reason[()] = text
                        break
                else:
                    reason[np.broadcast_to(mask, shape) & (self.state != _ENGAGED) & (reason == "")] = text
        return reason

    def _advance(self, fail, reason: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The state machine: a dump or a failure while engaged trips and latches; a pending engage goes
        ENGAGED when ready, or back to DISENGAGED at its timeout. Returns (state, ready, still pending, timeout)."""
        state = self.state.copy()
        dump = self._dump_pending
        if np.any(dump):
            fail.force(dump, self._name("dump"), CAUSE_DUMP, f"dump from {self._dump_station}")
        trip = dump | ((state == _ENGAGED) & (fail.index > 0))
        if np.any(trip):
            self._latch(trip, fail)
        state = np.where(trip, _TRIPPED, state)
        self._dump_pending = np.zeros(self.batch_shape, dtype=bool)
        ready = (state != _TRIPPED) & (reason == "")
        pending = state == _PENDING
        go = pending & (self.frame >= self.pending_at) & ready
        state = np.where(go, _ENGAGED, state)
        self.engaged_frame = np.where(go, self.frame, self.engaged_frame)
        self._counters = np.where(go, 0, self._counters)
        timeout = pending & ~go & (self.frame > self.pending_at + self.config.engage_timeout_frames)
        state = np.where(timeout, _DISENGAGED, state)
        self.state, self.ready, self.not_ready_reason = state, ready, reason
        return state, ready, pending & ~go & ~timeout, timeout

    def disengaged_outputs(self, cause: int, signal: str, message: str) -> tuple[Any, Any]:
        """``(VssStatus, EngageEnable)`` for when no frame will come (the frame master stopped, the node leaves).

        Both are of the frame after the last one: the last status, tripped with ``cause``, ``signal`` and
        ``message`` if it said ENGAGED (a latched trip stays as it was), the engage light and readiness off; the
        heartbeat says engage = false with the next sequence, so the servos revert (Section VIII). One run's
        block (no ensemble)."""
        k = 0 if self.frame is None else self.frame + 1
        status = copy.deepcopy(self.status) if self.status is not None else VssStatus()
        was_engaged = status.state == VssStatus.STATE_ENGAGED
        status.frame = k
        status.engage_light = False
        status.ready_to_engage = False
        status.disengage_warning = was_engaged or status.disengage_warning
        if was_engaged:
            status.state = VssStatus.STATE_TRIPPED
            status.trip_latched = True
            status.cause = cause
            status.signal = signal
            status.trip_frame = k
            status.message = message
        self.sequence += 1
        enable = EngageEnable(frame=k, stamp=status.stamp, engage=False, sequence=self.sequence)
        return status, enable

    def _engage_conditions(self, f: Frame, records) -> list[tuple[str, np.ndarray]]:
        servo, cmd = records.get("servo"), records.get("cmd")
        if servo is None:
            return [("no servo states", np.True_)]
        out = [("servo heartbeat not fresh", ~np.asarray(servo.heartbeat_fresh, dtype=bool))]
        frac = self.config.hinge_moment_fraction
        for ch in HYDRAULIC_CHANNELS:
            hm = np.abs(f.get(f"servo.{ch}.hinge_moment"))
            lim = self.servo_config.hydraulic[ch].hinge_moment_limit
            out.append((f"{ch} hinge moment above {frac:.0%} of its limit", ~(hm <= frac * lim)))
        for ch in signals.SERVO_CHANNELS:
            out.append((f"{ch} servo failure", f.get(f"servo.{ch}.failure") != 0))
        if cmd is None:
            return [*out, ("no surface commands", np.True_)]
        for ch in VSS_CHANNELS:
            tol = self.config.throttle_mismatch if ch == "throttle" else self.config.command_mismatch
            gap = np.abs(f.get(f"cmd.{ch}") - f.get(f"servo.{ch}.position"))
            out.append((f"{ch} command more than {math.degrees(tol):.3g} deg from the surface", gap > tol))
        return out

    def _latch(self, trip: np.ndarray, fail: _Failures) -> None:
        self.trip_cause = np.where(trip, fail.cause, self.trip_cause)
        self.trip_index = np.where(trip, fail.index, self.trip_index)
        self.trip_value = np.where(trip, fail.value, self.trip_value)
        self.trip_limit = np.where(trip, fail.limit, self.trip_limit)
        self.trip_frame = np.where(trip, self.frame, self.trip_frame)
        self.trip_stamp = np.where(trip, self.t, self.trip_stamp)
        for idx in zip(*np.nonzero(trip), strict=True) if self.batch_shape else [()]:
            message = f"TRIP frame {self.frame}: {fail.text[idx]}"
            self.trip_message[idx] = message
            self.trip_log.append(
                TripRecord(
                    int(fail.cause[idx]),
                    self.names[int(fail.index[idx])],
                    float(fail.value[idx]),
                    float(fail.limit[idx]),
                    self.frame,
                    self.t,
                    message,
                )
            )

    def _status(self, state, ready, reason, pending, timeout):
        tripped = state == _TRIPPED
        shape = self.batch_shape
        msg = np.full(shape, "engaged", dtype=object)
        msg[tripped] = self.trip_message[tripped]
        for idx in zip(*np.nonzero(~tripped & (state != _ENGAGED)), strict=True) if shape else [()]:
            if tripped[idx] or state[idx] == _ENGAGED:
                continue
            if pending[idx]:
                msg[idx] = f"{PENDING_MESSAGE} {self.pending_at[idx]}: " + (reason[idx] or "ready")
            elif timeout[idx]:
                msg[idx] = f"engage request timed out: {reason[idx]}"
            else:
                msg[idx] = "disengaged, ready to engage" if ready[idx] else f"disengaged, not ready: {reason[idx]}"
        names = np.asarray(self.names, dtype=object)
        out = VssStatus(frame=self.frame, stamp=self.t)
        out.state = record_value(np.where(state == _PENDING, _DISENGAGED, state).astype(np.uint8))
        out.engage_light = record_value(state == _ENGAGED)
        out.disengage_warning = record_value(tripped)
        out.ready_to_engage = record_value(ready)
        out.trip_latched = record_value(tripped)
        out.cause = record_value(np.where(tripped, self.trip_cause, CAUSE_NONE).astype(np.uint8))
        out.signal = _out_str(np.where(tripped, names[self.trip_index], ""))
        out.value = record_value(np.where(tripped, self.trip_value, np.nan))
        out.limit = record_value(np.where(tripped, self.trip_limit, np.nan))
        out.trip_frame = record_value(np.where(tripped, self.trip_frame, 0))
        out.trip_stamp = record_value(np.where(tripped, self.trip_stamp, np.nan))
        out.message = _out_str(msg)
        return out


class _Failures:
    """The first failing condition of a frame, per member."""

    def __init__(self, shape):
        self.shape = shape
        self.index = np.zeros(shape, dtype=np.int64)
        self.cause = np.zeros(shape, dtype=np.uint8)
        self.value = np.full(shape, np.nan)
        self.limit = np.full(shape, np.nan)
        self.text = np.full(shape, "", dtype=object)

    def add(self, mask, index, cause, value, limit, text) -> None:
        new = np.broadcast_to(mask, self.shape) & (self.index == 0)
        if not new.any():
            return
        self.index[new] = index
        self.cause[new] = cause
        self.value[new] = np.broadcast_to(np.asarray(value, dtype=float), self.shape)[new]
        self.limit[new] = np.broadcast_to(np.asarray(limit, dtype=float), self.shape)[new]
        self.text[new] = text

    def force(self, mask, index, cause, text) -> None:
        """A dump overrides whatever else failed this frame."""
        self.index[mask] = index
        self.cause[mask] = cause
        self.value[mask] = np.nan
        self.limit[mask] = np.nan
        self.text[mask] = text


def _stack(items, shape) -> np.ndarray:
    if not shape:
        return np.array([float(x) for x in items])
    out = np.empty((len(items), *shape))
    for i, x in enumerate(items):
        out[i] = x  # numpy broadcasts scalars and ensemble arrays alike
    return out


def _expand(a: np.ndarray, ndim: int) -> np.ndarray:
    return a.reshape(a.shape + (1,) * (ndim - 1))


def _out_str(x):
    """:func:`record_value` for text: an object array stays one (numpy would make it fixed-width), a 0-d a str."""
    a = np.asarray(x, dtype=object)
    return a.copy() if a.ndim else str(a.item())
