"""Intra-process delivery between the nodes of one composed process (rclcpp's intra-process communication,
for rclpy, which has none): a record crosses the process as it would cross a topic, through the same intake,
without the DDS round trip; every node still publishes every output on DDS. Which inputs are taken here, and
the order of delivery: docs/nodes_and_rig.md, Design notes: the nodes.
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable, Iterable
from typing import Any


class LocalBus:
    """Topics published inside this process, and their local subscribers."""

    def __init__(self, topics: Iterable[str]):
        self.topics = frozenset(topics)  # resolved names of every output of the process's nodes
        self._subscribers: dict[str, list[Callable[[Any], None]]] = {t: [] for t in self.topics}
        self._queue: deque[tuple[Callable[[Any], None], Any]] = deque()
        self._lock = threading.Lock()
        self._delivering: int | None = None  # the thread that delivers now
        self.delivered = 0

    def subscribe(self, topic: str, callback: Callable[[Any], None]) -> tuple[str, Callable[[Any], None]]:
        """Take ``topic``'s samples (it must be one of :attr:`topics`); returns the handle for unsubscribe."""
        self._subscribers[topic].append(callback)
        return topic, callback

    def unsubscribe(self, handle: tuple[str, Callable[[Any], None]]) -> None:
        topic, callback = handle
        if callback in self._subscribers.get(topic, []):
            self._subscribers[topic].remove(callback)

    def post(self, topic: str, payload: Any) -> None:
        """Queue ``payload`` (CDR bytes or an rclpy message) for every local subscriber of ``topic``."""
        for callback in self._subscribers.get(topic, ()):
            self._queue.append((callback, payload))

    def drain(self) -> None:
        """Deliver everything queued, in order, unless this or another thread is delivering already."""
        me = threading.get_ident()
        while True:
            with self._lock:
                if self._delivering is not None or not self._queue:
                    return
                self._delivering = me
            try:
                while self._queue:
                    callback, payload = self._queue.popleft()
                    callback(payload)
                    self.delivered += 1
            finally:
                with self._lock:
                    self._delivering = None
