"""``tifs replay <bag>``: republish a bag onto DDS with its original timing or in lockstep (the replayer:
:mod:`tifs_vss.rig.replayer`)."""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from pathlib import Path

from ..io import bag
from ..rig.replayer import SUMMARY_PREFIX, ReplayError, replay

HELP = "republish a bag onto DDS with its original timing (any rate, time window, topics) or in lockstep"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", help="bag directory or .mcap file")
    p.add_argument("-r", "--rate", type=float, default=1.0, help="rate factor (2: twice as fast)")
    p.add_argument("--start", type=float, help="start [s from the bag's first message]")
    p.add_argument("--end", type=float, help="end [s from the bag's first message]")
    p.add_argument("-t", "--topics", nargs="+", metavar="TOPIC|PREFIX", help="topics to replay (default all)")
    p.add_argument("-x", "--exclude", nargs="+", default=[], metavar="TOPIC|PREFIX", help="topics not to replay")
    p.add_argument("--remap", nargs="+", default=[], metavar="FROM:=TO", help="publish a topic under another name")
    p.add_argument("--clock", action="store_true", help="also publish /clock from the header stamps")
    p.add_argument("--lockstep", action="store_true", help="frame by frame, waiting for the consumer's output")
    p.add_argument("--wait-topic", default="/vss/status", help="the consumer's output topic (lockstep)")
    p.add_argument("--timeout", type=float, default=2.0, help="longest wait for the consumer per frame [s]")
    p.add_argument(
        "--vss-requests",
        action="store_true",
        help="re-issue the engage, dump and reset requests the recorded /vss/status shows (lockstep)",
    )
    p.add_argument("--wait-subscribers", type=int, default=0, help="wait for this many subscribers per topic")
    p.add_argument("--wait-subscribers-timeout", type=float, default=10.0, help="[s]")


def run(args) -> int:
    remap = {}
    for item in args.remap:
        src, sep, dst = item.partition(":=")
        if not sep:
            print(f"tifs replay: --remap {item!r}: expected FROM:=TO", file=sys.stderr)
            return 2
        remap[src] = dst
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        result = replay(
            Path(args.bag),
            topics=args.topics,
            exclude=args.exclude,
            start=args.start,
            end=args.end,
            rate=args.rate,
            lockstep=args.lockstep,
            wait_topic=args.wait_topic,
            timeout=args.timeout,
            remap=remap,
            clock=args.clock,
            wait_subscribers=args.wait_subscribers,
            wait_subscribers_timeout=args.wait_subscribers_timeout,
            stop=stop,
            vss_requests=args.vss_requests,
        )
    except (ReplayError, bag.BagError) as exc:
        print(f"tifs replay: {exc}", file=sys.stderr)
        return 1
    total = sum(result.published.values())
    print(
        f"tifs replay: {total} messages on {len(result.published)} topics, {result.frames} frames, "
        f"{result.wall_time:.2f} s wall for {result.recorded_span:.2f} s recorded ({result.mode})",
        file=sys.stderr,
    )
    print(SUMMARY_PREFIX + json.dumps(result.as_dict(with_times=True)), flush=True)
    return 0
