"""``tifs rig``: fly a scenario on the hardware-in-the-loop rig (:class:`tifs_vss.rig.bringup.Rig`), or
regenerate the launch file and the graph's drawing from the rig description.

The live views (cockpit page, Foxglove) are imported only with ``--cockpit`` or ``--foxglove``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path
from typing import Any

import yaml

from ..core.contract.config import ConfigError
from ..core.sim import scenario as scenario_mod
from ..rig.bringup import DATA_LOST, Rig
from ..rig.description import CLOCKS, RIG_FILE, load
from ..rig.generated import write_generated

HELP = "run the hardware-in-the-loop rig: every VSS node as a process, lifecycle bring-up, engage, fly, record"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", help="scenario name in config/scenarios (default: the rig's default_scenario)")
    p.add_argument("--clock", choices=CLOCKS, help="lockstep (sim time, deterministic) or realtime (wall clock)")
    p.add_argument("--servos", default="emulated", help="emulated, or zenoh[:endpoint] for a remote servo box")
    p.add_argument("--rig", default=RIG_FILE, help="rig description (default config/rig.yaml)")
    p.add_argument("--layout", help="processes: a layout of the rig description, or separate (a process per node)")
    p.add_argument("-o", "--out", help="output directory (default out/rig/<scenario>_<clock>_<time>)")
    p.add_argument("--no-record", action="store_true", help="do not record a bag")
    p.add_argument(
        "--allow-drops",
        action="store_true",
        help=f"a bag that lost data is reported but does not change the exit status (else {DATA_LOST})",
    )
    p.add_argument("--duration", type=float, help="fly this long [s] instead of the scenario's duration")
    p.add_argument("--pilot", choices=("scenario", "keyboard", "joystick"), default="scenario", help="who flies")
    p.add_argument(
        "--param", action="append", default=[], metavar="NODE:NAME=VALUE", help="an extra node parameter (repeatable)"
    )
    p.add_argument(
        "--cockpit", nargs="?", type=int, const=-1, metavar="PORT",
        help="fly from the evaluation cockpit in a browser, http://127.0.0.1:PORT/ (config/cockpit.yaml; "
        "--duration may then exceed the scenario's: the pilot flies on)",
    )  # fmt: skip
    p.add_argument("--foxglove", action="store_true", help="live Foxglove view: a Foxglove WebSocket server")
    p.add_argument("--foxglove-port", type=int, default=8765, metavar="N", help="its port on 127.0.0.1 (8765)")
    p.add_argument(
        "--write-generated", action="store_true", help="regenerate launch/rig.launch.py and docs/graph.md, and exit"
    )
    for old in ("--write-launch", "--write-graph"):  # the option's two earlier names
        p.add_argument(old, dest="write_generated", action="store_true", help=argparse.SUPPRESS)


def parse_param(text: str) -> tuple[str, str, Any]:
    node, _, rest = text.partition(":")
    name, _, value = rest.partition("=")
    if not node or not name or not _:
        raise ConfigError(None, "--param", text, "NODE:NAME=VALUE")
    return node, name, yaml.safe_load(value)


def run(args: argparse.Namespace) -> int:
    desc = load(args.rig)
    if args.write_generated:
        for p in write_generated(desc):
            print(f"wrote {p}")
        return 0
    if not (args.servos == "emulated" or args.servos == "zenoh" or args.servos.startswith("zenoh:")):
        raise ConfigError(None, "--servos", args.servos, "emulated or zenoh[:endpoint]")
    sc = scenario_mod.load(args.scenario or desc.default_scenario)
    if args.duration is not None:
        longest = math.inf if args.cockpit is not None else sc.duration  # a pilot flies on after the script
        if not sc.engage_time < args.duration <= longest:
            raise ConfigError(sc.file, "--duration", args.duration, f"a time in ({sc.engage_time:g}, {longest:g}] s")
        sc = dataclasses.replace(sc, duration=float(args.duration))
    extra: dict[str, dict[str, Any]] = {}
    for text in args.param:
        node, name, value = parse_param(text)
        extra.setdefault(node, {})[name] = value
    if args.pilot != "scenario":
        extra.setdefault("pilot_source", {})["pilot_input"] = args.pilot
    views = None
    if args.cockpit is not None or args.foxglove:
        from ..stations.live_views import LiveViews

        views = LiveViews(args.cockpit, args.foxglove_port if args.foxglove else None, sc)
    rig = Rig(
        desc,
        sc,
        clock=args.clock or desc.clock,
        servos=args.servos,
        out_dir=Path(args.out) if args.out else None,
        record=not args.no_record,
        extra_params=extra,
        layout=args.layout,
        views=views,
        allow_drops=args.allow_drops,
    )
    return rig.run()
