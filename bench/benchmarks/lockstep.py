"""``lockstep_rtf``: the lockstep graph's real-time factor (``tifs rig --clock lockstep``, 8 node processes, the
recorder and the rig) at 100 Hz, beside the batch simulator flying the same scenario in one process."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from tifs_vss.core.sim import batch
from tifs_vss.core.sim import scenario as scenario_mod

from .common import Plan, Progress, ros_env, target, tifs_command
from .processes import merge_memory, run_rig

RTF_TARGET = 5.0  # lockstep real-time factor at 100 Hz


def bench_lockstep_rtf(plan: Plan, work: Path, progress: Progress, memory_out: dict | None = None) -> dict[str, Any]:
    """Figure 2: the lockstep graph's real-time factor at 100 Hz, the batch simulator's beside it."""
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
    merge_memory(memory_out, run["memory"], "lockstep_rtf")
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
