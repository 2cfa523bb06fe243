"""The node framework of the VSS graph: the lifecycle node (:class:`VssNode`), parameters with unit and range
(:class:`ParamSpec`), the frame synchronizer (:class:`FrameSync`), the frame master and ``main``. Design notes (an
example node, each lifecycle step, the synchronizer's rules): docs/nodes_and_rig.md.
"""

from __future__ import annotations

from .frame_master import MASTER_PARAMETERS, FrameMasterNode
from .frame_sync import Frame, FrameSync, Input, InputStats, RingStats
from .node import LifecycleState, TransitionCallbackReturn, VssNode
from .params import CLOCK_MODES, COMMON_PARAMETERS, LOCKSTEP, REALTIME, ParameterError, ParamSpec, edit_distance
from .run import run_node, run_nodes, usage
from .topics import message_type, plain, plain_record, qos_profile, record_type, topic_qos

__all__ = [
    "CLOCK_MODES",
    "COMMON_PARAMETERS",
    "LOCKSTEP",
    "ParamSpec",
    "ParameterError",
    "REALTIME",
    "Frame",
    "FrameSync",
    "Input",
    "InputStats",
    "RingStats",
    "message_type",
    "plain",
    "plain_record",
    "qos_profile",
    "record_type",
    "topic_qos",
    "LifecycleState",
    "TransitionCallbackReturn",
    "VssNode",
    "FrameMasterNode",
    "MASTER_PARAMETERS",
    "edit_distance",
    "run_node",
    "run_nodes",
    "usage",
]
