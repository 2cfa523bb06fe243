"""The `zenoh_servo_bridge` node: the VSS end of the servo link to a servo box over Zenoh (docs/zenoh.md).

It takes the place of the graph's ``servo_emulator`` (step 7 of the frame, the Table 4.1 servos) when the servos
run elsewhere (``tifs servo-box``, :mod:`tifs_vss.stations.servo_box`): the same inputs go down to the box, and
the box's servo states come back on ``/vss/servo_states``. ``--servos zenoh[:endpoint]`` of ``tifs rig``:
:func:`servo_link_plan`. Order, missing heartbeats, lag and link loss: docs/zenoh.md, Design notes: the VSS's
Zenoh nodes.
"""

from __future__ import annotations

import math
import socket
import sys
import threading
import time
from dataclasses import dataclass
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus

from ..core.contract import signals
from ..io import cdr
from ..io import zenoh_link as zl
from .framework import Frame, Input, ParamSpec, RingStats, VssNode, run_node

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
# patch-panel prefix -> link key, in the order they are sent (the trigger last)
DOWN = (("cmd", "servo/cmd"), ("safety_pilot", "servo/safety_pilot"), ("tifs", "servo/flight_condition"))
ATTACHMENT_NAMES = ("cmd", "safety_pilot", "flight_condition", "enable")


class ZenohServoBridgeNode(VssNode):
    EVERY_FRAME = True  # a link: every frame passed on, as the patch panel queues it (nodes/framework/)
    NAME = "zenoh_servo_bridge"
    DESCRIPTION = "servo link to a servo box over Zenoh: commands and engage-enable down, servo states up"
    # the heartbeat waits out the safety trip's own stall on this frame first (nodes/framework/ Input)
    INPUTS = (Input("enable", trigger=True, stall_timeouts=2), Input("cmd"), Input("safety_pilot"), Input("tifs"))
    OUTPUTS = ("servo",)
    PARAMETERS = (
        ParamSpec(
            "endpoint", DEFAULT_ENDPOINT, description="the servo box's Zenoh endpoint: tcp/ on loopback, else tls/"
        ),
        ParamSpec(
            "profile", "auto", description="Zenoh profile: auto (loopback for tcp/, else vss), a name or a .json5"
        ),
        ParamSpec("certs", "", description="certificate directory of `tifs certs` (empty: $TIFS_ZENOH_CERTS)"),
        ParamSpec("rig_name", "", description="rig name in the key expressions (empty: from link_config)"),
        ParamSpec("link_config", zl.LINK_CONFIG, description="link settings: heartbeat, max servo-state lag"),
    )

    # -- lifecycle ---------------------------------------------------------------------------------------
    def configure_block(self) -> None:
        p = self.params
        self.settings = zl.load_settings(p["link_config"])
        self.rig = zl.check_rig_name(p["rig_name"] or self.settings.rig)
        profile = zl.auto_profile("vss", [p["endpoint"]]) if p["profile"] == "auto" else p["profile"]
        self.link = zl.open_session(
            profile, connect=[p["endpoint"]], certs=p["certs"] or None, warn=self.get_logger().warning
        )
        self._link_lock = threading.Lock()
        self.link_up = False
        self.newest_k = -1  # newest frame sent down
        self.last_frames: dict[str, int | None] = dict.fromkeys(ATTACHMENT_NAMES[:3])  # of the inputs sent
        self.last_enable: Any = None  # the last fresh engage-enable of the safety trip
        self.sent_at: dict[int, float] = {}
        self.round_trip = RingStats()
        self.forwarded = self.dropped_stale = self.dropped_link_down = self.dropped_unasked = 0
        self.counters = zl.DecodeCounters()
        s = self.link.session
        self._zpubs = {key: zl.declare_publisher(s, zl.key_expr(self.rig, key)) for _, key in DOWN}
        self._zpubs["servo/enable"] = zl.declare_publisher(s, zl.key_expr(self.rig, "servo/enable"))
        self._zsub = zl.subscribe_records(
            s,
            zl.key_expr(self.rig, "servo/state"),
            "ServoStates",
            self._on_state,
            counters=self.counters,
            on_error=self.get_logger().error,
        )
        self.watchdog = zl.LinkWatchdog(
            s,
            self.rig,
            "vss",
            "box",
            period=self.settings.heartbeat_period,
            timeout=self.settings.heartbeat_timeout,
            on_change=self._on_link,
            frame=lambda: max(self.newest_k, 0),
            info={"clock": self.clock_mode},
        ).start()
        self.get_logger().info(
            f"servo link to {p['endpoint']} ({self.link.profile.name}), rig {self.rig}; link-loss bound "
            f"{1e3 * self.watchdog.detection_bound:.0f} ms"
        )

    def initial_inputs(self) -> dict[str, Any]:
        return dict.fromkeys(("enable", "cmd", "safety_pilot", "tifs"))

    def cleanup_extra(self) -> None:
        link = getattr(self, "link", None)
        if link is None:
            return
        self.watchdog.stop()
        for entity in (self._zsub, *self._zpubs.values()):
            try:
                entity.undeclare()
            except Exception as exc:  # the session may be gone already
                self.get_logger().debug(f"undeclare: {exc}")
        link.close()
        self.link = None

    def leave_disengaged(self, reason: str) -> None:
        """Tell the box to disengage now: a fresh engage-enable with ``engage = false``."""
        link = getattr(self, "link", None)
        if link is None:
            return
        seq = 0 if self.last_enable is None else int(self.last_enable.sequence) + 1
        k = max(self.newest_k + 1, 0)
        off = signals.EngageEnable(frame=k, stamp=math.nan, engage=False, sequence=seq)
        # the newest inputs the box has: the surfaces go to the last safety-pilot positions, not stay put
        frames = {**self.last_frames, "enable": k}
        try:
            self._zpubs["servo/enable"].put(cdr.encode_record(off), attachment=zl.frames_attachment(frames))
        except Exception as exc:  # shutting down: the box's silence fail-safe covers it
            self.get_logger().warning(f"could not send the disengage to the servo box: {exc}")

    # -- frames --------------------------------------------------------------------------------------------
    def step(self, frame: Frame) -> dict[str, Any]:
        """Send frame k's inputs down; the servo states come back asynchronously (no output here)."""
        ins, ages, k = frame.inputs, frame.ages, frame.k
        frames: dict[str, int | None] = {}
        for prefix, key in DOWN:
            rec = ins[prefix]
            name = key.split("/")[1]
            frames[name] = None if rec is None else int(rec.frame)
            if rec is not None:
                self._zpubs[key].put(cdr.encode_record(rec))
        enable = ins["enable"]
        if enable is not None and ages["enable"] == 0:
            self.last_enable = enable
            frames["enable"] = k
            trigger = enable
        else:  # no fresh heartbeat for frame k: the box steps frame k without one
            frames["enable"] = None
            last = self.last_enable
            trigger = signals.EngageEnable(
                frame=k, stamp=frame.stamp, engage=False, sequence=0 if last is None else int(last.sequence)
            )
        self.last_frames = {name: frames[name] for name in ATTACHMENT_NAMES[:3]}
        with self._link_lock:
            self.newest_k = max(self.newest_k, k)
            self.sent_at[k] = time.monotonic()
            if len(self.sent_at) > 256:
                for old in sorted(self.sent_at)[:-128]:
                    del self.sent_at[old]
        self._zpubs["servo/enable"].put(cdr.encode_record(trigger), attachment=zl.frames_attachment(frames))
        return {}

    def _on_state(self, record: Any, raw: bytes) -> None:
        """A servo state from the box (Zenoh thread): forward it unchanged while the link is up and it is fresh."""
        k = int(record.frame)
        now = time.monotonic()
        with self._link_lock:
            sent = self.sent_at.pop(k, None)
            if sent is not None:
                self.round_trip.add(now - sent)
            if not self.link_up:
                self.dropped_link_down += 1
                return
            if k > self.newest_k and self.lockstep:  # the box's own clock ran: not a frame of the graph
                self.dropped_unasked += 1
                return
            if k < self.newest_k - self.settings.max_state_lag:
                self.dropped_stale += 1
                return
            self.forwarded += 1
        pub = self._pubs.get("servo")
        if pub is None or not self.active:
            return
        self._last_outputs = (k, {"servo": record})  # a lockstep resend of frame k re-publishes it
        pub.publish(raw)

    def _on_link(self, state: str, detection: zl.Detection | None) -> None:
        with self._link_lock:
            self.link_up = state == "up"
        if detection is None:
            self.get_logger().info("servo link up: the servo box's heartbeat is fresh")
        else:
            self.get_logger().error(
                f"servo link lost: no heartbeat from the servo box for {1e3 * detection.detection_time:.0f} ms "
                f"(bound {1e3 * self.watchdog.detection_bound:.0f} ms); servo states are no longer forwarded"
            )
        self.publish_diagnostics()

    # -- diagnostics -------------------------------------------------------------------------------------
    def diagnostic_status(self):
        st = super().diagnostic_status()

        if getattr(self, "link", None) is not None and self.active and not self.link_up:
            st.level = DiagnosticStatus.ERROR
            st.message = "servo link lost" if self.watchdog.monitor.ever_up else "servo link: waiting for the box"
        return st

    def extra_diagnostics(self) -> dict[str, Any]:
        if getattr(self, "link", None) is None:
            return {}
        wd = self.watchdog
        out: dict[str, Any] = {
            "servo_link": "up" if self.link_up else "lost" if wd.monitor.ever_up else "waiting",
            "servo_link.endpoint": self.params["endpoint"],
            "servo_link.profile": self.link.profile.name,
            "servo_link.box_hears_us": wd.peer_hears_us,
            "servo_link.bound_ms": round(1e3 * wd.detection_bound, 1),
            "servo_link.losses": wd.monitor.losses,
            "servo_link.box_restarts": wd.monitor.restarts,
            "servo_link.states_forwarded": self.forwarded,
            "servo_link.states_dropped_stale": self.dropped_stale,
            "servo_link.states_dropped_link_down": self.dropped_link_down,
            "servo_link.states_dropped_unasked": self.dropped_unasked,
            "servo_link.payloads_refused": self.counters.refused,
        }
        if wd.detections:
            out["servo_link.last_detection_ms"] = round(1e3 * wd.detections[-1].detection_time, 1)
            out["servo_link.last_detection_own_delay_ms"] = round(1e3 * wd.detections[-1].own_delay, 1)
        if self.round_trip.count:
            out["servo_link.round_trip_ms_p50"] = round(1e3 * self.round_trip.percentile(50), 3)
            out["servo_link.round_trip_ms_p99"] = round(1e3 * self.round_trip.percentile(99), 3)
        return out


# ---------------------------------------------------------------------------------------------------------
# For the rig: `tifs rig --servos zenoh[:endpoint]`
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ServoLinkPlan:
    """What the rig starts for ``--servos zenoh[:endpoint]``: the bridge node's parameters (in place of the
    servo_emulator node, same remappings) and, for a box on this machine, the box's command line."""

    bridge_parameters: dict[str, str]
    box_command: list[str] | None
    endpoint: str


def servo_link_plan(servos: str, *, certs: str = "", rig_name: str = "", python: str = sys.executable) -> ServoLinkPlan:
    """``"zenoh"``: a servo box on this machine (plain TCP on a free loopback port, started by the rig);
    ``"zenoh:<endpoint>"``: a box that runs elsewhere (``tls/<host>:<port>``; the rig only starts the bridge).
    """
    kind, _, endpoint = servos.partition(":")
    if kind != "zenoh":
        raise ValueError(f"--servos {servos!r}: expected zenoh or zenoh:<endpoint>")
    # only what is set: an empty `-p name:=` is not a valid ROS argument
    params = {k: v for k, v in (("certs", certs), ("rig_name", rig_name)) if v}
    if endpoint:
        zl.check_endpoint(endpoint)  # tls/ anywhere, tcp/ on loopback only (raises LinkSecurityError)
        return ServoLinkPlan({**params, "endpoint": endpoint}, None, endpoint)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    endpoint = f"tcp/127.0.0.1:{port}"
    box = [python, "-m", "tifs_vss.cli", "servo-box", "--listen", endpoint, "--json"]
    if rig_name:
        box += ["--rig", rig_name]
    return ServoLinkPlan({**params, "endpoint": endpoint}, box, endpoint)


def main(argv=None) -> int:
    return run_node(ZenohServoBridgeNode, argv)


if __name__ == "__main__":
    sys.exit(main())
