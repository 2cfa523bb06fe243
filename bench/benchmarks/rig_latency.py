"""``tifs bench <name>``: the performance benchmarks, each a figure beside a baseline measured in the
same run, with its target and whether it is met.

========================  ==============================================================================
``rig_latency``           the real-time rig (every node its own process, the recorder on) at 100 Hz and 200 Hz
                          for at least 60 s: pilot-force sample to surface command at the servo emulator
                          (p50, p99, max), every node's frame lateness, missed frames; baselines: a bare
                          sleep loop at the same rate (timer jitter) and a two-process rclpy ping-pong over
                          the same RMW (latency per hop)
``lockstep_rtf``          the lockstep graph's real-time factor at 100 Hz (target >= 5), beside the batch
                          simulator flying the same scenario in one process
``batch_vs_jsbsim``       bench/batch_vs_jsbsim.py: one run and a 256-member ensemble against JSBSim c172x
``campaign``              bench/campaign_throughput.py: ``tifs campaign`` throughput on a LocalCluster of 2
                          workers against 1 (target >= 1.6 x), interleaved rounds
``recorder``              ``tifs record`` under 10 x the rig's message rate: drops (target 0), MB/s
``reduce``                ``tifs reduce`` of a 1-hour bag of every rig topic at 100 Hz against the time
                          ``rosbags`` takes only to deserialize the same bag's messages
``memory``                resident set of every node process, the recorder and the rig (target <= 120 MB a
                          node), beside a bare rclpy node process
``all``                   every one of them (under 10 minutes), written to bench/results/<date>.json
========================  ==============================================================================

Every benchmark prints its JSON on stdout and a short table (figure, value, baseline, target, met) and its
progress on stderr. Timing is never asserted anywhere: on a shared machine a figure only means something beside
its baseline from the same run, and the load average is kept with every result. A real-time run that trips or
cannot engage is reported as it happened (exit status, the trip, frames flown); its latency figures up to that
point count and are labelled so; the benchmark never changes what it measures to turn a miss into a pass.

``--tiny`` runs every benchmark for a second or so (the test suite's mode): the same code and the same JSON, with
figures that mean nothing.

The helper programs live beside the results in the checkout's ``bench/`` directory (``baselines.py``,
``flood.py``, ``rosbags_read.py``, ``rig_disengaged.py``, ``batch_vs_jsbsim.py``); each runs as a process of its
own, as the thing it stands for does.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import importlib.util
import json
import math
import os
import platform
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tifs_vss.cli import progress as progress_mod
from tifs_vss.core.contract.config import config_dir, repo_root
from tifs_vss.rig import ros_domain

NAMES = ("rig_latency", "lockstep_rtf", "batch_vs_jsbsim", "campaign", "recorder", "reduce", "memory")
BENCH_DIR = repo_root() / "bench"
RESULTS_DIR = BENCH_DIR / "results"

# --- targets --------------------------------------------------------------------------------------------------
LATENCY_P99_100HZ_MS = 5.0  # p99 pilot-force sample to surface command at 100 Hz (5 % of the Level-1 100 ms)
LATENCY_HOP_FACTOR = 3.0  # p99 latency <= 3 x (hops x per-hop p99 of the ping-pong)
LATENESS_FACTOR = 1.5  # p99 frame lateness <= 1.5 x the bare loop's
RTF_TARGET = 5.0  # lockstep real-time factor at 100 Hz
RECORDER_MULTIPLE = 10  # the recorder sustains 10 x the rig's message rate...
RECORDER_DROPS = 0  # ...with no drop
NODE_RSS_MB = 120.0  # resident set of a node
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
SYNTH_VERSION = 1  # of the synthetic 1-hour bag (part of its cache key)


@dataclass(frozen=True)
class Plan:
    """How long and how much each benchmark runs (``FULL`` or ``TINY``)."""

    def rig_duration_at(self, rate: float) -> float:
        """[s] of the real-time rig flight at ``rate``."""
        return self.rig_duration_100hz if rate == 100.0 else self.rig_duration

    rig_rates: tuple[float, ...] = (100.0, 200.0)
    rig_duration: float = 60.0  # [s] flown at each rate but 100 Hz (at least 60 s)
    rig_duration_100hz: float = 600.0  # [s] at 100 Hz: ten minutes engaged
    hog_duration: float = 60.0  # [s] at 100 Hz beside a CPU hog (one busy process per core); 0: not flown
    baseline_duration: float = 10.0  # [s] of the sleep loop and of the ping-pong at each rate
    lockstep_scenario: str = "elevator_step"
    lockstep_duration: float | None = None  # [s] (None: the scenario's)
    batch_duration: float | None = None
    batch_ensembles: tuple[int, ...] = (256,)
    batch_rounds: int = 1
    campaign_seeds: int = 40  # the Section 4.4.4 Monte Carlo, seeds flown at each worker count
    campaign_members: int = 5  # seeds a task
    campaign_duration: float = 2.0  # [s] counted of each flight
    campaign_rounds: int = 2
    recorder_multiples: tuple[int, ...] = (1, RECORDER_MULTIPLE)
    recorder_duration: float = 10.0  # [s] of flooding at each multiple
    reduce_hours: float = 1.0
    reduce_scenario: str = "rudder_doublet_flight_1"  # the segment: turbulence, engaged, a doublet
    reduce_segment: float | None = None  # [s] of the segment (None: the scenario's)
    memory_duration: float = 3.0  # [s] of lockstep flight when memory runs alone
    rig_fallback: bool = True  # fly the rig disengaged when the engaged run stops early
    cache: bool = True  # keep the synthetic hour for the next run


FULL = Plan()
TINY = Plan(
    rig_rates=(100.0,),
    rig_duration=1.6,
    rig_duration_100hz=1.6,
    hog_duration=0.0,
    baseline_duration=0.5,
    lockstep_duration=1.5,
    batch_duration=0.2,
    batch_ensembles=(4,),
    campaign_seeds=2,
    campaign_members=1,
    campaign_duration=1.0,
    campaign_rounds=1,
    recorder_multiples=(RECORDER_MULTIPLE,),
    recorder_duration=0.5,
    reduce_hours=20.0 / 3600.0,
    reduce_segment=2.0,
    memory_duration=1.5,
    rig_fallback=False,
    cache=False,
)


# --- small helpers -------------------------------------------------------------------------------------------
class Progress:
    """The benchmarks' progress (:mod:`tifs_vss.cli.progress`): a bar over the benchmarks, and above it one line per
    step (elapsed time of the whole invocation, benchmark, what is happening). Silent when stderr is not a
    terminal, unless ``show="on"``; ``quiet`` silences it."""

    def __init__(self, stream=None, quiet: bool = False, total: int | None = None, show: str = "auto"):
        self.t0 = time.monotonic()
        self.quiet = quiet
        self.name = ""
        self.bar = progress_mod.Progress("bench", total, unit="benchmark", show="off" if quiet else show, stream=stream)

    def start(self, name: str) -> None:
        """The next benchmark begins (the bar counts those done)."""
        if self.name:
            self.bar.step(n=1)
        self.name = name
        self.bar.doing(name)

    def __call__(self, text: str) -> None:
        el = time.monotonic() - self.t0
        self.bar.note(f"[bench {el:6.1f} s] {self.name}: {text}")

    def close(self) -> None:
        self.bar.close()


def dist(values_s: Iterable[float], period: float | None = None) -> dict[str, Any]:
    """p50/p99/max [ms] of times in seconds; with ``period`` also how many exceed one frame period."""
    v = np.asarray([x for x in values_s if x is not None and math.isfinite(x)], dtype=float)
    out: dict[str, Any] = {"n": int(v.size)}
    if v.size:
        out.update(
            p50_ms=float(np.percentile(v, 50) * 1e3),
            p99_ms=float(np.percentile(v, 99) * 1e3),
            max_ms=float(v.max() * 1e3),
            mean_ms=float(v.mean() * 1e3),
        )
    else:
        out.update(p50_ms=None, p99_ms=None, max_ms=None, mean_ms=None)
    if period is not None:
        out["over_one_period"] = int(np.sum(v > period))
    return out


def target(
    name: str,
    value: float | None,
    limit: float | None,
    *,
    unit: str,
    target_text: str,
    baseline: float | None = None,
    baseline_name: str = "",
    baseline_unit: str | None = None,
    higher_is_better: bool = False,
    note: str = "",
) -> dict[str, Any]:
    """One row of a benchmark's verdict: figure, its baseline, the target and met (None: not measurable)."""
    met = None
    if value is not None and limit is not None and math.isfinite(value) and math.isfinite(limit):
        met = bool(value >= limit) if higher_is_better else bool(value <= limit)
    return {
        "name": name,
        "value": value,
        "unit": unit,
        "baseline": baseline,
        "baseline_name": baseline_name,
        "baseline_unit": unit if baseline_unit is None else baseline_unit,
        "limit": limit,
        "target": target_text,
        "met": met,
        "note": note,
    }


def _fmt(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:,.0f}" if abs(x) >= 1000 else f"{x:.3g}"
    return str(x)


def table(results: Iterable[dict[str, Any]]) -> str:
    """The short table of one or more benchmark results."""
    rows = [("benchmark", "figure", "value", "baseline", "target", "met")]
    for res in results:
        for t in res.get("targets", []):
            base = f"{_fmt(t['baseline'])} {t['baseline_unit']} ({t['baseline_name']})"
            base = base if t["baseline"] is not None else "-"
            met = {True: "met", False: "MISSED", None: "n/a"}[t["met"]]
            rows.append((res["benchmark"], t["name"], f"{_fmt(t['value'])} {t['unit']}", base, t["target"], met))
    widths = [min(60, max(len(r[i]) for r in rows)) for i in range(6)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def machine() -> dict[str, Any]:
    return {
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "load_avg": list(os.getloadavg()),
        "rmw": os.environ.get("RMW_IMPLEMENTATION", ""),
    }


def _git_head() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo_root(), capture_output=True, text=True, timeout=10)
        return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def ros_env() -> dict[str, str]:
    """Environment of every child: loopback DDS and a ROS domain of the bench's own (the test session's under
    pytest; else the first free one of 120..229, locked as test/conftest.py locks them), so a benchmark never
    talks to another rig on the machine."""
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env["PYTHONUNBUFFERED"] = "1"
    if "TIFS_TEST_DOMAIN" in os.environ:
        env["ROS_DOMAIN_ID"] = os.environ["TIFS_TEST_DOMAIN"]
        return env
    env["ROS_DOMAIN_ID"] = str(ros_domain.take_domain())
    return env


def bench_script(name: str) -> Path:
    path = BENCH_DIR / name
    if not path.is_file():
        raise FileNotFoundError(f"{path}: tifs bench runs from a checkout (bench/ holds its helper programs)")
    return path


def load_bench_script(name: str) -> Any:
    """A helper program of bench/ imported as a module (its functions run in this process)."""
    spec = importlib.util.spec_from_file_location(f"bench_{Path(name).stem}", bench_script(name))
    mod = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(mod)
    return mod


def tifs_command(*args: str) -> list[str]:
    """``tifs <args>`` as this interpreter runs it."""
    return [sys.executable, "-m", "tifs_vss.cli", *map(str, args)]


@dataclass
class ChildResult:
    returncode: int
    wall_s: float
    cpu_s: float
    max_rss_mb: float
    stdout: str
    stderr: str


def run_child(cmd: Sequence[str], env: dict[str, str], timeout: float, stdout_path: Path | None = None) -> ChildResult:
    """Run a process to completion: wall time, its CPU time and peak resident set (wait4 rusage)."""
    out = open(stdout_path, "w") if stdout_path else subprocess.PIPE
    t0 = time.perf_counter()
    p = subprocess.Popen(list(cmd), stdout=out, stderr=subprocess.PIPE, text=True, env=env)
    err_chunks: list[str] = []
    out_chunks: list[str] = []
    readers = [threading.Thread(target=lambda: err_chunks.append(p.stderr.read()), daemon=True)]
    if stdout_path is None:  # both pipes drained while it runs: a large output must not block the child
        readers.append(threading.Thread(target=lambda: out_chunks.append(p.stdout.read()), daemon=True))
    for r in readers:
        r.start()
    deadline = time.monotonic() + timeout
    while True:
        pid, status, ru = os.wait4(p.pid, os.WNOHANG)
        if pid:
            break
        if time.monotonic() > deadline:  # os.kill, not Popen's: its poll() would reap the child before wait4
            os.kill(p.pid, signal.SIGINT)
            for _ in range(50):
                pid, status, ru = os.wait4(p.pid, os.WNOHANG)
                if pid:
                    break
                time.sleep(0.1)
            if not pid:
                os.kill(p.pid, signal.SIGKILL)
                pid, status, ru = os.wait4(p.pid, 0)
            break
        time.sleep(0.02)
    wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    for r in readers:
        r.join(timeout=5)
    if stdout_path is None:
        stdout_text = "".join(out_chunks)
    else:
        out.close()
        stdout_text = Path(stdout_path).read_text()
    return ChildResult(
        p.returncode, wall, ru.ru_utime + ru.ru_stime, ru.ru_maxrss / 1024.0, stdout_text, "".join(err_chunks)
    )


def _last_json(text: str) -> dict[str, Any]:
    for line in reversed(text.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            return json.loads(line)
    raise ValueError(f"no JSON line in the output: {text[-500:]!r}")


# --- memory: the process tree of a rig -----------------------------------------------------------------------
def _read_status(pid: int) -> dict[str, int]:
    out = {}
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith(("VmRSS:", "VmHWM:")):
                out[line.split(":")[0]] = int(line.split()[1])  # kB
    return out


def _read_rollup(pid: int) -> dict[str, int]:
    out = {}
    with contextlib.suppress(OSError), open(f"/proc/{pid}/smaps_rollup") as f:
        for line in f:
            key = line.split(":")[0]
            if key in ("Pss", "Private_Clean", "Private_Dirty"):
                out[key] = int(line.split()[1])
    return out


def _process_name(pid: int) -> str:
    with open(f"/proc/{pid}/cmdline", "rb") as f:
        args = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
    for a in args:
        if a.startswith("__node:="):
            return a.split(":=", 1)[1]
        if a.endswith(".params.yaml"):  # a composed process: the rig names its parameter file after it
            return Path(a).name[: -len(".params.yaml")]
    if "record" in args and "tifs_vss.cli" in args:
        return "recorder"
    if "servo-box" in args and "tifs_vss.cli" in args:
        return "servo_box"
    return Path(args[0]).name if args else str(pid)


def _children(root: int) -> list[int]:
    kids: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            kids.setdefault(ppid, []).append(int(d))
    out, todo = [], [root]
    while todo:
        p = todo.pop()
        for c in kids.get(p, []):
            out.append(c)
            todo.append(c)
    return out


class TreeSampler:
    """Samples the resident set of a process and its descendants every ``period`` s (VmRSS, VmHWM, PSS,
    private memory from /proc), keeping the peak of each by process name, and the CPU time each has used."""

    def __init__(self, root: int, root_name: str = "rig", period: float = 0.5):
        self.root, self.root_name, self.period = root, root_name, period
        self.peak: dict[str, dict[str, float]] = {}
        self.cpu_series: dict[str, list[tuple[float, float]]] = {}  # name -> [(monotonic time, CPU s so far)]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _sample(self) -> None:
        for pid in [self.root, *_children(self.root)]:
            try:
                name = self.root_name if pid == self.root else _process_name(pid)
                st = _read_status(pid)
                roll = _read_rollup(pid)
            except (OSError, ValueError):
                continue
            if not st.get("VmRSS") or name.isdigit():
                continue  # exited (a zombie has no memory left), or between fork and exec (no command line yet)
            cpu = _proc_cpu(pid)
            rec = self.peak.setdefault(name, {"rss_mb": 0.0, "hwm_mb": 0.0, "pss_mb": 0.0, "private_mb": 0.0})
            if cpu is not None:
                rec["cpu_s"] = max(rec.get("cpu_s", 0.0), cpu)  # user + system CPU time so far
                self.cpu_series.setdefault(name, []).append((time.monotonic(), cpu))
            rec["rss_mb"] = max(rec["rss_mb"], st.get("VmRSS", 0) / 1024)
            rec["hwm_mb"] = max(rec["hwm_mb"], st.get("VmHWM", 0) / 1024)
            rec["pss_mb"] = max(rec["pss_mb"], roll.get("Pss", 0) / 1024)
            priv = roll.get("Private_Clean", 0) + roll.get("Private_Dirty", 0)
            rec["private_mb"] = max(rec["private_mb"], priv / 1024)

    def _loop(self) -> None:
        while not self._stop.is_set():
            self._sample()
            self._stop.wait(self.period)

    def stop(self) -> dict[str, dict[str, float]]:
        self._stop.set()
        self._thread.join(timeout=5)
        return self.peak


# --- the rig runs --------------------------------------------------------------------------------------------
TIMING_SCENARIO = "elevator_doublet"  # Figure 5.2's doublet, flown again every REPEAT_PERIOD s (bench_scenario_text)
REPEAT_PERIOD = 10.0  # [s]: the doublet (2 s) and 8 s of settling; the model following holds through every one


def bench_scenario_text(base: str, rate: float, duration: float, repeat: float | None = None) -> tuple[str, str]:
    """(name, YAML) of a scenario: ``base`` from config/scenarios at ``rate`` for ``duration`` seconds; with
    ``repeat``, its inputs are flown again every ``repeat`` seconds to the end (a flight whose model following
    holds for as long as the benchmark flies, so that a trip is the schedule's, not the law's)."""
    import yaml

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


def run_rig(
    cmd: Sequence[str], env: dict[str, str], out_dir: Path, timeout: float, progress: Progress
) -> dict[str, Any]:
    """Run one rig process, sampling its process tree's memory; its summary.json and exit status."""
    out_dir.mkdir(parents=True, exist_ok=True)
    log = open(out_dir / "rig_stdout.log", "w")
    t0 = time.perf_counter()
    p = subprocess.Popen(list(cmd), stdout=log, stderr=subprocess.STDOUT, text=True, env=env)
    sampler = TreeSampler(p.pid)
    try:
        p.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        progress(f"the rig did not finish in {timeout:g} s: SIGINT")
        p.send_signal(signal.SIGINT)
        p.wait(timeout=60)
    memory = sampler.stop()
    cpu_series = sampler.cpu_series
    log.close()
    wall = time.perf_counter() - t0
    summary_path = out_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    text = (out_dir / "rig_stdout.log").read_text()
    return {
        "command": [str(c) for c in cmd],
        "cpu_s": {name: rec.get("cpu_s") for name, rec in memory.items()},
        "exit_status": p.returncode,
        "process_wall_s": wall,
        "summary": summary,
        "memory": memory,
        "cpu_series": cpu_series,
        "log_tail": text.strip().splitlines()[-12:],
        "out_dir": str(out_dir),
    }


def _bag_timing(bag_path: Path) -> dict[str, dict[str, np.ndarray]]:
    """Per topic: frame, header stamp, log (receive) time and publish (source) time of every message [s]."""
    from tifs_vss.io import bag, cdr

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
    from tifs_vss.core.contract import signals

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
    from tifs_vss.core.contract import signals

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
    from tifs_vss.core.contract import signals

    period = 1.0 / rate
    summary = run["summary"]
    diag = summary.get("diagnostics") or {}
    engaged_frames = [
        int(s["frame"])
        for s in summary.get("status_history") or []
        if int(s["state"]) == signals.VssStatus.STATE_ENGAGED
    ]
    trip = _trip_frame(summary)
    res: dict[str, Any] = {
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
    af = diag.get("airframe") or {}
    res["airframe"] = {
        k: af.get(k)
        for k in (
            "master_frame",
            "frames_late",
            "frames_overrun",
            "lateness_ms_p50",
            "lateness_ms_p99",
            "lateness_ms_max",
            "compute_ms_p50",
            "compute_ms_p99",
        )
    }
    res["diagnostics_window"] = {  # RingStats of the nodes: their last 2048 frames
        n: {
            k: d.get(k)
            for k in ("frames_computed", "frames_skipped", "compute_ms_p50", "compute_ms_p99", "compute_ms_max")
            + ("output_age_ms_p50", "output_age_ms_p99", "output_age_ms_max")
        }
        for n, d in diag.items()
        if isinstance(d, dict)
    }
    se = diag.get("servo_emulator") or {}
    res["servo_emulator_cmd_age_window"] = {
        k: se.get(f"cmd.latency_ms_{k}") for k in ("p50", "p99", "max")
    }  # receive at the servo emulator minus the frame's deadline
    bag_dir = summary.get("bag")
    if not bag_dir or not Path(bag_dir).exists():
        res.update(latency=None, lateness=None, frames_published=0, flown_s=0.0, note="no bag recorded")
        return res
    timing = _bag_timing(Path(bag_dir))
    tifs = timing.get("/tifs/state")
    published = sorted(set(tifs["frame"].tolist())) if tifs is not None else []
    published = [k for k in published if k >= 1]  # frame 0 is published while held, before release
    res["frames_published"] = len(published)
    res["frames_not_published"] = max(0, frames_expected - len(published))  # overruns, or a stop before the end
    res["flown_s"] = len(published) * period
    res["frames_missed_by_airframe"] = max(0, (published[-1] - published[0] + 1 - len(published))) if published else 0
    start = res["engaged_at_frame"]
    end = trip if trip is not None else (published[-1] if published else None)
    res["engaged_frames_flown"] = end - start if start is not None and end is not None else 0
    res["frames_expected_engaged"] = frames_expected - (start if start is not None else int(rate))
    res["cpu_ms_per_frame"] = _cpu_per_frame(run, summary, rate)
    # latency: the source time of pilot[k] (pilot_source's publish) to the receive time of cmd[k] at a subscriber
    # of the command topic (the recorder, beside the servo emulator; same topic, same QoS, same machine)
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
    res["latency"] = lat
    # frame lateness of every node: source time of its output of frame k minus frame k's deadline (the stamp the
    # frame master gave it); per node the later of its topics; frames it never published in the flown span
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
    res["lateness"] = lateness
    return res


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
    sleep = _last_json(r.stdout)
    progress(f"{rate:g} Hz: rclpy ping-pong, {duration:g} s")
    echo = subprocess.Popen(
        [sys.executable, script, "echo"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env
    )
    try:
        echo.stdout.readline()  # "ready"
        r = run_child(
            [sys.executable, script, "ping", "--rate", str(rate), "--duration", str(duration)], env, duration + 60
        )
        ping = _last_json(r.stdout)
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
    _merge_memory(memory_out, run["memory"], f"rig_latency {rate:g} Hz engaged")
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
        _merge_memory(memory_out, run["memory"], f"rig_latency {rate:g} Hz disengaged")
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
    _merge_memory(memory_out, run["memory"], "rig_latency 100 Hz beside a CPU hog")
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


def _merge_memory(into: dict | None, sample: dict[str, dict[str, float]], label: str) -> None:
    if into is None:
        return
    for name, rec in sample.items():
        cur = into.setdefault(name, {"rss_mb": 0.0, "hwm_mb": 0.0, "pss_mb": 0.0, "private_mb": 0.0, "runs": []})
        for k in ("rss_mb", "hwm_mb", "pss_mb", "private_mb"):
            cur[k] = max(cur[k], rec[k])
        cur["runs"].append(label)


# --- lockstep ------------------------------------------------------------------------------------------------
def bench_lockstep_rtf(plan: Plan, work: Path, progress: Progress, memory_out: dict | None = None) -> dict[str, Any]:
    """Figure 2: the lockstep graph's real-time factor at 100 Hz, the batch simulator's beside it."""
    from tifs_vss.core.sim import batch
    from tifs_vss.core.sim import scenario as scenario_mod

    env = ros_env()
    sc = scenario_mod.load(plan.lockstep_scenario)
    duration = plan.lockstep_duration or sc.duration
    progress(f"batch simulator, {sc.name}, {duration:g} s (the baseline: the same blocks in one process)")
    bs = batch.BatchSimulator(sc.name, batch.Settings(duration=duration))
    br = bs.run()
    batch_rtf = br.frames_per_second / sc.frame_rate
    progress(f"tifs rig --clock lockstep --scenario {sc.name}, {duration:g} s simulated")
    out_dir = work / "lockstep"
    cmd = tifs_command("rig", "--clock", "lockstep", "--scenario", sc.name, "--out", str(out_dir))
    if plan.lockstep_duration is not None:
        cmd += ["--duration", str(duration)]
    run = run_rig(cmd, env, out_dir, duration * 20 + 180, progress)
    _merge_memory(memory_out, run["memory"], "lockstep_rtf")
    summary = run["summary"]
    n_frames = int(round(duration * sc.frame_rate))
    wall = summary.get("wall_time_s")
    sim_s = (n_frames - 1) / sc.frame_rate
    rtf = sim_s / wall if wall else None
    processes = len(summary.get("exit_codes") or {}) + 1 + (1 if summary.get("recorder") else 0)
    res = {
        "benchmark": "lockstep_rtf",
        "scenario": sc.name,
        "frame_rate_hz": sc.frame_rate,
        "simulated_s": sim_s,
        "frames": n_frames,
        "rig_exit_status": run["exit_status"],
        "rig_error": summary.get("error"),
        "processes": processes,
        "node_processes": len(summary.get("exit_codes") or {}),
        "flying_wall_s": wall,
        "frames_per_second": (n_frames - 1) / wall if wall else None,
        "real_time_factor": rtf,
        "batch": {"frames_per_second": br.frames_per_second, "real_time_factor": batch_rtf, "frames": br.n_frames},
        "latency": summary.get("latency"),
        "recorder": summary.get("recorder"),
        "process_cpu_s": run["cpu_s"],
        "process_wall_s": run["process_wall_s"],
        "compute_ms_p50": {
            n: d.get("compute_ms_p50") for n, d in (summary.get("diagnostics") or {}).items() if isinstance(d, dict)
        },
        "log_tail": run["log_tail"],
    }
    res["targets"] = [
        target(
            f"real-time factor, {res['node_processes']} node processes + recorder + rig, {sc.frame_rate:g} Hz",
            rtf,
            RTF_TARGET,
            unit="x",
            baseline=batch_rtf,
            baseline_name="batch simulator, one process",
            target_text=f">= {RTF_TARGET:g} x",
            higher_is_better=True,
            note=f"exit {run['exit_status']}",
        )
    ]
    return res


# --- batch against JSBSim ------------------------------------------------------------------------------------
def bench_batch_vs_jsbsim(plan: Plan, work: Path, progress: Progress, memory_out: dict | None = None) -> dict[str, Any]:
    """Figure 3: bench/batch_vs_jsbsim.py's interleaved comparison."""
    mod = load_bench_script("batch_vs_jsbsim.py")
    progress(f"{plan.batch_rounds} round(s): JSBSim c172x, one run, ensembles {list(plan.batch_ensembles)}")
    res = mod.compare("elevator_step", plan.batch_duration, list(plan.batch_ensembles), plan.batch_rounds)
    jsb = res["jsbsim"]["frames_per_second"]
    res["targets"] = [
        target(
            "one run (2 airframes, controller, servos, feel, safety trip)",
            res["single"]["frames_per_second"],
            mod.SINGLE_TARGET * jsb,
            unit="frames/s",
            baseline=jsb,
            baseline_name="JSBSim c172x",
            target_text=f">= {mod.SINGLE_TARGET:g} x JSBSim",
            higher_is_better=True,
            note=f"{res['single']['ratio_to_jsbsim']:.4f} x JSBSim",
        )
    ]
    for e in res["ensembles"]:
        res["targets"].append(
            target(
                f"ensemble of {e['members']}, vectorized",
                e["member_frames_per_second"],
                mod.ENSEMBLE_TARGET * jsb if e["members"] >= mod.MIN_ENSEMBLE else None,
                unit="member-frames/s",
                baseline=jsb,
                baseline_name="JSBSim c172x",
                baseline_unit="frames/s",
                target_text=f">= {mod.ENSEMBLE_TARGET:g} x JSBSim (>= {mod.MIN_ENSEMBLE} members)",
                higher_is_better=True,
                note=f"{e['ratio_to_jsbsim']:.3f} x JSBSim",
            )
        )
    return res


# --- campaign throughput -------------------------------------------------------------------------------------
def bench_campaign(plan: Plan, work: Path, progress: Progress, memory_out: dict | None = None) -> dict[str, Any]:
    """bench/campaign_throughput.py: the Rice campaign on a LocalCluster of 2 workers against 1."""
    mod = load_bench_script("campaign_throughput.py")
    progress(f"{plan.campaign_rounds} round(s) of 1 and 2 workers, {plan.campaign_seeds} seeds each")
    res = mod.compare(plan.campaign_seeds, plan.campaign_members, plan.campaign_duration, plan.campaign_rounds)
    res["targets"] = [
        target(
            "campaign throughput, LocalCluster of 2 workers against 1 (Section 4.4.4 Monte Carlo)",
            res["ratio"],
            mod.TARGET,
            unit="x",
            baseline=res["flights_per_second"]["1"],
            baseline_name="1 worker, flights/s",
            baseline_unit="flights/s",
            target_text=f">= {mod.TARGET:g} x one worker",
            higher_is_better=True,
            note=f"{res['flights_per_second']['2']:.3g} flights/s on 2 workers",
        )
    ]
    return res


# --- recorder ------------------------------------------------------------------------------------------------
def _bag_bytes(path: Path) -> int:
    return sum(f.stat().st_size for f in Path(path).glob("*.mcap"))


def _count_with_rosbags(path: Path) -> dict[str, int]:
    """Messages per topic, read back by the independent reader (rosbags), without deserializing."""
    from rosbags.highlevel import AnyReader

    counts: dict[str, int] = {}
    with AnyReader([Path(path)]) as reader:
        for conn, _t, _raw in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    return counts


def bench_recorder(plan: Plan, work: Path, progress: Progress, memory_out: dict | None = None) -> dict[str, Any]:
    """Figure 4: ``tifs record`` (as the rig starts it) under the rig's topics at multiples of its message rate."""
    from tifs_vss.rig import recorder as record

    sys.path.insert(0, str(BENCH_DIR))
    try:
        import flood as flood_mod  # bench/flood.py: the topic list
    finally:
        sys.path.remove(str(BENCH_DIR))
    env = ros_env()
    rig_rate = 100.0
    topics = flood_mod.rig_topics()
    rig_msgs = rig_rate * len(topics)
    out: dict[str, Any] = {
        "benchmark": "recorder",
        "rig_frame_rate_hz": rig_rate,
        "rig_topics": len(topics),
        "rig_messages_per_second": rig_msgs,
        "runs": [],
        "targets": [],
    }
    for mult in plan.recorder_multiples:
        bag_dir = work / f"recorder_x{mult}"
        if bag_dir.exists():
            shutil.rmtree(bag_dir)
        progress(f"{mult} x the rig's rate ({mult * rig_msgs:,.0f} messages/s), {plan.recorder_duration:g} s")
        rec = record.start_recorder(bag_dir, env=env)
        sampler = TreeSampler(rec.pid, "recorder")
        cpu0 = _proc_cpu(rec.pid)
        try:
            fl = run_child(
                [
                    sys.executable,
                    str(bench_script("flood.py")),
                    "--rate",
                    str(mult * rig_rate),
                    "--duration",
                    str(plan.recorder_duration),
                ],
                env,
                plan.recorder_duration * 10 + 60,
            )
            sent = _last_json(fl.stdout)
            _wait_quiet(bag_dir, 1.0, 30.0)  # the recorder drains its queues
            cpu1 = _proc_cpu(rec.pid)
        finally:
            result = rec.stop()
            mem = sampler.stop()
        counts = _count_with_rosbags(bag_dir)
        n_sent = sum(sent["sent"].values())
        in_bag = sum(counts.get(t, 0) for t in sent["sent"])
        size = _bag_bytes(bag_dir)
        run = {
            "multiple": mult,
            "target_messages_per_second": mult * rig_msgs,
            "sent": n_sent,
            "publisher_messages_per_second": sent["messages_per_second"],
            "publisher_behind_max_s": sent["behind_max_s"],
            "publisher_wall_s": sent["wall_s"],
            "in_bag": in_bag,
            "dropped": n_sent - in_bag,
            "recorder_reported_dropped": result.dropped,
            "recorder_status": result.returncode,
            "bag_bytes": size,
            "mb_per_second": size / 1e6 / sent["wall_s"],
            "payload_bytes_per_message": sent["bytes_per_message"],
            "recorder_cpu_s": (cpu1 - cpu0) if cpu0 is not None and cpu1 is not None else None,
            "recorder_memory": mem.get("recorder"),
            "per_topic_in_bag": counts,
        }
        out["runs"].append(run)
        progress(f"{mult} x: sent {n_sent}, in the bag {in_bag}, {run['mb_per_second']:.2f} MB/s")
        if mult == RECORDER_MULTIPLE:
            short = run["publisher_messages_per_second"] < 0.98 * mult * rig_msgs
            out["targets"].append(
                target(
                    f"drops at {mult} x the rig's message rate",
                    float(run["dropped"]),
                    float(RECORDER_DROPS),
                    unit="messages",
                    baseline=rig_msgs,
                    baseline_name="the rig's rate",
                    baseline_unit="messages/s",
                    target_text=f"{RECORDER_DROPS} drops at {mult * rig_msgs:,.0f} messages/s",
                    note=f"{run['mb_per_second']:.2f} MB/s written; publisher reached "
                    f"{run['publisher_messages_per_second']:,.0f} messages/s"
                    + (" (short of the rate)" if short else ""),
                )
            )
            if short:
                out["targets"][-1]["met"] = False
    return out


def _proc_cpu(pid: int) -> float | None:
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def _wait_quiet(bag_dir: Path, quiet_s: float, timeout: float) -> None:
    """Until the bag's files stop growing for ``quiet_s`` (the recorder flushes every 0.1 s)."""
    end = time.monotonic() + timeout
    last, since = -1, time.monotonic()
    while time.monotonic() < end:
        size = _bag_bytes(bag_dir)
        if size != last:
            last, since = size, time.monotonic()
        elif time.monotonic() - since >= quiet_s:
            return
        time.sleep(0.1)


# --- reduce --------------------------------------------------------------------------------------------------
def _synth_key(plan: Plan) -> str:
    from tifs_vss.core.contract import patch_panel as pp
    from tifs_vss.io import definitions

    h = hashlib.sha256()
    h.update(f"{SYNTH_VERSION} {plan.reduce_scenario} {plan.reduce_segment} {plan.reduce_hours}".encode())
    h.update((config_dir() / "scenarios" / f"{plan.reduce_scenario}.yaml").read_bytes())
    for t in sorted({t.type for t in pp.default().topics.values()}):
        h.update(definitions.message_definition(t).encode())
    return h.hexdigest()[:16]


def synthesize_hour(segment: Path, out: Path, seconds: float, frame_rate: float, progress: Progress) -> dict:
    """A ``seconds``-long bag from a recorded segment, tiled: frame k of the output is frame k mod N of the
    segment with its header stamp, frame counter, log and publish times re-stamped to k / frame_rate, written
    through :class:`tifs_vss.io.bag.BagWriter` (the recorder's writer), one message per topic per frame."""
    from tifs_vss.io import bag, cdr

    reader = bag.BagReader(segment)
    frames: dict[int, list[Any]] = {}
    offsets: dict[str, int] = {}
    for m in sorted(reader.messages(), key=lambda m: m.log_time):
        try:
            _s, _fid, k = cdr.peek_header(m.data)
        except bag.BagError:
            continue
        if k is None:
            continue
        frames.setdefault(k, []).append(m)
        if m.topic not in offsets:
            n = struct.unpack_from("<I", m.data, 12)[0]
            offsets[m.topic] = 4 + ((16 + n - 4 + 7) & ~7)  # the frame counter after the header (peek_header)
    keys = sorted(frames)
    if not keys:
        raise RuntimeError(f"{segment}: no frame-synchronous messages")
    total = int(round(seconds * frame_rate))
    dt_ns = int(round(1e9 / frame_rate))
    custom = dict(reader.custom_data)
    custom.update(label=f"tifs bench: {seconds / 3600:g} h tiled from {reader.name}", source="tifs bench reduce")
    t0 = time.perf_counter()
    messages = 0
    with bag.BagWriter(out, custom_data=custom, overwrite=True) as w:
        w.add_patch_panel_topics()
        pack_time, pack_frame = struct.Struct("<iI").pack_into, struct.Struct("<Q").pack_into
        for k in range(total):
            ns = k * dt_ns
            sec, nsec = divmod(ns, 1_000_000_000)
            for m in frames[keys[k % len(keys)]]:
                b = bytearray(m.data)
                pack_time(b, 4, sec, nsec)
                pack_frame(b, offsets[m.topic], k)
                w.write(m.topic, b, ns, ns)
                messages += 1
            if k and k % (total // 10 or 1) == 0:
                progress(f"synthesizing: {100 * k / total:.0f} % ({messages:,} messages)")
    return {
        "messages": messages,
        "frames": total,
        "seconds": seconds,
        "synth_s": time.perf_counter() - t0,
        "segment_frames": len(keys),
        "bytes": _bag_bytes(out),
    }


def bench_reduce(plan: Plan, work: Path, progress: Progress, memory_out: dict | None = None) -> dict[str, Any]:
    """Figure 5: ``tifs reduce`` of a 1-hour bag against rosbags deserializing the same bag, same run."""
    from tifs_vss.core.sim import scenario as scenario_mod

    env = ros_env()
    sc = scenario_mod.load(plan.reduce_scenario)
    seconds = plan.reduce_hours * 3600.0
    key = _synth_key(plan)
    cache_root = Path(os.environ.get("TIFS_BENCH_CACHE", Path.home() / ".cache" / "tifs_vss" / "bench"))
    hour = (cache_root if plan.cache else work) / f"reduce_{seconds:g}s_{key}"
    info_path = hour / "bench_synth.json"
    if plan.cache and info_path.is_file():
        synth = {**json.loads(info_path.read_text()), "reused_cache": True}
        progress(f"the synthetic {seconds:g} s bag from the cache: {hour}")
    else:
        seg_dir = work / "reduce_segment"
        if seg_dir.exists():
            shutil.rmtree(seg_dir)
        progress(f"segment: tifs sim --scenario {sc.name} (batch simulator)")
        cmd = tifs_command("sim", "--scenario", sc.name, "-o", str(seg_dir), "--progress", "off")
        if plan.reduce_segment is not None:
            cmd += ["--duration", str(plan.reduce_segment)]
        r = run_child(cmd, env, 600)
        if r.returncode != 0:
            raise RuntimeError(f"tifs sim failed ({r.returncode}): {r.stderr[-800:]}")
        progress(f"synthesizing {seconds:g} s at {sc.frame_rate:g} Hz")
        synth = synthesize_hour(seg_dir / sc.name, hour, seconds, sc.frame_rate, progress)
        synth["reused_cache"] = False
        info_path.write_text(json.dumps(synth))
    for f in hour.glob("*.mcap"):  # into the page cache, so neither reader pays the first read from disk
        with open(f, "rb") as fh:
            while fh.read(1 << 24):
                pass
    report = work / "reduce_report"
    if report.exists():
        shutil.rmtree(report)
    # Both at once, each a process of its own: on a shared machine whose load changes by the minute, the two
    # then run under the same conditions (on an idle two-core machine each simply has a core).
    progress(f"tifs reduce and, beside it, rosbags reading and deserializing every message ({synth['messages']:,})")
    jobs = {
        "rosbags": [sys.executable, str(bench_script("rosbags_read.py")), str(hour)],
        "reduce": tifs_command("reduce", str(hour), "-o", str(report), "--quiet"),
    }
    done: dict[str, ChildResult] = {}
    threads = [
        threading.Thread(target=lambda k=k, c=c: done.__setitem__(k, run_child(c, env, 3600))) for k, c in jobs.items()
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    rb, rr = done["rosbags"], done["reduce"]
    if rb.returncode != 0:
        raise RuntimeError(f"rosbags_read failed: {rb.stderr[-800:]}")
    if rr.returncode != 0:
        raise RuntimeError(f"tifs reduce failed ({rr.returncode}): {rr.stderr[-800:]}")
    rosbags = {
        **_last_json(rb.stdout),
        "process_wall_s": rb.wall_s,
        "process_cpu_s": rb.cpu_s,
        "max_rss_mb": rb.max_rss_mb,
    }
    progress(f"rosbags {rb.wall_s:.1f} s (CPU {rb.cpu_s:.1f} s), tifs reduce {rr.wall_s:.1f} s (CPU {rr.cpu_s:.1f} s)")
    from tifs_vss.reduction import data as reduce_mod

    needed_topics = sorted({_topic_of(n) for n in reduce_mod.needed_signals()} & set(rosbags["per_topic"]))
    res = {
        "benchmark": "reduce",
        "bag": {**synth, "path": str(hour), "topics": len(rosbags["per_topic"]), "scenario": sc.name},
        "tifs_reduce": {
            "wall_s": rr.wall_s,
            "cpu_s": rr.cpu_s,
            "max_rss_mb": rr.max_rss_mb,
            "report": str(report / "index.html"),
            "topics_read": needed_topics,
        },
        "rosbags": rosbags,
        "rosbags_deserialize_s_of_reduce_topics": sum(rosbags["per_topic"][t]["deserialize_s"] for t in needed_topics),
    }
    res["targets"] = [
        target(
            f"tifs reduce, full report of a {seconds / 3600:g} h bag ({synth['messages']:,} messages)"
            if seconds >= 3600
            else f"tifs reduce, full report of a {seconds:g} s bag ({synth['messages']:,} messages)",
            rr.wall_s,
            rb.wall_s,
            unit="s",
            baseline=rb.wall_s,
            baseline_name="rosbags read + deserialize",
            target_text="< rosbags' time",
            note=f"run side by side; CPU {rr.cpu_s:.1f} s against {rb.cpu_s:.1f} s",
        )
    ]
    if res["targets"][0]["met"] and rr.wall_s == rb.wall_s:
        res["targets"][0]["met"] = False  # strictly less
    return res


def _topic_of(signal_name: str) -> str:
    from tifs_vss.core.contract import patch_panel as pp

    return pp.default().signal(signal_name).topic


# --- memory --------------------------------------------------------------------------------------------------
IDLE_NODE = (
    "import sys, time, rclpy, numpy, scipy.linalg, tifs_msgs.msg\n"
    "rclpy.init(); n = rclpy.create_node('bench_idle'); print('ready', flush=True); time.sleep(float(sys.argv[1]))\n"
)


def _idle_node_rss(env: dict[str, str]) -> dict[str, float]:
    """The baseline: a bare rclpy process (rclpy, numpy, scipy, tifs_msgs imported, one node), idle."""
    p = subprocess.Popen([sys.executable, "-c", IDLE_NODE, "30"], stdout=subprocess.PIPE, text=True, env=env)
    try:
        p.stdout.readline()
        time.sleep(0.5)
        st, roll = _read_status(p.pid), _read_rollup(p.pid)
    finally:
        p.kill()
        p.wait()
    return {
        "rss_mb": st.get("VmRSS", 0) / 1024,
        "pss_mb": roll.get("Pss", 0) / 1024,
        "private_mb": (roll.get("Private_Clean", 0) + roll.get("Private_Dirty", 0)) / 1024,
    }


def bench_memory(plan: Plan, work: Path, progress: Progress, samples: dict | None = None) -> dict[str, Any]:
    """Figure 6: the resident set of every process of the rig (from the rig runs of this invocation, or a short
    lockstep flight when run alone), against a bare rclpy node."""
    env = ros_env()
    if not samples:
        samples = {}
        progress(f"tifs rig --clock lockstep, {plan.memory_duration:g} s, sampling /proc")
        out_dir = work / "memory_rig"
        cmd = tifs_command(
            "rig",
            "--clock",
            "lockstep",
            "--scenario",
            "elevator_step",
            "--duration",
            str(plan.memory_duration),
            "--out",
            str(out_dir),
        )
        run = run_rig(cmd, env, out_dir, 300, progress)
        _merge_memory(samples, run["memory"], "memory (lockstep)")
    progress("baseline: a bare rclpy node process")
    idle = _idle_node_rss(env)
    res: dict[str, Any] = {"benchmark": "memory", "bare_rclpy_node": idle, "processes": samples, "targets": []}
    hosted = composed_processes()
    res["hosted"] = hosted
    for name in sorted(samples):
        rec = samples[name]
        peak = max(rec["rss_mb"], rec["hwm_mb"])
        n = len(hosted.get(name, ())) or (1 if name in NODE_TOPICS or name == "zenoh_servo_bridge" else 0)
        what = f"{name} ({n} nodes)" if n > 1 else name if n else f"{name} (not a node)"
        res["targets"].append(
            target(
                f"resident set, {what}",
                peak,
                NODE_RSS_MB * n if n else None,
                unit="MB",
                baseline=idle["rss_mb"],
                baseline_name="bare rclpy node",
                target_text=(f"<= {NODE_RSS_MB:g} MB a node" if n > 1 else f"<= {NODE_RSS_MB:g} MB") if n else "-",
                note=f"PSS {rec['pss_mb']:.0f} MB, private {rec['private_mb']:.0f} MB",
            )
        )
    return res


def composed_processes() -> dict[str, list[str]]:
    """The processes of config/rig.yaml's default layout that host more than one node: name -> nodes."""
    from tifs_vss.rig import description as rig

    desc = rig.load(rig.RIG_FILE)
    return {p: list(m) for p, m in desc.processes(desc.layout).items() if len(m) > 1}


# --- all -----------------------------------------------------------------------------------------------------
BENCHES: dict[str, Callable[..., dict[str, Any]]] = {
    "rig_latency": bench_rig_latency,
    "lockstep_rtf": bench_lockstep_rtf,
    "batch_vs_jsbsim": bench_batch_vs_jsbsim,
    "campaign": bench_campaign,
    "recorder": bench_recorder,
    "reduce": bench_reduce,
}


def run_benchmarks(names: Sequence[str], plan: Plan, work: Path, progress: Progress) -> dict[str, Any]:
    """Run the named benchmarks in order (``memory`` from the rig runs among them); the combined result."""
    t0 = time.perf_counter()
    doc: dict[str, Any] = {
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "git_head": _git_head(),
        "plan": "tiny" if plan == TINY else ("full" if plan == FULL else "custom"),
        "machine": machine(),
        "results": {},
    }
    memory: dict[str, Any] = {}
    for name in names:
        progress.start(name)
        la0 = list(os.getloadavg())
        b0 = time.perf_counter()
        try:
            if name == "memory":
                res = bench_memory(plan, work, progress, memory if len(names) > 1 else None)
            else:
                res = BENCHES[name](plan, work, progress, memory)
        except Exception as exc:  # one benchmark's failure is a result, and the others still run
            progress(f"FAILED: {type(exc).__name__}: {exc}")
            res = {"benchmark": name, "error": f"{type(exc).__name__}: {exc}", "targets": []}
        res["wall_s"] = time.perf_counter() - b0
        res["load_avg_before"], res["load_avg_after"] = la0, list(os.getloadavg())
        doc["results"][name] = res
        progress(f"done in {res['wall_s']:.0f} s (load average {la0[0]:.1f} -> {res['load_avg_after'][0]:.1f})")
    doc["wall_s"] = time.perf_counter() - t0
    doc["machine"]["load_avg_end"] = list(os.getloadavg())
    return doc


def _json_default(x: Any) -> Any:
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    return str(x)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", nargs="+", choices=(*NAMES, "all"), help="the benchmark(s), or all of them")
    p.add_argument("--tiny", action="store_true", help="seconds instead of minutes (tests): figures mean nothing")
    p.add_argument("-o", "--out", help="results file (default: all -> bench/results/<date>.json; one -> none)")
    p.add_argument("--output", dest="out", help=argparse.SUPPRESS)  # the option's earlier name
    p.add_argument("--work", help="directory for rig runs, bags and reports (default: a temporary one, removed)")
    p.add_argument("--keep", action="store_true", help="keep the work directory")
    p.add_argument("--quiet", action="store_true", help="no progress lines (the same as --progress off)")
    progress_mod.add_argument(p)


def run(args: argparse.Namespace) -> int:
    plan = TINY if args.tiny else FULL
    names = list(NAMES) if "all" in args.name else list(dict.fromkeys(args.name))
    progress = Progress(quiet=args.quiet, total=len(names), show=args.progress)
    work = Path(args.work) if args.work else Path(tempfile.mkdtemp(prefix="tifs_bench_"))
    work.mkdir(parents=True, exist_ok=True)
    try:
        doc = run_benchmarks(names, plan, work, progress)
    finally:
        progress.close()
        if not args.work and not args.keep:
            shutil.rmtree(work, ignore_errors=True)
        elif not args.quiet:
            print(f"tifs bench: work directory {work}", file=sys.stderr)
    output = args.out
    if output is None and "all" in args.name and not args.tiny:
        output = str(RESULTS_DIR / f"{time.strftime('%Y-%m-%d', time.gmtime())}.json")
    text = json.dumps(doc if len(names) > 1 else {**doc, **doc["results"][names[0]]}, indent=1, default=_json_default)
    if output:
        Path(output).parent.mkdir(parents=True, exist_ok=True)
        Path(output).write_text(text + "\n")
    print(text)
    print(table(doc["results"].values()), file=sys.stderr)
    print(
        f"tifs bench: {len(names)} benchmark(s) in {doc['wall_s']:.0f} s"
        + (f"; results in {output}" if output else ""),
        file=sys.stderr,
    )
    return 1 if any("error" in r for r in doc["results"].values()) else 0


if __name__ == "__main__":
    from tifs_vss.cli import main as _main

    sys.exit(_main(["bench", *sys.argv[1:]]))
