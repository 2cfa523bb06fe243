"""The VSS safety trip: engage, trip and reset as an explicit state machine (report Sections IV.3.1, VIII, IX).

"The TIFS variable stability system has built into it a safety trip system that will disengage the variable
stability system and return control of the aircraft to the safety pilots if the action commanded of a control
surface would exceed the structural or other preselected limitation of the basic airframe" (Section VIII).
States DISENGAGED, ENGAGE_PENDING, ENGAGED and TRIPPED (``State``); a trip or a dump latches with its cause,
signal, value, limit, frame and time (VssStatus) and clears only through reset, never straight back to
ENGAGED. Each ``step`` (docs/architecture.md step 6) returns VssStatus and the EngageEnable heartbeat, so a
dump or a limit exceedance disengages the servos within one frame.

Arrays over ``batch_shape`` (an ensemble, each member with its own state and trip record); signals and limits
in SI. Design notes (transitions, engage conditions, order of effects): docs/servo_feel_safety.md.
"""

from __future__ import annotations

import copy
import enum
import math
import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import envelopes, hinge_moments, limits, patch_panel, signals, units
from .aircraft import load_aircraft
from .config import ConfigError, Section
from .servo import HYDRAULIC_CHANNELS, ServoConfig
from .servo import load_config as load_servo_config
from .signals import EngageEnable, VssStatus

VSS_CHANNELS = ("elevator", "aileron", "rudder", "throttle", "side_force_surface", "direct_lift_flap")
NAN_ALLOWED = ("cmd.fowler_flap", "cmd.gear")  # NaN there means "no command on this channel"
STATIONS = ("evaluation_pilot", "safety_pilot", "test_engineer", "rig")

CAUSE_NONE = VssStatus.CAUSE_NONE
CAUSE_LIMIT = VssStatus.CAUSE_LIMIT
CAUSE_RATE_LIMIT = VssStatus.CAUSE_RATE_LIMIT
CAUSE_COMBINATION = VssStatus.CAUSE_COMBINATION
CAUSE_STALE = VssStatus.CAUSE_STALE
CAUSE_NON_FINITE = VssStatus.CAUSE_NON_FINITE
CAUSE_DUMP = VssStatus.CAUSE_DUMP
CAUSE_NODE_LOST = VssStatus.CAUSE_NODE_LOST
CAUSE_FOLLOWING_ERROR = VssStatus.CAUSE_FOLLOWING_ERROR
CAUSE_LINK_LOST = VssStatus.CAUSE_LINK_LOST


class State(enum.IntEnum):
    """Safety-trip states. The first three are VssStatus.STATE_*; ENGAGE_PENDING is internal."""

    DISENGAGED = VssStatus.STATE_DISENGAGED
    ENGAGED = VssStatus.STATE_ENGAGED
    TRIPPED = VssStatus.STATE_TRIPPED
    ENGAGE_PENDING = 3


_DISENGAGED, _ENGAGED, _TRIPPED, _PENDING = (int(s) for s in State)  # plain ints: enum lookups are slow per frame


# ---------------------------------------------------------------------------------------------------------
# Checks
# ---------------------------------------------------------------------------------------------------------
class Frame:
    """This frame's records by patch-panel prefix, read by signal name as float arrays (NaN if missing)."""

    _getters: dict[str, tuple[str, Callable]] = {}

    def __init__(self, records: Mapping[str, Any], shape: tuple[int, ...]):
        self.records, self.shape = records, shape
        self._cache: dict[str, Any] = {}

    @classmethod
    def _getter(cls, name: str) -> tuple[str, Callable]:
        g = cls._getters.get(name)
        if g is None:
            prefix, _, path = name.partition(".")
            g = cls._getters[name] = (prefix, operator.attrgetter(path))
        return g

    def get(self, name: str):
        v = self._cache.get(name)
        if v is None:
            prefix, getter = self._getter(name)
            rec = self.records.get(prefix)
            if rec is None:
                v = np.full(self.shape, np.nan)
            elif not self.shape:
                v = np.float64(getter(rec))
            else:
                v = np.asarray(getter(rec), dtype=float)  # broadcasts against the ensemble where used
            self._cache[name] = v
        return v


@dataclass
class Check:
    """One trip condition: ``evaluate(frame) -> (value, lower, upper)``; violated outside [lower, upper]."""

    name: str  # patch-panel signal, or a combination's name, reported as VssStatus.signal
    cause: int
    unit: str  # SI unit of value and limits (for the crew message)
    evaluate: Callable[[Frame], tuple[Any, Any, Any]]
    uses: tuple[str, ...]  # signals it reads (checked for NaN/Inf first)
    persistence: int = 1
    description: str = ""
    when_engaged_only: bool = False  # not an engage condition (following errors)


@dataclass
class TripRecord:
    """A latched trip, as VssStatus reports it."""

    cause: int
    signal: str
    value: float
    limit: float
    frame: int
    stamp: float
    message: str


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
    st = sec.section("stations")
    stations = {}
    for k in ("engage", "reset"):
        raw = st.raw(k)
        if not isinstance(raw, list) or not all(s in STATIONS for s in raw):
            raise st.error(k, raw, f"a list of stations from {list(STATIONS)}")
        stations[k] = tuple(raw)
    isec = sec.section("inputs")
    inputs = {}
    for prefix in isec.keys():
        if prefix not in panel.topics:
            raise isec.error(prefix, prefix, f"a patch-panel prefix ({sorted(panel.topics)})")
        s = isec.section(prefix)
        inputs[prefix] = InputSpec(
            s.integer("stale_after_frames", bounds=(1, None)), s.integer("lag_frames", default=0, bounds=(0, 100))
        )
    nodes = sec.raw("required_nodes")
    if not isinstance(nodes, list) or not all(isinstance(n, str) for n in nodes):
        raise sec.error("required_nodes", nodes, "a list of node names")
    e = sec.section("engage")
    b = sec.section("builtin")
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
    envelope = envelopes.from_config(sec.section("load_factor_envelope"))
    f = sec.section("following_error")
    lsec = f.section("limits")
    fe_limits = {}
    for name in lsec.keys():
        if name not in _FOLLOWING_ERRORS:
            raise lsec.error(name, "...", f"a FollowingErrors field ({sorted(_FOLLOWING_ERRORS)})")
        fe_limits[name] = lsec.si(name, _FOLLOWING_ERRORS[name], bounds=(0.0, None))
    following = {
        "enabled": f.flag("enabled"),
        "arm_delay_frames": f.integer("arm_delay_frames", bounds=(0, None)),
        "persistence": f.integer("persistence_frames", bounds=(1, None)),
        "limits": fe_limits,
    }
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


# ---------------------------------------------------------------------------------------------------------
# The block
# ---------------------------------------------------------------------------------------------------------
def _fmt(value: float, unit: str) -> str:
    if not math.isfinite(value):
        return f"{value}"
    if unit == "rad":
        return f"{value:.4g} rad ({math.degrees(value):.3g} deg)"
    if unit == "rad/s":
        return f"{value:.4g} rad/s ({math.degrees(value):.3g} deg/s)"
    return f"{value:.4g} {unit}".rstrip()


class SafetyTrip:
    """The safety-trip block (docs/architecture.md step 6). See the module docstring for states and order.

    ``config``: a SafetyConfig or a path (default ``config/safety.yaml``); ``servo_config`` for travel and
    hinge-moment limits (default ``config/servos.yaml``); ``aircraft``: the TIFS AircraftModel for the
    weight and wing area of the C_L estimate (default ``config/tifs.yaml``); ``batch_shape``: ensemble.

    Public state after each step: ``state`` (State per member), ``ready``, ``not_ready_reason``,
    ``violations`` (every (signal, cause) violated this frame), ``trip_log`` (every trip, in order).
    """

    def __init__(
        self,
        config: SafetyConfig | str | Path | None = None,
        *,
        servo_config: ServoConfig | str | Path | None = None,
        aircraft: Any = None,
        batch_shape: tuple[int, ...] = (),
    ):
        self.panel = patch_panel.default()
        self.config = config if isinstance(config, SafetyConfig) else load_config(config or "safety.yaml")
        self.servo_config = (
            servo_config if isinstance(servo_config, ServoConfig) else load_servo_config(servo_config or "servos.yaml")
        )
        self.batch_shape = tuple(batch_shape)
        self._aircraft = aircraft
        self.checks = self._build_checks()
        for c in self.checks:
            for sig in c.uses:
                prefix = sig.split(".", 1)[0]
                if prefix not in self.config.inputs:
                    raise ConfigError(
                        self.config.file, "inputs", prefix, f"an inputs entry for {prefix!r} (used by {c.name})"
                    )
        self._used = tuple(dict.fromkeys(sig for c in self.checks for sig in c.uses if sig not in NAN_ALLOWED))
        self._persistence = np.array([c.persistence for c in self.checks], dtype=np.int64)
        self._engaged_only = np.array([c.when_engaged_only for c in self.checks], dtype=bool)
        self._check_prefixes = [tuple(dict.fromkeys(sig.split(".", 1)[0] for sig in c.uses)) for c in self.checks]
        self._prefixes = tuple(dict.fromkeys([*self.config.inputs, *(p for ps in self._check_prefixes for p in ps)]))
        self._present_cache: dict[tuple, tuple] = {}
        self.names: list[str] = [""]
        self._index: dict[str, int] = {"": 0}
        self.initialize()

    def _name(self, name: str) -> int:
        i = self._index.get(name)
        if i is None:
            i = self._index[name] = len(self.names)
            self.names.append(name)
        return i

    # -- checks ------------------------------------------------------------------------------------------
    def _weight_and_area(self) -> tuple[float, float]:
        ac = self._aircraft
        if ac is None:
            ac = self._aircraft = load_aircraft("tifs.yaml")
        return float(ac.weight), float(ac.wing_area)

    def _build_checks(self) -> list[Check]:
        cfg, sc, b = self.config, self.servo_config, self.config.builtin
        out: list[Check] = []

        def add(name, cause, unit, fn, uses, builtin=None, persistence=None, description="", engaged_only=False):
            if builtin is not None:
                if not b[builtin]["enabled"]:
                    return
                persistence = b[builtin]["persistence"]
            out.append(Check(name, cause, unit, fn, tuple(uses), persistence or 1, description, engaged_only))

        for ch in signals.SERVO_CHANNELS:
            sig = f"servo.{ch}.failure"
            add(
                sig,
                CAUSE_LIMIT,
                "1",
                lambda f, s=sig: (f.get(s), 0.0, 0.0),
                [sig],
                "servo_failure",
                description="servo failure",
            )
        for ch in VSS_CHANNELS:
            lo, hi = sc.travel(ch)
            sig = f"cmd.{ch}"
            add(
                sig,
                CAUSE_LIMIT,
                "rad",
                lambda f, s=sig, lo=lo, hi=hi: (f.get(s), lo, hi),
                [sig],
                "command_travel",
                description="Table 4.1 travel",
            )
        dlf_lo, dlf_hi = limits.direct_lift_flap_limits()
        add(
            "cmd.direct_lift_flap",
            CAUSE_LIMIT,
            "rad",
            lambda f, lo=dlf_lo, hi=dlf_hi: (f.get("cmd.direct_lift_flap"), lo, hi),
            ["cmd.direct_lift_flap"],
            "dlf_operational",
            description="(3.14) operational limit",
        )
        margin = b["command_hinge_moment"].get("margin", 1.0)
        for ch in HYDRAULIC_CHANNELS:
            model = hinge_moments.model(ch)
            hm_limit = sc.hydraulic[ch].hinge_moment_limit * margin

            def hm_needed(f, ch=ch, model=model, hm_limit=hm_limit):
                # the hinge moment at the commanded position: the measured moment (frame k-1) minus the
                # stiffness times the distance still to go -- the trim tab needs no separate knowledge
                k = model.stiffness(f.get("tifs.dynamic_pressure"), f.get("tifs.alpha"))
                hm = f.get(f"servo.{ch}.hinge_moment") - k * (f.get(f"cmd.{ch}") - f.get(f"servo.{ch}.position"))
                return hm, -hm_limit, hm_limit

            add(
                f"cmd.{ch}",
                CAUSE_LIMIT,
                "N m",
                hm_needed,
                [
                    "tifs.dynamic_pressure",
                    "tifs.alpha",
                    f"servo.{ch}.hinge_moment",
                    f"cmd.{ch}",
                    f"servo.{ch}.position",
                ],
                "command_hinge_moment",
                description="hinge moment needed, Table 4.1 limit",
            )
        vmax = limits.max_equivalent_airspeed()
        add(
            "air.equivalent_airspeed",
            CAUSE_LIMIT,
            "m/s",
            lambda f, vmax=vmax: (f.get("air.equivalent_airspeed"), -np.inf, vmax),
            ["air.equivalent_airspeed"],
            "max_speed",
            description="(3.18) 295 KEAS",
        )
        add(
            "servo.fowler_flap.position",
            CAUSE_COMBINATION,
            "rad",
            lambda f: (
                f.get("servo.fowler_flap.position"),
                -np.inf,
                limits.fowler_flap_max_deflection(f.get("air.equivalent_airspeed")),
            ),
            ["servo.fowler_flap.position", "air.equivalent_airspeed"],
            "fowler_flap",
            description="(3.19) Fowler flap vs V_e",
        )
        add(
            "limits.stall",
            CAUSE_COMBINATION,
            "rad",
            lambda f: (f.get("tifs.alpha"), -np.inf, limits.stall_angle_of_attack(f.get("cmd.direct_lift_flap"))),
            ["tifs.alpha", "cmd.direct_lift_flap"],
            "stall",
            description="(3.15) stall alpha vs DLF",
        )
        add(
            "limits.buffet",
            CAUSE_COMBINATION,
            "rad",
            lambda f: (f.get("tifs.alpha"), limits.buffet_angle_of_attack(f.get("cmd.direct_lift_flap")), np.inf),
            ["tifs.alpha", "cmd.direct_lift_flap"],
            "buffet",
            description="(3.16) buffet alpha vs DLF",
        )
        if b["aft_fuselage"]["enabled"]:
            weight, area = self._weight_and_area()

            def lift(f):
                # C_L from the accelerometers (wind-axis lift of aerodynamics plus thrust, less the thrust)
                a = f.get("tifs.alpha")
                thrust = np.nan_to_num(f.get("servo.thrust"), nan=0.0)
                total = weight * (f.get("tifs.n_x") * np.sin(a) - f.get("tifs.n_z") * np.cos(a))
                cl = (total - thrust * np.sin(a)) / (f.get("tifs.dynamic_pressure") * area)
                return cl, limits.aft_fuselage_min_lift_coefficient(f.get("cmd.direct_lift_flap")), np.inf

            add(
                "limits.aft_fuselage",
                CAUSE_COMBINATION,
                "1",
                lift,
                ["tifs.alpha", "tifs.n_x", "tifs.n_z", "tifs.dynamic_pressure", "cmd.direct_lift_flap"],
                "aft_fuselage",
                description="(3.17) C_L vs DLF",
            )

        def tail(f):
            r = limits.vertical_tail_load_ratio(
                f.get("tifs.beta"),
                f.get("cmd.rudder"),
                f.get("tifs.p"),
                f.get("tifs.r"),
                f.get("tifs.airspeed"),
                f.get("tifs.dynamic_pressure"),
            )
            return r, -np.inf, 1.0

        add(
            "limits.vertical_tail",
            CAUSE_COMBINATION,
            "1",
            tail,
            ["tifs.beta", "cmd.rudder", "tifs.p", "tifs.r", "tifs.airspeed", "tifs.dynamic_pressure"],
            "vertical_tail",
            description="(4.19) vertical-tail load ellipse",
        )
        sfs = b["side_force_surface_stall"]
        lim, kb = sfs.get("limit", np.inf), sfs.get("sideslip_factor", 0.0)
        add(
            "limits.side_force_surface_stall",
            CAUSE_COMBINATION,
            "rad",
            lambda f, lim=lim, kb=kb: (f.get("cmd.side_force_surface") - kb * f.get("tifs.beta"), -lim, lim),
            ["cmd.side_force_surface", "tifs.beta"],
            "side_force_surface_stall",
            description="(3.22) SFS stall",
        )
        env = cfg.envelope

        def load(f):
            lo, hi = env.limits(f.get("air.equivalent_airspeed"), f.get("cmd.direct_lift_flap"))
            return -f.get("tifs.n_z"), lo, hi

        add(
            "limits.load_factor",
            CAUSE_COMBINATION,
            "1",
            load,
            ["tifs.n_z", "air.equivalent_airspeed", "cmd.direct_lift_flap"],
            "load_factor",
            description="75 % load-factor envelope, n = -n_z",
        )
        for m in cfg.monitors:
            sig = m["signal"]
            if m["min"] is not None or m["max"] is not None:
                lo = -np.inf if m["min"] is None else m["min"]
                hi = np.inf if m["max"] is None else m["max"]
                add(
                    sig,
                    CAUSE_LIMIT,
                    m["unit"],
                    lambda f, s=sig, lo=lo, hi=hi: (f.get(s), lo, hi),
                    [sig],
                    persistence=m["persistence"],
                    description="monitor",
                )
            if m["rate_max"] is not None:
                r = m["rate_max"]
                add(
                    sig,
                    CAUSE_RATE_LIMIT,
                    m["unit"] + "/s",
                    lambda f, s=sig, r=r: (self._rate(s, f), -r, r),
                    [sig],
                    persistence=m["persistence"],
                    description="rate monitor",
                )
        for c in cfg.combinations:

            def combo(f, terms=c["terms"], norm=c["norm"], top=c["max"]):
                parts = [f.get(s) / scale for s, scale in terms]
                if norm == "sum":
                    v = sum(parts)
                elif norm == "rss":
                    v = np.sqrt(sum(p**2 for p in parts))
                else:
                    v = np.max(np.abs(np.stack(np.broadcast_arrays(*parts))), axis=0)
                return v, -np.inf, top

            add(
                f"combination.{c['name']}",
                CAUSE_COMBINATION,
                "1",
                combo,
                [s for s, _ in c["terms"]],
                persistence=c["persistence"],
                description="preselected combination",
            )
        fe = cfg.following_error
        if fe["enabled"]:
            for name, lim in fe["limits"].items():
                sig = f"err.{name}"
                add(
                    sig,
                    CAUSE_FOLLOWING_ERROR,
                    self.panel.signal(sig).unit,
                    lambda f, s=sig, lim=lim: (f.get(s), -lim, lim),
                    [sig],
                    persistence=fe["persistence"],
                    description="model-following error",
                    engaged_only=True,
                )
        return out

    def _rate(self, name: str, f: Frame):
        """Backward difference of a signal over the time since its last sample (a gap widens the interval)."""
        v = f.get(name)
        prev = self._previous.get(name)
        self._next_previous[name] = (self.t, v)
        if prev is None or not self.t > prev[0]:
            return np.zeros(self.batch_shape)
        return (v - prev[1]) / (self.t - prev[0])

    # -- state -------------------------------------------------------------------------------------------
    def initialize(self) -> None:
        """Power-up: DISENGAGED, nothing latched, no input seen, heartbeat sequence at zero.

        This block's ``reset(station)`` is the ResetTrip service of Section VIII, so the power-up that other
        blocks call ``reset()`` is named ``initialize`` here.
        """
        shape = self.batch_shape
        self.state = np.full(shape, _DISENGAGED, dtype=np.int64)
        self.sequence = 0
        self.frame: int | None = None
        self.t: float | None = None
        self.pending_at = np.zeros(shape, dtype=np.int64)
        self.engaged_frame = np.full(shape, -1, dtype=np.int64)
        self._dump_pending = np.zeros(shape, dtype=bool)
        self._dump_station = ""
        self.status: VssStatus | None = None  # the last frame's
        self.trip_cause = np.zeros(shape, dtype=np.uint8)
        self.trip_index = np.zeros(shape, dtype=np.int64)
        self.trip_value = np.full(shape, np.nan)
        self.trip_limit = np.full(shape, np.nan)
        self.trip_frame = np.zeros(shape, dtype=np.int64)
        self.trip_stamp = np.full(shape, np.nan)
        self.trip_message = np.full(shape, "", dtype=object)
        self.trip_log: list[TripRecord] = []
        self._counters = np.zeros((len(self.checks), *shape), dtype=np.int64)
        self._last_seen: dict[str, int | None] = dict.fromkeys(self.config.inputs)
        self._previous: dict[str, tuple[float, Any]] = {}  # signal -> (time, value) of its last sample
        self._next_previous: dict[str, tuple[float, Any]] = {}
        self.ready = np.zeros(shape, dtype=bool)
        self.violation_present = np.zeros(shape, dtype=bool)
        self.violation_reason = np.full(shape, "", dtype=object)
        self.not_ready_reason = np.full(shape, "no frame yet", dtype=object)
        self.violations: list[tuple[str, int]] = []

    def _members(self, members) -> np.ndarray:
        mask = np.zeros(self.batch_shape, dtype=bool)
        mask[() if members is None else members] = True
        return mask

    # -- requests (between frames) -----------------------------------------------------------------------
    def request_engage(self, at_frame: int = 0, station: str = "rig", *, members=None) -> tuple[bool, str]:
        """Engage.srv: engage at the first frame >= ``at_frame`` (0: the next frame) where ready."""
        if station not in self.config.engage_stations:
            return False, f"station {station!r} may not engage (allowed: {', '.join(self.config.engage_stations)})"
        m = self._members(members)
        if np.any(m & (self.state == _TRIPPED)):
            return False, "trip latched: reset it first"
        if np.all(self.state[m] == _ENGAGED):
            return False, "already engaged"
        target = max(int(at_frame), 0 if self.frame is None else self.frame + 1)
        sel = m & ((self.state == _DISENGAGED) | (self.state == _PENDING))
        self.state = np.where(sel, _PENDING, self.state)
        self.pending_at = np.where(sel, target, self.pending_at)
        return True, f"engage pending at frame {target}"

    def dump(self, station: str = "test_engineer", *, members=None) -> tuple[bool, str]:
        """Disengage.srv, the dump button: accepted from any station, latched like a trip, acts next frame."""
        m = self._members(members)
        new = m & (self.state != _TRIPPED)  # a trip already latched keeps its first cause
        self._dump_pending |= new
        self._dump_station = station or "unknown station"
        self.state = np.where(m, _TRIPPED, self.state)
        if not np.any(new):
            return True, f"dump from {self._dump_station}: already disengaged by a latched trip"
        return True, f"dump from {self._dump_station}: disengage, latched until reset"

    @property
    def pending_dump_station(self) -> str | None:
        """The station of a dump accepted that no frame has processed yet, else None."""
        if not np.any(self._dump_pending):
            return None
        return self._dump_station or "unknown station"

    def reset(self, station: str, *, members=None) -> tuple[bool, str]:
        """ResetTrip.srv: clear a latched trip if no trip condition is present now. Never re-engages."""
        if station not in self.config.reset_stations:
            return False, f"station {station!r} may not reset (allowed: {', '.join(self.config.reset_stations)})"
        tripped = self._members(members) & (self.state == _TRIPPED)
        if not np.any(tripped):
            return False, "no trip latched"
        if np.any(tripped & self._dump_pending):
            return False, "dump not yet processed (reset after the next frame)"
        blocked = tripped & self.violation_present
        if np.any(blocked):
            return False, f"cause still present: {np.ravel(self.violation_reason[blocked])[0]}"
        self.state = np.where(tripped, _DISENGAGED, self.state)
        return True, "trip reset; engaging again takes a new engage request"

    # -- one frame ---------------------------------------------------------------------------------------
    def step(
        self,
        frame: int,
        t: float,
        *,
        cmd=None,
        tifs=None,
        air=None,
        err=None,
        servo=None,
        others: Mapping[str, Any] | None = None,
        input_ages: Mapping[str, int] | None = None,
        nodes_active: Mapping[str, bool] | None = None,
    ) -> tuple[Any, Any]:
        """One frame (docs/architecture.md step 6): ``cmd[k]``, ``tifs[k]``, ``air[k]``, ``err[k]``,
        ``servo[k-1]`` (None where missing), ``others`` by patch-panel prefix, ``input_ages`` in frames by
        prefix (from the node; default: from the records' frame counters), ``nodes_active`` by node name
        (None: no node supervision). Returns ``(VssStatus, EngageEnable)`` of frame ``frame``."""
        shape = self.batch_shape
        self.frame, self.t = int(frame), float(t)
        records = {"cmd": cmd, "tifs": tifs, "air": air, "err": err, "servo": servo, **(others or {})}
        f = Frame(records, shape)
        self._next_previous = {}
        self.violations = []
        # per member: the first failing condition of this frame (name index, cause, value, limit, text)
        fail = _Failures(shape)
        engaged = self.state == _ENGAGED

        # 2. input ages
        not_fresh = ""
        for prefix, spec in self.config.inputs.items():
            rec = records.get(prefix)
            if rec is not None:
                rf = int(np.max(np.asarray(rec.frame)))
                last = self._last_seen[prefix]
                self._last_seen[prefix] = rf if last is None else max(last, rf)
            if input_ages is not None and prefix in input_ages:
                age = int(input_ages[prefix])
            else:
                last = self._last_seen[prefix]
                age = 10**9 if last is None else self.frame - last - spec.lag_frames
            if age >= spec.stale_after_frames:
                text = f"{prefix} stale: {'never received' if age >= 10**9 else f'{age} frames old'}"
                fail.add(True, self._name(prefix), CAUSE_STALE, float(age), float(spec.stale_after_frames), text)
                self.violations.append((prefix, CAUSE_STALE))
            elif age > 0 and not not_fresh:
                not_fresh = f"{prefix} not fresh ({age} frames old)"
        # 2b. the ages of every other node's inputs, carried in the records (input_age)
        limit = self.config.upstream_stale_after_frames
        for prefix, rec in records.items():
            upstream = None if rec is None else getattr(rec, "input_age", None)
            if upstream is None:
                continue
            old = np.asarray(upstream) >= limit
            if np.any(old):
                a = int(np.max(upstream))
                text = f"{prefix} computed from an input {a} frames old"
                fail.add(old, self._name(f"{prefix}.input_age"), CAUSE_STALE, upstream, float(limit), text)
                self.violations.append((f"{prefix}.input_age", CAUSE_STALE))
            elif np.any(np.asarray(upstream) > 0) and not not_fresh:
                not_fresh = f"{prefix} computed from an input {int(np.max(upstream))} frames old"
        if nodes_active is not None:
            lost = [n for n in self.config.required_nodes if not nodes_active.get(n, False)]
            if lost:
                text = f"node not active: {', '.join(lost)}"
                fail.add(True, self._name("nodes"), CAUSE_NODE_LOST, np.nan, np.nan, text)
                self.violations.append(("nodes", CAUSE_NODE_LOST))
        # 3a. non-finite values of every signal a check reads
        key = tuple(records.get(p) is not None for p in self._prefixes)
        cached = self._present_cache.get(key)
        if cached is None:
            have = {p for p, k in zip(self._prefixes, key, strict=True) if k}
            cached = self._present_cache[key] = (
                [s for s in self._used if s.split(".", 1)[0] in have],
                np.array([all(p in have for p in ps) for ps in self._check_prefixes], dtype=bool),
            )
        present_used, present = cached
        if present_used:
            vals = _stack([f.get(s) for s in present_used], shape)
            bad = ~np.isfinite(vals)
            if bad.any():
                for j in np.flatnonzero(bad.reshape(len(present_used), -1).any(axis=1)):
                    s = present_used[j]
                    fail.add(bad[j], self._name(s), CAUSE_NON_FINITE, vals[j], np.nan, f"{s} is not finite")
                    self.violations.append((s, CAUSE_NON_FINITE))
        # servo link: the servos must obey the heartbeat from the frame of engagement on
        if servo is not None and self.config.builtin["servo_link"]["enabled"]:
            sf = int(np.max(np.asarray(servo.frame)))
            lost = engaged & (sf >= self.engaged_frame) & ~np.asarray(servo.vss_engaged, dtype=bool)
            if np.any(lost):
                text = "servos not engaged while the VSS is engaged (heartbeat lost)"
                fail.add(lost, self._name("servo.vss_engaged"), CAUSE_LINK_LOST, 0.0, 1.0, text)
                self.violations.append(("servo.vss_engaged", CAUSE_LINK_LOST))
        # 3b. the checks, vectorized
        n = len(self.checks)
        if n:
            nan3 = (np.nan, -np.inf, np.inf)
            with np.errstate(invalid="ignore", divide="ignore"):
                res = [c.evaluate(f) if ok else nan3 for c, ok in zip(self.checks, present, strict=True)]
                value = _stack([r[0] for r in res], shape)
                lo = _stack([r[1] for r in res], shape)
                hi = _stack([r[2] for r in res], shape)
                tol = 1e-9 * np.maximum(1.0, np.abs(np.where(np.isfinite(hi), hi, 0.0)))
                below, above = value < lo - tol, value > hi + tol
            armed = engaged & (self.frame - self.engaged_frame >= self.config.following_error["arm_delay_frames"])
            viol = (below | above) & np.isfinite(value)
            viol &= np.where(_expand(self._engaged_only, value.ndim), armed, True)
            self._counters = np.where(viol, self._counters + 1, 0)
            hit = self._counters >= _expand(self._persistence, value.ndim)
            if hit.any():
                limit = np.where(below, lo, hi)
                for i in np.flatnonzero(hit.reshape(n, -1).any(axis=1)):
                    c = self.checks[i]
                    sel = hit[i]
                    v0 = float(np.asarray(value[i])[np.asarray(sel)].ravel()[0])
                    l0 = float(np.asarray(limit[i])[np.asarray(sel)].ravel()[0])
                    text = f"{c.name} = {_fmt(v0, c.unit)} beyond {_fmt(l0, c.unit)} [{c.description}]"
                    fail.add(sel, self._name(c.name), c.cause, value[i], limit[i], text)
                    self.violations.append((c.name, c.cause))
        self._previous.update(self._next_previous)
        self.violation_present = fail.index > 0
        self.violation_reason = fail.text.copy()

        # readiness: no violation, every input fresh, the engage conditions
        reason = fail.text.copy()
        if not_fresh:
            reason[reason == ""] = not_fresh
        if not np.all(self.state == _ENGAGED):  # an engaged member's readiness is its single run's (no conditions)
            for text, mask in self._engage_conditions(f, records):
                if not shape:
                    if bool(mask) and reason[()] == "":
                        reason[()] = text
                        break
                else:
                    reason[np.broadcast_to(mask, shape) & (self.state != _ENGAGED) & (reason == "")] = text

        # 4. state machine
        state = self.state.copy()
        dump = self._dump_pending
        if np.any(dump):
            fail.force(dump, self._name("dump"), CAUSE_DUMP, f"dump from {self._dump_station}")
        trip = dump | ((state == _ENGAGED) & (fail.index > 0))
        if np.any(trip):
            self._latch(trip, fail)
        state = np.where(trip, _TRIPPED, state)
        self._dump_pending = np.zeros(shape, dtype=bool)
        ready = (state != _TRIPPED) & (reason == "")
        pending = state == _PENDING
        go = pending & (self.frame >= self.pending_at) & ready
        state = np.where(go, _ENGAGED, state)
        self.engaged_frame = np.where(go, self.frame, self.engaged_frame)
        self._counters = np.where(go, 0, self._counters)
        timeout = pending & ~go & (self.frame > self.pending_at + self.config.engage_timeout_frames)
        state = np.where(timeout, _DISENGAGED, state)
        self.state, self.ready, self.not_ready_reason = state, ready, reason

        # 5. outputs
        self.sequence += 1
        status = self._status(state, ready, reason, pending & ~go & ~timeout, timeout)
        enable = EngageEnable(frame=self.frame, stamp=self.t, engage=_out(state == _ENGAGED), sequence=self.sequence)
        self.status = status
        return status, enable

    def disengaged_outputs(self, cause: int, signal: str, message: str) -> tuple[Any, Any]:
        """``(VssStatus, EngageEnable)`` for when no frame will come (the frame master stopped, the node leaves).

        Both are of the frame after the last one: the last status, tripped with ``cause``, ``signal`` and
        ``message`` if it said ENGAGED (a latched trip stays as it was), the engage light and readiness off; the
        heartbeat says engage = false with the next sequence, so the servos revert (Section VIII). One run's
        block (no ensemble)."""
        k = 0 if self.frame is None else self.frame + 1
        status = copy.deepcopy(self.status) if self.status is not None else VssStatus()
        was_engaged = status.state == VssStatus.STATE_ENGAGED
        status.frame = k
        status.engage_light = False
        status.ready_to_engage = False
        status.disengage_warning = was_engaged or status.disengage_warning
        if was_engaged:
            status.state = VssStatus.STATE_TRIPPED
            status.trip_latched = True
            status.cause = cause
            status.signal = signal
            status.trip_frame = k
            status.message = message
        self.sequence += 1
        enable = EngageEnable(frame=k, stamp=status.stamp, engage=False, sequence=self.sequence)
        return status, enable

    def _engage_conditions(self, f: Frame, records) -> list[tuple[str, np.ndarray]]:
        servo, cmd = records.get("servo"), records.get("cmd")
        if servo is None:
            return [("no servo states", np.True_)]
        out = [("servo heartbeat not fresh", ~np.asarray(servo.heartbeat_fresh, dtype=bool))]
        frac = self.config.hinge_moment_fraction
        for ch in HYDRAULIC_CHANNELS:
            hm = np.abs(f.get(f"servo.{ch}.hinge_moment"))
            lim = self.servo_config.hydraulic[ch].hinge_moment_limit
            out.append((f"{ch} hinge moment above {frac:.0%} of its limit", ~(hm <= frac * lim)))
        for ch in signals.SERVO_CHANNELS:
            out.append((f"{ch} servo failure", f.get(f"servo.{ch}.failure") != 0))
        if cmd is None:
            return [*out, ("no surface commands", np.True_)]
        for ch in VSS_CHANNELS:
            tol = self.config.throttle_mismatch if ch == "throttle" else self.config.command_mismatch
            gap = np.abs(f.get(f"cmd.{ch}") - f.get(f"servo.{ch}.position"))
            out.append((f"{ch} command more than {math.degrees(tol):.3g} deg from the surface", gap > tol))
        return out

    def _latch(self, trip: np.ndarray, fail: _Failures) -> None:
        self.trip_cause = np.where(trip, fail.cause, self.trip_cause)
        self.trip_index = np.where(trip, fail.index, self.trip_index)
        self.trip_value = np.where(trip, fail.value, self.trip_value)
        self.trip_limit = np.where(trip, fail.limit, self.trip_limit)
        self.trip_frame = np.where(trip, self.frame, self.trip_frame)
        self.trip_stamp = np.where(trip, self.t, self.trip_stamp)
        for idx in zip(*np.nonzero(trip), strict=True) if self.batch_shape else [()]:
            message = f"TRIP frame {self.frame}: {fail.text[idx]}"
            self.trip_message[idx] = message
            self.trip_log.append(
                TripRecord(
                    int(fail.cause[idx]),
                    self.names[int(fail.index[idx])],
                    float(fail.value[idx]),
                    float(fail.limit[idx]),
                    self.frame,
                    self.t,
                    message,
                )
            )

    def _status(self, state, ready, reason, pending, timeout):
        tripped = state == _TRIPPED
        shape = self.batch_shape
        msg = np.full(shape, "engaged", dtype=object)
        msg[tripped] = self.trip_message[tripped]
        for idx in zip(*np.nonzero(~tripped & (state != _ENGAGED)), strict=True) if shape else [()]:
            if tripped[idx] or state[idx] == _ENGAGED:
                continue
            if pending[idx]:
                msg[idx] = f"engage pending from frame {self.pending_at[idx]}: " + (reason[idx] or "ready")
            elif timeout[idx]:
                msg[idx] = f"engage request timed out: {reason[idx]}"
            else:
                msg[idx] = "disengaged, ready to engage" if ready[idx] else f"disengaged, not ready: {reason[idx]}"
        names = np.asarray(self.names, dtype=object)
        out = VssStatus(frame=self.frame, stamp=self.t)
        out.state = _out(np.where(state == _PENDING, _DISENGAGED, state).astype(np.uint8))
        out.engage_light = _out(state == _ENGAGED)
        out.disengage_warning = _out(tripped)
        out.ready_to_engage = _out(ready)
        out.trip_latched = _out(tripped)
        out.cause = _out(np.where(tripped, self.trip_cause, CAUSE_NONE).astype(np.uint8))
        out.signal = _out_str(np.where(tripped, names[self.trip_index], ""))
        out.value = _out(np.where(tripped, self.trip_value, np.nan))
        out.limit = _out(np.where(tripped, self.trip_limit, np.nan))
        out.trip_frame = _out(np.where(tripped, self.trip_frame, 0))
        out.trip_stamp = _out(np.where(tripped, self.trip_stamp, np.nan))
        out.message = _out_str(msg)
        return out


class _Failures:
    """The first failing condition of a frame, per member."""

    def __init__(self, shape):
        self.shape = shape
        self.index = np.zeros(shape, dtype=np.int64)
        self.cause = np.zeros(shape, dtype=np.uint8)
        self.value = np.full(shape, np.nan)
        self.limit = np.full(shape, np.nan)
        self.text = np.full(shape, "", dtype=object)

    def add(self, mask, index, cause, value, limit, text) -> None:
        new = np.broadcast_to(mask, self.shape) & (self.index == 0)
        if not new.any():
            return
        self.index[new] = index
        self.cause[new] = cause
        self.value[new] = np.broadcast_to(np.asarray(value, dtype=float), self.shape)[new]
        self.limit[new] = np.broadcast_to(np.asarray(limit, dtype=float), self.shape)[new]
        self.text[new] = text

    def force(self, mask, index, cause, text) -> None:
        """A dump overrides whatever else failed this frame."""
        self.index[mask] = index
        self.cause[mask] = cause
        self.value[mask] = np.nan
        self.limit[mask] = np.nan
        self.text[mask] = text


def _stack(items, shape) -> np.ndarray:
    if not shape:
        return np.array([float(x) for x in items])
    out = np.empty((len(items), *shape))
    for i, x in enumerate(items):
        out[i] = x  # numpy broadcasts scalars and ensemble arrays alike
    return out


def _expand(a: np.ndarray, ndim: int) -> np.ndarray:
    return a.reshape(a.shape + (1,) * (ndim - 1))


def _out(x):
    a = np.asarray(x)
    return a.copy() if a.ndim else a.item()


def _out_str(x):
    a = np.asarray(x, dtype=object)
    return a.copy() if a.ndim else str(a.item())
