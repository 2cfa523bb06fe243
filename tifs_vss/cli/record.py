"""``tifs record``: record patch-panel topics to a crash-safe rosbag2 MCAP bag (the recorder:
:mod:`tifs_vss.rig.recorder`), with the FDR channel table; ``--recover`` repairs a bag cut by a crash."""

from __future__ import annotations

import argparse
import json
import sys
import time

from ..core.data import fdr as fdr_core
from ..io import bag
from ..nodes import realtime
from ..rig.recorder import (
    GRAPH_PREFIX,
    READY_LINE,
    SUMMARY_PREFIX,
    RecordingStopped,
    fdr_from_bag,
    record,
    select_topics,
    summary_table,
)

HELP = "record patch-panel topics to a crash-safe rosbag2 MCAP bag (optionally with the FDR channel table)"


def default_output() -> str:
    return time.strftime("tifs_%Y_%m_%d-%H_%M_%S")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--out", dest="output", help="bag directory to create (default tifs_<date-time>)")
    p.add_argument("--output", dest="output", help=argparse.SUPPRESS)  # the option's earlier name
    p.add_argument(
        "-t",
        "--topics",
        nargs="+",
        metavar="PREFIX|TOPIC",
        help="patch-panel prefixes (tifs, model_tcg, ...) or topic names; default: every topic",
    )
    p.add_argument("-x", "--exclude", nargs="+", default=[], metavar="PREFIX|TOPIC", help="topics not to record")
    p.add_argument("--compression", choices=bag.COMPRESSIONS, default="none", help="chunk compression")
    p.add_argument("--chunk-size", type=int, default=bag.DEFAULT_CHUNK_SIZE, help="chunk size [bytes]")
    p.add_argument(
        "--flush-interval",
        type=float,
        default=bag.DEFAULT_FLUSH_INTERVAL,
        help="longest time data waits in memory [s]; bounds the loss on kill -9",
    )
    p.add_argument("-b", "--max-bag-size", type=int, help="split into files of at most this size [bytes]")
    p.add_argument("-d", "--max-bag-duration", type=float, help="split into files of at most this duration [s]")
    p.add_argument("--duration", type=float, help="stop after this time [s]")
    p.add_argument(
        "--use-sim-time",
        action="store_true",
        help="log time = the messages' sample stamps (simulated time of a lockstep graph), not receive time",
    )
    p.add_argument("--fdr", action="store_true", help="also write the FDR channel table on /fdr/channels")
    p.add_argument("--fdr-config", default="fdr.yaml", help="FDR channel list (config/fdr.yaml)")
    p.add_argument("--frame-rate", type=float, default=100.0, help="VSS frame rate [Hz] for the FDR block")
    p.add_argument("--scenario", help="scenario name, shown in reports")
    p.add_argument("--flight-condition", help="flight condition, e.g. '135 KIAS, 10000 ft', shown in reports")
    p.add_argument("--custom", action="append", default=[], metavar="KEY=VALUE", help="custom_data entry")
    p.add_argument("--recover", metavar="BAG", help="make a bag whose recorder was killed valid again, and exit")
    p.add_argument("--fdr-from", metavar="BAG", help="copy BAG to --out with the FDR table added, and exit")


def _custom(args) -> dict[str, str]:
    custom = {}
    for item in args.custom:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise SystemExit(f"tifs record: --custom {item!r}: expected KEY=VALUE")
        custom[key] = value
    if args.scenario:
        custom["tifs.scenario"] = args.scenario
    if args.flight_condition:
        custom["tifs.flight_condition"] = args.flight_condition
    return custom


def run(args) -> int:
    if args.recover:
        report = bag.recover(args.recover)
        print(report.summary())
        for problem in report.problems:
            print(f"  {problem}", file=sys.stderr)
        return 0
    config = fdr_core.load_config(args.fdr_config) if (args.fdr or args.fdr_from) else None
    output = args.output or default_output()
    if args.fdr_from:
        result = fdr_from_bag(args.fdr_from, output, config)
        print(f"{output}: FDR table of {len(config.channels)} channels, {result['samples']} samples")
        return 0
    topics = select_topics(args.topics, args.exclude)
    realtime.setup_process("tifs record")  # memory locked when the rig asks (TIFS_REALTIME)

    def ready(writer: bag.BagWriter) -> None:
        names = ", ".join(t for t, _, _ in topics)
        print(f"{READY_LINE} {len(topics)} topics to {writer.path}{' with FDR' if config else ''}: {names}", flush=True)

    def on_graph(report: dict) -> None:
        print(GRAPH_PREFIX + json.dumps(report), flush=True)

    try:
        stats = record(
            output,
            topics,
            duration=args.duration,
            compression=args.compression,
            chunk_size=args.chunk_size,
            flush_interval=args.flush_interval,
            max_file_size=args.max_bag_size,
            max_file_duration=args.max_bag_duration,
            custom_data=_custom(args),
            fdr_config=config,
            frame_rate=args.frame_rate,
            ready=ready,
            use_sim_time=args.use_sim_time,
            on_graph=on_graph,
        )
    except RecordingStopped as exc:
        print(summary_table(exc.stats), file=sys.stderr)
        print(SUMMARY_PREFIX + json.dumps({t: s.as_dict() for t, s in exc.stats.items()}), flush=True)
        print(f"tifs record: {exc}", file=sys.stderr)
        return 1
    except bag.BagError as exc:
        print(f"tifs record: {exc}", file=sys.stderr)
        return 2
    print(summary_table(stats), file=sys.stderr)
    print(SUMMARY_PREFIX + json.dumps({t: s.as_dict() for t, s in stats.items()}), flush=True)
    return 0
