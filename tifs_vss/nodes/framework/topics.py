"""QoS, message types and plain records of the patch panel's topics.

rclpy's QoS is imported where a profile is built: the topics' records import without a ROS runtime.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ...core.contract import patch_panel as pp
from ...core.contract import signals
from ...io import convert


# ----------------------------------------------------------------------------------------------------------
# QoS and topics from the patch panel
# ----------------------------------------------------------------------------------------------------------
def qos_profile(name: str, panel: pp.PatchPanel | None = None):
    """The rclpy QoSProfile of a patch-panel profile name (``frame``, ``status``, ``heartbeat``)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    panel = panel or pp.default()
    spec = panel.qos[name]
    return QoSProfile(
        reliability={"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT}[
            spec.get("reliability", "reliable")
        ],
        durability={"volatile": DurabilityPolicy.VOLATILE, "transient_local": DurabilityPolicy.TRANSIENT_LOCAL}[
            spec.get("durability", "volatile")
        ],
        history={"keep_last": HistoryPolicy.KEEP_LAST, "keep_all": HistoryPolicy.KEEP_ALL}[
            spec.get("history", "keep_last")
        ],
        depth=int(spec.get("depth", 10)),
    )


def topic_qos(prefix: str, panel: pp.PatchPanel | None = None):
    panel = panel or pp.default()
    return qos_profile(panel.topics[prefix].qos, panel)


def message_type(prefix: str, panel: pp.PatchPanel | None = None):
    panel = panel or pp.default()
    return convert.message_class(panel.topics[prefix].type)


def record_type(prefix: str, panel: pp.PatchPanel | None = None) -> type:
    panel = panel or pp.default()
    return signals.RECORDS[panel.topics[prefix].type]


def plain(value: Any) -> Any:
    """numpy scalars to Python scalars, so a record converts to a message (rosidl checks exact types)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value.item()
    return value


def plain_record(record: Any) -> Any:
    """Make every field of a record (recursively) a plain Python value, in place; returns the record."""
    for f in dataclasses.fields(record):
        v = getattr(record, f.name)
        if dataclasses.is_dataclass(v):
            plain_record(v)
        elif isinstance(v, (np.generic, np.ndarray)):
            setattr(record, f.name, plain(v))
    return record
