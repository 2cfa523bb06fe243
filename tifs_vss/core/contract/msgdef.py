"""Reading the tifs_msgs definitions (``.msg`` text) without ROS: fields, types, constants and units.

The ``.msg`` files are the single source of truth for the signal set. The core builds its signal
records from them (:mod:`.signals`) and the patch panel takes each signal's unit from the field comment
(``float64 q  # pitch rate [rad/s], + nose up``).
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from .config import installed_share, repo_root

_FIELD = re.compile(r"^\s*([A-Za-z_][\w/]*)(\[\d*\])?\s+([A-Za-z_]\w*)\s*(?:=\s*([^#]+?))?\s*(?:#\s*(.*))?$")
_UNIT = re.compile(r"\[([^\]]+)\]")
# primitive ros2msg types -> little-endian struct codes (the CDR codecs of the bags and of the nodes)
STRUCT_CODES = {
    "float64": "d",
    "float32": "f",
    "int8": "b",
    "uint8": "B",
    "byte": "B",
    "char": "B",
    "int16": "h",
    "uint16": "H",
    "int32": "i",
    "uint32": "I",
    "int64": "q",
    "uint64": "Q",
    "bool": "?",
}


@dataclass(frozen=True)
class FieldDef:
    name: str
    type: str  # e.g. "float64", "ServoState", "std_msgs/Header"
    array: bool
    comment: str

    @property
    def unit(self) -> str:
        """The first bracketed unit of the comment, e.g. ``"rad/s"``; ``""`` if none."""
        m = _UNIT.search(self.comment)
        return m.group(1).strip() if m else ""

    @property
    def description(self) -> str:
        return re.sub(r"\s+([,;])", r"\1", _UNIT.sub("", self.comment)).strip(" ,;")


@dataclass(frozen=True)
class MsgDef:
    name: str
    fields: tuple[FieldDef, ...]
    constants: dict[str, int | float | str]


def msg_dir() -> Path:
    """Where the ``.msg`` files are: the checkout's ``tifs_msgs/msg``, else an installed ``share``."""
    local = repo_root() / "tifs_msgs" / "msg"
    if local.is_dir():
        return local
    installed = installed_share("tifs_msgs", "msg")
    if installed is None:
        raise FileNotFoundError(f"tifs_msgs/msg not found in the checkout, on AMENT_PREFIX_PATH or in {sys.prefix}")
    return installed


def parse(text: str, name: str) -> MsgDef:
    """Parse ``.msg`` text. Constants are ``TYPE NAME=VALUE`` lines; everything else is a field."""
    fields, constants = [], {}
    for line in text.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        m = _FIELD.match(line)
        if not m:
            raise ValueError(f"{name}.msg: cannot parse line {line!r}")
        ftype, arr, fname, const, comment = m.groups()
        if const is not None:
            value = const.strip()
            constants[fname] = int(value) if re.fullmatch(r"-?\d+", value) else value
        else:
            fields.append(FieldDef(fname, ftype, arr is not None, (comment or "").strip()))
    return MsgDef(name, tuple(fields), constants)


@cache
def load(name: str) -> MsgDef:
    """The definition of ``tifs_msgs/<name>``."""
    path = msg_dir() / f"{name}.msg"
    return parse(path.read_text(), name)


def all_names() -> list[str]:
    return sorted(p.stem for p in msg_dir().glob("*.msg"))
