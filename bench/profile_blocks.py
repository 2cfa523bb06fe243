"""Per-block cost of one frame of the closed loop: ms of CPU per frame for each block, single run and ensemble.

Runs the batch simulator (tifs_vss.core.sim.batch, the same step functions every node calls) with a timer around
each block's entry point and prints JSON (and a short table on stderr)::

    python bench/profile_blocks.py [--scenario elevator_step] [--frames 600] [--ensemble 256] [--profile]

Blocks: airframe output (step 0, without its sensors), sensors (the air-data sensors inside step 0), natural
turbulence (inside step 0), airframe step (step 8), pilot source (1), feel (2), gust estimator (3), model computer
(4), model following (5), safety trip (6), servos (7), and the batch simulator's own bookkeeping (records, the
recorder). Nested timers subtract their children, so the columns add up to the whole frame.
``--profile`` adds a cProfile listing (top functions by own time) of the same frames.

Timing is CPU time of this process (``time.process_time``) by default, so that other work on a shared machine
inflates it less than wall time (``--clock wall`` for wall time); still, compare figures from the same run.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import pstats
import sys
import time
from collections.abc import Callable

from tifs_vss.core.sim import batch

BLOCKS = (
    "airframe_output",
    "sensors",
    "turbulence",
    "airframe_step",
    "pilot_source",
    "feel",
    "gust_estimator",
    "model_computer",
    "model_following",
    "safety_trip",
    "servos",
)


CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}


class Timers:
    """Nested timers: a block's own time excludes the blocks called inside it."""

    def __init__(self, clock: str = "cpu") -> None:
        self.own: dict[str, float] = {}
        self.stack: list[list[float]] = []
        self.now = CLOCKS[clock]

    def wrap(self, name: str, fn: Callable) -> Callable:
        now = self.now

        def timed(*args, **kwargs):
            self.stack.append([0.0])
            t0 = now()
            try:
                return fn(*args, **kwargs)
            finally:
                dt = now() - t0
                children = self.stack.pop()[0]
                self.own[name] = self.own.get(name, 0.0) + dt - children
                if self.stack:
                    self.stack[-1][0] += dt

        return timed


def instrument(sim: batch.BatchSimulator, timers: Timers) -> None:
    """Wrap every block's entry point of ``sim`` (instance attributes: the blocks themselves are unchanged)."""
    b = sim.blocks
    b.airframe.output = timers.wrap("airframe_output", b.airframe.output)
    b.airframe.step = timers.wrap("airframe_step", b.airframe.step)
    if b.airframe.sensors is not None:
        b.airframe.sensors.step = timers.wrap("sensors", b.airframe.sensors.step)
    if b.airframe.turbulence is not None:
        b.airframe.turbulence.step = timers.wrap("turbulence", b.airframe.turbulence.step)
    b.player.frame = timers.wrap("pilot_source", b.player.frame)
    if b.canned is not None:
        b.canned.step = timers.wrap("pilot_source", b.canned.step)
    b.feel.step = timers.wrap("feel", b.feel.step)
    b.gust_estimator.step = timers.wrap("gust_estimator", b.gust_estimator.step)
    b.model_computer.step = timers.wrap("model_computer", b.model_computer.step)
    b.model_following.step = timers.wrap("model_following", b.model_following.step)
    b.safety.step = timers.wrap("safety_trip", b.safety.step)
    b.servos.step = timers.wrap("servos", b.servos.step)


def profile_blocks(
    scenario: str,
    frames: int,
    ensemble: int | None,
    warmup: int | None = None,
    profile: bool = False,
    clock: str = "cpu",
) -> dict[str, object]:
    """ms per frame of every block over ``frames`` frames after ``warmup`` frames (default: until 10 frames
    after the engage frame, so that the frames timed fly engaged, as the rig mostly does)."""
    sim = batch.BatchSimulator(scenario, ensemble=ensemble)
    if warmup is None:
        warmup = sim.scenario.engage_frame + 10
    frames = min(frames, sim.n_frames - warmup)
    for _ in range(warmup):
        sim.step()
    timers = Timers(clock)
    instrument(sim, timers)
    prof = cProfile.Profile() if profile else None
    t0 = timers.now()
    if prof is not None:
        prof.enable()
    frame_timer = timers.wrap("frame", sim.step)
    for _ in range(frames):
        frame_timer()
    if prof is not None:
        prof.disable()
    wall = timers.now() - t0
    per = {name: 1e3 * timers.own.get(name, 0.0) / frames for name in BLOCKS}
    per["bookkeeping"] = 1e3 * timers.own.get("frame", 0.0) / frames
    out: dict[str, object] = {
        "scenario": scenario,
        "ensemble": ensemble or 1,
        "frames": frames,
        "clock": clock,
        "ms_per_frame": {k: round(v, 4) for k, v in per.items()},
        "frame_ms": round(1e3 * wall / frames, 4),
        "frames_per_second": round(frames / wall, 1),
        "member_frames_per_second": round(frames * (ensemble or 1) / wall, 1),
    }
    if prof is not None:
        s = io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(25)
        out["profile"] = s.getvalue()
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="elevator_step")
    p.add_argument("--frames", type=int, default=600)
    p.add_argument("--ensemble", type=int, default=256, help="members of the ensemble run (0: single run only)")
    p.add_argument("--ensemble-frames", type=int, default=200)
    p.add_argument("--profile", action="store_true", help="add a cProfile listing of each run")
    p.add_argument("--clock", choices=sorted(CLOCKS), default="cpu", help="CPU time of this process, or wall time")
    args = p.parse_args(argv)
    runs = [profile_blocks(args.scenario, args.frames, None, profile=args.profile, clock=args.clock)]
    if args.ensemble:
        runs.append(
            profile_blocks(args.scenario, args.ensemble_frames, args.ensemble, profile=args.profile, clock=args.clock)
        )
    for r in runs:
        print(f"\n{r['scenario']}  ensemble {r['ensemble']}  {r['frames']} frames", file=sys.stderr)
        for k, v in r["ms_per_frame"].items():
            print(f"  {k:16s} {v:9.3f} ms", file=sys.stderr)
        print(f"  {'frame':16s} {r['frame_ms']:9.3f} ms  ({r['frames_per_second']} frames/s)", file=sys.stderr)
        if "profile" in r:
            print(r.pop("profile"), file=sys.stderr)
    print(json.dumps(runs, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
