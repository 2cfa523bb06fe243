"""The safety trip's configuration, ``config/safety.yaml``, read and checked once: engage and reset stations,
monitored inputs and their ages, the built-in limits of report Sections III, IV.3.1 and VIII, the following-error
limits, and the preselected monitors and combinations. Any problem is one ConfigError line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..contract import patch_panel, units
from ..contract.config import ConfigError, Section
from ..physics import envelopes

STATIONS = ("evaluation_pilot", "safety_pilot", "test_engineer", "rig")


@dataclass(frozen=True)
class InputSpec:
    stale_after_frames: int
    lag_frames: int


@dataclass(frozen=True)
class SafetyConfig:
    engage_stations: tuple[str, ...]
    reset_stations: tuple[str, ...]
    inputs: dict[str, InputSpec]
    upstream_stale_after_frames: int  # an input of any node this old (a record's input_age) is stale
    required_nodes: tuple[str, ...]
    engage_timeout_frames: int
    hinge_moment_fraction: float
    command_mismatch: float  # [rad]
    throttle_mismatch: float  # [rad]
    builtin: dict[str, dict[str, Any]]
    envelope: envelopes.LoadFactorEnvelope
    following_error: dict[str, Any]
    monitors: list[dict[str, Any]] = field(default_factory=list)
    combinations: list[dict[str, Any]] = field(default_factory=list)
    file: str = "<config>"


_RATE_DIMENSION = {
    "angle": "angular_rate",
    "angular_rate": "angular_acceleration",
    "length": "speed",
    "speed": "acceleration",
    "dimensionless": "inverse_time",
    "force": "rate_of_force",
}
_BUILTINS = (
    "command_travel",
    "command_hinge_moment",
    "dlf_operational",
    "stall",
    "buffet",
    "aft_fuselage",
    "max_speed",
    "fowler_flap",
    "vertical_tail",
    "load_factor",
    "side_force_surface_stall",
    "servo_failure",
    "servo_link",
)
_FOLLOWING_ERRORS = {
    "e_q": "angular_rate",
    "e_theta": "angle",
    "e_alpha": "angle",
    "e_n_z": "dimensionless",
    "e_p": "angular_rate",
    "e_phi": "angle",
    "e_beta": "angle",
    "e_r": "angular_rate",
    "e_airspeed": "speed",
    "e_gamma": "dimensionless",
    "e_psi": "angle",
    "e_n_y": "dimensionless",
}


def _signal_dimension(sec: Section, key: str, panel: patch_panel.PatchPanel, name: str) -> tuple[str, str]:
    try:
        sig = panel.signal(name)
    except KeyError:
        raise sec.error(key, name, "a patch-panel signal name (`tifs patch-panel` lists them)") from None
    try:
        return sig.unit, units.dimension(sig.unit)
    except KeyError:
        raise sec.error(key, name, f"a signal with a known unit (its unit is {sig.unit!r})") from None


def _persistence(sec: Section) -> int:
    return sec.integer("persistence_frames", required=False, default=1, bounds=(1, 100000))


def load_config(path: str | Path = "safety.yaml", *, panel: patch_panel.PatchPanel | None = None) -> SafetyConfig:
    """Read and check ``config/safety.yaml`` (one-line ConfigError on any problem)."""
    panel = panel or patch_panel.default()
    sec = Section.open(path)
    stations = _stations(sec.section("stations"))
    inputs = _inputs(sec.section("inputs"), panel)
    nodes = sec.raw("required_nodes")
    if not isinstance(nodes, list) or not all(isinstance(n, str) for n in nodes):
        raise sec.error("required_nodes", nodes, "a list of node names")
    e = sec.section("engage")
    builtin = _builtin(sec.section("builtin"))
    envelope = envelopes.from_config(sec.section("load_factor_envelope"))
    following = _following_error(sec.section("following_error"))
    monitors = _monitors(sec, panel)
    combos = _combinations(sec, panel)
    cfg = SafetyConfig(
        engage_stations=stations["engage"],
        reset_stations=stations["reset"],
        inputs=inputs,
        upstream_stale_after_frames=sec.integer("upstream_stale_after_frames", bounds=(1, None)),
        required_nodes=tuple(nodes),
        engage_timeout_frames=e.integer("timeout_frames", bounds=(1, None)),
        hinge_moment_fraction=e.si("hinge_moment_fraction", "dimensionless", bounds=(0.0, 1.0)),
        command_mismatch=e.si("command_mismatch", "angle", bounds=(0.0, None)),
        throttle_mismatch=e.si("throttle_mismatch", "angle", bounds=(0.0, None)),
        builtin=builtin,
        envelope=envelope,
        following_error=following,
        monitors=monitors,
        combinations=combos,
        file=sec.file,
    )
    sec.finish()
    for name in _BUILTINS:
        if name not in builtin:
            raise ConfigError(
                sec.file, f"builtin.{name}", "<missing>", "this built-in monitor (enabled: false to switch it off)"
            )
    return cfg


def _stations(st: Section) -> dict[str, tuple[str, ...]]:
    """The stations allowed to engage and to reset (Section VIII: engage and reset switches)."""
    stations = {}
    for k in ("engage", "reset"):
        raw = st.raw(k)
        if not isinstance(raw, list) or not all(s in STATIONS for s in raw):
            raise st.error(k, raw, f"a list of stations from {list(STATIONS)}")
        stations[k] = tuple(raw)
    return stations


def _inputs(isec: Section, panel: patch_panel.PatchPanel) -> dict[str, InputSpec]:
    """The monitored inputs by patch-panel prefix: the age at which each is stale, and its lag."""
    inputs = {}
    for prefix in isec.keys():
        if prefix not in panel.topics:
            raise isec.error(prefix, prefix, f"a patch-panel prefix ({sorted(panel.topics)})")
        s = isec.section(prefix)
        inputs[prefix] = InputSpec(
            s.integer("stale_after_frames", bounds=(1, None)), s.integer("lag_frames", default=0, bounds=(0, 100))
        )
    return inputs


def _builtin(b: Section) -> dict[str, dict[str, Any]]:
    """The built-in limit monitors: each enabled or not, with its persistence and its own values."""
    builtin: dict[str, dict[str, Any]] = {}
    for name in b.keys():
        if name not in _BUILTINS:
            raise b.error(name, "...", f"one of {list(_BUILTINS)}")
        s = b.section(name)
        d: dict[str, Any] = {"enabled": s.flag("enabled"), "persistence": _persistence(s)}
        if name == "command_hinge_moment":
            d["margin"] = s.si("margin", "dimensionless", bounds=(0.0, None))
        if name == "side_force_surface_stall":
            d["limit"] = s.si("limit", "angle")
            d["sideslip_factor"] = s.si("sideslip_factor", "dimensionless")
        builtin[name] = d
    return builtin


def _following_error(f: Section) -> dict[str, Any]:
    """The model-following error limits (FollowingErrors fields), their arming delay and persistence."""
    lsec = f.section("limits")
    fe_limits = {}
    for name in lsec.keys():
        if name not in _FOLLOWING_ERRORS:
            raise lsec.error(name, "...", f"a FollowingErrors field ({sorted(_FOLLOWING_ERRORS)})")
        fe_limits[name] = lsec.si(name, _FOLLOWING_ERRORS[name], bounds=(0.0, None))
    return {
        "enabled": f.flag("enabled"),
        "arm_delay_frames": f.integer("arm_delay_frames", bounds=(0, None)),
        "persistence": f.integer("persistence_frames", bounds=(1, None)),
        "limits": fe_limits,
    }


def _monitors(sec: Section, panel: patch_panel.PatchPanel) -> list[dict[str, Any]]:
    """The preselected signal monitors: min, max and rate limits of any patch-panel signal, in its unit."""
    monitors = []
    raw_monitors = sec.raw("monitors", required=False, default=[]) or []
    if not isinstance(raw_monitors, list):
        raise sec.error("monitors", raw_monitors, "a list of {signal, min, max, rate_max}")
    for i, raw in enumerate(raw_monitors):
        m = Section(raw, sec.file, f"monitors[{i}]")
        name = m.text("signal")
        unit, dim = _signal_dimension(m, "signal", panel, name)
        mon = {"signal": name, "unit": unit, "persistence": _persistence(m)}
        for k in ("min", "max"):
            mon[k] = m.si(k, dim) if m.has(k) else None
        if m.has("rate_max"):
            if dim not in _RATE_DIMENSION:
                raise m.error("rate_max", name, f"a signal whose rate has a unit (dimension {dim} has none)")
            mon["rate_max"] = m.si("rate_max", _RATE_DIMENSION[dim], bounds=(0.0, None))
        else:
            mon["rate_max"] = None
        if mon["min"] is None and mon["max"] is None and mon["rate_max"] is None:
            raise m.error("signal", name, "at least one of min, max, rate_max")
        if mon["min"] is not None and mon["max"] is not None and mon["min"] >= mon["max"]:
            raise m.error("min", mon["min"], "min < max")
        m.finish()
        monitors.append(mon)
    return monitors


def _combinations(sec: Section, panel: patch_panel.PatchPanel) -> list[dict[str, Any]]:
    """The preselected combinations: a sum, RSS or max of scaled signals against one limit (Section VIII)."""
    combos = []
    raw_combos = sec.raw("combinations", required=False, default=[]) or []
    if not isinstance(raw_combos, list):
        raise sec.error("combinations", raw_combos, "a list of {name, norm, max, terms}")
    for i, raw in enumerate(raw_combos):
        c = Section(raw, sec.file, f"combinations[{i}]")
        terms = []
        raw_terms = c.raw("terms")
        if not isinstance(raw_terms, list) or not raw_terms:
            raise c.error("terms", raw_terms, "a non-empty list of {signal, scale}")
        for j, rt in enumerate(raw_terms):
            t = Section(rt, sec.file, f"combinations[{i}].terms[{j}]")
            name = t.text("signal")
            _, dim = _signal_dimension(t, "signal", panel, name)
            scale = t.si("scale", dim)
            if scale == 0.0:
                raise t.error("scale", scale, "a non-zero scale")
            t.finish()
            terms.append((name, scale))
        combos.append(
            {
                "name": c.text("name"),
                "norm": c.choice("norm", ("sum", "rss", "max")),
                "max": c.number("max"),
                "terms": terms,
                "persistence": _persistence(c),
            }
        )
        c.finish()
    return combos
