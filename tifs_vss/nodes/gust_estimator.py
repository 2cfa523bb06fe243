"""The `gust_estimator` node: the measured gust, vane minus inertial (Section 6.1, Fig. 6.1).

Step 3 of the frame: ``tifs[k]`` and ``air[k]`` into :class:`tifs_vss.core.blocks.gust_estimator.GustEstimator`;
out ``gust[k]``, to the alleviation path of the model following and, when the scenario patches it so, to the
model computer. The estimator's mode follows the scenario's model gust source (Section 2.5 table).
"""

from __future__ import annotations

import sys
from typing import Any

from ..core.sim import batch, factory
from .framework import Frame, Input, ParamSpec, VssNode, run_node


class GustEstimatorNode(VssNode):
    NAME = "gust_estimator"
    DESCRIPTION = "gust estimator: compensated vanes and pitot minus inertial velocity (Section 6.1)"
    INPUTS = (Input("air", trigger=True), Input("tifs"))
    OUTPUTS = ("gust",)
    PARAMETERS = (
        ParamSpec("gust_estimator_config", "gust_estimator.yaml", description="estimator settings"),
        ParamSpec("sensors_config", "sensors.yaml", description="vane and pitot geometry"),
    )

    def configure_block(self) -> None:
        settings = factory.Settings.from_parameters(self.params)
        sc = factory.node_scenario(self.params["scenario"], settings, self.frame_rate)
        self.block = factory.build_gust_estimator(sc, settings)

    def activate_block(self) -> None:
        self.block.reset()

    def step(self, frame: Frame) -> dict[str, Any]:
        return {"gust": batch.gust_estimator_step(self.block, self.dt, frame.inputs["tifs"], frame.inputs["air"])}

    def extra_diagnostics(self) -> dict[str, Any]:
        block = getattr(self, "block", None)
        return {} if block is None else {"mode": block.mode, "valid": block.valid}


def main(argv=None) -> int:
    return run_node(GustEstimatorNode, argv)


if __name__ == "__main__":
    sys.exit(main())
