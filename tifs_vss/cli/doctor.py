"""``tifs doctor``: the pre-flight check of the VSS graph, each failure with its fix (the checks: :mod:`.doctor`).

Static checks only (``--static``: configuration files and parameters), or also those of a graph that is up (nodes,
QoS, type hashes, parameters, clocks). Exit status: 0 all passed (warnings allowed), 1 a check of the graph failed,
2 a configuration or parameter error in the files.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict
from typing import Any

from ..core.sim import scenario as scenario_mod
from ..rig import bringup, description
from ..rig.doctor import graph_checks, report, static_checks
from ..rig.graph_client import GraphClient, wait_for
from .rig import parse_param

HELP = "pre-flight check: configs, parameters, safety-trip coverage; live graph: nodes, QoS, type hashes, clocks"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rig", default="rig.yaml", help="rig description (default config/rig.yaml)")
    p.add_argument("--scenario", help="scenario the graph flies (default: the rig's default_scenario)")
    p.add_argument("--clock", choices=("lockstep", "realtime"), help="clock mode (default: the rig's)")
    p.add_argument("--static", action="store_true", help="only the checks that need no running graph")
    p.add_argument("--param", action="append", default=[], metavar="NODE:NAME=VALUE", help="as for tifs rig")
    p.add_argument("--servos", default="emulated", help="emulated, or zenoh[:endpoint] (the servo bridge's graph)")
    p.add_argument("--wait", type=float, default=5.0, help="seconds to wait for the rig's nodes to be discovered")
    p.add_argument("--json", action="store_true", help="print the findings as JSON")


def run(args: argparse.Namespace) -> int:
    desc = description.load(args.rig)
    sc = scenario_mod.load(args.scenario or desc.default_scenario)
    extra: dict[str, dict[str, Any]] = {}
    for text in args.param:
        node, name, value = parse_param(text)
        extra.setdefault(node, {})[name] = value
    static = static_checks(desc, sc, extra, args.clock)
    findings = list(static)
    if not args.static:
        nodes = bringup.Rig(desc, sc, clock=args.clock or desc.clock, servos=args.servos).nodes()
        names = {n.name for n in nodes}
        with GraphClient("tifs_doctor") as client:
            # discovery: every node of the rig seen (or the wait over), then a moment for their endpoints
            wait_for(lambda: names <= set(client.node_names()), args.wait)
            time.sleep(0.5)
            findings += graph_checks(client, desc, nodes)
    if args.json:
        print(json.dumps([asdict(f) for f in findings], indent=1))
    else:
        report(findings, sys.stdout)
    if any(f.failed and f.check in ("config", "parameters") for f in findings if f in static):
        return 2
    return 1 if any(f.failed for f in findings) else 0
