"""What the evaluation cockpit's instruments show, from the graph's records (no rclpy: tested directly).

The USAF PIFAX panel of Figure 8.2 (Section VIII), driven through the MF-RF patch panel from the TIFS's sensors
or the computed model; SI in, display units out (deg, kt, ft, ft/min, g, lb, percent). Each instrument and
light: docs/cockpit.md, The evaluation cockpit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ...core.contract import units
from ...core.contract.signals import VssStatus
from ...core.physics import atmosphere
from ...core.physics.aircraft import load_aircraft
from ...core.physics.trim import trim
from .settings import AXES, CockpitSettings

STANDARD_RATE = 3.0 * units.DEG  # [rad/s] a standard-rate turn: the turn needle's reference deflection
FPM = units.FT / 60.0  # [m/s] per ft/min

CAUSE_WORDS = {
    VssStatus.CAUSE_NONE: "",
    VssStatus.CAUSE_LIMIT: "a monitored value beyond its limit",
    VssStatus.CAUSE_RATE_LIMIT: "a monitored rate beyond its limit",
    VssStatus.CAUSE_COMBINATION: "a preselected combination beyond its limit",
    VssStatus.CAUSE_STALE: "an input lost (older than its allowed age)",
    VssStatus.CAUSE_NON_FINITE: "a monitored signal not finite",
    VssStatus.CAUSE_DUMP: "dump button",
    VssStatus.CAUSE_NODE_LOST: "a node of the graph lost",
    VssStatus.CAUSE_FOLLOWING_ERROR: "model-following error beyond its limit",
    VssStatus.CAUSE_LINK_LOST: "a remote link lost",
}
STATE_WORDS = {
    VssStatus.STATE_DISENGAGED: "DISENGAGED",
    VssStatus.STATE_ENGAGED: "ENGAGED",
    VssStatus.STATE_TRIPPED: "TRIPPED",
}


def _f(x: Any) -> float | None:
    """A finite float for JSON, else None."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def turn_rate(state: Any) -> float:
    """Heading rate psi-dot [rad/s] from body rates and Euler angles (3-2-1): (q sin phi + r cos phi) / cos theta."""
    return (state.q * math.sin(state.phi) + state.r * math.cos(state.phi)) / math.cos(state.theta)


def vertical_speed(state: Any) -> float:
    """Rate of climb [m/s], + up, from the inertial body velocities (FRD) and the Euler angles (NED)."""
    st, ct = math.sin(state.theta), math.cos(state.theta)
    sp, cp = math.sin(state.phi), math.cos(state.phi)
    return state.u * st - state.v * sp * ct - state.w * cp * ct


def indicated_airspeed(state: Any, air: Any = None) -> float:
    """Indicated airspeed [m/s]: the TIFS's pitot-static system when its air data of the frame is given, else
    the calibrated airspeed of the state's true airspeed at its pressure altitude (no position error)."""
    if air is not None and int(air.frame) == int(state.frame) and math.isfinite(air.indicated_airspeed):
        return float(air.indicated_airspeed)
    return float(atmosphere.cas_from_tas(state.airspeed, state.altitude))


class ModelThrust:
    """The model's thrust as a fraction of its maximum, from its throttle: trim plus the increments of the
    feel system's lever and the automatic inputs (as the model computer forms it, ``controls: incremental``)."""

    def __init__(self, model: Any, trim_controls: Mapping[str, float]):
        self.model, self.controls = model, {**model.default_controls(), **dict(trim_controls)}
        self.trim_throttle = float(self.controls["throttle"])
        hi = model.controls["throttle"].travel[1]
        self.max_thrust = float(model.thrust({**self.controls, "throttle": hi}, 100.0, 0.0))

    @classmethod
    def for_scenario(cls, scenario: Any) -> ModelThrust:
        model = load_aircraft(str(scenario.model_file))
        return cls(model, trim(model, scenario.flight_condition()).controls)

    def fraction(self, state: Any, lever_increment: float = 0.0, auto_increment: float = 0.0) -> float:
        lo, hi = self.model.controls["throttle"].travel
        inc = sum(x for x in (lever_increment, auto_increment) if x is not None and math.isfinite(x))
        throttle = min(hi, max(lo, self.trim_throttle + inc))
        t = float(self.model.thrust({**self.controls, "throttle": throttle}, state.airspeed, state.altitude))
        return t / self.max_thrust if self.max_thrust > 0 else math.nan


@dataclass
class FlightDirector:
    """Steering needles toward the attitude held at engagement: wings level and the engage pitch attitude (the
    report's flight director computer is not modelled; docs/cockpit.md). Centred while not engaged."""

    pitch_full_scale: float  # [rad]
    roll_full_scale: float  # [rad]
    theta_ref: float | None = None

    def needles(self, state: Any, engaged: bool) -> tuple[float, float]:
        """(horizontal needle: + fly up, vertical needle: + fly right), each in [-1, 1]."""
        if not engaged:
            self.theta_ref = None
            return 0.0, 0.0
        if self.theta_ref is None:
            self.theta_ref = float(state.theta)
        up = (self.theta_ref - state.theta) / self.pitch_full_scale
        right = (0.0 - state.phi) / self.roll_full_scale
        return max(-1.0, min(1.0, up)), max(-1.0, min(1.0, right))


class Panel:
    """The display values of one frame, as the page draws them (:meth:`frame`)."""

    def __init__(self, settings: CockpitSettings, thrust: ModelThrust | None = None):
        self.settings = settings
        self.thrust = thrust
        self.director = FlightDirector(settings.pitch_full_scale, settings.roll_full_scale)

    def radar_altitude(self, state: Any) -> float:
        """Height above the simulated ground [m] (the VVI's radar altitude)."""
        return float(state.altitude) - self.settings.ground_elevation

    def marker(self, state: Any) -> bool:
        """Over a marker beacon: inside the cone of one of the configured beacons."""
        h = self.radar_altitude(state)
        if h <= 0 or not self.settings.markers_north:
            return False
        reach = h * math.tan(self.settings.marker_half_angle)
        return any(math.hypot(state.north - n, state.east) <= reach for n in self.settings.markers_north)

    def instruments(self, state: Any, air: Any = None, engaged: bool = False) -> dict[str, Any]:
        steer_up, steer_right = self.director.needles(state, engaged)
        return {
            "frame": int(state.frame),
            "t": _f(state.stamp),
            "pitch_deg": _f(state.theta / units.DEG),
            "roll_deg": _f(state.phi / units.DEG),
            "turn_rate_std": _f(turn_rate(state) / STANDARD_RATE),
            "steer_up": _f(steer_up),
            "steer_right": _f(steer_right),
            "ias_kt": _f(indicated_airspeed(state, air) / units.KT),
            "tas_kt": _f(state.airspeed / units.KT),
            "mach": _f(state.mach),
            "altitude_ft": _f(state.altitude / units.FT),
            "radar_altitude_ft": _f(self.radar_altitude(state) / units.FT),
            "vertical_speed_fpm": _f(vertical_speed(state) / FPM),
            "heading_deg": _f((state.psi / units.DEG) % 360.0),
            "sideslip_deg": _f(state.beta / units.DEG),
            "accel_g": _f(-state.n_z_pilot),
            "marker": self.marker(state),
            "touchdown": self.radar_altitude(state) <= self.settings.touchdown_height,
        }

    def engines(self, model_state: Any, model_ctl: Any = None, auto: Any = None) -> dict[str, Any]:
        """Percent thrust of the model (every engine instrument shows it, Section VIII)."""
        if self.thrust is None or model_state is None:
            return {"thrust_pct": None}
        lever = getattr(model_ctl, "throttle", 0.0) if model_ctl is not None else 0.0
        inc = getattr(auto, "throttle", 0.0) if auto is not None else 0.0
        return {"thrust_pct": _f(100.0 * self.thrust.fraction(model_state, lever, inc))}

    @staticmethod
    def status(vss: Any) -> dict[str, Any]:
        """The lights and words of the VSS status: ENGAGE light, disengage warning, trip cause."""
        if vss is None:
            return {"state": "NO STATUS", "engage_light": False, "warning": False, "latched": False, "cause": "",
                    "message": "no VSS status yet", "frame": None}  # fmt: skip
        return {
            "state": STATE_WORDS.get(int(vss.state), str(vss.state)),
            "engage_light": bool(vss.engage_light),
            "warning": bool(vss.disengage_warning),
            "latched": bool(vss.trip_latched),
            "cause": CAUSE_WORDS.get(int(vss.cause), f"cause {vss.cause}"),
            "message": str(vss.message),
            "ready": bool(vss.ready_to_engage),
            "frame": int(vss.frame),
            "trip_frame": int(vss.trip_frame),
        }

    def controls(self, cockpit: Any, pilot: Any) -> dict[str, Any]:
        """Controller positions (fraction of the Table 7.1 displacement, + aft / clockwise / right pedal) and
        the forces [lb] the pilot applies, as the feel system reports them."""
        out: dict[str, Any] = {}
        names = {"column": "column", "wheel": "wheel", "pedals": "pedal"}
        for a in AXES:
            n = names[a]
            pos = getattr(cockpit, f"{n}_position", math.nan) if cockpit is not None else math.nan
            force = getattr(pilot, f"{n}_force", math.nan) if pilot is not None else math.nan
            out[f"{a}_position"] = _f(pos / self.settings.max_displacement[a])
            out[f"{a}_force_lb"] = _f(force / units.LBF)
        out["frame"] = int(cockpit.frame) if cockpit is not None else None
        out["pilot_frame"] = int(pilot.frame) if pilot is not None else None
        out["pilot_source"] = str(pilot.source) if pilot is not None else ""
        return out


def pilot_link(tifs_frame: int | None, pilot_frame: int | None, diag: Mapping[str, str] | None) -> str:
    """The rig's view of the cockpit link: ``up``, ``waiting`` (no page yet) or ``lost`` (pilot_source says so)."""
    state = (diag or {}).get("cockpit_link")
    if state:
        return state
    if tifs_frame is None or pilot_frame is None:
        return "waiting"
    return "up"
