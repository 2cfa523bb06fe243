"""The block factory (tifs_vss/core/sim/factory.py): a node's parameters build the block the batch simulator builds."""

from __future__ import annotations

import numpy as np
import pytest

from tifs_vss.core.contract.config import ConfigError
from tifs_vss.core.sim import factory


def test_node_parameters_give_the_block_settings_and_not_the_run_overrides():
    params = {"frame_rate": 200.0, "tifs_config": "tifs.yaml", "equations": "small_angle", "stall_timeout": 1.0}
    s = factory.Settings.from_parameters(params, gains=None)
    assert s.equations == "small_angle" and s.tifs_config == "tifs.yaml"
    assert s.frame_rate is None  # a node flies the scenario as written, at its own rate (checked, not applied)


def test_a_node_at_another_frame_rate_than_its_scenario_is_refused():
    with pytest.raises(ConfigError, match="frame_rate"):
        factory.node_scenario("elevator_step", factory.Settings(), 200.0)
    assert factory.node_scenario("elevator_step", factory.Settings(), 100.0).frame_rate == 100.0


def test_the_model_controls_are_a_checked_setting():
    with pytest.raises(ConfigError, match="model_controls"):
        factory.prepare_scenario("elevator_step", factory.Settings(model_controls="relative"))
    mc = factory.build_model_computer(factory.prepare_scenario("elevator_step"), factory.Settings())
    assert mc.controls_mode == "incremental"  # the feel system's neutral is the model's trim


def test_the_airframe_node_turbulence_switch_is_the_batch_settings_switch():
    """The natural turbulence an airframe node builds with ``turbulence: on`` draws what the batch run's does with
    ``natural_turbulence=True`` (the same seed [seed, 41], Section 6.2)."""
    node = factory.Settings.from_parameters({"turbulence_config": "turbulence.yaml"}, natural_turbulence=True)
    sc_node = factory.node_scenario("elevator_step", node, 100.0)
    blocks = factory.build_blocks("elevator_step", factory.Settings(natural_turbulence=True))
    a, b = factory.build_airframe(sc_node, node).turbulence, blocks.natural_turbulence
    draws = [(a.step(0.01, 70.0, 3000.0), b.step(0.01, 70.0, 3000.0)) for _ in range(50)]
    u = np.array([[x.u_g, y.u_g] for x, y in draws])
    assert np.any(u[:, 0] != 0.0) and np.array_equal(u[:, 0], u[:, 1])
