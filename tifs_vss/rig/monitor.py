"""The rig's own listening: VSS status, following errors, frames, and the stick-to-servo latency.

A node of its own (``tifs_rig_monitor``) on the rig's client context, with rclpy's EventsExecutor in a thread
of its own, and raw subscriptions decoded by the nodes' compiled codec (:mod:`tifs_vss.io.wire`): the
monitor reads six topics every frame, and through the client's single-threaded executor and rclpy's message
objects it was the costliest process of the real-time rig (14 CPU-seconds in a 72-s flight, more than any
node). It keeps what the rig needs: the status history, the following errors of the engaged frames, the
frame master's progress, and the receive times of pilot[k], cmd[k] and servo[k].
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any

import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.serialization import deserialize_message

from ..core.contract import patch_panel as pp
from ..core.contract import signals, units
from ..core.data import analysis
from ..io import convert, wire
from ..nodes.framework import message_type, topic_qos

ERROR_DISPLAY = {  # FollowingErrors field -> (display unit, factor from SI)
    "e_airspeed": ("kt", 1.0 / units.KT),
    "e_airspeed_dot": ("ft/s^2", 1.0 / units.FT),
    "e_alpha": ("deg", 1.0 / units.DEG),
    "e_theta": ("deg", 1.0 / units.DEG),
    "e_q": ("deg/s", 1.0 / units.DEG),
    "e_n_z": ("g", 1.0),
    "e_gamma": ("deg", 1.0 / units.DEG),  # the error of sin(gamma), shown as the angle it is to first order
    "e_beta": ("deg", 1.0 / units.DEG),
    "e_phi": ("deg", 1.0 / units.DEG),
    "e_psi": ("deg", 1.0 / units.DEG),
    "e_p": ("deg/s", 1.0 / units.DEG),
    "e_r": ("deg/s", 1.0 / units.DEG),
    "e_n_y": ("g", 1.0),
}


class Monitor:
    """The rig's own listening: VSS status, following errors, frames, and the stick-to-servo latency."""

    def __init__(self, client: Any):
        self.lock = threading.Lock()
        self.status: Any = None
        self.status_history: list[Any] = []
        self.errors: dict[int, Any] = {}
        self.engaged_frames: set[int] = set()
        self.last_frame = -1
        self.last_frame_wall = time.monotonic()
        self.pilot_wall: dict[int, float] = {}
        self.latency_cmd: dict[int, float] = {}  # frame -> receive time of cmd[k] minus that of pilot[k] [s]
        self.latency_servo: dict[int, float] = {}  # the same for servo[k]; a re-sent frame counts once
        self.node = rclpy.create_node("tifs_rig_monitor", context=client.context)
        self.executor = EventsExecutor(context=client.context)
        panel = pp.default()
        for prefix, cb in (
            ("vss", self._on_vss),
            ("err", self._on_err),
            ("tifs", self._on_tifs),
            ("pilot", self._on_pilot),
            ("cmd", self._on_cmd),
            ("servo", self._on_servo),
        ):
            decode = _decoder(prefix)
            self.node.create_subscription(
                message_type(prefix),
                panel.topics[prefix].topic,
                lambda data, cb=cb, decode=decode: _call(cb, decode(data)),
                topic_qos(prefix),
                raw=True,
            )
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name="tifs-rig-monitor", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            try:
                self.executor.spin_once(timeout_sec=0.1)
            except Exception:  # the context shut down under us: stop quietly
                if self._stop.is_set() or not self.node.context.ok():
                    return
                raise

    def close(self) -> None:
        if self._stop.is_set():
            return
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()

    # -- callbacks ---------------------------------------------------------------------------------------
    def _on_vss(self, rec: Any) -> None:
        with self.lock:
            self.status = rec
            last = self.status_history[-1] if self.status_history else None
            if last is None or (last.state, last.cause) != (rec.state, rec.cause):
                self.status_history.append(rec)
            if rec.state == signals.VssStatus.STATE_ENGAGED:
                self.engaged_frames.add(int(rec.frame))

    def _on_err(self, rec: Any) -> None:
        with self.lock:
            self.errors[int(rec.frame)] = rec

    def _on_tifs(self, rec: Any) -> None:
        with self.lock:
            if rec.frame > self.last_frame or self.last_frame < 0:
                self.last_frame = int(rec.frame)
                self.last_frame_wall = time.monotonic()

    def _on_pilot(self, rec: Any) -> None:
        with self.lock:
            self.pilot_wall.setdefault(int(rec.frame), time.monotonic())

    def _latency(self, rec: Any, out: dict[int, float]) -> None:
        now = time.monotonic()
        k = int(rec.frame)
        with self.lock:
            t0 = self.pilot_wall.get(k)
            if t0 is not None:
                out.setdefault(k, now - t0)

    def _on_cmd(self, rec: Any) -> None:
        self._latency(rec, self.latency_cmd)

    def _on_servo(self, rec: Any) -> None:
        self._latency(rec, self.latency_servo)
        with self.lock:
            for k in [k for k in self.pilot_wall if k < rec.frame - 200]:
                del self.pilot_wall[k]

    # -- summaries ---------------------------------------------------------------------------------------
    def following_summary(self) -> dict[str, dict[str, float]]:
        """RMS and max |error| of every following error over the frames the law flew engaged, in display units:
        the same statistics as ``tifs sim`` (:func:`tifs_vss.core.data.analysis.engaged_error_statistics`)."""
        with self.lock:
            if not self.errors:
                return {"_frames": {"following": 0, "engaged": 0}}
            first, last = min(self.errors), max(self.errors)
            frames = range(first, last + 1)
            engaged = np.array([k in self.engaged_frames for k in frames])
            recs = [self.errors.get(k) for k in frames]
        series = {
            name: np.array([getattr(r, name) if r is not None else math.nan for r in recs], dtype=float) * factor
            for name, (_, factor) in ERROR_DISPLAY.items()
        }
        stats = analysis.engaged_error_statistics(series, engaged)
        out = {}
        for name, (unit, _) in ERROR_DISPLAY.items():
            if math.isfinite(stats[name]["rms"]):
                out[name] = {"unit": unit, "rms": stats[name]["rms"], "max_abs": stats[name]["peak"]}
        out["_frames"] = {**stats["_frames"], "engaged": int(engaged.sum())}
        return out

    def latency_summary(self) -> dict[str, dict[str, float]]:
        out = {}
        with self.lock:
            data = {"pilot_to_cmd": list(self.latency_cmd.values())}
            data["pilot_to_servo"] = list(self.latency_servo.values())
        for name, values in data.items():
            v = np.array(values) * 1e3
            if v.size:
                out[name] = {
                    "n": int(v.size),
                    "p50_ms": float(np.percentile(v, 50)),
                    "p99_ms": float(np.percentile(v, 99)),
                    "max_ms": float(v.max()),
                }
        return out


def _decoder(prefix: str):
    """bytes -> record: the compiled codec, else rclpy's deserialization (a value the codec refuses, e.g. Inf,
    still reaches the rig's summary as sent)."""
    panel = pp.default()
    codec = wire.codec(panel.topics[prefix].type)
    cls = message_type(prefix)

    def decode(data: bytes) -> Any | None:
        rec = codec.decode(data) if codec is not None else None
        if rec is None:
            try:
                rec = convert.from_msg(deserialize_message(data, cls))
            except Exception:  # not a message of the type: nothing the rig can use
                return None
        return rec

    return decode


def _call(cb, rec: Any) -> None:
    if rec is not None:
        cb(rec)
