"""Signal records of the VSS patch panel, built from the tifs_msgs definitions.

Each record mirrors one ``tifs_msgs`` message field for field, so the node graph converts a record to
its message (and back) by name, and the batch simulator and the graph exchange exactly the same numbers.
The message header becomes ``stamp`` (time the sample represents [s]) and ``frame_id``. A float field
defaults to NaN (unknown / no command), an integer to 0, a bool to False.

Fields hold floats, or numpy arrays when the batch simulator runs an ensemble.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from . import msgdef

# frame_id of each record type: body axes FRD, earth axes NED (declared exception to REP-103)
FRAME_IDS = {
    "PilotForces": "evaluation_cockpit",
    "CockpitControls": "evaluation_cockpit",
    "ModelControls": "model",
    "AircraftState": "tifs/body_frd",
    "AirData": "tifs/body_frd",
    "SurfaceCommands": "tifs/body_frd",
    "ServoStates": "tifs/body_frd",
    "GustEstimate": "tifs/body_frd",
    "FollowingErrors": "tifs/body_frd",
    "VssStatus": "vss",
    "EngageEnable": "vss",
    "SignalSample": "vss",
}

_FLOATS = {"float64", "float32"}
_INTS = {"uint8", "int8", "uint16", "int16", "uint32", "int32", "uint64", "int64"}


def _field_spec(f: msgdef.FieldDef, records: dict[str, type]) -> tuple[str, Any, dataclasses.Field]:
    if f.array:
        return f.name, list, dataclasses.field(default_factory=list)
    if f.type in _FLOATS:
        return f.name, float, dataclasses.field(default=math.nan)
    if f.type in _INTS:
        return f.name, int, dataclasses.field(default=0)
    if f.type == "bool":
        return f.name, bool, dataclasses.field(default=False)
    if f.type == "string":
        return f.name, str, dataclasses.field(default="")
    if f.type == "builtin_interfaces/Time":
        return f.name, float, dataclasses.field(default=math.nan)
    if f.type in records:
        return f.name, records[f.type], dataclasses.field(default_factory=records[f.type])
    raise TypeError(f"no record type for field {f.name}: {f.type}")


def _make(name: str, records: dict[str, type]) -> type:
    d = msgdef.load(name)
    specs = []
    if any(f.type == "std_msgs/Header" for f in d.fields):
        specs.append(("stamp", float, dataclasses.field(default=math.nan)))
        specs.append(("frame_id", str, dataclasses.field(default=FRAME_IDS.get(name, ""))))
    specs += [_field_spec(f, records) for f in d.fields if f.type != "std_msgs/Header"]
    cls = dataclasses.make_dataclass(name, specs, slots=True, namespace={"MSG": d, **d.constants})
    cls.__module__ = __name__
    cls.__doc__ = f"Record of tifs_msgs/{name}. " + "; ".join(f"{f.name} [{f.unit}]" for f in d.fields if f.unit)
    return cls


def _build() -> dict[str, type]:
    records: dict[str, type] = {}
    # nested types first
    for name in ["ServoState"] + [n for n in msgdef.all_names() if n != "ServoState"]:
        records[name] = _make(name, records)
    return records


RECORDS = _build()
PilotForces = RECORDS["PilotForces"]
CockpitControls = RECORDS["CockpitControls"]
ModelControls = RECORDS["ModelControls"]
AircraftState = RECORDS["AircraftState"]
AirData = RECORDS["AirData"]
SurfaceCommands = RECORDS["SurfaceCommands"]
ServoState = RECORDS["ServoState"]
ServoStates = RECORDS["ServoStates"]
GustEstimate = RECORDS["GustEstimate"]
FollowingErrors = RECORDS["FollowingErrors"]
VssStatus = RECORDS["VssStatus"]
EngageEnable = RECORDS["EngageEnable"]
SignalSample = RECORDS["SignalSample"]

# The servo channels of ServoStates and SurfaceCommands, in Table 4.1 order plus Fowler flap and gear.
SERVO_CHANNELS = (
    "elevator",
    "aileron",
    "rudder",
    "throttle",
    "side_force_surface",
    "direct_lift_flap",
    "fowler_flap",
    "gear",
)


def to_dict(record: Any) -> dict[str, Any]:
    """Flat ``{"a.b": value}`` view of a record (nested records joined with dots)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(record):
        value = getattr(record, f.name)
        if dataclasses.is_dataclass(value):
            for k, v in to_dict(value).items():
                out[f"{f.name}.{k}"] = v
        else:
            out[f.name] = value
    return out


def numeric_fields(record_type: type, prefix: str = "") -> list[str]:
    """Dotted names of every float, int and bool field of a record type (for recording and monitoring)."""
    names = []
    for f in dataclasses.fields(record_type):
        if f.name in ("frame_id",):
            continue
        if f.type in (float, int, bool, "float", "int", "bool"):
            names.append(prefix + f.name)
        elif isinstance(f.type, type) and dataclasses.is_dataclass(f.type):
            names += numeric_fields(f.type, prefix + f.name + ".")
    return names


def get_path(record: Any, dotted: str) -> Any:
    """``get_path(servo_states, "elevator.position")``."""
    obj = record
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj
