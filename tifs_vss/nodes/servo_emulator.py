"""The `servo_emulator` node: the TIFS control-surface servos (Table 4.1) behind the engage-enable heartbeat.

Step 7 of the frame: ``cmd[k]``, ``enable[k]``, ``safety_pilot[k]`` and ``tifs[k]`` (q-bar and alpha for the
hinge moments, airspeed and altitude for the thrust) into :class:`tifs_vss.core.blocks.servo.ServoEmulator`; out
``servo[k]``. Servo failures are injected through the dynamic parameters ``failure.<channel>`` and
``failure_at_frame``. The missing heartbeat and the failures: docs/nodes_and_rig.md, Design notes: the nodes.
"""

from __future__ import annotations

import sys
from typing import Any

from ..core.blocks import servo
from ..core.contract import signals
from ..core.sim import batch, factory
from .framework import Frame, Input, ParamSpec, VssNode, run_node

# failure.<channel> value -> (FAILURE_* code, hardover direction)
FAILURES = {
    "none": (servo.FAILURE_NONE, 1.0),
    "stuck": (servo.FAILURE_STUCK, 1.0),
    "hardover_max": (servo.FAILURE_HARDOVER, 1.0),
    "hardover_min": (servo.FAILURE_HARDOVER, -1.0),
    "float": (servo.FAILURE_FLOAT, 1.0),
    "hydraulics": (servo.FAILURE_HYDRAULICS, 1.0),
    "slow": (servo.FAILURE_SLOW, 1.0),
}


class ServoEmulatorNode(VssNode):
    NAME = "servo_emulator"
    DESCRIPTION = "servo emulation (Table 4.1): obeys surface commands only while the heartbeat is fresh"
    # the heartbeat waits out the safety trip's own stall on this frame first (nodes/framework/ Input)
    INPUTS = (Input("enable", trigger=True, stall_timeouts=2), Input("cmd"), Input("safety_pilot"), Input("tifs"))
    OUTPUTS = ("servo",)
    PARAMETERS = (
        ParamSpec("servo_config", "servos.yaml", description="servo settings (Table 4.1)"),
        ParamSpec("tifs_config", "tifs.yaml", description="the TIFS aircraft data (the thrust fit, eq. 3.21)"),
        ParamSpec(
            "failure_at_frame",
            -1,
            "frames",
            "frame at which failure.<channel> settings take effect (-1: the next frame computed)",
            -1,
            2**62,
            dynamic=True,
        ),
        *(
            ParamSpec(
                f"failure.{ch}",
                "none",
                description=f"a failure of the {ch} servo (stuck: frozen; hardover: full rate to a stop; float: zero "
                "force; hydraulics: pressure bleeds away; slow: reduced rate)",
                choices=tuple(FAILURES),
                dynamic=True,
            )
            for ch in signals.SERVO_CHANNELS
        ),
    )

    def configure_block(self) -> None:
        self.block = factory.build_servo_emulator(factory.Settings.from_parameters(self.params))
        self._first = True
        self.failure_frames: dict[str, int] = {}

    def activate_block(self) -> None:
        self._first = True
        self._last_k: int | None = None
        self.heartbeats_missed_in_gaps = 0
        self.failure_frames = {}
        for ch in signals.SERVO_CHANNELS:  # a new flight: the last one's failures healed, the parameters re-armed
            self.block.clear_failure(ch)
        self._pending_failures = {
            ch: self.params[f"failure.{ch}"] for ch in signals.SERVO_CHANNELS if self.params[f"failure.{ch}"] != "none"
        }

    def on_parameter(self, name: str, value) -> None:
        if name.startswith("failure."):
            self.__dict__.setdefault("_pending_failures", {})[name.split(".", 1)[1]] = value

    def _inject(self, k: int) -> None:
        """Apply the failure.<channel> settings due at frame k (before the block steps: effective this frame)."""
        if not getattr(self, "_pending_failures", None) or k < self.params["failure_at_frame"]:
            return
        for ch, what in self._pending_failures.items():
            code, direction = FAILURES[what]
            if code == servo.FAILURE_NONE:
                self.block.clear_failure(ch)
            else:
                self.block.set_failure(ch, code, direction=direction)
            self.failure_frames[ch] = k
            self.get_logger().warning(f"frame {k}: {ch} servo failure {what} injected")
        self._pending_failures = {}

    def initial_inputs(self) -> dict[str, Any]:
        return dict.fromkeys(("enable", "cmd", "safety_pilot", "tifs"))

    def step(self, frame: Frame) -> dict[str, Any]:
        ins, ages = frame.inputs, frame.ages
        if self._first:
            self.block.reset(ins["safety_pilot"])
            self._first = False
        self._inject(frame.k)
        last, self._last_k = getattr(self, "_last_k", None), frame.k
        if last is not None and frame.k - last > 1:
            # frames this node never computed (it was frozen, or jumped to the graph's frame after a fault): each
            # is a heartbeat missed, so a thawed emulator reverts at once instead of obeying stale commands for
            # heartbeat_timeout_frames more frames after the VSS has tripped
            gap = frame.k - last - 1
            self.heartbeats_missed_in_gaps += gap
            self.block.miss_heartbeats(gap)
        enable = ins["enable"] if ages["enable"] == 0 else None
        out = batch.servo_emulator_step(
            self.block, self.dt, frame.k, ins["cmd"], enable, ins["safety_pilot"], ins["tifs"]
        )
        return {"servo": out}

    def leave_disengaged(self, reason: str) -> None:
        # a re-activated emulator starts disengaged, at the safety pilot's positions
        self._first = True

    def extra_diagnostics(self) -> dict[str, Any]:
        block = getattr(self, "block", None)
        if block is None:
            return {}
        out = {"vss_engaged": bool(block.vss_engaged), "rearm_required": bool(block.rearm_required)}
        out["heartbeats_missed_in_gaps"] = getattr(self, "heartbeats_missed_in_gaps", 0)
        out.update({f"failure.{ch}": self.params[f"failure.{ch}"] for ch in signals.SERVO_CHANNELS})
        out.update({f"failure_frame.{ch}": k for ch, k in getattr(self, "failure_frames", {}).items()})
        return out


def main(argv=None) -> int:
    return run_node(ServoEmulatorNode, argv)


if __name__ == "__main__":
    sys.exit(main())
