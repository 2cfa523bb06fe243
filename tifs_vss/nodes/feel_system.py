"""The `feel_system` node: evaluation-pilot forces in, cockpit controls and model controls out (Section VII).

Step 2 of the frame (docs/architecture.md): ``pilot[k]`` and the model's state of frame k-1 (bobweight and
gradient schedules) into :class:`tifs_vss.core.feel.FeelSystem`; out ``cockpit[k]`` and ``model_ctl[k]``.
The first frame has no model state yet: the block takes ``None`` (no bobweight), as the batch simulator does.
Model controls are increments from the model's trim deflections (the block's default neutral).

The feel system never turns an old force into a control: a frame computed without its own ``pilot[k]`` (the
input lost after ``stall_timeout`` in lockstep) publishes nothing, so the controls' age grows and the safety
trip trips on it, as for any lost input (the browser cockpit's lost link ends here: tifs_vss/cockpit).
"""

from __future__ import annotations

import sys
from typing import Any

from ..core import batch, feel
from .base import Frame, Input, ParamSpec, VssNode, run_node


class FeelSystemNode(VssNode):
    NAME = "feel_system"
    DESCRIPTION = "evaluation-cockpit feel system: pilot forces to controller positions and model controls"
    INPUTS = (Input("pilot", trigger=True), Input("model", previous=True))
    OUTPUTS = ("cockpit", "model_ctl")
    PARAMETERS = (ParamSpec("feel_config", "feel.yaml", description="feel-system settings (Tables 7.1 to 7.3)"),)

    def configure_block(self) -> None:
        self.block = feel.FeelSystem(feel.load_config(self.params["feel_config"]))

    def activate_block(self) -> None:
        self.block.reset()

    def initial_inputs(self) -> dict[str, Any]:
        return {"model": None}

    def step(self, frame: Frame) -> dict[str, Any]:
        if frame.ages.get("pilot", 0) != 0:
            self.pilot_lost_frames = getattr(self, "pilot_lost_frames", 0) + 1
            return {}
        cockpit, model_ctl = batch.feel_system_step(self.block, self.dt, frame.inputs["pilot"], frame.inputs["model"])
        return {"cockpit": cockpit, "model_ctl": model_ctl}

    def extra_diagnostics(self) -> dict[str, Any]:
        return {"pilot_lost_frames": getattr(self, "pilot_lost_frames", 0)}


def main(argv=None) -> int:
    return run_node(FeelSystemNode, argv)


if __name__ == "__main__":
    sys.exit(main())
