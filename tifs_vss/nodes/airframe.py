"""The `airframe` node: the TIFS plant and its sensors, the frame master of the graph (owns simulated time).

Steps 0 and 8 of the frame (docs/architecture.md): it publishes ``tifs[k]`` and ``air[k]`` of
:class:`tifs_vss.core.blocks.airframe.Airframe` and integrates x_p[k] -> x_p[k+1] with ``servo[k]``; the clock,
hold, re-send and deadline loop are the :class:`~tifs_vss.nodes.framework.FrameMasterNode`'s. Its trim, natural
turbulence and the fail-safe on lost servo states: docs/nodes_and_rig.md, Design notes: the nodes.
"""

from __future__ import annotations

import sys
from typing import Any

from ..core.physics.aircraft import load_aircraft
from ..core.sim import batch, factory
from .framework import Frame, FrameMasterNode, Input, ParamSpec, run_node


class AirframeNode(FrameMasterNode):
    NAME = "airframe"
    DESCRIPTION = "TIFS airframe and sensors, through natural turbulence; the frame master (/clock in lockstep)"
    INPUTS = (Input("servo", trigger=True), Input("safety_pilot"))
    OUTPUTS = ("tifs", "air")
    PARAMETERS = (
        ParamSpec("tifs_config", "tifs.yaml", description="the TIFS aircraft data"),
        ParamSpec("sensors_config", "sensors.yaml", description="air-data sensors (vanes, pitot-static)"),
        ParamSpec("turbulence_config", "turbulence.yaml", description="turbulence settings (natural section)"),
        ParamSpec(
            "turbulence",
            "scenario",
            description="natural turbulence on, off or as the scenario says",
            choices=("scenario", "on", "off"),
        ),
        ParamSpec(
            "equations", "full", description="equations of motion (Section 2.1)", choices=("full", "small_angle")
        ),
        ParamSpec(
            "servo_lost_frames", 5, "frames", "servo states this late: surfaces follow the safety pilot", 1, 10000
        ),
    )

    def configure_block(self) -> None:
        turbulence = {"scenario": None, "on": True, "off": False}[self.params["turbulence"]]
        settings = factory.Settings.from_parameters(self.params, natural_turbulence=turbulence)
        sc = factory.node_scenario(self.params["scenario"], settings, self.frame_rate)
        tifs = load_aircraft(settings.tifs_config)
        self.trim = factory.trim_tifs(sc, settings, tifs)
        self.block = factory.build_airframe(sc, settings, tifs)
        self.mechanical = 0  # frames flown on the safety pilot's controls

    def initial_inputs(self) -> dict[str, Any]:
        return {"servo": None, "safety_pilot": None}

    def start_plant(self) -> dict[str, Any]:
        self.block.reset(self.trim)
        tifs, air = batch.airframe_output(self.block, 0, self.dt)
        return {"tifs": tifs, "air": air}

    def advance(self, frame: Frame) -> dict[str, Any]:
        servo, age = frame.inputs["servo"], frame.ages["servo"]
        lost = servo is None or age < 0 or age >= self.params["servo_lost_frames"] or "servo" in self.sync.lost
        sp = frame.inputs["safety_pilot"]
        if lost and sp is not None:
            self.mechanical += 1
            surfaces = {c: getattr(sp, c) for c in self.block.aircraft.control_names}
            batch.airframe_step(self.block, self.dt, surfaces)
        else:
            batch.airframe_step(self.block, self.dt, servo if servo is not None else {})
        tifs, air = batch.airframe_output(self.block, frame.k + 1, self.dt)
        return {"tifs": tifs, "air": air}

    def extra_diagnostics(self) -> dict[str, Any]:
        out = super().extra_diagnostics()
        block = getattr(self, "block", None)
        if block is not None:
            out.update(diverged=block.diverged, input_faults=block.input_faults, mechanical_frames=self.mechanical)
        return out


def main(argv=None) -> int:
    return run_node(AirframeNode, argv)


if __name__ == "__main__":
    sys.exit(main())
