"""The node graph in lockstep equals the batch simulator frame for frame (docs/architecture.md, the frame protocol).

`tifs rig` flies the scenario with every node as its own process over DDS and records every topic; the
batch simulator (tifs_vss/core/sim/batch.py) flies the same scenario and seed in one loop. Every record of every
frame must be the same, field for field: float64 values bit-identical (they pass through the messages
unchanged), stamps to the header's 1 ns (t_k = k dt is carried in whole nanoseconds, and a stamp of exactly 0,
frame 0, reads back as "unknown").
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from node_harness import same

from tifs_vss.core.contract import patch_panel
from tifs_vss.core.sim import batch
from tifs_vss.io import bag
from tifs_vss.rig import description as rig_description

DESC = rig_description.load()
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not all(rig_description.node_class(n.executable) is not None for n in DESC.nodes),
        reason="a node is not written yet",
    ),
]
DURATION = 4.0  # [s]: engaged at 1 s, the elevator step at 3 s


@pytest.mark.parametrize(
    "layout",
    [DESC.layout, rig_description.SEPARATE] if DESC.layout != rig_description.SEPARATE else [rig_description.SEPARATE],
)
def test_lockstep_graph_equals_the_batch_simulator_frame_for_frame(tmp_path, ros_env, layout):
    """In the default layout (nodes composed into processes) and with every node a process of its own."""
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "tifs_vss.cli", "rig", "--scenario", "elevator_step", "--duration", str(DURATION),
         "--out", str(out), "--layout", layout],
        env=ros_env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["recorder"]["dropped"] == 0, summary["recorder"]
    reader = bag.BagReader(summary["bag"])
    result = batch.BatchSimulator("elevator_step", batch.Settings(duration=DURATION)).run()
    n = int(round(DURATION * 100))
    panel = patch_panel.default()
    compared = 0
    for prefix in batch.FRAME_PREFIXES:
        expected = result.records.get(prefix)
        if expected is None or all(r is None for r in expected):
            continue  # not produced in this scenario (canned gust, model gust input: patched to none)
        by_frame = {}
        for rec in reader.records(panel.topics[prefix].topic):
            by_frame.setdefault(int(rec.frame), rec)  # a re-sent frame is the same record again
        missing = [k for k in range(n) if k not in by_frame]
        assert not missing, f"{prefix}: frames {missing[:10]} not in the bag"
        for k in range(n):
            diff = same(by_frame[k], expected[k])
            assert diff == [], f"{prefix}[{k}] graph != batch: {diff[:5]}"
            compared += 1
    assert compared >= 15 * n
    assert result.records["vss"][150].state == result.records["vss"][150].STATE_ENGAGED
