"""The rig-latency baselines, each run as its own process like a node (``tifs bench rig_latency``).

``sleep``: a bare deadline loop at the frame rate, the airframe's real-time loop without the work (sleep until
the next frame's deadline, then note how late the wake-up was): the machine's own timer jitter.

``ping`` / ``echo``: a two-process rclpy ping-pong over the same RMW, with the nodes' executor (rclpy's
EventsExecutor), the patch panel's ``frame`` QoS and the largest message of the chain (``AircraftState``).
``ping`` publishes at the frame rate with the send time in the header stamp; ``echo`` puts its one-way time
(receive minus stamp) into ``airspeed`` and re-stamps with its own send time; ``ping`` notes the second one-way
time on arrival. Both one-way times are hops of the rig's kind (publish, DDS, deserialize, callback); times are
the system clock, which every process on the machine shares. ::

    python bench/baselines.py sleep --rate 100 --duration 10
    python bench/baselines.py echo &  python bench/baselines.py ping --rate 100 --duration 10

``sleep`` and ``ping`` print one JSON object on stdout: lateness or hop times [s], as lists.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time

PING_TOPIC = "/bench/ping"
PONG_TOPIC = "/bench/pong"


def sleep_loop(rate: float, duration: float) -> dict:
    """Wake-up lateness [s] of a bare deadline loop at ``rate`` for ``duration`` seconds (as the airframe)."""
    period = 1.0 / rate
    n = max(1, int(round(duration * rate)))
    late = []
    t0 = time.monotonic()
    for k in range(1, n + 1):
        delay = t0 + k * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        late.append(time.monotonic() - (t0 + k * period))
    return {"rate_hz": rate, "frames": n, "lateness_s": late}


def _node_setup(name: str):
    import rclpy
    from rclpy.experimental import EventsExecutor

    from tifs_vss.nodes.framework import topic_qos

    rclpy.init()
    node = rclpy.create_node(name)
    ex = EventsExecutor()
    ex.add_node(node)
    return rclpy, node, ex, topic_qos("tifs")


def _now_to(stamp) -> None:
    ns = time.time_ns()
    stamp.sec, stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000


def _age(stamp) -> float:
    return time.time() - (stamp.sec + stamp.nanosec * 1e-9)


def echo() -> int:
    """Answer every ping until SIGINT/SIGTERM."""
    from tifs_msgs.msg import AircraftState

    rclpy, node, ex, qos = _node_setup("bench_echo")
    pub = node.create_publisher(AircraftState, PONG_TOPIC, qos)

    def on_ping(msg):
        msg.airspeed = _age(msg.header.stamp)
        _now_to(msg.header.stamp)
        pub.publish(msg)

    node.create_subscription(AircraftState, PING_TOPIC, on_ping, qos)
    stop = threading.Event()
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stop.set())
    print("ready", flush=True)
    while not stop.is_set():
        ex.spin_once(timeout_sec=0.1)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def ping(rate: float, duration: float, match_timeout: float = 20.0) -> dict:
    """Ping at ``rate`` for ``duration`` s once the echo is matched; one-way hop times [s]."""
    from tifs_msgs.msg import AircraftState

    rclpy, node, ex, qos = _node_setup("bench_ping")
    pub = node.create_publisher(AircraftState, PING_TOPIC, qos)
    hop_out, hop_back, got = [], [], set()

    def on_pong(msg):
        hop_back.append(_age(msg.header.stamp))
        hop_out.append(msg.airspeed)
        got.add(msg.frame)

    node.create_subscription(AircraftState, PONG_TOPIC, on_pong, qos)
    end = time.monotonic() + match_timeout
    while (pub.get_subscription_count() < 1 or node.count_publishers(PONG_TOPIC) < 1) and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.05)
    matched = pub.get_subscription_count() >= 1
    msg = AircraftState()
    msg.header.frame_id = "tifs/body_frd"
    sent = 0
    n = max(1, int(round(duration * rate)))

    def tick():
        nonlocal sent
        if sent >= n:
            return
        msg.frame = sent
        _now_to(msg.header.stamp)
        pub.publish(msg)
        sent += 1

    node.create_timer(1.0 / rate, tick)
    stop_at = time.monotonic() + duration  # a loaded machine fires fewer ticks: the duration holds, not the count
    while sent < n and time.monotonic() < stop_at:
        ex.spin_once(timeout_sec=0.05)
    end = time.monotonic() + 2.0  # the last answers
    while len(got) < sent and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.05)
    node.destroy_node()
    rclpy.try_shutdown()
    return {
        "rate_hz": rate,
        "matched": matched,
        "intended": n,
        "sent": sent,
        "answered": len(got),
        "hop_s": hop_out + hop_back,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("what", choices=("sleep", "ping", "echo"))
    p.add_argument("--rate", type=float, default=100.0, help="frame rate [Hz]")
    p.add_argument("--duration", type=float, default=10.0, help="[s]")
    a = p.parse_args(argv)
    if a.what == "echo":
        return echo()
    res = sleep_loop(a.rate, a.duration) if a.what == "sleep" else ping(a.rate, a.duration)
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
