"""The evaluation cockpit's settings, ``config/cockpit.yaml``: server, MF-RF default, pilot-input mappings,
flight director and lights. One-line :class:`~tifs_vss.core.contract.config.ConfigError` on a bad value."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

from ...core.blocks import feel
from ...core.contract import units
from ...core.contract.config import Section

CONFIG_FILE = "cockpit.yaml"
SOURCES = ("model", "tifs")  # the MF-RF switch: the computed model or the TIFS's own sensors
AXES = ("column", "wheel", "pedals")


@dataclass(frozen=True)
class GamepadAxis:
    axis: int  # Gamepad API axis index, -1: none
    sign: int  # +1 or -1


@dataclass(frozen=True)
class CockpitSettings:
    port: int
    display_rate: float  # [Hz]
    page_timeout: float  # [s]
    instruments: str  # "model" or "tifs"
    gamepad: dict[str, GamepadAxis]
    deadzone: float  # [1]
    keyboard_force: dict[str, float]  # [N] by axis
    keyboard_ramp_time: float  # [s]
    mouse_full_scale: float  # [1] of the maximum force
    max_force: dict[str, float]  # [N] by axis: Table 7.1, from the feel system's config
    max_displacement: dict[str, float]  # [m or rad] by axis, from the feel system's config
    pitch_full_scale: float  # [rad]
    roll_full_scale: float  # [rad]
    ground_elevation: float  # [m]
    touchdown_height: float  # [m]
    markers_north: tuple[float, ...]  # [m]
    marker_half_angle: float  # [rad]
    file: str = "<config>"

    def page_config(self, lost_after: float) -> dict:
        """What the page needs: mappings, full-scale forces [N] and the lost-input bound [s]."""
        d = asdict(self)
        keep = ("display_rate", "deadzone", "keyboard_force", "keyboard_ramp_time", "mouse_full_scale", "max_force")
        out = {k: d[k] for k in keep}
        out["gamepad"] = {a: {"axis": g.axis, "sign": g.sign} for a, g in self.gamepad.items()}
        out["lost_after"] = float(lost_after)
        return out


def load(path: str | Path = CONFIG_FILE, feel_config: str | Path = "feel.yaml") -> CockpitSettings:
    """Read ``config/cockpit.yaml`` (and the feel system's Table 7.1 limits from ``feel_config``)."""
    sec = Section.open(path)
    srv = sec.section("server")
    gp = sec.section("gamepad")
    axes = {}
    for a in AXES:
        s = gp.section(a)
        sign = s.integer("sign", bounds=(-1, 1))
        if sign == 0:
            raise s.error("sign", sign, "+1 or -1")
        axes[a] = GamepadAxis(s.integer("axis", bounds=(-1, 31)), sign)
    kb = sec.section("keyboard")
    fd = sec.section("flight_director")
    li = sec.section("lights")
    mk = li.section("markers")
    fc = feel.load_config(feel_config)
    out = CockpitSettings(
        port=srv.integer("port", bounds=(1024, 65535)),
        display_rate=srv.si("display_rate", "frequency", bounds=(30.0, 120.0)),
        page_timeout=srv.si("page_timeout", "time", bounds=(1.0, None)),
        instruments=sec.choice("instruments", SOURCES),
        gamepad=axes,
        deadzone=gp.si("deadzone", "dimensionless", bounds=(0.0, 0.5)),
        keyboard_force={a: kb.si(f"{_prefix(a)}_force", "force", bounds=(0.0, None)) for a in AXES},
        keyboard_ramp_time=kb.si("ramp_time", "time", bounds=(0.0, None)),
        mouse_full_scale=sec.section("mouse").si("full_scale", "dimensionless", bounds=(0.05, 1.0)),
        max_force={a: float(fc.axes[a].max_force) for a in AXES},
        max_displacement={a: float(fc.axes[a].max_displacement) for a in AXES},
        pitch_full_scale=fd.si("pitch_full_scale", "angle", bounds=(0.0, None)),
        roll_full_scale=fd.si("roll_full_scale", "angle", bounds=(0.0, None)),
        ground_elevation=li.si("ground_elevation", "length"),
        touchdown_height=li.si("touchdown_height", "length", bounds=(0.0, None)),
        markers_north=tuple(mk.array("north", "length")),
        marker_half_angle=mk.si("cone_half_angle", "angle", bounds=(1.0, 89.0), bounds_unit="deg"),
        file=sec.file,
    )
    for a in AXES:
        if out.keyboard_force[a] > out.max_force[a] * (1 + 1e-9):
            name = f"{_prefix(a)}_force"
            shown = f"{units.from_si(out.keyboard_force[a], 'lb'):g} lb"
            limit = f"{out.max_force[a] / units.LBF:g} lb"
            raise kb.error(name, shown, f"at most the feel system's maximum force ({limit})")
    sec.finish()
    return out


def _prefix(axis: str) -> str:
    return feel.PREFIX[axis]
