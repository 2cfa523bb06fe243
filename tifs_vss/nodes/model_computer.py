"""The `model_computer` node: the simulated airplane, at its own c.g. and moved to the TIFS c.g.

Step 4 of the frame (docs/architecture.md): ``model_ctl[k]`` (feel system), ``auto[k]`` (automatic test
inputs), ``model_gust[k]`` (the patch panel's choice: measured, canned or nothing), ``vss[k-1]`` and
``tifs[k]`` into :class:`tifs_vss.core.blocks.model_computer.ModelComputer`; out ``model[k]`` and ``model_tcg[k]``.

While ``vss[k-1]`` is not ENGAGED the model tracks the TIFS; on the first frame it is, the block initializes
from ``tifs[k]`` in its own trim (smooth engagement, Section 2.5), the trim computed ahead for the engage that
``vss[k-1]`` says is pending. The feel system's controls are increments
from the model's trim (``model_controls: incremental``, the feel system's neutral), as in the batch simulator.
The gust input exists only when the scenario patches one in; the rig remaps /model/gust_input to it.
"""

from __future__ import annotations

import sys
from typing import Any

from ..core.physics.aircraft import load_aircraft
from ..core.sim import batch, factory
from .framework import Frame, Input, ParamSpec, VssNode, run_node


class ModelComputerNode(VssNode):
    NAME = "model_computer"
    DESCRIPTION = "model computer: the simulated airplane's equations of motion, at its c.g. and the TIFS c.g."
    INPUTS = (
        Input("model_ctl", trigger=True),
        Input("auto"),
        Input("model_gust", optional=True),
        Input("vss", previous=True),
        Input("tifs"),
    )
    OUTPUTS = ("model", "model_tcg")
    PARAMETERS = (
        ParamSpec("tifs_config", "tifs.yaml", description="the TIFS aircraft data (pilot station, trim)"),
        ParamSpec("equations", "full", description="model equations (Section 2.1)", choices=("full", "small_angle")),
        ParamSpec(
            "model_controls",
            "incremental",
            description="feel-system controls: increments from trim or absolute",
            choices=factory.MODEL_CONTROLS,
        ),
    )

    def configure_block(self) -> None:
        settings = factory.Settings.from_parameters(self.params)
        self.scenario = factory.node_scenario(self.params["scenario"], settings, self.frame_rate)
        tifs = load_aircraft(settings.tifs_config)
        self.block = factory.build_model_computer(self.scenario, settings, tifs)
        self.tifs_controls = dict(factory.trim_tifs(self.scenario, settings, tifs).controls)

    def active_inputs(self) -> tuple[Input, ...]:
        with_gust = self.scenario.gust.model_source != "none"
        return tuple(i for i in self.INPUTS if i.prefix != "model_gust" or with_gust)

    def initial_inputs(self) -> dict[str, Any]:
        return dict.fromkeys(i.prefix for i in self.active_inputs())

    def step(self, frame: Frame) -> dict[str, Any]:
        ins = frame.inputs
        model, at_tcg = batch.model_computer_step(
            self.block,
            self.dt,
            frame.k,
            ins["model_ctl"],
            ins["auto"],
            ins.get("model_gust"),
            ins["vss"],
            ins["tifs"],
            self.tifs_controls,
        )
        return {"model": model, "model_tcg": at_tcg}

    def extra_diagnostics(self) -> dict[str, Any]:
        block = getattr(self, "block", None)
        return {} if block is None else {"engaged": block.engaged, "diverged": block.diverged}


def main(argv=None) -> int:
    return run_node(ModelComputerNode, argv)


if __name__ == "__main__":
    sys.exit(main())
