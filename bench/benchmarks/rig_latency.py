"""``rig_latency``: the real-time rig (``tifs rig --clock realtime``) at 100 Hz and 200 Hz, and at 100 Hz beside
a CPU hog: pilot-force sample to surface command at the servo emulator, every node's frame lateness and the
missed frames, from the rig's bag; beside a bare sleep loop at the same rate (timer jitter) and a two-process rclpy
ping-pong (latency per hop), measured in the same run (bench/baselines.py)."""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from tifs_vss.core.contract import signals
from tifs_vss.core.contract.config import config_dir
from tifs_vss.io import bag, cdr

from .common import Plan, Progress, bench_script, dist, last_json, ros_env, run_child, target, tifs_command
from .processes import merge_memory, run_rig

LATENCY_P99_100HZ_MS = 5.0  # p99 pilot-force sample to surface command at 100 Hz (5 % of the Level-1 100 ms)
LATENCY_HOP_FACTOR = 3.0  # p99 latency <= 3 x (hops x per-hop p99 of the ping-pong)
LATENESS_FACTOR = 1.5  # p99 frame lateness <= 1.5 x the bare loop's
# The path of a pilot-force sample to the surface command at the servo emulator (docs/architecture.md frame
# order): pilot -> feel_system -> model_ctl -> model_computer -> model_tcg -> model_following -> cmd -> servos.
LATENCY_HOPS = 4
# The node that publishes each rig topic (the patch panel's source), for lateness per node.
NODE_TOPICS = {
    "airframe": ("/tifs/state", "/tifs/air_data"),
    "pilot_source": ("/cockpit/pilot_forces", "/safety_pilot/controls", "/model/auto_input"),
    "feel_system": ("/cockpit/controls", "/model/controls"),
    "gust_estimator": ("/gust/estimate",),
    "model_computer": ("/model/state", "/model/state_tcg"),
    "model_following": ("/vss/surface_commands", "/vss/following_errors"),
    "safety_trip": ("/vss/status", "/vss/engage_enable"),
    "servo_emulator": ("/vss/servo_states",),
}
PILOT_TOPIC, CMD_TOPIC, SERVO_TOPIC, VSS_TOPIC = (
    "/cockpit/pilot_forces",
    "/vss/surface_commands",
    "/vss/servo_states",
    "/vss/status",
)
# what a run keeps of the frame master's diagnostics, and of every node's (their last 2048 frames)
AIRFRAME_KEYS = (
    "master_frame",
    "frames_late",
    "frames_overrun",
    "lateness_ms_p50",
    "lateness_ms_p99",
    "lateness_ms_max",
    "compute_ms_p50",
    "compute_ms_p99",
)
WINDOW_KEYS = (
    "frames_computed",
    "frames_skipped",
    "compute_ms_p50",
    "compute_ms_p99",
    "compute_ms_max",
    "output_age_ms_p50",
    "output_age_ms_p99",
    "output_age_ms_max",
)
TIMING_SCENARIO = "elevator_doublet"  # Figure 5.2's doublet, flown again every REPEAT_PERIOD s (bench_scenario_text)
REPEAT_PERIOD = 10.0  # [s]: the doublet (2 s) and 8 s of settling; the model following holds through every one


def bench_scenario_text(base: str, rate: float, duration: float, repeat: float | None = None) -> tuple[str, str]:
    """(name, YAML) of a scenario: ``base`` from config/scenarios at ``rate`` for ``duration`` seconds; with
    ``repeat``, its inputs are flown again every ``repeat`` seconds to the end (a flight whose model following
    holds for as long as the benchmark flies, so that a trip is the schedule's, not the law's)."""
    src = config_dir() / "scenarios" / f"{base}.yaml"
    data = yaml.safe_load(src.read_text())
    name = f"bench_{base}_{rate:g}hz_{duration:g}s".replace(".", "p")
    data["name"] = name
    data["description"] = f"{data.get('description', base)} -- tifs bench: {rate:g} Hz, {duration:g} s"
    data["duration"] = {"value": float(duration), "unit": "s"}
    fr = dict(data.get("frame_rate") or {})
    fr.update(value=float(rate), unit="Hz")
    data["frame_rate"] = fr
    if repeat:
        inputs = []
        for n in range(int((duration - 1e-9) // repeat) + 1):
            for item in data.get("inputs") or []:
                copy = dict(item)
                start = dict(copy["start"])
                start["value"] = float(start["value"]) + n * repeat
                if start["value"] >= duration:
                    continue
                copy["start"] = start
                inputs.append(copy)
        data["inputs"] = inputs
        data["description"] += f", the inputs again every {repeat:g} s"
    return name, yaml.safe_dump(data, sort_keys=False)


def config_overlay(work: Path, scenarios: dict[str, str]) -> Path:
    """A configuration directory (for ``TIFS_CONFIG_DIR``): the real one by symbolic links, plus the benchmark's
    scenarios beside the shipped ones. Every node process of the rig reads its scenario by name from there."""
    src = config_dir()
    dst = work / "config"
    if dst.exists():
        shutil.rmtree(dst)
    dst.mkdir(parents=True)
    for entry in src.iterdir():
        if entry.name != "scenarios":
            (dst / entry.name).symlink_to(entry.resolve())
    (dst / "scenarios").mkdir()
    for entry in (src / "scenarios").iterdir():
        (dst / "scenarios" / entry.name).symlink_to(entry.resolve())
    for name, text in scenarios.items():
        (dst / "scenarios" / f"{name}.yaml").write_text(text)
    return dst


def _bag_timing(bag_path: Path) -> dict[str, dict[str, np.ndarray]]:
    """Per topic: frame, header stamp, log (receive) time and publish (source) time of every message [s]."""
    cols: dict[str, tuple[list, list, list, list]] = {}
    reader = bag.BagReader(bag_path)
    for m in reader.messages():
        try:
            stamp_ns, _fid, frame = cdr.peek_header(m.data)
        except bag.BagError:
            continue
        c = cols.setdefault(m.topic, ([], [], [], []))
        c[0].append(-1 if frame is None else frame)
        c[1].append(stamp_ns)
        c[2].append(m.log_time)
        c[3].append(m.publish_time)
    out = {}
    for topic, (f, s, lt, pt) in cols.items():
        out[topic] = {
            "frame": np.asarray(f, dtype=np.int64),
            "stamp": np.asarray(s, dtype=np.int64) * 1e-9,
            "log": np.asarray(lt, dtype=np.int64) * 1e-9,
            "pub": np.asarray(pt, dtype=np.int64) * 1e-9,
        }
    return out


def _first_by_frame(col: dict[str, np.ndarray], key: str) -> dict[int, float]:
    out: dict[int, float] = {}
    for k, v in zip(col["frame"].tolist(), col[key].tolist(), strict=True):
        if k not in out:
            out[k] = v  # the first delivery of a frame (a re-send does not count again)
    return out


def _first_trip(summary: dict[str, Any]) -> dict[str, Any] | None:
    """The first trip in the rig's status history (state 2 = tripped), None if none."""
    for s in summary.get("status_history") or []:
        if int(s.get("state", -1)) == signals.VssStatus.STATE_TRIPPED:
            return s
    return None


def _trip_frame(summary: dict[str, Any]) -> int | None:
    trip = _first_trip(summary)
    return None if trip is None else int(trip.get("frame", 0))


def trip_kind(cause: int) -> str:
    """What a trip says about the run: ``timing`` (a stale input, a lost node or link: the schedule), ``following
    error`` (the law), ``limit`` (the flight reached a command or airplane limit) or ``other``."""
    S = signals.VssStatus
    if cause in (S.CAUSE_STALE, S.CAUSE_NODE_LOST, S.CAUSE_LINK_LOST):
        return "timing"
    if cause == S.CAUSE_FOLLOWING_ERROR:
        return "following error"
    if cause in (S.CAUSE_LIMIT, S.CAUSE_RATE_LIMIT, S.CAUSE_COMBINATION):
        return "limit"
    return "other"


def analyze_rig_run(run: dict[str, Any], rate: float, frames_expected: int) -> dict[str, Any]:
    """Latency, lateness and missed frames of one real-time rig run, from its bag (every message's receive and
    source times) and its summary (the rig's own monitor and every node's last diagnostics)."""
    period = 1.0 / rate
    summary = run["summary"]
    res = _run_outcome(run, frames_expected)
    res.update(_diagnostics(summary.get("diagnostics") or {}))
    bag_dir = summary.get("bag")
    if not bag_dir or not Path(bag_dir).exists():
        res.update(latency=None, lateness=None, frames_published=0, flown_s=0.0, note="no bag recorded")
        return res
    timing = _bag_timing(Path(bag_dir))
    tifs = timing.get("/tifs/state")
    published = sorted(set(tifs["frame"].tolist())) if tifs is not None else []
    published = [k for k in published if k >= 1]  # frame 0 is published while held, before release
    trip = res["trip_frame"]
    res["frames_published"] = len(published)
    res["frames_not_published"] = max(0, frames_expected - len(published))  # overruns, or a stop before the end
    res["flown_s"] = len(published) * period
    res["frames_missed_by_airframe"] = max(0, (published[-1] - published[0] + 1 - len(published))) if published else 0
    start = res["engaged_at_frame"]
    end = trip if trip is not None else (published[-1] if published else None)
    res["engaged_frames_flown"] = end - start if start is not None and end is not None else 0
    res["frames_expected_engaged"] = frames_expected - (start if start is not None else int(rate))
    res["cpu_ms_per_frame"] = _cpu_per_frame(run, summary, rate)
    res["latency"] = _latency(timing, published, trip)
    res["lateness"] = _lateness(timing, published, period)
    return res


def _run_outcome(run: dict[str, Any], frames_expected: int) -> dict[str, Any]:
    """How a rig run ended: exit status, first error line, engage frame, the first trip and its kind."""
    summary = run["summary"]
    engaged_frames = [
        int(s["frame"])
        for s in summary.get("status_history") or []
        if int(s["state"]) == signals.VssStatus.STATE_ENGAGED
    ]
    trip = _trip_frame(summary)
    return {
        "exit_status": run["exit_status"],
        "error": (summary.get("error") or "").splitlines()[0] if summary.get("error") else None,
        "engaged": bool(engaged_frames),
        "engaged_at_frame": engaged_frames[0] if engaged_frames else None,
        "trip_frame": trip,
        "trip_kind": None if trip is None else trip_kind(int(_first_trip(summary).get("cause", 0))),
        "trip_message": None if trip is None else _first_trip(summary).get("message"),
        "status_history": summary.get("status_history"),
        "frames_expected": frames_expected,
        "monitor_latency": summary.get("latency"),
        "recorder": summary.get("recorder"),
        "log_tail": run["log_tail"],
        "process_cpu_s": run.get("cpu_s"),  # CPU time of every process of the rig over the whole run
        "process_wall_s": run.get("process_wall_s"),
    }


def _diagnostics(diag: dict[str, Any]) -> dict[str, Any]:
    """The nodes' last diagnostics: the frame master's lateness, every node's window, the servo emulator's cmd age."""
    af = diag.get("airframe") or {}
    se = diag.get("servo_emulator") or {}
    return {
        "airframe": {k: af.get(k) for k in AIRFRAME_KEYS},
        # RingStats of the nodes: their last 2048 frames
        "diagnostics_window": {n: {k: d.get(k) for k in WINDOW_KEYS} for n, d in diag.items() if isinstance(d, dict)},
        # receive at the servo emulator minus the frame's deadline
        "servo_emulator_cmd_age_window": {k: se.get(f"cmd.latency_ms_{k}") for k in ("p50", "p99", "max")},
    }


def _latency(timing: dict[str, dict[str, np.ndarray]], published: list[int], trip: int | None) -> dict[str, Any]:
    """The source time of pilot[k] (pilot_source's publish) to the receive time of cmd[k] (and of servo[k]) at a
    subscriber of the topic (the recorder, beside the servo emulator; same topic, same QoS, same machine)."""
    lat: dict[str, Any] = {}
    pilot = _first_by_frame(timing[PILOT_TOPIC], "pub") if PILOT_TOPIC in timing else {}
    released = published[0] if published else 1
    for name, topic in (("pilot_to_cmd", CMD_TOPIC), ("pilot_to_servo", SERVO_TOPIC)):
        if topic not in timing:
            lat[name] = dist([])
            continue
        arrive = _first_by_frame(timing[topic], "log")
        pairs = [(k, arrive[k] - pilot[k]) for k in arrive if k in pilot and k >= released]
        lat[name] = dist(v for _, v in pairs)
        if trip is not None:
            lat[name + "_before_trip"] = dist(v for k, v in pairs if k < trip)
    return lat


def _lateness(timing: dict[str, dict[str, np.ndarray]], published: list[int], period: float) -> dict[str, Any]:
    """Frame lateness of every node: source time of its output of frame k minus frame k's deadline (the stamp the
    frame master gave it); per node the later of its topics; frames it never published in the flown span."""
    lateness: dict[str, Any] = {}
    span = set(published)
    for node, topics in NODE_TOPICS.items():
        worst: dict[int, float] = {}
        for topic in topics:
            if topic not in timing:
                continue
            col = timing[topic]
            for k, pub, st in zip(col["frame"].tolist(), col["pub"].tolist(), col["stamp"].tolist(), strict=True):
                if k in span:
                    worst[k] = max(worst.get(k, -math.inf), pub - st)
        d = dist(worst.values(), period)
        d["frames_missing"] = len(span - set(worst))
        lateness[node] = d
    return lateness


def _cpu_per_frame(run: dict[str, Any], summary: dict[str, Any], rate: float) -> dict[str, float]:
    """ms of CPU per frame of every process of the rig over the flight (release to the last frame: the
    sampler's CPU times at the flight's CLOCK_MONOTONIC ends, interpolated), and their sum ("all")."""
    span = summary.get("flight_monotonic_s")
    if not span or span[1] <= span[0]:
        return {}
    frames = (span[1] - span[0]) * rate
    out = {}
    for name, series in (run.get("cpu_series") or {}).items():
        if len(series) < 2 or series[0][0] > span[0] or series[-1][0] < span[1]:
            continue
        t, c = np.asarray(series, dtype=float).T
        out[name] = round(1e3 * float(np.interp(span[1], t, c) - np.interp(span[0], t, c)) / frames, 3)
    if out:
        out["all"] = round(sum(out.values()), 3)
    return out


def _baselines(rate: float, duration: float, env: dict[str, str], progress: Progress) -> dict[str, Any]:
    period = 1.0 / rate
    script = str(bench_script("baselines.py"))
    progress(f"{rate:g} Hz: bare sleep loop, {duration:g} s")
    r = run_child(
        [sys.executable, script, "sleep", "--rate", str(rate), "--duration", str(duration)], env, duration + 60
    )
    sleep = last_json(r.stdout)
    progress(f"{rate:g} Hz: rclpy ping-pong, {duration:g} s")
    echo = subprocess.Popen(
        [sys.executable, script, "echo"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env
    )
    try:
        echo.stdout.readline()  # "ready"
        r = run_child(
            [sys.executable, script, "ping", "--rate", str(rate), "--duration", str(duration)], env, duration + 60
        )
        ping = last_json(r.stdout)
    finally:
        echo.send_signal(signal.SIGINT)
        try:
            echo.wait(timeout=10)
        except subprocess.TimeoutExpired:
            echo.kill()
            echo.wait()
    return {
        "sleep_loop": {**dist(sleep["lateness_s"], period), "frames": sleep["frames"]},
        "pingpong": {
            "per_hop": dist(ping["hop_s"]),
            "intended": ping["intended"],
            "sent": ping["sent"],
            "answered": ping["answered"],
            "matched": ping["matched"],
            "message": "tifs_msgs/AircraftState",
            "executor": "rclpy EventsExecutor",
        },
    }


def bench_rig_latency(plan: Plan, work: Path, progress: Progress, memory_out: dict | None = None) -> dict[str, Any]:
    """Rig latency (docs/performance.md, "Rig latency") at each of ``plan.rig_rates``."""
    env = ros_env()
    scen = {}
    texts = {}
    for rate in plan.rig_rates:
        name, texts[name] = bench_scenario_text(TIMING_SCENARIO, rate, plan.rig_duration_at(rate), REPEAT_PERIOD)
        scen[rate] = name
    if plan.hog_duration:
        name, texts[name] = bench_scenario_text(TIMING_SCENARIO, 100.0, plan.hog_duration, REPEAT_PERIOD)
        scen["hog"] = name
    overlay = config_overlay(work, texts)
    env_rig = {**env, "TIFS_CONFIG_DIR": str(overlay)}
    out: dict[str, Any] = {"benchmark": "rig_latency", "hops": LATENCY_HOPS, "rates": [], "targets": []}
    for rate in plan.rig_rates:
        try:
            entry = _rig_latency_at(rate, plan, work, progress, memory_out, scen[rate], env, env_rig)
            if rate == 100.0 and plan.hog_duration:
                entry["runs"].append(_rig_beside_hog(plan, work, progress, memory_out, scen["hog"], env_rig))
        except Exception as exc:  # the other rate still runs; the failure is part of the result
            progress(f"{rate:g} Hz FAILED: {type(exc).__name__}: {exc}")
            entry = {"rate_hz": rate, "error": f"{type(exc).__name__}: {exc}", "runs": []}
        out["rates"].append(entry)
        if "error" not in entry:
            out["targets"] += _rig_targets(entry)
    if any("error" in e for e in out["rates"]):
        out["error"] = "; ".join(f"{e['rate_hz']:g} Hz: {e['error']}" for e in out["rates"] if "error" in e)
    return out


def _rig_latency_at(
    rate: float,
    plan: Plan,
    work: Path,
    progress: Progress,
    memory_out: dict | None,
    scenario: str,
    env: dict[str, str],
    env_rig: dict[str, str],
) -> dict[str, Any]:
    """Baselines, the engaged real-time run and, if it stopped early, the disengaged one, at one rate."""
    duration = plan.rig_duration_at(rate)
    frames_expected = int(round(duration * rate)) - 1
    entry: dict[str, Any] = {"rate_hz": rate, "scenario": scenario, "duration_s": duration}
    entry["load_avg_before"] = list(os.getloadavg())
    entry["baselines"] = _baselines(rate, plan.baseline_duration, env, progress)
    timeout = duration * 3 + 180
    progress(f"{rate:g} Hz: tifs rig --clock realtime, engaged, {duration:g} s")
    cmd = tifs_command("rig", "--clock", "realtime", "--scenario", scenario)
    run = run_rig(
        [*cmd, "--out", str(work / f"rig_{rate:g}hz_engaged")],
        env_rig,
        work / f"rig_{rate:g}hz_engaged",
        timeout,
        progress,
    )
    runs = [{"kind": "engaged", **analyze_rig_run(run, rate, frames_expected)}]
    merge_memory(memory_out, run["memory"], f"rig_latency {rate:g} Hz engaged")
    progress(
        f"{rate:g} Hz: engaged run: exit {run['exit_status']}, {runs[0]['frames_published']} of "
        f"{frames_expected} frames published" + (f"; {runs[0]['error']}" if runs[0]["error"] else "")
    )
    if plan.rig_fallback and runs[0]["frames_published"] < 0.95 * frames_expected:
        progress(f"{rate:g} Hz: the engaged run stopped early; the same rig disengaged, {duration:g} s")
        d_out = work / f"rig_{rate:g}hz_disengaged"
        dcmd = [
            sys.executable,
            str(bench_script("rig_disengaged.py")),
            "--scenario",
            scenario,
            "--clock",
            "realtime",
            "--out",
            str(d_out),
        ]
        run = run_rig(dcmd, env_rig, d_out, timeout, progress)
        runs.append({"kind": "disengaged", **analyze_rig_run(run, rate, frames_expected)})
        merge_memory(memory_out, run["memory"], f"rig_latency {rate:g} Hz disengaged")
        progress(f"{rate:g} Hz: disengaged run: exit {run['exit_status']}, {runs[1]['frames_published']} frames")
    entry["runs"] = runs
    entry["load_avg_after"] = list(os.getloadavg())
    return entry


def _rig_beside_hog(
    plan: Plan, work: Path, progress: Progress, memory_out: dict | None, scenario: str, env_rig: dict[str, str]
) -> dict[str, Any]:
    """The engaged real-time rig at 100 Hz beside a CPU hog: one busy process per core at normal priority (as on
    a shared lab PC during a compile), started before the rig and stopped after it."""
    duration = plan.hog_duration
    frames_expected = int(round(duration * 100.0)) - 1
    n = os.cpu_count() or 1
    progress(f"100 Hz beside a CPU hog ({n} busy processes): tifs rig --clock realtime, engaged, {duration:g} s")
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    try:
        out = work / "rig_100hz_hog"
        cmd = tifs_command("rig", "--clock", "realtime", "--scenario", scenario, "--out", str(out))
        run = run_rig(cmd, env_rig, out, duration * 3 + 180, progress)
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    merge_memory(memory_out, run["memory"], "rig_latency 100 Hz beside a CPU hog")
    res = {"kind": "engaged beside a CPU hog", "hog_processes": n, **analyze_rig_run(run, 100.0, frames_expected)}
    progress(f"100 Hz beside a CPU hog: exit {run['exit_status']}, {res['frames_published']} frames published")
    return res


def _rig_targets(entry: dict[str, Any]) -> list[dict[str, Any]]:
    rate = entry["rate_hz"]
    base = entry["baselines"]
    hop99 = base["pingpong"]["per_hop"]["p99_ms"]
    loop99 = base["sleep_loop"]["p99_ms"]
    rows = []
    for run in entry["runs"]:
        tag = f"{rate:g} Hz {run['kind']}"
        lat = (run.get("latency") or {}).get("pilot_to_cmd") or {}
        p99 = lat.get("p99_ms")
        note = f"{lat.get('n', 0)} frames; exit {run['exit_status']}"
        if run.get("trip_frame") is not None:
            note += f"; {run.get('trip_kind') or 'a'} trip at frame {run['trip_frame']} (frames after it included)"
        if run.get("error"):
            note += f"; stopped: {run['error']}"
        engaged = run.get("engaged_frames_flown")
        rows.append(
            target(
                f"{tag}: engaged frames flown without a trip",
                engaged,
                run.get("frames_expected_engaged"),
                unit="frames",
                target_text="every frame after the engage, no trip",
                higher_is_better=True,
                note=note,
            )
        )
        if rate == 100.0 and run["kind"] == "engaged":
            rows.append(
                target(
                    f"{tag}: p99 pilot force to surface command at the servos",
                    p99,
                    LATENCY_P99_100HZ_MS,
                    unit="ms",
                    target_text=f"<= {LATENCY_P99_100HZ_MS:g} ms",
                    note=note,
                )
            )
        limit = LATENCY_HOP_FACTOR * LATENCY_HOPS * hop99 if hop99 is not None else None
        rows.append(
            target(
                f"{tag}: p99 latency against {LATENCY_HOPS} ping-pong hops",
                p99,
                limit,
                unit="ms",
                baseline=hop99,
                baseline_name="per-hop p99",
                target_text=f"<= {LATENCY_HOP_FACTOR:g} x {LATENCY_HOPS} x hop p99",
                note=note,
            )
        )
        for node, d in (run.get("lateness") or {}).items():
            lim = LATENESS_FACTOR * loop99 if loop99 is not None else None
            rows.append(
                target(
                    f"{tag}: p99 frame lateness, {node}",
                    d.get("p99_ms"),
                    lim,
                    unit="ms",
                    baseline=loop99,
                    baseline_name="bare loop p99",
                    target_text=f"<= {LATENESS_FACTOR:g} x bare loop p99",
                    note=f"{d.get('over_one_period', 0)} frames over a period, {d.get('frames_missing', 0)} missing",
                )
            )
    return rows
