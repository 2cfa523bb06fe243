"""``tifs cockpit``: serve the evaluation cockpit of Section VIII in a browser on 127.0.0.1 (the server:
:mod:`tifs_vss.stations.cockpit.server`)."""

from __future__ import annotations

import argparse
import asyncio
import json
import signal
import sys

from ..core.sim import scenario as scenario_mod
from ..stations.cockpit import settings as settings_mod
from ..stations.cockpit.server import CockpitHub, serve

HELP = "the evaluation cockpit in a browser: PIFAX panel, lights, MF-RF switch, pilot input (127.0.0.1)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--port", type=int, help="port on 127.0.0.1 (default from config/cockpit.yaml; 0: any free port)")
    p.add_argument("--scenario", help="scenario of the flight (the model's thrust for the engine instruments)")
    p.add_argument("--config", default=settings_mod.CONFIG_FILE, help="cockpit settings (config/cockpit.yaml)")
    p.add_argument(
        "--lost-after", type=float, default=1.0, help="[s] the feel system's lost-input bound, shown by the page"
    )
    p.add_argument("--print-config", action="store_true", help="print the settings the page gets, and exit")


def run(args: argparse.Namespace) -> int:
    cfg = settings_mod.load(args.config)
    if args.print_config:
        print(json.dumps(cfg.page_config(args.lost_after), indent=1))
        return 0
    sc = None
    if args.scenario:
        sc = scenario_mod.load(args.scenario)
    port = cfg.port if args.port is None else int(args.port)
    hub = CockpitHub(cfg, sc)
    loop = asyncio.new_event_loop()
    stop = asyncio.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    try:
        loop.run_until_complete(serve(hub, port, args.lost_after, getattr(sc, "name", ""), stop))
    except OSError as exc:
        print(f"tifs cockpit: cannot serve on 127.0.0.1:{port}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    finally:
        loop.close()
        hub.close()
    return 0
