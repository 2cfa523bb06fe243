"""The `model_following` node: the model-following controller of the TIFS (Section V, eqs. 5.1 to 5.5).

Step 5 of the frame (docs/architecture.md): ``model_tcg[k]`` (the model at the TIFS c.g.), ``tifs[k]``,
``gust[k]`` (gust alleviation), ``vss[k-1]`` (engage state) and ``safety_pilot[k]`` (the positions it tracks
while disengaged) into :class:`tifs_vss.core.blocks.model_following.ModelFollowing`; out ``cmd[k]`` (the surface
commands) and ``err[k]`` (the following errors), published in that order (the safety trip triggers on err).

The gains are built as the batch simulator builds them (:func:`tifs_vss.core.sim.factory.build_gains`): the gain
file named by ``gains``, else gains synthesized for the scenario's flight condition and model. On the first
frame there is no ``vss[k-1]``; the block takes ``None`` exactly as the batch simulator passes it.
"""

from __future__ import annotations

import sys
from typing import Any

from ..core.sim import batch, factory
from .framework import Frame, Input, ParamSpec, VssNode, run_node


class ModelFollowingNode(VssNode):
    NAME = "model_following"
    DESCRIPTION = "model-following controller: feedforward, error feedback and gust alleviation (Section V)"
    INPUTS = (
        Input("model_tcg", trigger=True),
        Input("tifs"),
        Input("gust"),
        Input("vss", previous=True),
        Input("safety_pilot"),
    )
    OUTPUTS = ("cmd", "err")
    PARAMETERS = (
        ParamSpec("gains", "", description="gain file in config/gains (empty: synthesized for the condition)"),
        ParamSpec("tifs_config", "tifs.yaml", description="the TIFS aircraft data (travel, synthesis)"),
        ParamSpec("equations", "full", description="equations of the synthesis", choices=("full", "small_angle")),
    )

    def configure_block(self) -> None:
        settings = factory.Settings.from_parameters(self.params, gains=self.params["gains"] or None)
        sc = factory.node_scenario(self.params["scenario"], settings, self.frame_rate)
        self.gains, self.synthesis = factory.build_gains(sc, settings)
        self.block = factory.build_model_following(self.gains, settings)

    def activate_block(self) -> None:
        self.block.reset()

    def initial_inputs(self) -> dict[str, Any]:
        return dict.fromkeys(i.prefix for i in self.INPUTS)

    def step(self, frame: Frame) -> dict[str, Any]:
        ins = frame.inputs
        cmd, err = batch.model_following_step(
            self.block, self.dt, ins["model_tcg"], ins["tifs"], ins["gust"], ins["vss"], ins["safety_pilot"]
        )
        return {"cmd": cmd, "err": err}

    def extra_diagnostics(self) -> dict[str, Any]:
        block = getattr(self, "block", None)
        if block is None:
            return {}
        out = {"gains": getattr(self.gains, "name", "?"), "engaged": bool(getattr(block, "engaged", False))}
        out.update({f"saturated.{c}": bool(v) for c, v in getattr(block, "saturated", {}).items()})
        return out


def main(argv=None) -> int:
    return run_node(ModelFollowingNode, argv)


if __name__ == "__main__":
    sys.exit(main())
