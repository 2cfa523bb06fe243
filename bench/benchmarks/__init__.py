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

One module per benchmark family (``rig_latency``, ``lockstep``, ``batch``, ``campaign``, ``recorder``,
``reduce``, ``memory``), ``common`` for what they share (the plan, the verdict rows beside their same-run
baselines, the table and the JSON) and ``processes`` for the processes they run and what those cost. The helper
programs live beside the results in the checkout's ``bench/`` directory (``baselines.py``, ``flood.py``,
``rosbags_read.py``, ``rig_disengaged.py``, ``batch_vs_jsbsim.py``, ``campaign_throughput.py``); each runs as a
process of its own, as the thing it stands for does.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from tifs_vss.cli import progress as progress_mod

from .batch import bench_batch_vs_jsbsim
from .campaign import bench_campaign
from .common import (
    FULL,
    RECORDER_MULTIPLE,
    RESULTS_DIR,
    TINY,
    Plan,
    Progress,
    dist,
    git_head,
    json_default,
    machine,
    ros_env,
    table,
    target,
)
from .lockstep import bench_lockstep_rtf
from .memory import bench_memory
from .recorder import bench_recorder
from .reduce import bench_reduce, synthesize_hour
from .rig_latency import LATENCY_HOPS, NODE_TOPICS, bench_rig_latency, bench_scenario_text, config_overlay

__all__ = [
    "LATENCY_HOPS",
    "NAMES",
    "NODE_TOPICS",
    "RECORDER_MULTIPLE",
    "TINY",
    "Progress",
    "add_arguments",
    "bench_scenario_text",
    "config_overlay",
    "dist",
    "ros_env",
    "run",
    "synthesize_hour",
    "table",
    "target",
]

NAMES = ("rig_latency", "lockstep_rtf", "batch_vs_jsbsim", "campaign", "recorder", "reduce", "memory")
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
        "git_head": git_head(),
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
    text = json.dumps(doc if len(names) > 1 else {**doc, **doc["results"][names[0]]}, indent=1, default=json_default)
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
