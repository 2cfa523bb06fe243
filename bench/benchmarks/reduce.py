"""``reduce``: ``tifs reduce`` of a 1-hour bag of the 15 rig topics at 100 Hz, tiled from a batch-simulator segment
and re-stamped frame by frame through the recorder's writer (cached between runs), against ``rosbags`` merely
deserializing the same bag (bench/rosbags_read.py), the two run side by side."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import struct
import sys
import threading
import time
from pathlib import Path
from typing import Any

from tifs_vss.core.contract import patch_panel as pp
from tifs_vss.core.contract.config import config_dir
from tifs_vss.core.sim import scenario as scenario_mod
from tifs_vss.io import bag, cdr, definitions
from tifs_vss.reduction import data as reduce_mod

from .common import (
    ChildResult,
    Plan,
    Progress,
    bag_bytes,
    bench_script,
    last_json,
    ros_env,
    run_child,
    target,
    tifs_command,
)

SYNTH_VERSION = 1  # of the synthetic 1-hour bag (part of its cache key)


def _synth_key(plan: Plan) -> str:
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
        "bytes": bag_bytes(out),
    }


def bench_reduce(plan: Plan, work: Path, progress: Progress, memory_out: dict | None = None) -> dict[str, Any]:
    """Figure 5: ``tifs reduce`` of a 1-hour bag against rosbags deserializing the same bag, same run."""
    env = ros_env()
    sc = scenario_mod.load(plan.reduce_scenario)
    seconds = plan.reduce_hours * 3600.0
    hour, synth = _synthetic_bag(plan, sc, seconds, work, env, progress)
    report = work / "reduce_report"
    if report.exists():
        shutil.rmtree(report)
    progress(f"tifs reduce and, beside it, rosbags reading and deserializing every message ({synth['messages']:,})")
    rb, rr = _side_by_side(hour, report, env)
    rosbags = {
        **last_json(rb.stdout),
        "process_wall_s": rb.wall_s,
        "process_cpu_s": rb.cpu_s,
        "max_rss_mb": rb.max_rss_mb,
    }
    progress(f"rosbags {rb.wall_s:.1f} s (CPU {rb.cpu_s:.1f} s), tifs reduce {rr.wall_s:.1f} s (CPU {rr.cpu_s:.1f} s)")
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


def _synthetic_bag(
    plan: Plan, sc: Any, seconds: float, work: Path, env: dict[str, str], progress: Progress
) -> tuple[Path, dict[str, Any]]:
    """The ``seconds``-long bag (from the cache, or a ``tifs sim`` segment tiled) and its description; its files
    read once into the page cache, so that neither reader pays the first read from disk."""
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
    for f in hour.glob("*.mcap"):
        with open(f, "rb") as fh:
            while fh.read(1 << 24):
                pass
    return hour, synth


def _side_by_side(hour: Path, report: Path, env: dict[str, str]) -> tuple[ChildResult, ChildResult]:
    """rosbags deserializing the bag and ``tifs reduce`` of it, both at once, each a process of its own: on a
    shared machine whose load changes by the minute the two then run under the same conditions (on an idle
    two-core machine each simply has a core)."""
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
    return rb, rr


def _topic_of(signal_name: str) -> str:
    return pp.default().signal(signal_name).topic
