"""The gust_estimator node over DDS equals the GustEstimator block frame for frame (Section 6.1)."""

from __future__ import annotations

import dataclasses
import math

import pytest
from node_harness import NodeUnderTest, same

from tifs_vss.core.blocks import gust_estimator
from tifs_vss.core.contract import signals
from tifs_vss.core.sim import scenario

pytestmark = pytest.mark.ros


def _inputs(k):
    V = 75.0
    w_gust = 1.5 * math.sin(0.3 * k)  # a vertical gust seen by the vane
    tifs = signals.AircraftState(
        frame=k, stamp=k * 0.01, u=V, v=0.2, w=3.0, p=0.01, q=0.02 * math.cos(0.1 * k), r=-0.005, airspeed=V
    )
    air = signals.AirData(
        frame=k, stamp=k * 0.01, alpha_vane=math.atan2(3.0 + w_gust, V), beta_vane=0.003, true_airspeed=V + 0.1
    )
    return tifs, air


def test_gust_estimator_node_equals_the_block(ros_env):
    node = NodeUnderTest("gust_estimator", ["tifs", "air"], ["gust"], ros_env)
    settings = gust_estimator.load_gust_estimator_settings()
    mode = gust_estimator.mode_for(scenario.load("elevator_step").gust.model_source)
    block = gust_estimator.GustEstimator(dataclasses.replace(settings, mode=mode))
    n = 50
    try:
        node.bring_up()
        expected = []
        for k in range(n):
            tifs, air = _inputs(k)
            node.send("tifs", tifs)
            node.send("air", air)
            expected.append(block.step(0.01, tifs, air))
            node.wait("gust", k + 1)
        got = node.received["gust"]
        for k in range(n):
            assert got[k].frame == k and same(got[k], expected[k]) == [], k
        assert got[-1].source == signals.GustEstimate.SOURCE_MEASURED and math.isfinite(got[-1].alpha_g)
    finally:
        rc, out = node.stop()
    assert rc == 0, out
