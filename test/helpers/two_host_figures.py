"""Figures of a two-host flight (:class:`helpers.two_host.FlightResult`): what the ground station lost and
why, what the servo box did, and what each fault phase cost. The CI test asserts on them, the long trials
collect them (docs/zenoh.md gives the tables).
"""

from __future__ import annotations

import math

import numpy as np

from helpers.two_host import CHANNELS, FlightResult
from tifs_vss.core.contract import patch_panel

# the downlink samples frame k once each of its channels' topics has published frame k
DOWNLINK_TOPICS = tuple(dict.fromkeys(patch_panel.default().signal(name).topic for name in CHANNELS.split(",")))

OUTAGE_LEAD = 1.0  # [s] a sample made this long before a ground-link outage may still be queued when it starts


def ground_accounting(r: FlightResult, outages: list[dict] = (), disturbed_at: float = math.inf) -> dict:
    """Every telemetry sample the ground station should have, against what its bag holds.

    Expected: every even frame (decimation 2) from 0 to the rig's last frame. A frame is made when the last
    of the downlink's topics published it (/tifs/state, the model's state, the servo states: the servo states of
    a frame come back over the servo link), on the wall clock of the faults; a frame one of whose topics never
    published it was never made whole. Two causes of loss
    are allowed, and each is counted exactly:

    * lost on the ground link: samples the downlink sent that the station never received, only when a
      ground-link outage (``outages``, phases) cut the link; their frames were made from OUTAGE_LEAD before
      the outage to the first sample the station received after it;
    * never sampled: once the servo link was disturbed (``disturbed_at``, either end seeing the link lost, or
      the rig's first trip), the lockstep graph stalls on the missing servo states and its nodes jump frames
      to rejoin it, the downlink among them; the frames it skipped are in no sample (``expected - queued``),
      and by its own counters it computed or jumped every frame the rig made (``downlink_frames``).

    ``unexplained`` lists the missing frames that neither explains: made before the disturbance and outside
    every outage. ``lost_on_link`` must equal the missing frames inside the outages and ``never_sampled`` those
    after the disturbance; a sample lost anywhere else breaks one of the three. The station reports the gaps
    between the samples it received; a missing tail (only ever after the disturbance) is counted here.
    """
    frames = r.ground_frames
    made_at = made_whole_at(r)
    last = last_frame(r)
    expected = set(range(0, last + 1, 2))
    missing = sorted(expected - set(frames))
    windows = []
    for ph in outages:
        resumed = min((t for t in r.ground_times.values() if t > ph["t1"]), default=math.inf)
        windows.append((ph["t0"] - OUTAGE_LEAD, resumed))
    in_outage = [k for k in missing if any(a <= made_at.get(k, math.inf) <= b for a, b in windows)]
    disturbed = min(disturbed_at, r.rig_bag.tripped_at, r.servo_link_lost_at)
    after = [
        k for k in missing if k not in in_outage and math.isfinite(disturbed) and made_at.get(k, math.inf) >= disturbed
    ]
    unexplained = sorted(set(missing) - set(in_outage) - set(after))
    # after the last sample the station received it cannot tell a gap: the downlink's counters count the tail
    tail = [k for k in missing if frames and k > max(frames)]
    queued, sent = int(r.downlink.get("downlink.queued", -1)), int(r.downlink.get("downlink.sent", -1))
    mismatched = [k for k in frames if k in r.rig_bag.q and r.ground_values[k][0] != r.rig_bag.q[k]]
    return {
        "expected": len(expected),
        "received": len(frames),
        "recorded": r.ground_stopped.get("recorded"),
        "reported_samples": r.ground_stopped.get("samples"),
        "reported_gaps": r.ground_stopped.get("gaps"),
        "missing": len(missing),
        "missing_head_or_tail": sum(1 for k in missing if not frames or k < min(frames) or k > max(frames)),
        "missing_tail": len(tail),
        # a tail the downlink never sampled once the servo link was disturbed is counted there; any other is lost
        "missing_tail_before_disturbance": len(set(tail) - set(after)),
        "missing_in_outage": len(in_outage),
        "missing_after_disturbance": len(after),
        "unexplained": unexplained,
        "downlink_queued": queued,
        "downlink_sent": sent,
        "never_sampled": len(expected) - queued,
        "lost_on_link": sent - len(frames),
        "frames_made": last + 1,
        "downlink_frames": int(r.downlink.get("frames_computed", -1)) + int(r.downlink.get("frames_jumped", -1)),
        "in_order": frames == sorted(frames) and len(set(frames)) == len(frames),
        "value_mismatches": mismatched,
        "first": min(frames, default=None),
        "last": max(frames, default=None),
        "last_expected": max(expected, default=None),
    }


def last_frame(r: FlightResult) -> int:
    """The rig's last frame (of /tifs/state in its bag), -1 if none."""
    return max(r.rig_bag.times.get("/tifs/state", {}), default=-1)


def made_whole_at(r: FlightResult) -> dict[int, float]:
    """Per frame of /tifs/state: when the last of the downlink's topics published it [s, wall clock], or inf
    when one of them never did."""
    times = [r.rig_bag.times.get(t, {}) for t in DOWNLINK_TOPICS]
    return {k: max(t.get(k, math.inf) for t in times) for k in r.rig_bag.times.get("/tifs/state", {})}


def in_span(e: dict, ph: dict, after: float = 0.0) -> bool:
    """A box event (monotonic ``t``) within a phase's span, or up to ``after`` seconds past its end."""
    return ph["m0"] <= e["t"] <= ph["m1"] + after


REVERT_KEYS = ("t", "reason", "since_last_s", "since_last_frame_s", "own_delay_s", "frame", "free_frames", "vss_clock")


def box_outcome(r: FlightResult) -> dict:
    """What the servo box did: the hand-overs to the safety pilot and the VSS link's losses.

    A hand-over on a frame past the rig's last one (``after_flight``) is the end of the flight: the rig
    disengaged and stopped its frames, and the box fell back to the safety pilot when they fell silent before
    the rig's orderly stop reached it. It is listed, not counted as a fault's."""
    ready = (r.box("ready") or [{}])[0]
    last = last_frame(r)
    reverts = [{k: e[k] for k in REVERT_KEYS} for e in r.box("reverted")]
    return {
        "bound_s": ready.get("fail_safe_bound_s"),
        "silence_bound_s": ready.get("silence_bound_s"),
        "lockstep_silence_bound_s": ready.get("lockstep_silence_bound_s"),
        "engaged_at": [e["frame"] for e in r.box("engaged")],
        "reverts": [e for e in reverts if e["frame"] <= last],
        "after_flight": [e for e in reverts if e["frame"] > last],
        "link_losses": [
            {k: e[k] for k in ("t", "detection_s", "own_delay_s")} for e in r.box("vss_link_lost") if e["t"] < r_end(r)
        ],
        "link_ups": [e["t"] for e in r.box("vss_link_up")],
    }


def r_end(r: FlightResult) -> float:
    """Monotonic time the rig stopped its nodes (the box's last driven frame): link losses after it are the
    end of the flight, not faults."""
    driven = [e["t"] for e in r.box_events if e.get("event") == "status" and e.get("vss_link")]
    return max(driven, default=math.inf)


def revert_bound(box: dict, revert: dict) -> float:
    """The bound a hand-over was due within (the box's ``ready`` event, docs/zenoh.md): the link's detection
    bound when the VSS link was lost, else the silence of the VSS's clock (a lockstep VSS may be slow while
    alive), each with the block's heartbeat_timeout_frames."""
    if revert["reason"] == "vss link lost":
        return box["bound_s"]
    return box["silence_bound_s"] if revert["vss_clock"] == "realtime" else box["lockstep_silence_bound_s"]


def revert_within_bound(revert: dict, bound: float, margin: float = 0.002) -> bool:
    """The box's documented fail-safe bound (docs/zenoh.md): the surfaces go to the safety pilot at most
    ``bound`` after the VSS's last heartbeat (last frame, for silence), plus the box's own measured
    scheduling delay, plus ``margin`` for the rounding of the event's figures."""
    return revert["since_last_s"] <= bound + revert["own_delay_s"] + margin


def _pct(x: list[float]) -> dict:
    a = np.asarray(x) * 1e3
    if not a.size:
        return {"n": 0}
    return {
        "n": int(a.size),
        "p50_ms": round(float(np.median(a)), 1),
        "p99_ms": round(float(np.percentile(a, 99)), 1),
        "max_ms": round(float(a.max()), 1),
    }


_PHASE_KEYS = ("name", "t0", "t1", "m0", "m1", "box_rx_bytes", "box_tx_bytes")


def phase_table(r: FlightResult) -> list[dict]:
    """Per fault phase: wall time, frames the graph flew, the servo path's round trips, the servo link's bytes,
    and the box's link losses and hand-overs during it (and the second after it)."""
    rows = []
    for i, ph in enumerate(r.phases):
        wall = ph["t1"] - ph["t0"]
        # events of the second after a phase are its own, unless the next phase began
        after = min(1.0, r.phases[i + 1]["m0"] - ph["m1"]) if i + 1 < len(r.phases) else 1.0
        frames = r.rig_bag.frames_in(ph["t0"], ph["t1"])
        rows.append(
            {
                "phase": ph["name"],
                "wall_s": round(wall, 2),
                "frames": frames,
                "frames_per_s": round(frames / wall, 1) if wall > 0 else math.nan,
                "servo_round_trip": _pct(r.rig_bag.servo_round_trips(ph["t0"], ph["t1"])),
                "link_kbit_s_down": round(8e-3 * ph["box_rx_bytes"] / wall, 1) if wall > 0 else math.nan,
                "link_kbit_s_up": round(8e-3 * ph["box_tx_bytes"] / wall, 1) if wall > 0 else math.nan,
                "box_link_losses": sum(1 for e in r.box("vss_link_lost") if in_span(e, ph, after)),
                "box_reverts": sum(1 for e in r.box("reverted") if in_span(e, ph, after)),
                **{k: v for k, v in ph.items() if k not in _PHASE_KEYS},
            }
        )
    return rows


def _range(xs: list[float], scale: float = 1e3, digits: int = 0) -> str:
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    if not xs:
        return "-"
    lo, hi = round(scale * min(xs), digits), round(scale * max(xs), digits)
    fmt = f"{{:.{digits}f}}"
    return fmt.format(lo) if lo == hi else f"{fmt.format(lo)} to {fmt.format(hi)}"


def long_summary(rows: list[dict]) -> dict:
    """One line of the long trials' table for one fault: outcomes, hand-over times, the fault phase's
    figures (medians over the trials) and the ground station's accounting."""
    fault_phases = [ph for r in rows for ph in r["phases"] if ph["phase"] == r["fault"]]
    reverts = [rev for r in rows for rev in r["box"]["reverts"]]
    tripped = sum(1 for r in rows if r["trips"])
    handed = sum(1 for r in rows if r["box"]["reverts"])

    def med(key: str, sub: str | None = None) -> float:
        xs = [ph[key][sub] if sub else ph[key] for ph in fault_phases if (ph[key].get(sub) if sub else ph[key])]
        return round(float(np.median(xs)), 1) if xs else math.nan

    ground = [r["ground"] for r in rows]
    return {
        "fault": rows[0]["fault"] if rows else "",
        "trials": len(rows),
        "handed_over_and_tripped": f"{handed} of {len(rows)} (tripped {tripped})",
        "hand_overs_after_the_flight": sum(len(r["box"]["after_flight"]) for r in rows),
        "hand_over_ms_after_last_heartbeat": _range([rev["since_last_s"] for rev in reverts]),
        "box_own_delay_ms": _range([rev["own_delay_s"] for rev in reverts]),
        "link_losses_in_phase": [ph["box_link_losses"] for ph in fault_phases],
        "phase_frames_per_s": med("frames_per_s"),
        "servo_round_trip_p50_ms": med("servo_round_trip", "p50_ms"),
        "servo_round_trip_p99_ms": med("servo_round_trip", "p99_ms"),
        "link_kbit_s_down": med("link_kbit_s_down"),
        "packets_dropped": [ph.get("dropped") for ph in fault_phases if "dropped" in ph],
        "tbf_overlimits": [ph["tbf_vss"]["overlimits"] for ph in fault_phases if "tbf_vss" in ph],
        "ground_missing": [g["missing"] for g in ground],
        "ground_never_sampled": [g["never_sampled"] for g in ground],
        "ground_lost_on_link": [g["lost_on_link"] for g in ground],
        "ground_reported_every_loss": all(g["reported_gaps"] + g["missing_tail"] == g["missing"] for g in ground),
        "ground_unexplained": sum(len(g["unexplained"]) for g in ground),
    }
