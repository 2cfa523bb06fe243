"""The data-reduction baseline: the time the ``rosbags`` library takes only to read and deserialize
every message of a bag (``tifs bench reduce`` runs it as a process of its own beside ``tifs reduce``)::

    python bench/rosbags_read.py BAG [--topics /tifs/state ...]

Prints one JSON object: messages, wall and CPU seconds of the whole pass (opening the bag, reading, deserializing,
type registration from the bag's embedded definitions included, as any rosbags user pays it), and per topic the
message count and the seconds spent inside ``deserialize`` alone.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


def read_all(path: str, topics: list[str] | None = None) -> dict:
    from rosbags.highlevel import AnyReader

    w0, c0 = time.perf_counter(), time.process_time()
    counts: dict[str, int] = {}
    deser: dict[str, float] = {}
    clock = time.perf_counter
    with AnyReader([Path(path)]) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for conn, _t, raw in reader.messages(connections=conns):
            t = clock()
            reader.deserialize(raw, conn.msgtype)
            deser[conn.topic] = deser.get(conn.topic, 0.0) + clock() - t
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    return {
        "library": "rosbags",
        "messages": sum(counts.values()),
        "wall_s": time.perf_counter() - w0,
        "cpu_s": time.process_time() - c0,
        "per_topic": {k: {"messages": counts[k], "deserialize_s": deser[k]} for k in sorted(counts)},
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("bag")
    p.add_argument("--topics", nargs="*", help="only these topics (default: every message)")
    a = p.parse_args(argv)
    print(json.dumps(read_all(a.bag, a.topics)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
