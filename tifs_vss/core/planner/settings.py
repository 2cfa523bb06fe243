"""The planner's settings, ``config/planner.yaml``, read into SI (one-line ConfigError on any problem)."""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Any

from ..contract.config import Section


@dataclass(frozen=True)
class FlightPathOption:
    name: str
    configuration: dict[str, float]  # gear [1], fowler_flap [rad]
    source: str = ""


@dataclass(frozen=True)
class StructuralMode:
    name: str
    frequency: float  # [Hz]
    damping_ratio: float
    symmetric: bool
    source: str = ""


@dataclass(frozen=True)
class PlanSettings:
    """config/planner.yaml, SI (see the file for each value's meaning and source)."""

    speed_min: float
    speed_max: float
    sweep_points: int
    flight_path_options: tuple[FlightPathOption, ...]
    glide_slope: float
    figure_alpha: float
    beta_max: float
    crosswind_margin: float
    mismatch_model_file: str
    mismatch_model_airspeed: float  # EAS [m/s]
    maneuver_load_factor: float
    model_elevator_step: float
    structural_acceleration: float  # [g]
    structural_frequency: float
    frequency_min: float
    frequency_max: float
    modes: tuple[StructuralMode, ...]
    gust_sigma: float
    gust_scale_length: float
    rate_levels: tuple[float, ...]
    reference_case: dict[str, float]
    mc_ensemble: int
    mc_duration: float
    mc_seed: int
    verify_beyond: float
    verify_duration: float
    file: str = "<config>"

    def replace(self, **kw: Any) -> PlanSettings:
        return dataclasses.replace(self, **kw)


def load_settings(path: str | os.PathLike = "planner.yaml") -> PlanSettings:
    """Read config/planner.yaml (one-line ConfigError on any problem)."""
    sec = Section.open(path)
    oo = sec.section("one_to_one")
    speed_min = oo.si("speed_min", "speed", bounds=(0.0, None))
    speed_max = oo.si("speed_max", "speed")
    if not speed_max > speed_min:
        raise oo.error("speed_max", speed_max, f"a speed above speed_min = {speed_min:g} m/s")
    options = _flight_path_options(sec, oo)
    ss = sec.section("sideslip")
    vm = sec.section("velocity_mismatch")
    dy = sec.section("dynamic")
    st = sec.section("structural")
    modes = _structural_modes(sec, st)
    gs = sec.section("gust")
    rc = gs.section("reference_case")
    mc = sec.section("monte_carlo")
    ve = sec.section("verify")
    levels = gs.array("rate_levels", "angular_rate")
    if not levels or not all(v > 0 for v in levels):
        raise gs.error("rate_levels", levels, "a non-empty list of positive rates")
    out = PlanSettings(
        speed_min=speed_min,
        speed_max=speed_max,
        sweep_points=oo.integer("sweep_points", bounds=(5, 400)),
        flight_path_options=tuple(options),
        glide_slope=oo.si("glide_slope", "angle", bounds=(-20, 20), bounds_unit="deg"),
        figure_alpha=ss.si("figure_alpha", "angle", bounds=(-10, 20), bounds_unit="deg"),
        beta_max=ss.si("beta_max", "angle", bounds=(0.5, 30), bounds_unit="deg"),
        crosswind_margin=ss.si("crosswind_perturbation_margin", "angle", bounds=(0, 10), bounds_unit="deg"),
        mismatch_model_file=vm.text("model_file", required=False, default="") or "",
        mismatch_model_airspeed=vm.si("model_airspeed", "speed", bounds=(0.0, None)),
        maneuver_load_factor=vm.si("maneuver_load_factor", "dimensionless", bounds=(1.0, 5.0)),
        model_elevator_step=dy.si("model_elevator_step", "angle", bounds=(0, 45), bounds_unit="deg"),
        structural_acceleration=st.si("acceleration", "dimensionless", bounds=(0.0, 5.0)),
        structural_frequency=st.si("frequency", "frequency", bounds=(0.0, None)),
        frequency_min=st.si("frequency_min", "frequency", bounds=(0.0, None)),
        frequency_max=st.si("frequency_max", "frequency", bounds=(0.0, None)),
        modes=tuple(modes),
        gust_sigma=gs.si("sigma", "speed", bounds=(0.0, None)),
        gust_scale_length=gs.si("scale_length", "length", bounds=(0.0, None)),
        rate_levels=tuple(levels),
        reference_case={
            "equivalent_airspeed": rc.si("equivalent_airspeed", "speed", bounds=(0.0, None)),
            "altitude": rc.si("altitude", "length"),
            "lift_ratio": rc.si("lift_ratio", "dimensionless", bounds=(0.0, None)),
            "omega_n": rc.si("omega_n", "inverse_time", bounds=(0.0, None)),
            "damping_ratio": rc.si("damping_ratio", "dimensionless", bounds=(0.0, 5.0)),
        },
        mc_ensemble=mc.integer("ensemble", bounds=(1, 4096)),
        mc_duration=mc.si("duration", "time", bounds=(0.0, None)),
        mc_seed=mc.integer("seed", bounds=(0, None)),
        verify_beyond=ve.si("beyond", "dimensionless", bounds=(0.0, 1.0)),
        verify_duration=ve.si("duration", "time", bounds=(0.0, None)),
        file=sec.file,
    )
    if not out.frequency_max > out.frequency_min > 0:
        raise st.error("frequency_max", out.frequency_max, "frequency_min < frequency_max")
    sec.finish()
    return out


def _flight_path_options(sec: Section, oo: Section) -> list[FlightPathOption]:
    """``one_to_one.flight_path_options`` of config/planner.yaml."""
    options = []
    raw_options = oo.raw("flight_path_options")
    if not isinstance(raw_options, list) or not raw_options:
        raise oo.error("flight_path_options", raw_options, "a non-empty list of {name, gear, fowler_flap}")
    for i, raw in enumerate(raw_options):
        s = Section(raw, sec.file, f"one_to_one.flight_path_options[{i}]")
        gear = s.choice("gear", ("up", "down"))
        options.append(
            FlightPathOption(
                s.text("name"),
                {
                    "gear": 1.0 if gear == "down" else 0.0,
                    "fowler_flap": s.si("fowler_flap", "angle", bounds=(0, 40), bounds_unit="deg"),
                },
                s.text("source", required=False, default=""),
            )
        )
        s.finish()
    return options


def _structural_modes(sec: Section, st: Section) -> list[StructuralMode]:
    """``structural.modes`` of config/planner.yaml (Table 9.2)."""
    modes = []
    raw_modes = st.raw("modes")
    if not isinstance(raw_modes, list):
        raise st.error("modes", raw_modes, "a list of {name, frequency, damping_ratio, symmetric}")
    for i, raw in enumerate(raw_modes):
        s = Section(raw, sec.file, f"structural.modes[{i}]")
        modes.append(
            StructuralMode(
                s.text("name"),
                s.si("frequency", "frequency", bounds=(0.0, None)),
                s.number("damping_ratio", bounds=(0.0, 1.0)),
                s.flag("symmetric"),
                s.text("source", required=False, default=""),
            )
        )
        s.finish()
    return modes
