"""The recorder benchmark's load (docs/performance.md, "Recorder"): every topic the rig publishes, with its real
message type, QoS and header frame id, at a multiple of the rig's frame rate (``tifs bench recorder`` runs it)::

    python bench/flood.py --rate 1000 --duration 10 [--topics /tifs/state ...]

Each frame k publishes one message on every topic (frame counter k, stamp = the frame's deadline), paced by a
deadline loop; a late wake-up publishes the frames that are due at once, so the mean rate holds. Prints one JSON
object: messages sent per topic, bytes per message, the achieved rate and how far the pacing fell behind.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

# the topics the rig publishes in flight (canned_gust only with canned turbulence; model_gust is a remapping)
NOT_PUBLISHED = ("canned_gust", "model_gust")


def rig_topics() -> list[str]:
    from tifs_vss.core.contract import patch_panel as pp

    panel = pp.default()
    return [t.topic for prefix, t in panel.topics.items() if prefix not in NOT_PUBLISHED]


def flood(rate: float, duration: float, topics: list[str] | None = None, match_timeout: float = 20.0) -> dict:
    import rclpy
    from rclpy.serialization import serialize_message

    from tifs_vss.core.contract import patch_panel as pp
    from tifs_vss.core.contract import signals
    from tifs_vss.io import convert
    from tifs_vss.nodes.framework import message_type, topic_qos

    panel = pp.default()
    by_topic = {t.topic: prefix for prefix, t in panel.topics.items()}
    topics = topics or rig_topics()
    rclpy.init()
    node = rclpy.create_node("bench_flood")
    pubs, msgs, sizes = [], [], {}
    for topic in topics:
        prefix = by_topic[topic]
        rec = getattr(signals, panel.topics[prefix].type)()
        fid = convert.expected_frame_id(prefix)
        if fid is not None and hasattr(rec, "frame_id"):
            rec.frame_id = fid
        msg = convert.to_msg(rec)
        pubs.append(node.create_publisher(message_type(prefix), topic, topic_qos(prefix)))
        msgs.append(msg)
        sizes[topic] = len(serialize_message(msg))
    end = time.monotonic() + match_timeout
    while any(p.get_subscription_count() < 1 for p in pubs) and time.monotonic() < end:
        time.sleep(0.05)
    matched = all(p.get_subscription_count() >= 1 for p in pubs)
    time.sleep(0.5)  # discovery settles both ways before the first message
    period = 1.0 / rate
    n = max(1, int(round(duration * rate)))
    behind_max = 0.0
    t0, wall0 = time.monotonic(), time.time_ns()
    k = 0
    while k < n:
        due = min(n, int((time.monotonic() - t0) / period) + 1)
        behind_max = max(behind_max, (due - 1 - k) * period)
        while k < due:
            ns = wall0 + int(k * period * 1e9)
            for pub, msg in zip(pubs, msgs, strict=True):
                msg.frame = k
                msg.header.stamp.sec, msg.header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
                pub.publish(msg)
            k += 1
        delay = t0 + k * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    wall = time.monotonic() - t0
    time.sleep(0.5)  # let the last messages leave before the participant goes
    node.destroy_node()
    rclpy.try_shutdown()
    return {
        "rate_hz": rate,
        "frames": n,
        "matched": matched,
        "topics": len(topics),
        "sent": {t: n for t in topics},
        "bytes_per_message": sizes,
        "wall_s": wall,
        "messages_per_second": n * len(topics) / wall,
        "behind_max_s": behind_max,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rate", type=float, default=1000.0, help="frames per second [Hz]")
    p.add_argument("--duration", type=float, default=10.0, help="[s]")
    p.add_argument("--topics", nargs="*", help="topic names (default: every topic the rig publishes)")
    a = p.parse_args(argv)
    print(json.dumps(flood(a.rate, a.duration, a.topics)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
