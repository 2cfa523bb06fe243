"""The `telemetry_downlink` node: up to 8 patch-panel channels, sampled to SignalSample every ``decimation``
frames, put on Zenoh for the ground station (``tifs ground``, :mod:`tifs_vss.stations.ground`): the modern form of
the report's quick look (Section VIII: "any 8 of the 58 channels ... played back on the strip chart"). How it
never touches the flight loop, and its parameters: docs/zenoh.md, Design notes: the VSS's Zenoh nodes.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections import deque
from typing import Any

from ..core.contract import signals
from ..core.contract.config import ConfigError
from ..io import cdr
from ..io import zenoh_link as zl
from .framework import Frame, Input, ParamSpec, RingStats, VssNode, run_node

DEFAULT_LISTEN = "tcp/127.0.0.1:7448"
MAX_CHANNELS = 8  # the quick-look strip chart of Section VIII


def resolve_channels(names: list[str], panel) -> list[tuple[str, str, str]]:
    """(name, topic prefix, field) per channel; ConfigError for an unknown name or more than 8."""
    if not 1 <= len(names) <= MAX_CHANNELS:
        raise ConfigError(None, "channels", names, f"1 to {MAX_CHANNELS} patch-panel signal names")
    if len(set(names)) != len(names):
        raise ConfigError(None, "channels", names, "distinct signal names")
    out = []
    for n in names:
        if n not in panel.signals:
            raise ConfigError(None, "channels", n, "a patch-panel signal name (`tifs patch-panel` lists them)")
        prefix, _, field = n.partition(".")
        out.append((n, prefix, field))
    return out


def sample_value(record: Any, field: str) -> float:
    """A channel's value from its topic's record: float of the field, NaN when the record is missing."""
    if record is None:
        return math.nan
    try:
        return float(signals.get_path(record, field))
    except (TypeError, ValueError):
        return math.nan


class TelemetryDownlinkNode(VssNode):
    EVERY_FRAME = True  # a link: every frame passed on, as the patch panel queues it (nodes/framework/)
    NAME = "telemetry_downlink"
    DESCRIPTION = "ground telemetry downlink: up to 8 patch-panel channels as SignalSample over Zenoh, drop-oldest"
    INPUTS: tuple[Input, ...] = ()  # from the `channels` parameter (active_inputs)
    OUTPUTS = ()
    PARAMETERS = (
        ParamSpec("channels", "", description="comma-separated patch-panel signals, up to 8 (empty: link_config)"),
        ParamSpec("decimation", 0, "frames", "one sample every this many frames (0: link_config)", 0, 1000),
        ParamSpec("listen", DEFAULT_LISTEN, description="Zenoh endpoint the ground station connects to"),
        ParamSpec(
            "profile", "auto", description="Zenoh profile: auto (loopback for tcp/, else vss), a name or a .json5"
        ),
        ParamSpec("certs", "", description="certificate directory of `tifs certs` (empty: $TIFS_ZENOH_CERTS)"),
        ParamSpec("rig_name", "", description="rig name in the key expressions (empty: from link_config)"),
        ParamSpec("link_config", zl.LINK_CONFIG, description="link settings: channels, decimation, queue"),
    )

    def __init__(self, **kwargs: Any):
        super().__init__(**kwargs)
        p = self.params
        self.settings = zl.load_settings(p["link_config"])
        names = [c.strip() for c in p["channels"].split(",") if c.strip()] or list(self.settings.downlink_channels)
        self.channels = resolve_channels(names, self.panel)
        self.decimation = p["decimation"] or self.settings.downlink_decimation
        prefixes = list(dict.fromkeys(prefix for _, prefix, _ in self.channels))
        # the first channel's topic triggers a sample; the others give their latest
        self._inputs = tuple(Input(q, trigger=(i == 0)) for i, q in enumerate(prefixes))
        self.link = None

    def active_inputs(self) -> tuple[Input, ...]:
        return self._inputs

    def initial_inputs(self) -> dict[str, Any]:
        return {i.prefix: None for i in self._inputs}

    # -- lifecycle ---------------------------------------------------------------------------------------
    def configure_block(self) -> None:
        p = self.params
        self.rig = zl.check_rig_name(p["rig_name"] or self.settings.rig)
        profile = zl.auto_profile("vss", [p["listen"]]) if p["profile"] == "auto" else p["profile"]
        self.link = zl.open_session(
            profile, listen=[p["listen"]], certs=p["certs"] or None, warn=self.get_logger().warning
        )
        self.zpub = zl.declare_publisher(self.link.session, zl.key_expr(self.rig, "telemetry"), realtime=False)
        self.queue: deque = deque(maxlen=self.settings.downlink_queue)
        self.wake = threading.Condition()
        self.queued = self.sent = self.dropped = self.send_errors = 0
        self.put_time = RingStats()
        self.running = True
        self.sender = threading.Thread(target=self._send_loop, name="downlink", daemon=True)
        self.sender.start()
        names = ", ".join(n for n, _, _ in self.channels)
        self.get_logger().info(
            f"telemetry downlink on {p['listen']} ({self.link.profile.name}): {names}, every {self.decimation} frames"
        )

    def cleanup_extra(self) -> None:
        if self.link is None:
            return
        self.running = False
        with self.wake:
            self.wake.notify()
        self.sender.join(timeout=2.0)
        try:
            self.zpub.undeclare()
        except Exception as exc:  # the session may be gone already
            self.get_logger().debug(f"undeclare: {exc}")
        self.link.close()
        self.link = None

    # -- frames --------------------------------------------------------------------------------------------
    def step(self, frame: Frame) -> dict[str, Any]:
        """Sample frame k into the queue (never waits); nothing goes out on DDS."""
        if frame.k % self.decimation:
            return {}
        sample = signals.SignalSample(
            frame=frame.k,
            stamp=frame.stamp,
            names=[n for n, _, _ in self.channels],
            values=[sample_value(frame.inputs[prefix], field) for _, prefix, field in self.channels],
        )
        with self.wake:
            if len(self.queue) == self.queue.maxlen:
                self.dropped += 1  # the deque drops the oldest as it takes the newest
            self.queue.append(sample)
            self.queued += 1
            self.wake.notify()
        return {}

    def _send_loop(self) -> None:
        while True:
            with self.wake:
                while self.running and not self.queue:
                    self.wake.wait(0.5)
                if not self.running:
                    return
                sample = self.queue.popleft()
            t0 = time.perf_counter()
            try:
                self.zpub.put(cdr.encode_record(sample))
                self.sent += 1
            except Exception as exc:  # a closing session; counted, never raised into the graph
                self.send_errors += 1
                self.get_logger().warning(f"telemetry put failed: {exc}")
            self.put_time.add(time.perf_counter() - t0)

    def extra_diagnostics(self) -> dict[str, Any]:
        if self.link is None:
            return {"channels": ",".join(n for n, _, _ in self.channels)}
        try:
            ground = bool(self.zpub.matching_status)
        except Exception:  # the session is closing
            ground = False
        return {
            "channels": ",".join(n for n, _, _ in self.channels),
            "decimation": self.decimation,
            "downlink.listen": self.params["listen"],
            "downlink.ground_subscribed": ground,
            "downlink.queued": self.queued,
            "downlink.sent": self.sent,
            "downlink.dropped_queue_full": self.dropped,
            "downlink.send_errors": self.send_errors,
            "downlink.queue_depth": len(self.queue),
            "downlink.put_ms_max": round(1e3 * self.put_time.max, 3) if self.put_time.count else "nan",
        }


def main(argv=None) -> int:
    return run_node(TelemetryDownlinkNode, argv)


if __name__ == "__main__":
    sys.exit(main())
