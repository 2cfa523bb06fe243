"""The node framework of the VSS graph: lifecycle, parameters, the frame synchronizer, diagnostics.

A node of the graph is a :class:`VssNode` (an rclpy ``LifecycleNode``) that declares its ``INPUTS``,
``OUTPUTS`` and ``PARAMETERS`` in the patch panel's vocabulary (``config/patch_panel.yaml``), builds its core
block in ``configure_block`` and computes a frame in ``step``. The base class declares the parameters with
unit and range (:class:`ParamSpec`; a bad value stops the process with one line, exit status 2), runs the
lifecycle (subscriptions at configure, publishers at activate, :meth:`VssNode.leave_disengaged` on every way
down), turns arriving samples into frames (:class:`FrameSync`, lockstep or real time, the frame protocol of
docs/architecture.md) and publishes health and timing on ``/diagnostics``.

Design notes (an example node, each lifecycle step, the synchronizer's rules): docs/nodes_and_rig.md.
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
