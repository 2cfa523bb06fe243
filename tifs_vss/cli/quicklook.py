"""``tifs quicklook <bag>``: any 8 channels of a bag on one strip chart, to PNG or a window (the ground playback
unit of Section VIII; the chart: :mod:`tifs_vss.reduction.quicklook`)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..io import bag
from ..reduction.quicklook import parse_channels, quicklook

HELP = "strip chart of any 8 channels of a bag (the ground playback unit's Brush recorder) to PNG or a window"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", help="bag directory or .mcap file")
    p.add_argument(
        "-c",
        "--channels",
        required=True,
        nargs="+",
        help="up to 8 channels, comma-separated: patch-panel names, /topic:field or fdr:<signal>",
    )
    p.add_argument("-o", "--out", dest="output", help="PNG file (default <bag>_quicklook.png)")
    p.add_argument("--output", dest="output", help=argparse.SUPPRESS)  # the option's earlier name
    p.add_argument("--start", type=float, help="from this sample time [s]")
    p.add_argument("--end", type=float, help="to this sample time [s]")
    p.add_argument("--show", action="store_true", help="also open a window (needs a display)")


def run(args) -> int:
    try:
        channels = parse_channels(args.channels)
    except ValueError as exc:
        print(f"tifs quicklook: {exc}", file=sys.stderr)
        return 2
    show = bool(args.show)
    if show and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        print("tifs quicklook: no display; writing the PNG only", file=sys.stderr)
        show = False
    output = args.output or f"{Path(args.bag).resolve().name}_quicklook.png"
    try:
        path = quicklook(args.bag, channels, output, start=args.start, end=args.end, show=show)
    except (bag.BagError, KeyError) as exc:
        print(f"tifs quicklook: {exc}", file=sys.stderr)
        return 2
    if path is not None:
        print(path)
    return 0
