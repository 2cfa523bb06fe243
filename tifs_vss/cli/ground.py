"""``tifs ground``: the ground station, a live strip chart of the telemetry downlink in the terminal and on a web
page (127.0.0.1), recorded to a bag (the chart: :mod:`tifs_vss.stations.ground`).

The Foxglove bridge is imported only with ``--foxglove``.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import time
from typing import Any

from ..core.contract import patch_panel
from ..io import zenoh_link as zl
from ..stations.ground import DEFAULT_CONNECT, TOPIC, StripChart, open_recorder, serve_web

HELP = "ground station: live strip chart (terminal and/or web page on 127.0.0.1) of the telemetry downlink, MCAP"


def add_arguments(p: argparse.ArgumentParser) -> None:
    zl.add_link_arguments(p, connect=DEFAULT_CONNECT)
    p.add_argument("--record", metavar="DIR", help="record the telemetry into this bag directory (MCAP)")
    p.add_argument(
        "--web",
        nargs="?",
        type=int,
        const=-1,
        metavar="PORT",
        help="serve the strip chart on http://127.0.0.1:PORT (default port from zenoh_link.yaml)",
    )
    p.add_argument(
        "--foxglove", nargs="?", type=int, const=8766, metavar="PORT",
        help="a Foxglove WebSocket server of the downlink on ws://127.0.0.1:PORT (default 8766)",
    )  # fmt: skip
    p.add_argument("--no-terminal", action="store_true", help="no terminal chart (status lines only)")
    p.add_argument("--history", type=float, default=None, help="[s] strip-chart time span (default from config)")
    p.add_argument("--duration", type=float, default=None, help="[s] stop after this long (default: until Ctrl-C)")
    p.add_argument("--json", action="store_true", help="events and status as JSON lines (no chart)")


def run(args: argparse.Namespace) -> int:
    def say(name: str, **values: Any) -> None:
        if args.json:
            print(json.dumps({"event": name, "t": round(time.monotonic(), 6), **values}), flush=True)
        else:
            print(f"tifs ground: {name} " + " ".join(f"{k}={v}" for k, v in values.items()), flush=True)

    # everything that can refuse the start comes before the session opens
    settings = zl.load_settings(args.link_config)
    rig = zl.check_rig_name(args.rig or settings.rig)
    panel = patch_panel.default()
    chart = StripChart(args.history or settings.ground_history, {n: s.unit for n, s in panel.signals.items()})
    try:
        recorder = open_recorder(args.record, rig, settings.downlink_channels) if args.record else None
    except Exception as exc:  # a bag that cannot be made: say so, in one line
        print(f"tifs ground: cannot record into {args.record}: {exc}", file=sys.stderr)
        return 2
    try:
        return zl.run_station(
            args,
            "ground",
            "tifs ground",
            lambda link, settings, rig: _watch(args, link, settings, rig, chart, recorder, say),
            warn=lambda w: say("warning", text=w),
        )
    finally:
        if recorder is not None:
            recorder.close()  # idempotent: _watch closed it already unless the session never opened


def _watch(args, link, settings, rig: str, chart: StripChart, recorder, say) -> int:
    """The station on an open session, until SIGINT, SIGTERM or ``--duration``."""
    stop = zl.StopFlag()
    counters = zl.DecodeCounters()

    fox = None
    if getattr(args, "foxglove", None) is not None:
        from ..stations.foxglove_bridge import serve_records

        fox = serve_records(args.foxglove, {TOPIC: "tifs_msgs/SignalSample"})

    def on_sample(record: Any, raw: bytes) -> None:
        chart.add(record)
        if fox is not None:
            fox[1][TOPIC].log(bytes(raw), log_time=time.time_ns())
        if recorder is not None:
            stamp = record.stamp
            recorder.write(TOPIC, raw, time.time_ns(), int(stamp * 1e9) if math.isfinite(stamp) else None)

    sub = zl.subscribe_records(
        link.session,
        zl.key_expr(rig, "telemetry"),
        "SignalSample",
        on_sample,
        counters=counters,
        on_error=lambda text: say("refused", text=text),
    )
    web = None
    if args.web is not None:
        web = serve_web(chart, settings.ground_http_port if args.web < 0 else args.web)
    say(
        "ready",
        rig=rig,
        connect=link.connect,
        profile=link.profile.name,
        web=None if web is None else f"http://127.0.0.1:{web.server_address[1]}/",
        foxglove=None if fox is None else f"ws://127.0.0.1:{fox[0].port}",
        record=None if recorder is None else str(recorder.path),
    )
    tty = sys.stdout.isatty() and not args.no_terminal and not args.json
    end = math.inf if args.duration is None else time.monotonic() + args.duration
    last_status = 0.0
    try:
        while not stop.wait(0.2 if tty else 0.1) and time.monotonic() < end:
            if recorder is not None:
                recorder.tick()
            if tty:
                width = shutil.get_terminal_size((100, 20)).columns
                sys.stdout.write("\x1b[H\x1b[J" + "\n".join(chart.render(width)) + "\n")
                sys.stdout.flush()
            elif time.monotonic() - last_status >= 1.0:
                last_status = time.monotonic()
                say("status", frame=chart.last_frame, samples=chart.samples, gaps=chart.gaps, refused=counters.refused)
    finally:
        sub.undeclare()
        if web is not None:
            web.shutdown()
        if fox is not None:
            fox[0].stop()
        stats = recorder.close() if recorder is not None else None
        say(
            "stopped",
            samples=chart.samples,
            gaps=chart.gaps,
            refused=counters.refused,
            recorded=None if stats is None else stats[TOPIC].written,
        )
    return 0
