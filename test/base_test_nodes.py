"""A small real node built on tifs_vss.nodes.framework, run as a separate process by test_node_base.py.

``relay``: inputs tifs[k] (trigger), air[k] and vss[k-1]; output gust[k] whose fields record what the frame
synchronizer handed over (which frame of each input, and its age), so the test can check the protocol.
It publishes a disengaged engage-enable whenever it leaves the active state (the fail-safe hook).
The test process is the other node: it publishes the inputs frame by frame and manages the lifecycle.
"""

from __future__ import annotations

import math
import sys

from tifs_vss.core.contract import signals
from tifs_vss.nodes.framework import Frame, FrameMasterNode, Input, ParamSpec, VssNode, run_node


class Relay(VssNode):
    NAME = "base_relay"
    DESCRIPTION = "test relay: gust[k] = gain * tifs[k].q, with the frames it was computed from"
    INPUTS = (Input("tifs", trigger=True), Input("air"), Input("vss", previous=True))
    OUTPUTS = ("gust", "enable")
    PARAMETERS = (
        ParamSpec("gain", 2.0, "1", "output gain", 0.0, 10.0),
        ParamSpec("flavour", "plain", description="a string parameter with choices", choices=("plain", "fancy")),
        ParamSpec("depth", 3, "frames", "an integer parameter", 1, 9),
    )

    def configure_block(self) -> None:
        self.gain = self.params["gain"]
        self.sequence = 0

    def step(self, frame: Frame) -> dict:
        g = signals.GustEstimate()
        g.source = g.SOURCE_MEASURED
        g.q_g = self.gain * frame.inputs["tifs"].q
        g.alpha_g = float(frame.inputs["air"].frame)  # which air frame was used
        g.beta_g = float(frame.ages["air"])
        g.airspeed_g = float(frame.inputs["vss"].frame)  # which vss frame was used (k-1)
        g.p_g = float(frame.ages["vss"])
        self.sequence += 1
        e = signals.EngageEnable(engage=True, sequence=self.sequence)
        return {"gust": g, "enable": e}

    def leave_disengaged(self, reason: str) -> None:
        if "enable" in self._pubs:
            last = -1 if self.sync is None or self.sync.last_k is None else self.sync.last_k
            self.publish("enable", signals.EngageEnable(frame=max(last, 0), stamp=math.nan, engage=False))


class Master(FrameMasterNode):
    """A frame master with a one-state plant: x[k+1] = x[k] + dt * u[k], u = servo.elevator.command."""

    NAME = "base_master"
    DESCRIPTION = "test frame master: integrates x' = u with u from the servo states"
    INPUTS = (Input("servo", trigger=True),)
    OUTPUTS = ("tifs", "air")

    def start_plant(self) -> dict:
        self.x = 0.0
        return self._out()

    def _out(self) -> dict:
        return {"tifs": signals.AircraftState(q=self.x), "air": signals.AirData(alpha_vane=self.x)}

    def advance(self, frame: Frame) -> dict:
        servo = frame.inputs["servo"]
        u = 0.0 if servo is None else servo.elevator.command
        self.x = self.x + self.dt * u
        return self._out()

    def initial_inputs(self) -> dict:
        return {"servo": None}


class ServoEcho(VssNode):
    """The other half of the loop: servo[k].elevator.command = tifs[k].q + 1."""

    NAME = "base_servo_echo"
    DESCRIPTION = "test servo echo: u[k] = x[k] + 1"
    INPUTS = (Input("tifs", trigger=True),)
    OUTPUTS = ("servo",)

    def step(self, frame: Frame) -> dict:
        out = signals.ServoStates()
        out.elevator.command = frame.inputs["tifs"].q + 1.0
        return {"servo": out}


def main(argv=None) -> int:
    which = sys.argv.pop(1) if len(sys.argv) > 1 and not sys.argv[1].startswith("-") else "relay"
    return run_node({"relay": Relay, "master": Master, "echo": ServoEcho}[which], argv)


if __name__ == "__main__":
    sys.exit(main())
