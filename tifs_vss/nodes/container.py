"""``vss_container``: several VSS nodes in one process, on one executor -- composition, the ROS 2 way.

``ros2 run tifs_vss vss_container airframe pilot_source feel_system [--ros-args ...]`` constructs each named node
(an executable of this package, optionally ``executable:name``) and spins them all on one executor, as rclpy's
composition example does (ros2/examples, ``composed.py``). What composition keeps and saves, and what the rig
composes: docs/nodes_and_rig.md, Design notes: the nodes.

rclpy's argument parser is imported by :func:`main`: the node classes are looked up (:func:`node_class`, by
the rig and ``tifs doctor``) without a ROS runtime.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

from .framework import VssNode, run_nodes
from .local_bus import LocalBus

NAME = "vss_container"


def node_class(executable: str) -> type[VssNode] | None:
    """The VssNode subclass of one of this package's node executables, or None."""
    try:
        module = importlib.import_module(f"tifs_vss.nodes.{executable}")
    except ImportError:
        return None
    for obj in vars(module).values():
        if isinstance(obj, type) and issubclass(obj, VssNode) and obj is not VssNode and obj.NAME == executable:
            return obj
    return None


def parse_nodes(args: Sequence[str]) -> list[tuple[type[VssNode], str | None]]:
    """``["airframe", "feel_system:feel"]`` -> [(class, name or None)]; ValueError with one line."""
    out = []
    for arg in args:
        exe, _, name = arg.partition(":")
        cls = node_class(exe)
        if cls is None:
            raise ValueError(f"{arg!r}: not a node executable of tifs_vss")
        out.append((cls, name or None))
    if not out:
        raise ValueError("no node named (expected one or more node executables, e.g. airframe feel_system)")
    names = [name or cls.NAME for cls, name in out]
    if len(set(names)) != len(names):
        raise ValueError(f"{names}: a node name twice")
    return out


def usage() -> str:
    return (
        f"usage: ros2 run tifs_vss {NAME} NODE[:NAME]... [--ros-args -p name:=value --params-file FILE "
        "-r node:from:=to]\n\n"
        f"{__doc__.splitlines()[0].split(': ', 1)[1]}\n"
        "Each NODE is a node executable of tifs_vss (ros2 run tifs_vss NODE --help lists its topics and parameters)."
    )


def main(argv: Sequence[str] | None = None) -> int:
    from rclpy.utilities import remove_ros_args

    argv = list(sys.argv if argv is None else argv)
    try:
        own = remove_ros_args(argv)[1:]
    except Exception:  # malformed ROS arguments: run_nodes says what is wrong, in one line (exit 2)
        return run_nodes([], argv, prog=NAME, help_text=usage)
    if any(a in ("-h", "--help") for a in own):
        print(usage())
        return 0
    positional = [a for a in own if not a.startswith("-")]
    try:
        nodes = parse_nodes(positional)
    except ValueError as exc:
        print(f"{NAME}: {exc}", file=sys.stderr)
        return 2
    return run_nodes(nodes, argv, prog=NAME, help_text=usage, compose=share_local_topics)


def share_local_topics(nodes: Sequence[VssNode]) -> LocalBus:
    """Give the nodes of this process one :class:`LocalBus` of every topic they publish (resolved names, after
    each node's remappings): an input published here is taken from it, not from DDS."""
    topics = [node.resolve_topic_name(node.panel.topics[p].topic) for node in nodes for p in node.OUTPUTS]
    bus = LocalBus(topics)
    for node in nodes:
        node.local_bus = bus
    return bus


if __name__ == "__main__":
    sys.exit(main())
