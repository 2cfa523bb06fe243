"""``recorder``: ``tifs record``, as the rig starts it, under every topic the rig publishes (bench/flood.py: real
types, QoS and frame ids) at 1 x and 10 x the rig's message rate: messages lost, read back by ``rosbags``, and
MB/s of bag written. rosbags is imported where the bag is read back, to keep it out of the start-up of every
``tifs`` command (the parser of ``tifs bench`` imports this package)."""

from __future__ import annotations

import shutil
import sys
import time
from pathlib import Path
from typing import Any

from tifs_vss.rig import recorder as record

from .common import (
    RECORDER_MULTIPLE,
    Plan,
    Progress,
    bag_bytes,
    bench_script,
    last_json,
    load_bench_script,
    ros_env,
    run_child,
    target,
)
from .processes import TreeSampler, proc_cpu

RECORDER_DROPS = 0  # the recorder sustains RECORDER_MULTIPLE x the rig's message rate with no drop
RIG_RATE = 100.0  # [Hz] the rig's frame rate the multiples are of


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
    env = ros_env()
    topics = load_bench_script("flood.py").rig_topics()  # bench/flood.py: the topic list
    rig_msgs = RIG_RATE * len(topics)
    out: dict[str, Any] = {
        "benchmark": "recorder",
        "rig_frame_rate_hz": RIG_RATE,
        "rig_topics": len(topics),
        "rig_messages_per_second": rig_msgs,
        "runs": [],
        "targets": [],
    }
    for mult in plan.recorder_multiples:
        progress(f"{mult} x the rig's rate ({mult * rig_msgs:,.0f} messages/s), {plan.recorder_duration:g} s")
        run = _flood_run(mult, rig_msgs, plan.recorder_duration, work / f"recorder_x{mult}", env)
        out["runs"].append(run)
        progress(f"{mult} x: sent {run['sent']}, in the bag {run['in_bag']}, {run['mb_per_second']:.2f} MB/s")
        if mult == RECORDER_MULTIPLE:
            out["targets"].append(_drop_target(run, mult, rig_msgs))
    return out


def _flood_run(mult: int, rig_msgs: float, duration: float, bag_dir: Path, env: dict[str, str]) -> dict[str, Any]:
    """One recorder under bench/flood.py at ``mult`` x the rig's rate for ``duration`` s: sent against in the bag."""
    if bag_dir.exists():
        shutil.rmtree(bag_dir)
    rec = record.start_recorder(bag_dir, env=env)
    sampler = TreeSampler(rec.pid, "recorder")
    cpu0 = proc_cpu(rec.pid)
    try:
        cmd = [sys.executable, str(bench_script("flood.py")), "--rate", str(mult * RIG_RATE)]
        fl = run_child([*cmd, "--duration", str(duration)], env, duration * 10 + 60)
        sent = last_json(fl.stdout)
        _wait_quiet(bag_dir, 1.0, 30.0)  # the recorder drains its queues
        cpu1 = proc_cpu(rec.pid)
    finally:
        result = rec.stop()
        mem = sampler.stop()
    counts = _count_with_rosbags(bag_dir)
    n_sent = sum(sent["sent"].values())
    in_bag = sum(counts.get(t, 0) for t in sent["sent"])
    size = bag_bytes(bag_dir)
    return {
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


def _drop_target(run: dict[str, Any], mult: int, rig_msgs: float) -> dict[str, Any]:
    """The verdict: no drop at ``mult`` x the rig's rate; missed also when the publisher fell short of the rate."""
    short = run["publisher_messages_per_second"] < 0.98 * mult * rig_msgs
    row = target(
        f"drops at {mult} x the rig's message rate",
        float(run["dropped"]),
        float(RECORDER_DROPS),
        unit="messages",
        baseline=rig_msgs,
        baseline_name="the rig's rate",
        baseline_unit="messages/s",
        target_text=f"{RECORDER_DROPS} drops at {mult * rig_msgs:,.0f} messages/s",
        note=f"{run['mb_per_second']:.2f} MB/s written; publisher reached "
        f"{run['publisher_messages_per_second']:,.0f} messages/s" + (" (short of the rate)" if short else ""),
    )
    if short:
        row["met"] = False
    return row


def _wait_quiet(bag_dir: Path, quiet_s: float, timeout: float) -> None:
    """Until the bag's files stop growing for ``quiet_s`` (the recorder flushes every 0.1 s)."""
    end = time.monotonic() + timeout
    last, since = -1, time.monotonic()
    while time.monotonic() < end:
        size = bag_bytes(bag_dir)
        if size != last:
            last, since = size, time.monotonic()
        elif time.monotonic() - since >= quiet_s:
            return
        time.sleep(0.1)
