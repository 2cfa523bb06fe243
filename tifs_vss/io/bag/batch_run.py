"""A batch simulator run as a bag (producer b of docs/data.md): every record on its patch-panel topic, stamped in
simulated time, with the run's scenario, seed, gains and following errors in the custom data."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ...core.sim import batch
from .writer import BagWriter

BAG_PREFIXES = tuple(p for p in batch.FRAME_PREFIXES if p != "model_gust")  # a patch, not a topic of its own


def write_bag(result: batch.Result, directory: str | Path) -> Path:
    """The run as a rosbag2 MCAP bag: every record on its patch-panel topic, log time = stamp (simulated)."""
    sc = result.scenario
    cond = sc.flight_condition()
    custom = {
        "tifs.scenario": sc.name,
        "tifs.flight_condition": cond.description or cond.name,
        "tifs.label": f"{sc.name} (tifs sim, seed {sc.seed})",
        "tifs.source": "tifs sim (tifs_vss.core.sim.batch)",
        "tifs.seed": str(sc.seed),
        "tifs.frame_rate": f"{sc.frame_rate:g}",
        "tifs.gains": result.gains_name or "synthesized",
        "tifs.servo_config": str(result.settings.servo_config),
    }
    path = Path(directory)
    with BagWriter(path, custom_data=custom, overwrite=True) as writer:
        assert result.records is not None
        writer.add_patch_panel_topics([p for p in BAG_PREFIXES if p in result.records])
        for _k, prefix, record in result.iter_records():
            if prefix in BAG_PREFIXES:
                writer.write_record(prefix, record)
        writer.set_custom("tifs_sim_summary", jsonable(result.following_summary()))
    return path


def jsonable(x: Any) -> Any:
    """A JSON-ready copy: numpy arrays as lists, numpy scalars as Python numbers."""
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return x
