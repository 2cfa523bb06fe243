"""The patch panel (``config/patch_panel.yaml``): topics, their signals, QoS profiles and re-patching.

A signal is named ``<prefix>.<field>`` after its topic's prefix and the message field, e.g. ``tifs.q`` is the
``q`` field of ``/tifs/state``, and ``servo.elevator.hinge_moment`` a nested field of ``/vss/servo_states``.
Units come from the message definitions, so the table cannot disagree with the messages.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from . import msgdef, signals
from .config import ConfigError, Section


@dataclass(frozen=True)
class Topic:
    prefix: str
    topic: str
    type: str  # tifs_msgs type name, e.g. "AircraftState"
    source: str  # node that publishes it ("patch" for a remapped input)
    qos: str
    description: str


@dataclass(frozen=True)
class Signal:
    name: str  # e.g. "tifs.q"
    topic: str  # e.g. "/tifs/state"
    field: str  # dotted field path in the message, e.g. "q" or "elevator.position"
    unit: str  # SI unit from the message definition
    source: str
    description: str


@dataclass(frozen=True)
class PatchPanel:
    topics: dict[str, Topic]
    signals: dict[str, Signal]
    qos: dict[str, dict]
    services: dict[str, dict]
    patches: dict[str, dict]

    def signal(self, name: str) -> Signal:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no patch-panel signal {name!r}") from None

    def topic_of(self, prefix: str) -> Topic:
        return self.topics[prefix]


def _field_units(type_name: str, prefix: str = "") -> list[tuple[str, str, str]]:
    """(dotted field, unit, description) for every numeric or bool field of a message type."""
    out = []
    for f in msgdef.load(type_name).fields:
        if f.type == "std_msgs/Header" or f.array or f.type in ("string", "builtin_interfaces/Time"):
            continue
        if f.type in signals.RECORDS:
            out += _field_units(f.type, prefix + f.name + ".")
        else:
            unit = f.unit or ("1" if f.type in ("bool", "uint8", "uint64") else "")
            out.append((prefix + f.name, unit, f.description))
    return out


def load(path: str = "patch_panel.yaml") -> PatchPanel:
    """Load and check the patch panel; every topic's type must be a tifs_msgs type."""
    sec = Section.open(path)
    topics: dict[str, Topic] = {}
    tsec = sec.section("topics")
    for prefix in tsec.keys():
        t = tsec.section(prefix)
        type_name = t.text("type")
        if type_name not in signals.RECORDS:
            raise t.error("type", type_name, f"a tifs_msgs type ({sorted(signals.RECORDS)})")
        topics[prefix] = Topic(
            prefix, t.text("topic"), type_name, t.text("source"), t.text("qos"), t.text("description")
        )
    qsec, ssec, psec = sec.section("qos"), sec.section("services"), sec.section("patches")
    qos = {name: dict(qsec.raw(name)) for name in qsec.keys()}
    for t in topics.values():
        if t.qos not in qos:
            raise ConfigError(sec.file, f"topics.{t.prefix}.qos", t.qos, f"one of {sorted(qos)}")
    services = {name: dict(ssec.raw(name)) for name in ssec.keys()}
    patches = {name: dict(psec.raw(name)) for name in psec.keys()}
    sec.finish()
    sigs: dict[str, Signal] = {}
    for t in topics.values():
        for field, unit, desc in _field_units(t.type):
            name = f"{t.prefix}.{field}"
            sigs[name] = Signal(name, t.topic, field, unit, t.source, desc)
    return PatchPanel(topics, sigs, qos, services, patches)


@cache
def default() -> PatchPanel:
    """The project's patch panel, loaded once."""
    return load()
