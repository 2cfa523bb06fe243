"""The `feel_system` node: evaluation-pilot forces in, cockpit controls and model controls out (Section VII).

Step 2 of the frame (docs/architecture.md): ``pilot[k]`` and the model's state of frame k-1 (bobweight and
gradient schedules) into :class:`tifs_vss.core.blocks.feel.FeelSystem`; out ``cockpit[k]`` and ``model_ctl[k]``.
The first frame has no model state yet: the block takes ``None`` (no bobweight), as the batch simulator does.
Model controls are increments from the model's trim deflections (the block's default neutral).
"""

from __future__ import annotations

import sys
from typing import Any

from ..core.sim import batch, factory
from .framework import Frame, Input, ParamSpec, VssNode, run_node


class FeelSystemNode(VssNode):
    NAME = "feel_system"
    DESCRIPTION = "evaluation-cockpit feel system: pilot forces to controller positions and model controls"
    INPUTS = (Input("pilot", trigger=True), Input("model", previous=True))
    OUTPUTS = ("cockpit", "model_ctl")
    PARAMETERS = (ParamSpec("feel_config", "feel.yaml", description="feel-system settings (Tables 7.1 to 7.3)"),)

    def configure_block(self) -> None:
        self.block = factory.build_feel_system(factory.Settings.from_parameters(self.params))

    def activate_block(self) -> None:
        self.block.reset()

    def initial_inputs(self) -> dict[str, Any]:
        return {"model": None}

    def step(self, frame: Frame) -> dict[str, Any]:
        cockpit, model_ctl = batch.feel_system_step(self.block, self.dt, frame.inputs["pilot"], frame.inputs["model"])
        return {"cockpit": cockpit, "model_ctl": model_ctl}


def main(argv=None) -> int:
    return run_node(FeelSystemNode, argv)


if __name__ == "__main__":
    sys.exit(main())
