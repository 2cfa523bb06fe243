"""``tifs plan --verify``: fly the batch simulator just inside and just beyond each predicted edge and report the
first safety trip, engage refusal or servo saturation beside the predicted limit. The batch simulator is
imported inside the functions that fly it, to keep it out of the start-up of a plan that does not."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ..contract.config import ConfigError
from ..contract.units import DEG
from ..physics import trim
from ..sim import scenario as scenario_mod
from .dynamic import dlf_shaped_position
from .inputs import FRAME_RATE, PlanInputs
from .results import PlanReport, limit_label, to_display
from .simulation import one_to_one_condition, planned_scenario

# what the safety trip calls each planner limit (core/blocks/safety.py check names), for --verify
SAFETY_CHECKS: dict[str, tuple[str, ...]] = {
    "dlf_operational": ("cmd.direct_lift_flap",),
    "stall": ("limits.stall",),
    "buffet": ("limits.buffet",),
    "aft_fuselage": ("limits.aft_fuselage",),
    "max_speed": ("air.equivalent_airspeed",),
    "fowler_flap": ("servo.fowler_flap.position",),
    "vertical_tail": ("limits.vertical_tail",),
    "sfs_stall": ("limits.side_force_surface_stall",),
    "load_factor": ("limits.load_factor",),
    "min_speed": (),  # an operational limit (3.3.1): no safety-trip monitor
}


def safety_checks_for(limit: str) -> tuple[str, ...]:
    """The safety-trip signals that enforce a planner limit (travel and hinge moment: the command checks)."""
    if limit in SAFETY_CHECKS:
        return SAFETY_CHECKS[limit]
    kind, _, ch = limit.partition(".")
    if kind in ("travel", "hinge_moment"):
        return (f"cmd.{ch}",)
    return ()


def _first_event(res: Any, k0: int = 0) -> dict[str, Any]:
    """The first safety trip (signal, value, limit, time) and the first servo saturation of a single run."""
    out: dict[str, Any] = {"engaged": bool(np.any(res.engaged)), "tripped": bool(res.tripped)}
    if res.trips:
        t = res.trips[0]
        out.update(
            trip_signal=t.signal,
            trip_value=float(t.value),
            trip_limit=float(t.limit),
            trip_time=t.stamp,
            trip_message=t.message,
        )
    first = None
    for name, arr in res.signals.items():
        if not name.startswith("servo.") or not name.endswith("_saturated"):
            continue
        a = np.asarray(arr)[k0:] > 0.5
        if a.any():
            k = int(np.argmax(a)) + k0
            if first is None or k < first[0]:
                first = (k, name)
    if first is not None:
        out.update(saturation=first[1], saturation_time=first[0] * res.dt)
    return out


def _verdict(where: str, expected: Sequence[str], ev: Mapping[str, Any], messages: Sequence[str]):
    """(verdict text, agrees: True/False/None, what was reached) of one verification run."""
    if ev.get("tripped"):
        reached = f"trip on {ev.get('trip_signal', '?')}"
    elif ev.get("engaged"):
        reached = "engaged, no trip"
    elif ev.get("error"):
        reached = f"not flown: {ev['error']}"
    else:
        reached = "engage refused" + (f": {messages[-1]}" if messages else "")
    by_monitor = any(x and x in reached for x in expected)
    engage_condition = "hinge moment above" in reached
    if where == "inside":
        if ev.get("engaged") and not ev.get("tripped"):
            return "as predicted", True, reached
        if engage_condition:
            return "cannot be engaged here (the engage condition), not a flight limit", None, reached
        return "NOT as predicted", False, reached
    if not expected:
        return "not monitored by the safety trip (an operational limit)", None, reached
    if by_monitor:
        return "as predicted", True, reached
    return "NOT as predicted", False, reached


def verify(
    inputs: PlanInputs,
    report: PlanReport,
    *,
    duration: float | None = None,
    progress: Callable[[str], None] | None = None,
    runner: Callable[[Callable[[Any], Any], Sequence[Any]], list[Any]] | None = None,
) -> dict[str, Any]:
    """``tifs plan --verify``: fly the batch simulator just inside and just beyond each predicted edge that a
    steady or an abrupt run can show, and report which safety-trip limit (or servo saturation) is reached
    first, beside the limit the planner predicted:

    * the one-to-one speed range (6-DOF trims, 3.3.1): steady flight at the edge speed -/+ the settings'
      ``beyond`` fraction of its distance from the condition;
    * the largest abrupt model elevator step (4.4.1 with the c.g. offset, 4.22): the step at (1 -/+ beyond).

    The runs are independent: a ``runner`` (``map(fn, cases)`` in order; ``tifs plan --workers``: a Dask
    cluster) flies them, each as it would be flown here.
    """
    st = inputs.settings
    dur = st.verify_duration if duration is None else float(duration)
    frac = st.verify_beyond
    cases = []
    cases.extend(_speed_cases(inputs, report, frac))
    cases.extend(_elevator_step_cases(inputs, report, frac))
    rows, summary = [], []
    if runner is not None:
        if progress:
            progress(f"verify: {len(cases)} runs on the cluster")
        flown = runner(lambda c: _fly_case(inputs, c, dur), cases)
    for i, c in enumerate(cases):
        if runner is None:
            if progress:
                progress(f"verify {c['edge']} {c['where']}: {to_display(c['value'], c['unit']):.4g} {c['unit']}")
            ev, messages = _fly_case(inputs, c, dur)
        else:
            ev, messages = flown[i]
        expected = safety_checks_for(c["limit"])
        verdict, agrees, reached = _verdict(c["where"], expected, ev, messages)
        row = {
            **{k: v for k, v in c.items() if k not in ("condition", "inputs", "watch")},
            **ev,
            "reached": reached,
            "safety_checks": list(expected),
            "agrees": agrees,
            "verdict": verdict,
            "messages": messages[-3:],
        }
        rows.append(row)
        ramp_text = f", a {c['ramp'] * 1000:.0f} ms ramp" if c.get("ramp") else ""
        summary.append(
            f"{c['edge']} {c['where']} ({to_display(c['value'], c['unit']):.4g} {c['unit']}"
            f"{ramp_text}; predicted "
            f"{limit_label(c['limit'])} at {to_display(c['predicted'], c['unit']):.4g}): {reached}"
            f"{'; first servo saturation ' + ev['saturation'] if ev.get('saturation') else ''} -> {verdict}"
            + "".join(
                f"; peak {ch} command {ev[f'peak_command_increment.{ch}'] / DEG:+.2f} deg "
                f"(planned {ev[f'predicted_increment.{ch}'] / DEG:+.2f})"
                for ch in c.get("watch", {})
                if f"peak_command_increment.{ch}" in ev
            )
        )
    return {
        "title": "Verification with the batch simulator: just inside and just beyond each predicted edge",
        "cases": rows,
        "summary": summary,
        "tables": _verify_tables(rows),
        "notes": [
            "'Inside' agrees when the run engages and does not trip; 'beyond' when the safety trip fires (or "
            "refuses to engage) on the check that enforces the predicted limit. 1.15 V_s is an operational limit "
            "with no safety-trip monitor: beyond it the run is expected not to trip.",
            "The abrupt model elevator step is flown as the shortest ramp (whole frames) whose planned (4.22) DLF "
            "command increment stays under the command-rate monitor (config/safety.yaml rate_max on "
            "cmd.direct_lift_flap): a one-frame step would trip that monitor first (abrupt section, "
            "'direct_lift_flap_one_frame_step'), and the flight would not test the (4.22) edge.",
        ],
    }


def _verify_tables(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The table of :func:`verify`: each predicted edge flown, the first trip and saturation, the verdict."""
    return [
        {
            "caption": "Each predicted edge flown in the closed loop (core/sim/batch.py)",
            "columns": [
                "edge",
                "where",
                "value",
                "unit",
                "predicted limit",
                "engaged",
                "first trip (signal)",
                "first servo saturation",
                "as predicted",
            ],
            "rows": [
                [
                    r["edge"],
                    r["where"],
                    to_display(r["value"], r["unit"]),
                    r["unit"],
                    limit_label(r["limit"]),
                    "yes" if r.get("engaged") else "no",
                    r.get("reached", ""),
                    r.get("saturation", ""),
                    "yes" if r["agrees"] else "NO",
                ]
                for r in rows
            ],
        }
    ]


def _speed_cases(inputs: PlanInputs, report: PlanReport, frac: float) -> list[dict[str, Any]]:
    """The runs of :func:`verify` for the one-to-one speed range of the 6-DOF trims (3.3.1): inside and beyond."""
    cases = []
    sa = report.sections.get("speed_and_alpha")
    ve0 = inputs.equivalent_airspeed
    if sa is not None and not sa.error and "ve_min_trim" in sa.items:
        for key in ("ve_min_trim", "ve_max_trim"):
            e = sa[key]
            if e.limit in ("search_end", "no_trim"):
                continue
            for where, f in (("inside", 1 - frac), ("beyond", 1 + frac)):
                ve = ve0 + f * (e.value - ve0)
                cases.append(
                    {
                        "edge": key,
                        "predicted": e.value,
                        "limit": e.limit,
                        "where": where,
                        "value": ve,
                        "unit": "kt",
                        "condition": lambda ve=ve: one_to_one_condition(inputs, ve),
                        "inputs": (),
                    }
                )
    return cases


def _elevator_step_cases(inputs: PlanInputs, report: PlanReport, frac: float) -> list[dict[str, Any]]:
    """The runs of :func:`verify` for the largest abrupt model elevator step (4.4.1, (4.22)): inside and beyond."""
    cases = []
    cg = report.sections.get("cg_offset")
    step_time = 2.0  # one second after engagement (planned_scenario engages at 1 s)
    if cg is not None and not cg.error and "largest_elevator_step" in cg.items:
        e = cg["largest_elevator_step"]
        sign = cg.data.get("elevator_step_sign", -1.0)
        ramp = abrupt_ramp(inputs, cg["direct_lift_flap_per_model_elevator"].value * (1 + frac) * e.value)
        for where, f in (("inside", 1 - frac), ("beyond", 1 + frac)):
            amp = sign * f * e.value
            sig = scenario_mod.InputSignal(
                channel="auto.elevator",
                shape="ramp" if ramp > 0 else "step",
                start=step_time,
                amplitude=amp,
                duration=ramp if ramp > 0 else math.inf,
            )
            cases.append(
                {
                    "edge": "largest_elevator_step",
                    "predicted": e.value,
                    "limit": e.limit,
                    "where": where,
                    "value": abs(amp),
                    "unit": "deg",
                    "ramp": ramp,
                    "condition": lambda: one_to_one_condition(inputs),
                    "inputs": (sig,),
                    "watch": _planned_increments(inputs, cg, amp),
                    "watch_from": step_time,
                }
            )
    return cases


def abrupt_ramp(inputs: PlanInputs, dlf_increment: float, frame_rate: float = FRAME_RATE) -> float:
    """The shortest ramp [s], whole frames, over which an "abrupt" input asking ``dlf_increment`` [rad] of DLF
    command keeps it under the safety trip's command-rate monitor (config/safety.yaml rate_max on
    cmd.direct_lift_flap); 0 (a one-frame step) when there is no monitor or one frame is enough."""
    rate = inputs.command_rate_max.get("direct_lift_flap", math.inf)
    frames = math.ceil(abs(dlf_increment) * frame_rate / rate - 1e-9) if rate > 0 else 0
    return frames / frame_rate if frames > 1 else 0.0


def _planned_increments(inputs: PlanInputs, cg: Any, amp: float) -> dict[str, float]:
    """The DLF and elevator command increments (4.22) plans for a model elevator step ``amp``; the DLF's through
    its (3.12) lift shape from the trim, as the law commands it."""
    out = {ch: cg[f"{ch}_per_model_elevator"].value * amp for ch in ("direct_lift_flap", "elevator")}
    u0 = cg.data.get("direct_lift_flap_trim")
    if u0 is not None:
        out["direct_lift_flap"] = dlf_shaped_position(inputs, u0, out["direct_lift_flap"]) - u0
    return out


def _fly_case(inputs: PlanInputs, c: Mapping[str, Any], dur: float) -> tuple[dict[str, Any], list[str]]:
    """One run of :func:`verify`: its first event (engagement, trip, saturation, peak commands) and the messages."""
    from ..sim import batch

    sc = planned_scenario(
        inputs, c["condition"](), name=f"verify_{c['edge']}_{c['where']}", duration=dur, inputs_=c["inputs"]
    )
    messages: list[str] = []

    def grab(k, rec, messages=messages):
        msg = getattr(rec, "message", "")
        if msg and (not messages or messages[-1] != msg):
            messages.append(msg)
        return rec

    try:
        sim = batch.BatchSimulator(sc, keep_records=False)
        sim.tap("vss", grab)
        res = sim.run()
        ev = _first_event(res, sc.engage_frame)
        if c.get("watch"):
            k1 = int(round(c["watch_from"] / sc.dt))
            kt = res.trips[0].frame if res.trips else res.n_frames
            for ch, pred in c["watch"].items():
                cmd = np.asarray(res.signals[f"cmd.{ch}"])
                seg = cmd[k1 : max(kt + 1, k1 + 1)] - cmd[k1 - 1]
                peak = float(seg[np.argmax(np.abs(seg))]) if seg.size else math.nan
                ev[f"peak_command_increment.{ch}"] = peak
                ev[f"predicted_increment.{ch}"] = float(pred)
    except (trim.TrimError, ConfigError, ValueError) as exc:
        ev = {"engaged": False, "tripped": False, "error": f"{type(exc).__name__}: {exc}"}
    return ev, messages
