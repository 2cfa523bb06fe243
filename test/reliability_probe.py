"""The timing observer of the fault-injection trials: this process's view of the graph (:class:`Observer`) and the
probe process that stamps the status, servo and frame-master messages with CLOCK_MONOTONIC (:class:`Probe`,
``python test/reliability_probe.py``)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from reliability_bounds import ENGAGE_FRAME

from tifs_vss.core.contract import patch_panel


class Observer:
    """This process's view of the graph: the last frame of every topic; the status, servo and frame-master
    histories with their receive times come from a :class:`Probe` process.

    Why a probe: this process subscribes to every topic (about 1500 messages/s) in one Python executor; on a
    loaded machine it falls behind by up to a queue depth (100 frames, seconds), and its receive times would
    measure its own lag. The probe takes three topics, with the EventsExecutor, and stamps each message with
    CLOCK_MONOTONIC, which is one clock for every process of the host."""

    def __init__(self, client: Any, env: dict[str, str] | None = None):
        from tifs_vss.io import convert
        from tifs_vss.nodes.framework import message_type, topic_qos

        self.convert = convert
        self.lock = threading.Lock()
        self.panel = patch_panel.default()
        self.last: dict[str, tuple[int, float]] = {}  # prefix -> (frame, monotonic receive time)
        self.latest_msg: dict[str, Any] = {}
        self.status: list[tuple[float, Any]] = []  # (receive time, VssStatus record)
        self.servo: list[tuple[float, int, bool]] = []
        self.err: dict[int, tuple] = {}
        self.keep: set[str] = set()  # prefixes whose messages are kept by frame (first of each frame)
        self.kept_tifs: dict[int, float] = {}  # frame -> receive time of the frame master's tifs
        self.kept: dict[str, dict[int, Any]] = {}
        self.probed: dict[str, dict[int, dict]] = {}  # the probe's tifs and servo lines by frame (first of each)
        self.begun: set[str] = set()  # topics whose samples of the present flight have begun (_begun)
        self.cleared_at = -math.inf  # CLOCK_MONOTONIC of the last clear(): every node inactive
        for prefix, t in self.panel.topics.items():
            if t.source == "patch":
                continue
            client.subscribe(t.topic, message_type(prefix), lambda m, p=prefix: self._on(p, m), topic_qos(prefix))
        self.probe = Probe(self, env if env is not None else dict(os.environ))

    def _begun(self, key: str, k: int, received: float | None = None) -> bool:
        """After :meth:`clear` (a new flight) a topic counts again only from a sample of one of the new flight's
        first frames (before ENGAGE_FRAME). Samples of the last flight still queued in this process (which lags
        on a loaded machine) are later frames of that flight: frame 620 read after the clear passed for the new
        flight's, and a fault meant for frame 80 was injected at frame 21. A probe line also counts if the probe
        received it after the clear (``received``, CLOCK_MONOTONIC): every node was inactive then, so it is of the
        new flight. The new publishers of a flight may match the probe only after its first frames (an idle
        machine flies 20 lockstep frames in a fraction of a second): by frame alone the probe never began, and a
        whole flight's servo and TIFS lines were dropped."""
        if key not in self.begun and (k < ENGAGE_FRAME or (received is not None and received > self.cleared_at)):
            self.begun.add(key)
        return key in self.begun

    def _on(self, prefix: str, msg: Any) -> None:
        now = time.monotonic()
        k = int(msg.frame)
        with self.lock:
            if not self._begun(prefix, k):
                return
            self.latest_msg[prefix] = msg
            if prefix in self.keep:
                self.kept.setdefault(prefix, {}).setdefault(k, msg)
            old = self.last.get(prefix)
            if old is None or k > old[0] or k < old[0] - 50:  # a new flight starts again at frame 0
                self.last[prefix] = (k, now)
            if prefix == "err":
                self.err.setdefault(k, (msg.e_q, msg.e_alpha, msg.e_theta, msg.e_n_z, msg.e_p, msg.e_beta))

    def on_probe(self, d: dict[str, Any]) -> None:
        """One line of the probe: a status, servo-state or frame-master message and its receive time."""
        from tifs_vss.core.contract import signals

        t, k, p = float(d["t"]), int(d["k"]), d["p"]
        with self.lock:
            if not self._begun(f"probe {p}", k, t):
                return
            if p == "tifs":
                self.kept_tifs.setdefault(k, t)
                self.probed.setdefault("tifs", {}).setdefault(k, d)
            elif p == "servo":
                self.probed.setdefault("servo", {}).setdefault(k, d)
                if not self.servo or k != self.servo[-1][1]:  # re-sends once
                    self.servo.append((t, k, bool(d["engaged"])))
            elif p == "vss" and (not self.status or k != self.status[-1][1].frame):
                fields = {f: d[f] for f in ("state", "cause", "trip_frame", "message", "signal")}
                self.status.append((t, signals.VssStatus(frame=k, **fields)))

    def close(self) -> None:
        self.probe.close()

    def frame(self, prefix: str = "tifs") -> int:
        with self.lock:
            return self.last.get(prefix, (-1, 0.0))[0]

    def clear(self) -> None:
        """Forget the last flight; called with every node inactive (FaultGraph.new_flight)."""
        with self.lock:
            self.cleared_at = time.monotonic()
            self.begun.clear()
            self.last.clear()
            self.status.clear()
            self.servo.clear()
            self.err.clear()
            self.kept.clear()
            self.kept_tifs.clear()
            self.probed.clear()

    def story(self) -> str:
        """The status changes seen so far, one line each (for error messages)."""
        lines, last = [], None
        with self.lock:
            for _t, s in self.status:
                if (s.state, s.message) != last:
                    lines.append(f"  frame {s.frame}: state {s.state}: {s.message}")
                    last = (s.state, s.message)
        return "\n".join(lines[-12:])

    def engaged_now(self) -> bool:
        with self.lock:
            return bool(self.status) and self.status[-1][1].state == 1

    def first_status_after(self, t0: float, state: int) -> tuple[float, Any] | None:
        with self.lock:
            return next(((t, s) for t, s in self.status if t >= t0 and s.state == state), None)

    def first_frame_without_servo(self, t0: float, frame_after: int, settle: float = 0.5) -> tuple[float, int] | None:
        """The first frame master's frame k > frame_after received after t0 whose servo[k-1] never came: the
        airframe integrated without the servo states, on the safety pilot's controls (nodes/airframe.py).
        Only frames received ``settle`` s ago or earlier count: servo[k-1] reached the airframe before tifs[k]
        left it, but may reach this observer after tifs[k] (two topics, no order between them)."""
        now = time.monotonic()
        with self.lock:
            servo_frames = {k for _t, k, _e in self.servo}
            tifs = sorted(self.kept_tifs.items())
        for k, t in tifs:
            if k > frame_after and t0 <= t <= now - settle and k - 1 not in servo_frames:
                return t, k
        return None

    def first_servo_disengaged_after(self, t0: float, frame_after: int) -> tuple[float, int] | None:
        with self.lock:
            return next(((t, k) for t, k, e in self.servo if t >= t0 and k > frame_after and not e), None)


class Probe:
    """The timing observer: a process of its own (``--probe``) subscribed to /vss/status, /vss/servo_states
    and /tifs/state, writing one JSON line per message with its CLOCK_MONOTONIC receive time."""

    def __init__(self, observer: Observer, env: dict[str, str]):
        self.observer = observer
        cmd = [sys.executable, __file__]
        self.proc = subprocess.Popen(cmd, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        if not line.startswith("probe ready"):
            raise RuntimeError(f"the probe did not start: {line}")
        self.thread = threading.Thread(target=self._read, name="probe-reader", daemon=True)
        self.thread.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            try:
                self.observer.on_probe(json.loads(line))
            except (ValueError, KeyError):
                pass

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()  # the probe exits when its stdin closes
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def probe() -> int:
    """The probe process (see :class:`Probe`); exits when its stdin closes."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    from tifs_vss.nodes.framework import message_type, topic_qos

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("reliability_probe")
    out = sys.stdout
    lock = threading.Lock()

    def emit(d: dict[str, Any]) -> None:
        d["t"] = time.monotonic()
        with lock:
            out.write(json.dumps(d) + "\n")
            out.flush()

    def on_vss(m: Any) -> None:
        emit({"p": "vss", "k": m.frame, "state": m.state, "cause": m.cause, "trip_frame": m.trip_frame,
              "message": m.message, "signal": m.signal})  # fmt: skip

    panel = patch_panel.default()
    from tifs_vss.core.contract import signals

    def on_servo(m: Any) -> None:
        ch = {c: [getattr(m, c).position, getattr(m, c).failure] for c in signals.SERVO_CHANNELS}
        emit({"p": "servo", "k": m.frame, "engaged": bool(m.vss_engaged), "ch": ch})

    def on_tifs(m: Any) -> None:
        emit({"p": "tifs", "k": m.frame, "n_z": m.n_z, "beta": m.beta, "p_": m.p, "r": m.r, "airspeed": m.airspeed,
              "qbar": m.dynamic_pressure})  # fmt: skip

    callbacks = {"vss": on_vss, "servo": on_servo, "tifs": on_tifs}
    for prefix, cb in callbacks.items():
        node.create_subscription(message_type(prefix), panel.topics[prefix].topic, cb, topic_qos(prefix))
    executor = EventsExecutor()
    executor.add_node(node)
    threading.Thread(target=lambda: (sys.stdin.read(), rclpy.try_shutdown()), daemon=True).start()
    print("probe ready", flush=True)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except Exception:  # the context shut down under the spin: stdin closed
        pass
    return 0


if __name__ == "__main__":
    sys.exit(probe())
