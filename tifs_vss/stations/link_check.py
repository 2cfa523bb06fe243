"""``python -m tifs_vss.stations.link_check {ping,echo,heartbeat,dds-ping,dds-echo}``: check a Zenoh link by
hand, its round trip beside the same over DDS (docs/zenoh.md).

rclpy and tifs_msgs are imported by the echo and the DDS subcommands: the Zenoh checks run on a host without
a ROS runtime.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import threading
import time
from collections.abc import Callable

import numpy as np

from ..core.contract import signals
from ..core.contract.config import ConfigError
from ..io.cdr import encode_record
from ..io.zenoh_link import (
    Detection,
    Link,
    LinkSecurityError,
    LinkSettings,
    LinkWatchdog,
    StopFlag,
    add_link_arguments,
    declare_publisher,
    key_expr,
    open_from_args,
    subscribe_records,
)


def _stats(rtts: list[float], sent: int) -> dict:
    a = np.asarray(rtts) * 1e3
    return {
        "sent": sent,
        "received": int(a.size),
        "lost": sent - int(a.size),
        "median_ms": float(np.median(a)) if a.size else math.nan,
        "p99_ms": float(np.percentile(a, 99)) if a.size else math.nan,
        "max_ms": float(a.max()) if a.size else math.nan,
    }


def _ping_loop(
    send: Callable[[int], None],
    replies: dict,
    event: threading.Event,
    count: int,
    rate: float,
    timeout: float,
    stop: StopFlag | None = None,
    warmup: float = 10.0,
) -> dict:
    """Ping-pong: send frame k, wait for its reply, k += 1 at ``rate``; returns round-trip statistics [ms]."""
    start = time.monotonic()
    k = 0
    while 0 not in replies:  # first contact (the peer may not be up or matched yet)
        if time.monotonic() - start > warmup or (stop and stop.is_set()):
            raise TimeoutError(f"no reply within {warmup:g} s")
        send(0)
        event.wait(0.05)
        event.clear()
    rtts: list[float] = []
    period = 1.0 / rate
    next_t = time.monotonic()
    for k in range(1, count + 1):
        if stop and stop.is_set():
            break
        event.clear()
        t0 = time.perf_counter()
        send(k)
        while k not in replies and time.perf_counter() - t0 < timeout:
            event.wait(timeout - (time.perf_counter() - t0))  # a late reply of k-1 may wake us first
            event.clear()
        if k in replies:
            rtts.append(replies[k] - t0)
        next_t += period
        time.sleep(max(0.0, next_t - time.monotonic()))
    return _stats(rtts, k)


def cmd_ping(link: Link, rig: str, count: int, rate: float, timeout: float, stop: StopFlag) -> dict:
    """Round trips cmd -> state through a peer running ``echo`` (or a servo box)."""
    replies: dict[int, float] = {}
    event = threading.Event()

    def on_state(record, _raw):
        replies[int(record.frame)] = time.perf_counter()
        event.set()

    sub = subscribe_records(link.session, key_expr(rig, "servo/state"), "ServoStates", on_state)
    pub = declare_publisher(link.session, key_expr(rig, "servo/cmd"))
    cmd = signals.SurfaceCommands(source="ping")

    def send(k: int) -> None:
        cmd.frame, cmd.stamp, cmd.elevator = k, k * 0.01, 0.001 * k
        pub.put(encode_record(cmd))

    try:
        return _ping_loop(send, replies, event, count, rate, timeout, stop)
    finally:
        sub.undeclare()
        pub.undeclare()


def cmd_echo(link: Link, rig: str, codec: str, stop: StopFlag) -> None:
    """Answer each ``servo/cmd`` with a ``servo/state`` of the same frame (``codec rclpy``: via rclpy)."""
    pub = declare_publisher(link.session, key_expr(rig, "servo/state"))
    if codec == "rclpy":
        from rclpy.serialization import deserialize_message, serialize_message

        from tifs_msgs.msg import ServoStates, SurfaceCommands

        def on_cmd(sample) -> None:
            msg = deserialize_message(sample.payload.to_bytes(), SurfaceCommands)
            out = ServoStates()
            out.header = msg.header
            out.frame = msg.frame
            out.elevator.command = msg.elevator
            pub.put(serialize_message(out))

        sub = link.session.declare_subscriber(key_expr(rig, "servo/cmd"), on_cmd)
    else:

        def on_record(record, _raw) -> None:
            out = signals.ServoStates(frame=record.frame, stamp=record.stamp)
            out.elevator.command = record.elevator
            pub.put(encode_record(out))

        sub = subscribe_records(link.session, key_expr(rig, "servo/cmd"), "SurfaceCommands", on_record)
    print(json.dumps({"event": "ready", "listen": link.listen, "connect": link.connect}), flush=True)
    try:
        stop.wait()
    finally:
        sub.undeclare()
        pub.undeclare()


def cmd_heartbeat(link: Link, rig: str, own: str, settings: LinkSettings, stop: StopFlag) -> None:
    """Run one side of the link heartbeat; print a JSON line at each change."""
    peer = {"vss": "box", "box": "vss"}[own]

    def on_change(state: str, d: Detection | None) -> None:
        line = {"event": state, "t": time.monotonic(), "bound_s": wd.detection_bound}
        if d is not None:
            line.update(detection_s=d.detection_time, own_delay_s=d.own_delay, last_heartbeat=d.last_heartbeat)
        print(json.dumps(line), flush=True)

    wd = LinkWatchdog(
        link.session,
        rig,
        own,
        peer,
        period=settings.heartbeat_period,
        timeout=settings.heartbeat_timeout,
        on_change=on_change,
    ).start()
    print(json.dumps({"event": "ready", "own": own, "bound_s": wd.detection_bound}), flush=True)
    try:
        stop.wait()
    finally:
        wd.stop()


def cmd_dds(role: str, count: int, rate: float, timeout: float, stop: StopFlag) -> dict | None:
    """The DDS baseline of ``ping``/``echo``: the same payloads between two rclpy processes (loopback)."""
    import rclpy
    import rclpy.executors
    import rclpy.signals
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from tifs_msgs.msg import ServoStates, SurfaceCommands

    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    rclpy.init(args=None, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node(f"tifs_link_dds_{role}")
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)
    done = threading.Event()

    def spin() -> None:
        while not done.is_set():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin, name="dds-spin")
    try:
        if role == "echo":
            pub = node.create_publisher(ServoStates, "/tifs_link_bench/state", qos)

            def on_cmd(msg) -> None:
                out = ServoStates()
                out.header, out.frame = msg.header, msg.frame
                out.elevator.command = msg.elevator
                pub.publish(out)

            node.create_subscription(SurfaceCommands, "/tifs_link_bench/cmd", on_cmd, qos)
            spinner.start()
            print(json.dumps({"event": "ready"}), flush=True)
            stop.wait()
            return None
        replies: dict[int, float] = {}
        event = threading.Event()

        def on_state(msg) -> None:
            replies[int(msg.frame)] = time.perf_counter()
            event.set()

        node.create_subscription(ServoStates, "/tifs_link_bench/state", on_state, qos)
        pub = node.create_publisher(SurfaceCommands, "/tifs_link_bench/cmd", qos)
        spinner.start()
        cmd = SurfaceCommands(source="ping")

        def send(k: int) -> None:
            cmd.frame, cmd.elevator = k, 0.001 * k
            pub.publish(cmd)

        return _ping_loop(send, replies, event, count, rate, timeout, stop, warmup=30.0)
    finally:
        done.set()
        if spinner.is_alive():
            spinner.join(timeout=2.0)
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()


def main(argv: list[str] | None = None) -> int:
    """``python -m tifs_vss.stations.link_check {ping,echo,heartbeat,dds-ping,dds-echo}``: check a link by hand.

    On host B ``... echo --listen tls/0.0.0.0:7447 --certs DIR``; on host A
    ``... ping --connect tls/hostB:7447 --certs DIR`` prints the round-trip median and p99 as JSON.
    """
    parser = argparse.ArgumentParser(prog="python -m tifs_vss.stations.link_check", description=main.__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    parsers = {}
    for name, station, listen, connect in (
        ("ping", "vss", None, "tcp/127.0.0.1:7447"),
        ("echo", "servo_box", "tcp/127.0.0.1:7447", None),
        ("heartbeat", "vss", None, None),
    ):
        sp = sub.add_parser(name)
        if name == "heartbeat":
            sp.add_argument("--own", choices=("vss", "box"), required=True)
            sp.add_argument("--listen", action="append", metavar="ENDPOINT")
            sp.add_argument("--connect", action="append", metavar="ENDPOINT")
            add_link_arguments(sp)
        else:
            add_link_arguments(sp, listen=listen, connect=connect)
        if name == "echo":
            sp.add_argument("--codec", choices=("native", "rclpy"), default="native")
        parsers[name] = (sp, station)
    for name in ("ping", "dds-ping", "dds-echo"):
        sp = parsers[name][0] if name == "ping" else sub.add_parser(name)
        if name != "dds-echo":
            sp.add_argument("--count", type=int, default=1000)
            sp.add_argument("--rate", type=float, default=100.0, help="[Hz]")
            sp.add_argument("--timeout", type=float, default=1.0, help="per reply [s]")
    args = parser.parse_args(argv)
    stop = StopFlag()
    if args.command.startswith("dds-"):
        if args.command == "dds-echo":
            cmd_dds("echo", 0, 1.0, 1.0, stop)
            return 0
        print(json.dumps(cmd_dds("ping", args.count, args.rate, args.timeout, stop)), flush=True)
        return 0
    sp, station = parsers[args.command]
    if args.command == "heartbeat":
        station = "vss" if args.own == "vss" else "servo_box"
    try:
        link, settings, rig = open_from_args(args, station, warn=lambda w: print(f"warning: {w}", file=sys.stderr))
    except (ConfigError, LinkSecurityError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        if args.command == "ping":
            print(json.dumps(cmd_ping(link, rig, args.count, args.rate, args.timeout, stop)), flush=True)
        elif args.command == "echo":
            cmd_echo(link, rig, args.codec, stop)
        else:
            cmd_heartbeat(link, rig, args.own, settings, stop)
    except TimeoutError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    finally:
        link.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
