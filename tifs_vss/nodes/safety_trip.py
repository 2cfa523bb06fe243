"""The `safety_trip` node: monitors the graph, serves engage, dump and reset, publishes status and heartbeat.

Step 6 of the frame (docs/architecture.md): ``cmd[k]``, ``tifs[k]``, ``air[k]``, ``err[k]`` and ``servo[k-1]``
into :class:`tifs_vss.core.blocks.safety.SafetyTrip`; out ``vss[k]`` (VssStatus: engage light, disengage warning,
trip latch and cause) and ``enable[k]`` (the engage-enable heartbeat the servos obey, Section VIII). Services
``/vss/engage``, ``/vss/disengage`` and ``/vss/reset_trip``. Node supervision by data age and the frame
watchdog: docs/nodes_and_rig.md, Design notes: the nodes.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any

from tifs_msgs.srv import Disengage, Engage, ResetTrip

from ..core.blocks import safety
from ..core.contract import signals
from ..core.contract.config import ConfigError
from ..core.sim import batch, factory
from .framework import Frame, Input, ParamSpec, VssNode, run_node

MONITORED = batch.SUPERVISED  # read only for the age of their source node's data: model_ctl, model_tcg, gust


class SafetyTripNode(VssNode):
    NAME = "safety_trip"
    DESCRIPTION = "safety trip: limits, staleness and node supervision; engage, dump and reset services"
    INPUTS = (
        Input("cmd"),
        Input("tifs"),
        Input("air"),
        Input("err", trigger=True),  # model_following publishes cmd, then err
        Input("servo", previous=True),
        *(Input(p) for p in MONITORED),
    )
    OUTPUTS = ("vss", "enable")
    PARAMETERS = (
        ParamSpec("safety_config", "safety.yaml", description="safety-trip monitors and limits (Section VIII)"),
        ParamSpec("servo_config", "servos.yaml", description="travel and hinge-moment limits (Table 4.1)"),
        ParamSpec("tifs_config", "tifs.yaml", description="the TIFS aircraft data (weight and wing area for C_L)"),
        ParamSpec("graph_check_period", 0.2, "s", "how often node activity is read from the ROS graph", 0.02, 10.0),
        ParamSpec(
            "frame_watchdog",
            2.0,
            "s",
            "while engaged, no frame for this long (wall time) trips the VSS: the frame master stopped",
            0.05,
            600.0,
        ),
    )

    def configure_block(self) -> None:
        self.block = factory.build_safety_trip(factory.Settings.from_parameters(self.params))
        cfg = self.block.config
        self.stale_after = {p: int(spec.stale_after_frames) for p, spec in cfg.inputs.items()}
        self.default_stale = min(self.stale_after.values())
        # node -> the prefixes it publishes that this node reads (the patch panel's source column)
        self.node_topics: dict[str, list[str]] = {}
        for i in self.INPUTS:
            self.node_topics.setdefault(self.panel.topics[i.prefix].source, []).append(i.prefix)
        missing = [n for n in cfg.required_nodes if n not in self.node_topics]
        if missing:
            raise ConfigError(
                cfg.file, "required_nodes", missing, f"nodes whose data this node reads: {sorted(self.node_topics)}"
            )
        self.nodes_active: dict[str, bool] = dict.fromkeys(self.node_topics, False)
        self._publishers_ok: dict[str, bool] = dict.fromkeys(self.node_topics, False)
        self._graph_checked = -math.inf
        if self.lockstep and self.params["frame_watchdog"] <= self.params["stall_timeout"]:
            raise ConfigError(
                None,
                "frame_watchdog",
                self.params["frame_watchdog"],
                f"more than stall_timeout ({self.params['stall_timeout']:g} s) in lockstep",
            )

    def __init__(self, node_name: str | None = None, **kwargs: Any):
        super().__init__(node_name, **kwargs)
        # created with the node: they answer in every state (refusing unless active)
        s = self.panel.services
        self._vss_services = [
            self.create_service(Engage, s["engage"]["name"], self._on_engage),
            self.create_service(Disengage, s["disengage"]["name"], self._on_disengage),
            self.create_service(ResetTrip, s["reset_trip"]["name"], self._on_reset),
        ]

    def initial_inputs(self) -> dict[str, Any]:
        return {i.prefix: None for i in self.INPUTS}

    def activate_block(self) -> None:
        self.block.initialize()
        self.watchdog_trips = getattr(self, "watchdog_trips", 0)
        self._watchdog_frame: int | None = None  # the last frame after which the watchdog sent the disengage
        if getattr(self, "_watchdog_timer", None) is None:
            period = min(0.05, self.params["frame_watchdog"] / 4)
            self._watchdog_timer = self.create_timer(period, self._watchdog, clock=self.steady_clock)

    def _watchdog(self) -> None:
        """No frame for ``frame_watchdog`` s while the servos were last told to engage: trip now
        (docs/nodes_and_rig.md, Design notes: the nodes)."""
        block, sync = getattr(self, "block", None), self.sync
        if not self.active or block is None or sync is None or self._watchdog_frame == sync.last_k:
            return
        dump_station = block.pending_dump_station
        if int(block.state) != int(safety.State.ENGAGED) and dump_station is None:
            return
        idle = sync.frame_idle_time()
        if not idle >= self.params["frame_watchdog"]:
            return
        self._watchdog_frame = sync.last_k
        self.watchdog_trips += 1
        text = f"frame watchdog: no frame for {idle:.2f} s after frame {sync.last_k} (frame master stopped)"
        self.get_logger().error(text)
        if dump_station is not None:
            self._publish_disengaged(signals.VssStatus.CAUSE_DUMP, "dump", f"dump from {dump_station} ({text})")
            return
        block.dump(text)
        self._publish_disengaged(signals.VssStatus.CAUSE_STALE, "frame", text)

    # -- node supervision --------------------------------------------------------------------------------
    def _check_graph(self) -> None:
        now = time.monotonic()
        if now - self._graph_checked < self.params["graph_check_period"]:
            return
        self._graph_checked = now
        for node, prefixes in self.node_topics.items():
            self._publishers_ok[node] = all(self.count_publishers(self.panel.topics[p].topic) >= 1 for p in prefixes)

    def _supervise(self, frame: Frame) -> dict[str, int]:
        """Node activity from data age and the graph; returns the input ages to hand the block.

        Only inputs older than their frame are handed over: the block takes a fresh input's age from its frame
        counter, as in the batch simulator, so a healthy graph gives the block exactly the batch run's inputs."""
        self._check_graph()
        ages = {p: (10**9 if a < 0 else int(a)) for p, a in frame.ages.items()}
        for node, prefixes in self.node_topics.items():
            fresh = all(ages[p] < self.stale_after.get(p, self.default_stale) for p in prefixes)
            self.nodes_active[node] = fresh and self._publishers_ok[node]
        self.nodes_active[self.NAME] = True
        return {p: a for p, a in ages.items() if a > 0}

    # -- frames ------------------------------------------------------------------------------------------
    def step(self, frame: Frame) -> dict[str, Any]:
        ins = frame.inputs
        ages = self._supervise(frame)
        status, enable = batch.safety_trip_step(
            self.block,
            frame.k,
            self.dt,
            cmd=ins["cmd"],
            tifs=ins["tifs"],
            air=ins["air"],
            err=ins["err"],
            servo_previous=ins["servo"],
            supervised={p: ins[p] for p in batch.SUPERVISED},
            input_ages=ages,
            nodes_active=self.nodes_active,
        )
        return {"vss": status, "enable": enable}

    # -- services ----------------------------------------------------------------------------------------
    def _answer(self, response: Any, accepted: bool, reason: str) -> Any:
        response.accepted = bool(accepted)
        block = getattr(self, "block", None)
        state = 0 if block is None else int(block.state)
        response.state = min(state, signals.VssStatus.STATE_TRIPPED)
        if state == int(safety.State.ENGAGE_PENDING):
            response.state = signals.VssStatus.STATE_DISENGAGED
        response.reason = reason
        self.get_logger().info(
            f"{type(response).__name__.split('_')[0]}: {'accepted' if accepted else 'refused'}: {reason}"
        )
        return response

    def _on_engage(self, request: Any, response: Any) -> Any:
        if not self.active:
            return self._answer(response, False, f"safety trip not active ({self.state_label})")
        if self.sync is None or self.sync.last_k is None:
            return self._answer(response, False, "no frame computed yet")
        # every node active now (its publishers exist); data freshness is the block's check at the engage frame
        self._graph_checked = -math.inf
        self._check_graph()
        lost = [n for n, ok in self._publishers_ok.items() if not ok]
        if lost:
            return self._answer(response, False, f"nodes not active: {', '.join(sorted(lost))}")
        ok, reason = self.block.request_engage(int(request.at_frame), request.station)
        return self._answer(response, ok, reason)

    def _on_disengage(self, request: Any, response: Any) -> Any:
        if getattr(self, "block", None) is None:
            return self._answer(response, False, f"safety trip not configured ({self.state_label})")
        ok, reason = self.block.dump(request.station or "unknown station")
        return self._answer(response, ok, reason)

    def _on_reset(self, request: Any, response: Any) -> Any:
        if getattr(self, "block", None) is None:
            return self._answer(response, False, f"safety trip not configured ({self.state_label})")
        ok, reason = self.block.reset(request.station)
        return self._answer(response, ok, reason)

    # -- fail-safe ---------------------------------------------------------------------------------------
    def leave_disengaged(self, reason: str) -> None:
        """Say on the wire that the VSS is disengaged: a last status and a heartbeat with engage = false. A dump
        that no frame has processed yet (the rig's dump at the end of a run) is the cause, not the node leaving."""
        block = getattr(self, "block", None)
        station = None if block is None else block.pending_dump_station
        if station is not None:
            text = f"dump from {station} (safety trip {reason}: VSS disengaged)"
            self._publish_disengaged(signals.VssStatus.CAUSE_DUMP, "dump", text)
            return
        self._publish_disengaged(signals.VssStatus.CAUSE_NODE_LOST, self.NAME, f"safety trip {reason}: VSS disengaged")

    def _publish_disengaged(self, cause: int, signal: str, message: str) -> None:
        """The block's status for the frame after the last one (tripped if it was engaged) and an engage = false
        heartbeat, published now."""
        if "vss" not in self._pubs or getattr(self, "block", None) is None:
            return
        status, enable = self.block.disengaged_outputs(cause, signal, message)
        self.publish("vss", status)
        self.publish("enable", enable)

    def extra_diagnostics(self) -> dict[str, Any]:
        block = getattr(self, "block", None)
        if block is None:
            return {}
        out = {"vss_state": int(block.state), "ready": bool(block.ready), "not_ready": str(block.not_ready_reason)}
        out["watchdog_trips"] = getattr(self, "watchdog_trips", 0)
        out.update({f"node.{n}": ok for n, ok in getattr(self, "nodes_active", {}).items()})
        return out


def main(argv=None) -> int:
    return run_node(SafetyTripNode, argv)


if __name__ == "__main__":
    sys.exit(main())
