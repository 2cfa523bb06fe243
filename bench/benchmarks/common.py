"""What every benchmark shares: the plan (full or tiny), the progress lines, the verdict rows (a figure beside its
same-run baseline and its target), the results table and JSON, the machine's description and running a child
process to completion with its CPU time and peak memory."""

from __future__ import annotations

import importlib.util
import json
import math
import os
import platform
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tifs_vss.cli import progress as progress_mod
from tifs_vss.core.contract.config import repo_root
from tifs_vss.rig import ros_domain

BENCH_DIR = repo_root() / "bench"
RESULTS_DIR = BENCH_DIR / "results"
RECORDER_MULTIPLE = 10  # the recorder sustains 10 x the rig's message rate (the recorder benchmark's target)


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


def git_head() -> str:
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


def last_json(text: str) -> dict[str, Any]:
    for line in reversed(text.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            return json.loads(line)
    raise ValueError(f"no JSON line in the output: {text[-500:]!r}")


def bag_bytes(path: Path) -> int:
    """[bytes] of a bag's MCAP files."""
    return sum(f.stat().st_size for f in Path(path).glob("*.mcap"))


def json_default(x: Any) -> Any:
    """JSON of what ``json.dumps`` does not know: numpy numbers and arrays, paths."""
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    return str(x)
