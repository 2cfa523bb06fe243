"""Real rclpy processes for the data-system tests (run as ``python test/data_nodes.py <mode> ...``).

``publish``: publishes the synthetic flight (data_synthetic.py) on patch-panel topics at a wall-clock frame
rate, as tifs_msgs, with the patch panel's QoS. Prints ``publisher ready`` and, at the end, one JSON line
``published: {...}`` with the frames published per topic and the wall time of each publication.

``consume``: a stand-in for a node re-run in lockstep (like the safety trip): for every message on
``--input`` it publishes a VssStatus on ``--output`` carrying the same frame, after a deliberate delay, and
keeps a running sum of the input's field ``--field``. On SIGINT it prints ``consumed: {...}``.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _node(name: str):
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    return rclpy, rclpy.create_node(name)


def publish(args) -> int:
    from data_synthetic import SyntheticFlight

    from tifs_vss.core.contract import patch_panel
    from tifs_vss.io import convert
    from tifs_vss.rig.recorder import qos_from_profile

    panel = patch_panel.default()
    flight = SyntheticFlight(duration=args.duration, seed=args.seed, alleviation=args.alleviation)
    rclpy, node = _node("tifs_test_publisher")
    pubs = {}
    for prefix in args.topics:
        t = panel.topics[prefix]
        pubs[prefix] = node.create_publisher(convert.message_class(t.type), t.topic, qos_from_profile(panel.qos[t.qos]))
    t_end = time.monotonic() + args.wait_subscribers_timeout
    while args.wait_subscribers and time.monotonic() < t_end:
        if all(p.get_subscription_count() >= args.wait_subscribers for p in pubs.values()):
            break
        rclpy.spin_once(node, timeout_sec=0.05)
    print("publisher ready", flush=True)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    frames = {p: 0 for p in pubs}
    wall = []
    period = 1.0 / args.rate
    t0 = time.monotonic()
    for k in range(flight.n):
        if stop.is_set():
            break
        delay = t0 + k * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        recs = flight.records(k)
        wall.append(time.time_ns())
        for prefix, pub in pubs.items():
            pub.publish(convert.to_msg(recs[prefix]))
            frames[prefix] += 1
        rclpy.spin_once(node, timeout_sec=0)
    time.sleep(args.linger)
    print("published: " + json.dumps({"frames": frames, "wall_first": wall[0], "wall_last": wall[-1]}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def consume(args) -> int:
    import random

    from tifs_vss.core.contract import patch_panel, signals
    from tifs_vss.io import bag
    from tifs_vss.io.convert import message_class, to_msg
    from tifs_vss.rig.recorder import qos_from_profile

    panel = patch_panel.default()
    rclpy, node = _node("tifs_test_consumer")
    in_t = next(t for t in panel.topics.values() if t.topic == args.input)
    out_t = next(t for t in panel.topics.values() if t.topic == args.output)
    pub = node.create_publisher(message_class(out_t.type), out_t.topic, qos_from_profile(panel.qos[out_t.qos]))
    cls = message_class(in_t.type)
    frames: list[int] = []
    total = [0.0]
    rnd = random.Random(3)

    def on_input(msg) -> None:
        frames.append(int(msg.frame))
        total[0] += float(getattr(msg, args.field))
        time.sleep(rnd.uniform(0.0, args.delay))  # the "computation"
        pub.publish(
            to_msg(
                signals.VssStatus(
                    stamp=msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, frame=msg.frame, state=1
                )
            )
        )

    node.create_subscription(cls, in_t.topic, on_input, qos_from_profile(panel.qos[in_t.qos]))
    del bag
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    print("consumer ready", flush=True)
    while not stop.is_set():
        rclpy.spin_once(node, timeout_sec=0.05)
    print("consumed: " + json.dumps({"frames": frames, "sum": total[0]}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def main() -> int:
    p = argparse.ArgumentParser()
    sub = p.add_subparsers(dest="mode", required=True)
    pp = sub.add_parser("publish")
    pp.add_argument("--duration", type=float, default=5.0)
    pp.add_argument("--rate", type=float, default=100.0)
    pp.add_argument("--seed", type=int, default=7)
    pp.add_argument("--alleviation", type=float, default=0.0)
    pp.add_argument("--topics", nargs="+", default=["tifs", "model_tcg", "err", "gust", "vss"])
    pp.add_argument("--wait-subscribers", type=int, default=0)
    pp.add_argument("--wait-subscribers-timeout", type=float, default=20.0)
    pp.add_argument("--linger", type=float, default=0.5)
    pc = sub.add_parser("consume")
    pc.add_argument("--input", default="/tifs/state")
    pc.add_argument("--output", default="/vss/status")
    pc.add_argument("--field", default="q")
    pc.add_argument("--delay", type=float, default=0.004)
    args = p.parse_args()
    return publish(args) if args.mode == "publish" else consume(args)


if __name__ == "__main__":
    sys.exit(main())
