"""``tifs servo-box``: run the servo emulation of Table 4.1 as a separate servo box over Zenoh, with its own
fail-safe (the box: :mod:`tifs_vss.stations.servo_box`)."""

from __future__ import annotations

import argparse
import json
import threading
import time
from typing import Any

from ..core.contract.config import ConfigError
from ..core.sim import factory
from ..io import cdr
from ..io import zenoh_link as zl
from ..stations.servo_box import ATTACHMENT_NAMES, DEFAULT_LISTEN, INPUTS, ServoBox

HELP = "run the servo emulation (Table 4.1) as a separate servo box over Zenoh, with its own fail-safe"


def add_arguments(p: argparse.ArgumentParser) -> None:
    zl.add_link_arguments(p, listen=DEFAULT_LISTEN)
    p.add_argument("--servo-config", default="servos.yaml", help="servo settings, Table 4.1 (default %(default)s)")
    p.add_argument("--frame-rate", type=float, default=None, help="[Hz] own clock (default from zenoh_link.yaml)")
    p.add_argument("--status-period", type=float, default=5.0, help="[s] status line period (0: none)")
    p.add_argument("--json", action="store_true", help="events and status as JSON lines")


def run(args: argparse.Namespace) -> int:
    out_lock = threading.Lock()

    def say(name: str, **values: Any) -> None:
        values = {k: (round(v, 6) if isinstance(v, float) else v) for k, v in values.items()}
        with out_lock:
            if args.json:
                print(json.dumps({"event": name, "t": round(time.monotonic(), 6), **values}), flush=True)
            else:
                text = " ".join(f"{k}={v}" for k, v in values.items())
                print(f"tifs servo-box: {name} {text}".rstrip(), flush=True)

    # everything that can refuse the start comes before the session opens
    settings = zl.load_settings(args.link_config)
    rate = args.frame_rate or settings.frame_rate
    if not 1.0 <= rate <= 1000.0:
        raise ConfigError(None, "--frame-rate", rate, "a value in [1, 1000] Hz")
    emulator = factory.build_servo_emulator(factory.Settings(servo_config=args.servo_config))
    return zl.run_station(
        args,
        "servo_box",
        "tifs servo-box",
        lambda link, settings, rig: _serve(args, link, settings, rig, rate, emulator, say),
        warn=lambda w: say("warning", text=w),
    )


def _serve(args, link, settings, rig: str, rate: float, emulator, say) -> int:
    """The box on an open session, until SIGINT or SIGTERM."""
    stop = zl.StopFlag()
    session = link.session
    pub = zl.declare_publisher(session, zl.key_expr(rig, "servo/state"))
    counters = zl.DecodeCounters()

    def publish(record: Any) -> None:
        try:
            pub.put(cdr.encode_record(record))
        except Exception as exc:  # a session closing under us at shutdown
            if not stop.is_set():
                say("error", text=f"publishing servo/state: {exc}")

    box = ServoBox(
        emulator,
        dt=1.0 / rate,
        silence=settings.heartbeat_timeout,
        lockstep_silence=settings.lockstep_silence,
        publish=publish,
        event=say,
    )
    subs = _subscribe(session, rig, box, counters, say)
    wd = _watch_vss(session, rig, box, settings, say)
    thread = threading.Thread(target=box.run, name="servo-box", daemon=True)
    # the VSS link's detection bound (or the silence), then the block's heartbeat_timeout_frames on the box's clock
    tail = (emulator.config.heartbeat_timeout_frames - 1) / rate
    say(
        "ready",
        rig=rig,
        listen=link.listen,
        connect=link.connect,
        profile=link.profile.name,
        frame_rate=rate,
        fail_safe_bound_s=settings.detection_bound + tail,
        silence_bound_s=settings.heartbeat_timeout + tail,
        lockstep_silence_bound_s=settings.lockstep_silence + tail,
        link_bound_s=settings.detection_bound,
    )
    wd.start()
    thread.start()
    try:
        while not stop.wait(args.status_period if args.status_period > 0 else None):
            _say_status(say, box, wd, counters)
    finally:
        box.stop()
        thread.join(timeout=2.0)
        wd.stop()
        for sub in subs:
            sub.undeclare()
        pub.undeclare()
        say("stopped", driven=box.stats.frames_driven, free=box.stats.frames_free, reverts=len(box.stats.reverts))
    return 0


def _subscribe(session, rig: str, box: ServoBox, counters: zl.DecodeCounters, say) -> list[Any]:
    """The box's inputs from the VSS: the servo commands and states it pairs, and the engage-enable trigger."""
    refused = {"counters": counters, "on_error": lambda text: say("refused", text=text)}
    subs = [
        zl.subscribe_records(
            session,
            zl.key_expr(rig, f"servo/{p}"),
            zl.key_type(f"servo/{p}"),
            lambda rec, _raw, p=p: box.offer(p, rec),
            **refused,
        )
        for p in INPUTS
    ]
    subs.append(
        zl.subscribe_records(
            session,
            zl.key_expr(rig, "servo/enable"),
            "EngageEnable",
            lambda rec, _raw, att: box.trigger(rec, zl.parse_frames_attachment(att, ATTACHMENT_NAMES)),
            attachment=True,
            **refused,
        )
    )
    return subs


def _watch_vss(session, rig: str, box: ServoBox, settings, say) -> zl.LinkWatchdog:
    """The heartbeat watchdog of the link to the VSS (not started): it tells the box the link's state and the
    VSS's clock, and says each change."""

    def on_link(state: str, d: zl.Detection | None) -> None:
        box.set_link(state == "up", d)
        if d is None:
            say("vss_link_up", clock=box.vss_clock)
        else:
            say("vss_link_lost", detection_s=d.detection_time, own_delay_s=d.own_delay, bound_s=wd.detection_bound)

    def on_vss_info(info: dict) -> None:
        box.set_vss_clock(str(info.get("clock", "realtime")))
        say("vss_clock", clock=box.vss_clock)

    wd = zl.LinkWatchdog(
        session,
        rig,
        "box",
        "vss",
        period=settings.heartbeat_period,
        timeout=settings.heartbeat_timeout,
        on_change=on_link,
        frame=lambda: box.last_k or 0,
        on_peer_info=on_vss_info,
    )
    return wd


def _say_status(say, box: ServoBox, wd: zl.LinkWatchdog, counters: zl.DecodeCounters) -> None:
    s = box.stats
    say(
        "status",
        frame=box.last_k,
        engaged=box.engaged,
        free_running=box.free_running,
        vss_link=wd.up,
        driven=s.frames_driven,
        free=s.frames_free,
        resent=s.resent,
        stale=s.stale_frames,
        unpaired=s.unpaired_inputs,
        refused=counters.refused,
    )
