"""``tifs reduce <bag>...``: reduce flown bags into the analyst's HTML report with PNG, CSV and JSON (the report:
:mod:`tifs_vss.reduction.report`)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..io import bag
from ..reduction.report import reduce

HELP = "reduce bags to an HTML report: model-following time histories, error statistics, PSDs, modes, fits"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("bags", nargs="+", help="bag directories (or .mcap files), compared side by side")
    p.add_argument("-o", "--out", dest="output", help="report directory (default <first bag>_report)")
    p.add_argument("--output", dest="output", help=argparse.SUPPRESS)  # the option's earlier name
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument(
        "--servo-config",
        metavar="FILE",
        help="servo file of the flights, for the travel stops (default: the bag's, else config/servos.yaml)",
    )


def run(args) -> int:
    output = args.output or f"{Path(args.bags[0]).resolve().name}_report"
    t = time.monotonic()
    try:
        index = reduce(args.bags, output, progress=not args.quiet, servo_config=args.servo_config)
    except bag.BagError as exc:
        print(f"tifs reduce: {exc}", file=sys.stderr)
        return 2
    print(f"{index}  ({time.monotonic() - t:.1f} s)")
    return 0
