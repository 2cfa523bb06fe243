"""The plan's results: items (SI value, display unit, equation, the limit that sets an edge), sections and the
report, JSON-ready; and the names of the limits, with their report references."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..contract import units
from ..contract.units import DEG

# Names of the limits an edge can be set by (keys of every margins dict), with their report references.
LIMIT_LABELS: dict[str, str] = {
    "dlf_operational": "DLF operational limit +-35 deg (3.14)",
    "stall": "stall: alpha vs delta_z (3.15)",
    "buffet": "high-speed buffet: alpha vs delta_z (3.16)",
    "aft_fuselage": "aft-fuselage structure: C_L vs delta_z (3.17)",
    "max_speed": "V_max = 295 KEAS (3.18)",
    "fowler_flap": "Fowler flap vs V_e (3.19)",
    "min_speed": "operational limit 1.15 V_s (3.3.1)",
    "vertical_tail": "vertical-tail load ellipse (4.19)",
    "sfs_stall": "side-force-surface stall (3.22)",
    "load_factor": "75 % load-factor envelope (4.3.1)",
    "no_trim": "no trim solution",
    "search_end": "end of the search range",
}


def limit_label(key: str) -> str:
    """A readable name of a limit key (``travel.<control>`` and ``hinge_moment.<surface>`` included)."""
    if key in LIMIT_LABELS:
        return LIMIT_LABELS[key]
    kind, _, ch = key.partition(".")
    if kind == "travel":
        return f"{ch} travel (Table 4.1)"
    if kind == "hinge_moment":
        return f"{ch} hinge-moment limit (Table 4.1)"
    if kind == "rate_monitor":
        return f"cmd.{ch} rate monitor, one frame (config/safety.yaml rate_max)"
    if kind == "model_travel":
        return f"model {ch} travel (model file)"
    if kind == "engage_hinge_moment":
        return f"{ch} hinge moment too high to engage (config/safety.yaml engage)"
    return key


# display-only units (not config units): factor = SI value of one display unit
_DISPLAY_ONLY = {"h": 3600.0, "1/deg": 1.0 / DEG, "deg/g": DEG, "deg/s per ft/s": DEG}


def to_display(value: float, unit: str) -> float:
    """An SI value in a display unit (units.py names, plus h, 1/deg, deg/g, and deg/s per ft/s of gust)."""
    if unit in _DISPLAY_ONLY:
        return value / _DISPLAY_ONLY[unit]
    return units.from_si(value, unit)


@dataclass(frozen=True)
class Item:
    """One planner result. ``value`` is SI; ``unit`` the unit it is shown in (``shown``)."""

    key: str
    label: str
    value: float
    unit: str = "1"
    equation: str = ""
    limit: str = ""  # the governing limit (LIMIT_LABELS key) when the item is an edge
    note: str = ""

    @property
    def shown(self) -> float:
        return to_display(self.value, self.unit) if math.isfinite(self.value) else self.value

    def to_dict(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "label": self.label,
            "value_si": _json_float(self.value),
            "value": _json_float(self.shown),
            "unit": self.unit,
            "equation": self.equation,
            "limit": self.limit,
            "limit_label": limit_label(self.limit) if self.limit else "",
            "note": self.note,
        }


@dataclass
class PlanSection:
    """One section of the plan: its items, tables (columns + rows, shown units), notes and figure data."""

    key: str
    title: str
    reference: str
    items: dict[str, Item] = field(default_factory=dict)
    tables: dict[str, dict[str, Any]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)
    error: str = ""

    def add(self, key: str, label: str, value: float, unit: str = "1", **kw: str) -> Item:
        it = Item(key, label, float(value), unit, **kw)
        self.items[key] = it
        return it

    def __getitem__(self, key: str) -> Item:
        return self.items[key]

    def to_dict(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "title": self.title,
            "reference": self.reference,
            "error": self.error,
            "items": {k: v.to_dict() for k, v in self.items.items()},
            "tables": _jsonable(self.tables),
            "notes": list(self.notes),
            "data": _jsonable(self.data),
        }


@dataclass
class PlanReport:
    """Everything ``tifs plan`` computes, by section (see the module doc)."""

    summary: dict[str, Any]
    sections: dict[str, PlanSection]
    warnings: list[str] = field(default_factory=list)

    def __getitem__(self, key: str) -> PlanSection:
        return self.sections[key]

    @property
    def errors(self) -> dict[str, str]:
        return {k: s.error for k, s in self.sections.items() if s.error}

    def to_dict(self) -> dict[str, Any]:
        return {
            "summary": _jsonable(self.summary),
            "warnings": list(self.warnings),
            "errors": self.errors,
            "sections": {k: s.to_dict() for k, s in self.sections.items()},
        }


def _json_float(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _jsonable(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (float, np.floating)):
        return _json_float(float(x))
    if isinstance(x, (np.integer,)):
        return int(x)
    return x
