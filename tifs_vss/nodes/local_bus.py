"""Intra-process delivery between the nodes of one composed process (rclcpp's intra-process communication,
for rclpy, which has none).

Every node still publishes every output on DDS, for the recorder, the rig's monitor and the nodes of other
processes. A node whose every input of the current frame is published in its own process (k-1 feedbacks may
come from outside; the frame master reads its inputs at its deadlines, so it always qualifies) takes the local
ones from here instead of from DDS subscriptions (:meth:`tifs_vss.nodes.framework.VssNode._local_topics`): the
publisher posts the CDR bytes it has just published (or the rclpy message, where the codec does not apply), and
the subscriber takes them through the same intake as a DDS sample (:meth:`tifs_vss.nodes.framework.VssNode._on_input`:
decoded into a fresh record, every check applied), so a record crosses the process exactly as it would cross a
topic, without the DDS round trip, the reader thread and the executor's wake-up (the frame chain's deliveries
inside the process, about two thirds of them).

Deliveries run breadth first, in the order they were posted, on the thread that posted the first of them: a
node's outputs are all published before any of them is delivered, and the nodes they trigger publish theirs
after every earlier delivery, which is the order DDS gives them (a node triggers on its last input and finds
the others already in). One thread delivers at a time; a post from another thread while one delivers is
delivered by that one.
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
