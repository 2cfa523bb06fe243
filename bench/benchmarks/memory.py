"""``memory``: the resident set of every process of the rig (every node, the recorder, the rig), sampled from
/proc during this invocation's rig runs (or a short lockstep flight when run alone), beside a bare rclpy node
process."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from tifs_vss.rig import description as rig

from .common import Plan, Progress, ros_env, target, tifs_command
from .processes import merge_memory, read_rollup, read_status, run_rig
from .rig_latency import NODE_TOPICS

NODE_RSS_MB = 120.0  # resident set of a node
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
        st, roll = read_status(p.pid), read_rollup(p.pid)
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
        merge_memory(samples, run["memory"], "memory (lockstep)")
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
    desc = rig.load(rig.RIG_FILE)
    return {p: list(m) for p, m in desc.processes(desc.layout).items() if len(m) > 1}
