"""The plan's inputs: both airplanes, the flight condition and every limit the plan uses, loaded from the aircraft
files, ``config/servos.yaml`` (Table 4.1) and ``config/safety.yaml``."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

from ..blocks.servo import ServoConfig
from ..blocks.servo import load_config as load_servo_config
from ..contract.config import ConfigError, Section
from ..physics import atmosphere, envelopes, tifs_aero, trim
from ..physics.aircraft import AircraftModel, load_aircraft
from .settings import PlanSettings, load_settings

VSS_CHANNELS = tifs_aero.VSS_CONTROLS


_RHO0 = atmosphere.RHO0
FRAME_RATE = 100.0  # [Hz] the frame rate of every planned run, as the shipped scenarios (Section VIII data rate)


@dataclass
class PlanInputs:
    """The airplanes, the flight condition and every limit the plan uses (all SI).

    ``condition`` is the one-to-one flight condition (altitude, airspeed, gamma, the TIFS configuration: gear
    and Fowler flap); entries of ``condition.fixed`` are ignored where the plan matches alpha with the DLF.
    """

    tifs: AircraftModel
    model: AircraftModel
    condition: trim.FlightCondition
    settings: PlanSettings
    servos: ServoConfig
    envelope: envelopes.LoadFactorEnvelope
    sfs_stall_limit: float  # |delta_y - k beta| [rad] (config/safety.yaml)
    sfs_sideslip_factor: float
    mismatch_model: AircraftModel
    engage_hinge_moment_fraction: float = 1.0  # engage only below this fraction of each hinge-moment limit
    command_rate_max: dict[str, float] = field(default_factory=dict)  # rate monitors on cmd.<control> [rad/s]
    files: dict[str, str] = field(default_factory=dict)

    @classmethod
    def load(
        cls,
        model_file: str | os.PathLike,
        condition: trim.FlightCondition | str | os.PathLike,
        *,
        tifs_file: str | os.PathLike = tifs_aero.TIFS_FILE,
        settings: PlanSettings | str | os.PathLike = "planner.yaml",
        servos_file: str | os.PathLike = "servos.yaml",
        safety_file: str | os.PathLike = "safety.yaml",
        mismatch_model_file: str | os.PathLike | None = None,
    ) -> PlanInputs:
        """Load every input from its config file; ConfigError (exit 2) on any problem."""
        st = settings if isinstance(settings, PlanSettings) else load_settings(settings)
        cond = condition if isinstance(condition, trim.FlightCondition) else trim.load_condition(condition)
        model = load_aircraft(model_file)
        mm_file = mismatch_model_file or st.mismatch_model_file or model_file
        mismatch = load_aircraft(mm_file) if str(mm_file) != str(model_file) else model
        sec = Section.open(safety_file)
        env = envelopes.from_config(sec.section("load_factor_envelope"))
        sfs = sec.section("builtin").section("side_force_surface_stall")
        inputs = cls(
            tifs=load_aircraft(tifs_file),
            model=model,
            condition=cond,
            settings=st,
            servos=load_servo_config(servos_file),
            envelope=env,
            sfs_stall_limit=sfs.si("limit", "angle"),
            sfs_sideslip_factor=sfs.si("sideslip_factor", "dimensionless"),
            mismatch_model=mismatch,
            engage_hinge_moment_fraction=sec.section("engage").si("hinge_moment_fraction", "dimensionless"),
            command_rate_max=_command_rate_monitors(sec),
            files={
                "model": str(model_file),
                "mismatch_model": str(mm_file),
                "tifs": str(tifs_file),
                "settings": st.file,
                "servos": str(servos_file),
                "safety": str(safety_file),
            },
        )
        inputs.check()
        return inputs

    def check(self) -> None:
        for name, ac in (("model", self.model), ("mismatch model", self.mismatch_model)):
            if "elevator" not in ac.controls:
                raise ConfigError(ac.file, "controls.elevator", "<missing>", f"an elevator on the {name}")
        missing = [c for c in (*VSS_CHANNELS, "gear", "fowler_flap") if c not in self.tifs.controls]
        if missing:
            raise ConfigError(self.tifs.file, "controls", missing, "the six VSS controls, gear and fowler_flap")
        ve = self.equivalent_airspeed
        if not (math.isfinite(ve) and ve > 0):
            raise ConfigError("<condition>", "airspeed", self.condition.airspeed, "a positive airspeed")

    # -- derived ----------------------------------------------------------------------------------------
    @property
    def altitude(self) -> float:
        return float(self.condition.altitude)

    @property
    def true_airspeed(self) -> float:
        return float(self.condition.true_airspeed)

    @property
    def equivalent_airspeed(self) -> float:
        return float(atmosphere.eas_from_tas(self.true_airspeed, self.altitude))

    @property
    def dynamic_pressure(self) -> float:
        return 0.5 * _RHO0 * self.equivalent_airspeed**2

    @property
    def configuration(self) -> dict[str, float]:
        """The TIFS configuration of the condition: gear [1] and Fowler flap [rad]."""
        c = {"gear": 0.0, "fowler_flap": 0.0}
        c.update({k: v for k, v in self.condition.configuration.items() if k in c})
        return c

    def wing_loading_ratio(self, model: AircraftModel | None = None) -> float:
        """(W/S) / (W/S)_m, the factor of (3.9)-(3.11)."""
        m = model or self.model
        return (self.tifs.weight / self.tifs.wing_area) / (m.weight / m.wing_area)

    def tas(self, ve: float, h: float | None = None) -> float:
        return float(atmosphere.tas_from_eas(ve, self.altitude if h is None else h))


def _command_rate_monitors(sec: Section) -> dict[str, float]:
    """The safety trip's rate monitors on the VSS commands (``monitors`` of config/safety.yaml, rate_max on
    cmd.<control>), by control [rad/s]: the largest command change one frame may ask for."""
    out = {}
    for i, raw in enumerate(sec.raw("monitors", required=False, default=[]) or []):
        m = Section(raw, sec.file, f"monitors[{i}]") if isinstance(raw, dict) else None
        if m is None or not m.has("rate_max"):
            continue
        kind, _, ch = str(m.raw("signal")).partition(".")
        if kind == "cmd" and ch in VSS_CHANNELS:
            out[ch] = m.si("rate_max", "angular_rate", bounds=(0.0, None))
    return out
