"""The processes a benchmark runs and what they cost: the memory and CPU time of a process tree, sampled from
/proc (VmRSS, VmHWM, PSS, private memory), and one rig process run to its end with its tree sampled."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .common import Progress


def read_status(pid: int) -> dict[str, int]:
    out = {}
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith(("VmRSS:", "VmHWM:")):
                out[line.split(":")[0]] = int(line.split()[1])  # kB
    return out


def read_rollup(pid: int) -> dict[str, int]:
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
                st = read_status(pid)
                roll = read_rollup(pid)
            except (OSError, ValueError):
                continue
            if not st.get("VmRSS") or name.isdigit():
                continue  # exited (a zombie has no memory left), or between fork and exec (no command line yet)
            cpu = proc_cpu(pid)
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


def proc_cpu(pid: int) -> float | None:
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def merge_memory(into: dict | None, sample: dict[str, dict[str, float]], label: str) -> None:
    if into is None:
        return
    for name, rec in sample.items():
        cur = into.setdefault(name, {"rss_mb": 0.0, "hwm_mb": 0.0, "pss_mb": 0.0, "private_mb": 0.0, "runs": []})
        for k in ("rss_mb", "hwm_mb", "pss_mb", "private_mb"):
            cur[k] = max(cur[k], rec[k])
        cur["runs"].append(label)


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
