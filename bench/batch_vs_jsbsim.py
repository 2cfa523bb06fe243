"""Batch simulator speed beside JSBSim, measured in the same run (docs/performance.md, "The figures").

JSBSim (the ``jsbsim`` wheel from PyPI, model ``c172x``) flies the same number of frames at the same frame rate as
our closed loop; it runs in a temporary directory (it writes nothing into the checkout) with its output off.
Our side is :mod:`tifs_vss.core.sim.batch`: one run (two airframes, the controller, servos, feel system, sensors, gust
estimator and safety trip in the frame order of docs/architecture.md) and a vectorized ensemble. Figures are
frames per second of wall time for the flying only (set-up -- trims, gain synthesis -- is reported apart), the
ensemble's as member-frames per second. The rounds interleave JSBSim and our runs so that a noisy neighbour on the
shared machine hits both; each ratio is of medians over the rounds. Everything runs in this one process (one
core), JSBSim included::

    python bench/batch_vs_jsbsim.py [--scenario elevator_step] [--duration 15] [--ensemble 256 1024] [--rounds 3]

prints JSON (and a short table on stderr). Targets: one run >= 0.25 x JSBSim's frames/s; an ensemble of
>= 256 members >= 5 x JSBSim's aggregate frames/s (JSBSim's frames/s in one process: one core each).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from tifs_vss.core.sim import batch

SINGLE_TARGET = 0.25  # one run >= 0.25 x JSBSim's frames/s
ENSEMBLE_TARGET = 5.0  # an ensemble >= 5 x JSBSim's aggregate frames/s
MIN_ENSEMBLE = 256


@contextlib.contextmanager
def _quiet_stdout():
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def jsbsim_frames_per_second(n_frames: int, frame_rate: float, model: str = "c172x") -> dict[str, Any]:
    """JSBSim flying ``model`` for ``n_frames`` steps of 1/``frame_rate`` s (engine running, 100 KCAS, 5000 ft),
    in a temporary working directory with output disabled; frames per second of the stepping loop."""
    import jsbsim

    cwd = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="jsbsim_") as tmp:
        os.chdir(tmp)
        try:
            with _quiet_stdout():  # JSBSim's C++ banner would corrupt the JSON on stdout
                fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
            fdm.set_debug_level(0)
            fdm.disable_output()
            fdm.load_model(model)
            fdm.set_dt(1.0 / frame_rate)
            fdm["ic/h-sl-ft"] = 5000.0
            fdm["ic/vc-kts"] = 100.0
            fdm["ic/gamma-deg"] = 0.0
            fdm.run_ic()
            fdm["propulsion/engine/set-running"] = 1
            fdm["fcs/throttle-cmd-norm"] = 0.8
            fdm["fcs/mixture-cmd-norm"] = 0.9
            run = fdm.run
            t0 = time.perf_counter()
            for _ in range(n_frames):
                run()
            wall = time.perf_counter() - t0
            sim_time = fdm["simulation/sim-time-sec"]
            written = sorted(p.name for p in Path(tmp).iterdir())
        finally:
            os.chdir(cwd)
    return {
        "frames": n_frames,
        "wall_s": wall,
        "frames_per_second": n_frames / wall,
        "sim_time_s": sim_time,
        "files_written": written,
        "version": jsbsim.__version__,
    }


def batch_single(scenario: str, settings: batch.Settings) -> dict[str, Any]:
    """One closed-loop run: frames/s of the flying (records kept, as ``tifs sim`` keeps them for a bag)."""
    t0 = time.perf_counter()
    sim = batch.BatchSimulator(scenario, settings)
    setup = time.perf_counter() - t0
    result = sim.run()
    return {
        "frames": result.n_frames,
        "setup_s": setup,
        "wall_s": result.wall_time,
        "frames_per_second": result.frames_per_second,
        "engaged_frames": int(np.sum(result.engaged)),
        "trips": len(result.trips),
    }


def batch_ensemble(scenario: str, settings: batch.Settings, n: int) -> dict[str, Any]:
    """A vectorized ensemble of ``n`` members: member-frames/s of the flying (the default ensemble signals)."""
    t0 = time.perf_counter()
    sim = batch.BatchSimulator(scenario, settings, ensemble=n, signals=getattr(batch, "ENSEMBLE_SIGNALS", None))
    setup = time.perf_counter() - t0
    result = sim.run()
    return {
        "members": n,
        "frames": result.n_frames,
        "setup_s": setup,
        "wall_s": result.wall_time,
        "frames_per_second": result.frames_per_second,
        "member_frames_per_second": n * result.frames_per_second,
        "engaged_members": int(np.sum(result.engaged[-1])),
    }


def compare(scenario: str, duration: float | None, ensembles: list[int], rounds: int) -> dict[str, Any]:
    """Interleaved rounds of JSBSim, one run and each ensemble; medians and ratios with the targets."""
    settings = batch.Settings(duration=duration)
    sc = batch.prepare_scenario(scenario, settings)
    jsb, single, ens = [], [], {n: [] for n in ensembles}
    for _ in range(rounds):
        jsb.append(jsbsim_frames_per_second(sc.n_frames, sc.frame_rate))
        single.append(batch_single(scenario, settings))
        for n in ensembles:
            ens[n].append(batch_ensemble(scenario, settings, n))
    jsb_fps = statistics.median(r["frames_per_second"] for r in jsb)
    single_fps = statistics.median(r["frames_per_second"] for r in single)
    out: dict[str, Any] = {
        "benchmark": "batch_vs_jsbsim",
        "date": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "load_avg": os.getloadavg()},
        "scenario": sc.name,
        "frame_rate_hz": sc.frame_rate,
        "frames": sc.n_frames,
        "rounds": rounds,
        "jsbsim": {"model": "c172x", "frames_per_second": jsb_fps, "runs": jsb},
        "single": {
            "frames_per_second": single_fps,
            "ratio_to_jsbsim": single_fps / jsb_fps,
            "target_ratio": SINGLE_TARGET,
            "met": single_fps / jsb_fps >= SINGLE_TARGET,
            "runs": single,
        },
        "ensembles": [],
    }
    for n, runs in ens.items():
        agg = statistics.median(r["member_frames_per_second"] for r in runs)
        out["ensembles"].append(
            {
                "members": n,
                "member_frames_per_second": agg,
                "ratio_to_jsbsim": agg / jsb_fps,
                "target_ratio": ENSEMBLE_TARGET,
                "met": n >= MIN_ENSEMBLE and agg / jsb_fps >= ENSEMBLE_TARGET,
                "runs": runs,
            }
        )
    return out


def table(res: dict[str, Any]) -> str:
    jsb = res["jsbsim"]["frames_per_second"]
    rows = [
        f"{res['scenario']}: {res['frames']} frames at {res['frame_rate_hz']:g} Hz, {res['rounds']} rounds "
        f"(load average {res['machine']['load_avg'][0]:.1f} on {res['machine']['cpus']} CPUs)",
        f"  {'JSBSim c172x':28s} {jsb:12,.0f} frames/s",
    ]
    s = res["single"]
    rows.append(
        f"  {'one run':28s} {s['frames_per_second']:12,.0f} frames/s  {s['ratio_to_jsbsim']:8.4f} x JSBSim "
        f"(target {s['target_ratio']} x: {'met' if s['met'] else 'MISSED'})"
    )
    for e in res["ensembles"]:
        rows.append(
            f"  {'ensemble of ' + str(e['members']):28s} {e['member_frames_per_second']:12,.0f} member-frames/s  "
            f"{e['ratio_to_jsbsim']:8.4f} x JSBSim (target {e['target_ratio']} x: {'met' if e['met'] else 'MISSED'})"
        )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="elevator_step")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    p.add_argument("--ensemble", type=int, nargs="*", default=[MIN_ENSEMBLE, 1024], help="ensemble sizes")
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args(argv)
    res = compare(args.scenario, args.duration, list(args.ensemble), max(1, args.rounds))
    print(table(res), file=sys.stderr)
    print(json.dumps(res, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
