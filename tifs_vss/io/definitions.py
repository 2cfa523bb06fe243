"""Message definitions: the complete ros2msg text and the RIHS01 type hash of every type, as rosbag2 embeds
them in a bag (from the checkout's tifs_msgs, the ROS share directories or a built-in copy), and the io errors."""

from __future__ import annotations

import functools
import importlib
import json
import os
import re
from pathlib import Path

from ..core.contract import msgdef
from ..core.contract.config import repo_root

DELIMITER = "=" * 80 + "\n"


# Fallback texts for the few standard types the tifs_msgs depend on, when no ROS share directory is present.
_BUILTIN_DEFINITIONS = {
    "std_msgs/Header": (
        "# Standard metadata for higher-level stamped data types.\n"
        "# This is generally used to communicate timestamped data\n"
        "# in a particular coordinate frame.\n\n"
        "# Two-integer timestamp that is expressed as seconds and nanoseconds.\n"
        "builtin_interfaces/Time stamp\n\n"
        "# Transform frame with which this data is associated.\n"
        "string frame_id\n"
    ),
    "builtin_interfaces/Time": (
        "# This message communicates ROS Time defined here:\n"
        "# https://design.ros2.org/articles/clock_and_time.html\n\n"
        "# The seconds component, valid over all int32 values.\n"
        "int32 sec\n\n"
        "# The nanoseconds component, valid in the range [0, 1e9).\n"
        "uint32 nanosec\n"
    ),
    "rosgraph_msgs/Clock": (
        "# This message communicates the current time.\n#\n"
        "# For more information, see https://design.ros2.org/articles/clock_and_time.html.\n"
        "builtin_interfaces/Time clock\n"
    ),
}
_PRIMITIVES = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}
# rosbag2's MSG_FIELD_TYPE_REGEX (local_message_definition_source.cpp)
_MSG_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")


class BagError(Exception):
    """A bag that cannot be written or read, with the file and what is wrong, on one line."""


# -- message definitions ---------------------------------------------------------------------------------


def normalize_type(type_name: str) -> str:
    """``"AircraftState"``, ``"tifs_msgs/AircraftState"`` or ``"tifs_msgs/msg/AircraftState"`` ->
    ``"tifs_msgs/msg/AircraftState"`` (the form rosbag2 stores)."""
    parts = type_name.strip().split("/")
    if len(parts) == 1:
        return f"tifs_msgs/msg/{parts[0]}"
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3:
        return type_name.strip()
    raise BagError(f"message type {type_name!r}: expected pkg/msg/Name")


def short_name(type_name: str) -> str:
    pkg, _, name = normalize_type(type_name).split("/")
    return f"{pkg}/{name}"


def _share_dirs() -> list[Path]:
    dirs = [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    venv = os.environ.get("VIRTUAL_ENV")
    if venv:
        dirs.append(Path(venv) / "share")
    dirs.append(repo_root() / ".venv" / "share")
    return dirs


@functools.cache
def _definition_file(short: str, ext: str) -> Path | None:
    pkg, name = short.split("/")
    if pkg == "tifs_msgs" and ext == ".msg":
        local = msgdef.msg_dir() / f"{name}.msg"
        if local.is_file():
            return local
    for share in _share_dirs():
        candidate = share / pkg / "msg" / f"{name}{ext}"
        if candidate.is_file():
            return candidate
    return None


def _msg_text(short: str) -> str:
    path = _definition_file(short, ".msg")
    if path is not None:
        return path.read_text()
    if short in _BUILTIN_DEFINITIONS:
        return _BUILTIN_DEFINITIONS[short]
    raise BagError(f"no .msg definition found for {short} (checkout, AMENT_PREFIX_PATH or built-in)")


def _dependencies(text: str, package: str) -> list[str]:
    deps = set()
    for m in _MSG_FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in _PRIMITIVES:
            continue
        deps.add(t if "/" in t else f"{package}/{t}")
    return sorted(deps)


@functools.cache
def message_definition(type_name: str) -> str:
    """The complete ``ros2msg`` definition of a type, byte for byte as rosbag2 embeds it."""
    seen: set[str] = set()

    def full(short: str, depth: int) -> str:
        if depth <= 0:
            raise BagError(f"message definition of {type_name}: dependency depth exceeded")
        text = _msg_text(short)
        out = text
        for dep in _dependencies(text, short.split("/")[0]):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + DELIMITER + f"MSG: {dep}\n" + full(dep, depth - 1)
        return out

    return full(short_name(type_name), 50)


@functools.cache
def type_hash(type_name: str) -> str:
    """The RIHS01 type hash of a type from its generated ``.json`` type description; ``""`` if not installed."""
    path = _definition_file(short_name(type_name), ".json")
    if path is None:
        return ""
    try:
        for entry in json.loads(path.read_text()).get("type_hashes", []):
            if entry.get("type_name") == normalize_type(type_name):
                return str(entry.get("hash_string", ""))
    except (OSError, ValueError):
        return ""
    return ""


def message_class(type_name: str):
    """The rclpy message class of ``pkg/msg/Name`` (needs the ROS runtime)."""
    pkg, _, name = normalize_type(type_name).split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)
