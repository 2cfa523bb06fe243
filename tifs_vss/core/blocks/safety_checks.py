"""The safety trip's conditions, one :class:`Check` each: the built-in structural and flight-envelope limits
(Table 4.1, eqs. 3.14 to 3.22, 4.19, the load-factor envelope), the configured monitors and combinations, and the
model-following errors (report Sections III, IV.3.1 and VIII). The state machine that acts on them:
:mod:`.safety`.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..contract import patch_panel, signals
from ..contract.signals import VssStatus
from ..physics import hinge_moments, limits
from .safety_config import SafetyConfig
from .servo import HYDRAULIC_CHANNELS, ServoConfig

VSS_CHANNELS = ("elevator", "aileron", "rudder", "throttle", "side_force_surface", "direct_lift_flap")
NAN_ALLOWED = ("cmd.fowler_flap", "cmd.gear")  # NaN there means "no command on this channel"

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


class _Checks(list):
    """The checks being built, in evaluation order: ``add`` skips a disabled built-in and takes its persistence."""

    def __init__(self, builtin: Mapping[str, Mapping[str, Any]]):
        super().__init__()
        self.builtin = builtin

    def add(self, name, cause, unit, fn, uses, builtin=None, persistence=None, description="", engaged_only=False):
        if builtin is not None:
            if not self.builtin[builtin]["enabled"]:
                return
            persistence = self.builtin[builtin]["persistence"]
        self.append(Check(name, cause, unit, fn, tuple(uses), persistence or 1, description, engaged_only))


def build_checks(
    cfg: SafetyConfig,
    servo_config: ServoConfig,
    *,
    panel: patch_panel.PatchPanel,
    weight_and_area: Callable[[], tuple[float, float]],
    rate: Callable[[str, Frame], Any],
) -> list[Check]:
    """Every check of ``cfg`` in evaluation order: the surfaces, the flight envelope, the structure, then the
    configured monitors, combinations and following errors.

    ``weight_and_area()`` gives the TIFS weight [N] and wing area [m^2] (called only if the aft-fuselage check
    is on); ``rate(signal, frame)`` the signal's rate [unit/s] for a rate monitor.
    """
    out = _Checks(cfg.builtin)
    _surface_checks(out, servo_config)
    _hinge_moment_checks(out, servo_config)
    _envelope_checks(out)
    _structural_checks(out, cfg, weight_and_area)
    _configured_checks(out, cfg, panel, rate)
    return list(out)


def _surface_checks(out: _Checks, sc: ServoConfig) -> None:
    """Servo failures, the Table 4.1 travel of every command and the (3.14) operational DLF limit."""
    for ch in signals.SERVO_CHANNELS:
        sig = f"servo.{ch}.failure"
        out.add(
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
        out.add(
            sig,
            CAUSE_LIMIT,
            "rad",
            lambda f, s=sig, lo=lo, hi=hi: (f.get(s), lo, hi),
            [sig],
            "command_travel",
            description="Table 4.1 travel",
        )
    dlf_lo, dlf_hi = limits.direct_lift_flap_limits()
    out.add(
        "cmd.direct_lift_flap",
        CAUSE_LIMIT,
        "rad",
        lambda f, lo=dlf_lo, hi=dlf_hi: (f.get("cmd.direct_lift_flap"), lo, hi),
        ["cmd.direct_lift_flap"],
        "dlf_operational",
        description="(3.14) operational limit",
    )


def _hinge_moment_checks(out: _Checks, sc: ServoConfig) -> None:
    """The hinge moment each hydraulic command needs, against the Table 4.1 limit times the margin."""
    margin = out.builtin["command_hinge_moment"].get("margin", 1.0)
    for ch in HYDRAULIC_CHANNELS:
        model = hinge_moments.model(ch)
        hm_limit = sc.hydraulic[ch].hinge_moment_limit * margin

        def hm_needed(f, ch=ch, model=model, hm_limit=hm_limit):
            # the hinge moment at the commanded position: the measured moment (frame k-1) minus the
            # stiffness times the distance still to go -- the trim tab needs no separate knowledge
            k = model.stiffness(f.get("tifs.dynamic_pressure"), f.get("tifs.alpha"))
            hm = f.get(f"servo.{ch}.hinge_moment") - k * (f.get(f"cmd.{ch}") - f.get(f"servo.{ch}.position"))
            return hm, -hm_limit, hm_limit

        out.add(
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


def _envelope_checks(out: _Checks) -> None:
    """The flight-envelope limits of Section 3.2: (3.18) speed, (3.19) Fowler flap, (3.15) stall, (3.16) buffet."""
    vmax = limits.max_equivalent_airspeed()
    out.add(
        "air.equivalent_airspeed",
        CAUSE_LIMIT,
        "m/s",
        lambda f, vmax=vmax: (f.get("air.equivalent_airspeed"), -np.inf, vmax),
        ["air.equivalent_airspeed"],
        "max_speed",
        description="(3.18) 295 KEAS",
    )
    out.add(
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
    out.add(
        "limits.stall",
        CAUSE_COMBINATION,
        "rad",
        lambda f: (f.get("tifs.alpha"), -np.inf, limits.stall_angle_of_attack(f.get("cmd.direct_lift_flap"))),
        ["tifs.alpha", "cmd.direct_lift_flap"],
        "stall",
        description="(3.15) stall alpha vs DLF",
    )
    out.add(
        "limits.buffet",
        CAUSE_COMBINATION,
        "rad",
        lambda f: (f.get("tifs.alpha"), limits.buffet_angle_of_attack(f.get("cmd.direct_lift_flap")), np.inf),
        ["tifs.alpha", "cmd.direct_lift_flap"],
        "buffet",
        description="(3.16) buffet alpha vs DLF",
    )


def _structural_checks(out: _Checks, cfg: SafetyConfig, weight_and_area: Callable[[], tuple[float, float]]) -> None:
    """(3.17) aft-fuselage C_L, (4.19) vertical-tail load, (3.22) SFS stall and the load-factor envelope."""
    if out.builtin["aft_fuselage"]["enabled"]:
        weight, area = weight_and_area()

        def lift(f):
            # C_L from the accelerometers (wind-axis lift of aerodynamics plus thrust, less the thrust)
            a = f.get("tifs.alpha")
            thrust = np.nan_to_num(f.get("servo.thrust"), nan=0.0)
            total = weight * (f.get("tifs.n_x") * np.sin(a) - f.get("tifs.n_z") * np.cos(a))
            cl = (total - thrust * np.sin(a)) / (f.get("tifs.dynamic_pressure") * area)
            return cl, limits.aft_fuselage_min_lift_coefficient(f.get("cmd.direct_lift_flap")), np.inf

        out.add(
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

    out.add(
        "limits.vertical_tail",
        CAUSE_COMBINATION,
        "1",
        tail,
        ["tifs.beta", "cmd.rudder", "tifs.p", "tifs.r", "tifs.airspeed", "tifs.dynamic_pressure"],
        "vertical_tail",
        description="(4.19) vertical-tail load ellipse",
    )
    sfs = out.builtin["side_force_surface_stall"]
    lim, kb = sfs.get("limit", np.inf), sfs.get("sideslip_factor", 0.0)
    out.add(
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

    out.add(
        "limits.load_factor",
        CAUSE_COMBINATION,
        "1",
        load,
        ["tifs.n_z", "air.equivalent_airspeed", "cmd.direct_lift_flap"],
        "load_factor",
        description="75 % load-factor envelope, n = -n_z",
    )


def _configured_checks(
    out: _Checks, cfg: SafetyConfig, panel: patch_panel.PatchPanel, rate: Callable[[str, Frame], Any]
) -> None:
    """The preselected monitors (value and rate) and combinations of Section VIII, and the following errors."""
    for m in cfg.monitors:
        sig = m["signal"]
        if m["min"] is not None or m["max"] is not None:
            lo = -np.inf if m["min"] is None else m["min"]
            hi = np.inf if m["max"] is None else m["max"]
            out.add(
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
            out.add(
                sig,
                CAUSE_RATE_LIMIT,
                m["unit"] + "/s",
                lambda f, s=sig, r=r: (rate(s, f), -r, r),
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

        out.add(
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
            out.add(
                sig,
                CAUSE_FOLLOWING_ERROR,
                panel.signal(sig).unit,
                lambda f, s=sig, lim=lim: (f.get(s), -lim, lim),
                [sig],
                persistence=fe["persistence"],
                description="model-following error",
                engaged_only=True,
            )
