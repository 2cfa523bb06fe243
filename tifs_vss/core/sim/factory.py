"""The block factory: every VSS block built from the validated config, one way, for the batch simulator and the nodes.

A run's :class:`Settings` names the config files of the blocks (config/*.yaml) and what it overrides of its
scenario; a node builds its Settings from its parameters of the same names. Each ``build_*`` function builds one
block of docs/architecture.md's frame from a prepared scenario and those settings, seeded per block from the
scenario seed; :func:`build_blocks` builds them all for one run or one vectorized ensemble.

Late imports, for the nodes' memory (docs/performance.md): gain synthesis (Section V) and the model-following
controller, which imports it, are imported where they are built, so only the model-following node loads them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..blocks import feel as feel_mod
from ..blocks import gust_estimator as gust_mod
from ..blocks import servo as servo_mod
from ..blocks import streams, turbulence
from ..blocks.airframe import Airframe
from ..blocks.model_computer import EnsembleModelComputer, ModelComputer
from ..blocks.safety import SafetyTrip
from ..blocks.sensors import BLOCK_ID_AIR_DATA, AirDataSensors
from ..contract import signals
from ..contract.config import ConfigError, config_dir
from ..physics.aircraft import AircraftModel, load_aircraft
from ..physics.trim import TrimResult, trim
from . import scenario as scenario_mod

EQUATIONS = ("full", "small_angle")  # Section 2.1: the full nonlinear set or the small-angle set
# the feel system's controls into the model computer: increments from the model's trim (its neutral), or absolute
MODEL_CONTROLS = ("incremental", "absolute")
# what a batch run overrides of its scenario (Settings); the graph flies the scenario as written
RUN_OVERRIDES = ("frame_rate", "seed", "duration", "model", "engage", "member_seeds")
TURBULENCE_BLOCK_IDS = {
    "natural": turbulence.BLOCK_ID_NATURAL_TURBULENCE,  # the airframe's air
    "canned": turbulence.BLOCK_ID_CANNED_TURBULENCE,  # the pilot source's tape for the model
}


@dataclass(frozen=True)
class Settings:
    """What a run overrides of its scenario, and the config files of the blocks (names in config/).

    ``frame_rate`` [Hz], ``seed``, ``duration`` [s] and ``model`` (a config/models name) replace the scenario's;
    ``gains`` names a gain file (config/gains/<name>.yaml or a path) instead of synthesizing gains for the
    condition; ``natural_turbulence`` switches the airframe's turbulence on or off over the scenario;
    ``engage`` False flies the whole run disengaged (the safety pilot's controls); ``equations`` the equations
    of motion (Section 2.1); ``model_controls`` whether the feel system's controls are increments from the
    model's trim or absolute positions; ``member_seeds`` gives each member of an ensemble its own seed (its random
    streams those of the single run of that seed, :mod:`.streams`) instead of N draws of one stream. The
    ``*_config`` fields are the nodes' parameters of the same names.
    """

    frame_rate: float | None = None
    seed: int | None = None
    duration: float | None = None
    model: str | None = None
    gains: str | None = None
    natural_turbulence: bool | None = None
    engage: bool = True
    equations: str = "full"
    model_controls: str = "incremental"
    tifs_config: str = "tifs.yaml"
    servo_config: str = "servos.yaml"
    feel_config: str = "feel.yaml"
    safety_config: str = "safety.yaml"
    sensors_config: str = "sensors.yaml"
    gust_estimator_config: str = "gust_estimator.yaml"
    turbulence_config: str = "turbulence.yaml"
    member_seeds: tuple[int, ...] | None = None

    @classmethod
    def from_parameters(cls, params: dict[str, Any], **overrides: Any) -> Settings:
        """The settings a node's parameters give: every parameter named as a block's setting, then ``overrides``.

        The run's overrides of its scenario (frame rate, seed, duration, model, engage) are not taken: a node
        flies the scenario as written, and :func:`node_scenario` checks its frame rate against the node's."""
        names = {f.name for f in dataclasses.fields(cls)} - set(RUN_OVERRIDES)
        return cls(**{**{k: v for k, v in params.items() if k in names}, **overrides})


def prepare_scenario(scenario: Any, settings: Settings | None = None) -> scenario_mod.Scenario:
    """The scenario (a Scenario, a name or a path) with the settings' overrides applied and checked."""
    sc = scenario if isinstance(scenario, scenario_mod.Scenario) else scenario_mod.load(scenario)
    s = settings or Settings()
    where = "<settings>"
    changes: dict[str, Any] = {}
    if s.frame_rate is not None:
        if not (1.0 <= s.frame_rate <= 1000.0):
            raise ConfigError(where, "frame_rate", s.frame_rate, "a frame rate in [1, 1000] Hz")
        changes["frame_rate"] = float(s.frame_rate)
    if s.seed is not None:
        if not (0 <= int(s.seed) < 2**63):
            raise ConfigError(where, "seed", s.seed, "an integer in [0, 2^63)")
        changes["seed"] = int(s.seed)
    if s.duration is not None:
        if not (0.01 <= s.duration <= 86400.0):
            raise ConfigError(where, "duration", s.duration, "a duration in [0.01, 86400] s")
        changes["duration"] = float(s.duration)
    if s.model is not None:
        if not (config_dir() / "models" / f"{s.model}.yaml").exists():
            known = sorted(p.stem for p in (config_dir() / "models").glob("*.yaml"))
            raise ConfigError(where, "model", s.model, f"a file in config/models: one of {known}")
        changes["model"] = s.model
    if s.natural_turbulence is not None:
        changes["gust"] = dataclasses.replace(sc.gust, natural_turbulence=bool(s.natural_turbulence))
    if s.equations not in EQUATIONS:
        raise ConfigError(where, "equations", s.equations, "'full' or 'small_angle'")
    if s.model_controls not in MODEL_CONTROLS:
        raise ConfigError(where, "model_controls", s.model_controls, "'incremental' or 'absolute'")
    sc = dataclasses.replace(sc, **changes) if changes else sc
    for sig in sc.inputs:
        if sig.shape == "sweep" and max(sig.f_start, sig.f_end) >= 0.5 * sc.frame_rate:
            raise ConfigError(sc.file, "frame_rate", sc.frame_rate, f"above twice the sweep's {sig.f_end:g} Hz")
    return sc


def node_scenario(name: str, settings: Settings, frame_rate: float) -> scenario_mod.Scenario:
    """The scenario a node flies, prepared as the batch simulator prepares it; it must fly at the node's rate."""
    sc = prepare_scenario(name, settings)
    if abs(sc.frame_rate - frame_rate) > 1e-9:
        raise ConfigError(sc.file, "frame_rate", frame_rate, f"the scenario's {sc.frame_rate:g} Hz")
    return sc


def _tifs(settings: Settings, tifs: AircraftModel | None) -> AircraftModel:
    return tifs if tifs is not None else load_aircraft(settings.tifs_config)


# ---------------------------------------------------------------------------------------------------------
# The TIFS at the scenario's condition
# ---------------------------------------------------------------------------------------------------------
def trim_tifs(sc: scenario_mod.Scenario, settings: Settings, tifs: AircraftModel | None = None) -> TrimResult:
    """The TIFS trimmed at the scenario's flight condition: where the airframe starts, the safety pilot holds
    the controls, and the model computer takes the TIFS's control positions from."""
    result = trim(_tifs(settings, tifs), sc.flight_condition(), equations=settings.equations)
    if not result.converged:
        raise ConfigError(sc.condition_file, "condition", sc.condition, "a condition the TIFS trims at")
    return result


def safety_pilot_positions(tifs_trim: TrimResult) -> Any:
    """SurfaceCommands at the TIFS trim: where the safety pilot holds the controls, and the servos revert."""
    return signals.SurfaceCommands(source="safety_pilot", **{c: float(v) for c, v in tifs_trim.controls.items()})


# ---------------------------------------------------------------------------------------------------------
# One builder per block
# ---------------------------------------------------------------------------------------------------------
def build_turbulence(
    sc: scenario_mod.Scenario, settings: Settings, section: str, ensemble: int | None = None
) -> turbulence.TurbulenceSource:
    """The ``natural`` (airframe) or ``canned`` (pilot source's tape) turbulence of config/turbulence.yaml with
    the scenario's overrides (Section 6.2), seeded ``[seed, block_id]``."""
    return turbulence.TurbulenceSource.from_config(
        section,
        settings.turbulence_config,
        overrides=sc.turbulence_overrides(section),
        seed=streams.block_seed(sc.seed, TURBULENCE_BLOCK_IDS[section], settings.member_seeds),
        ensemble=ensemble,
    )


def build_canned_turbulence(
    sc: scenario_mod.Scenario, settings: Settings, ensemble: int | None = None
) -> turbulence.TurbulenceSource | None:
    """The canned-turbulence tape, when the scenario patches it to the model's gust input (Section 2.5)."""
    return build_turbulence(sc, settings, "canned", ensemble) if sc.gust.model_source == "canned" else None


def build_airframe(
    sc: scenario_mod.Scenario, settings: Settings, tifs: AircraftModel | None = None, ensemble: int | None = None
) -> Airframe:
    """The TIFS airframe with its air-data sensors, flying through the natural turbulence."""
    natural = build_turbulence(sc, settings, "natural", ensemble)
    air_data_seed = streams.block_seed(sc.seed, BLOCK_ID_AIR_DATA, settings.member_seeds)
    sensors = AirDataSensors.from_config(settings.sensors_config, seed=air_data_seed, ensemble=ensemble)
    return Airframe(_tifs(settings, tifs), dt=sc.dt, equations=settings.equations, sensors=sensors, turbulence=natural)


def build_input_player(sc: scenario_mod.Scenario, tifs_trim: TrimResult) -> scenario_mod.InputPlayer:
    """The scenario's pilot, safety-pilot and automatic inputs, the safety pilot's on the TIFS trim."""
    return scenario_mod.InputPlayer(sc, base={"safety_pilot": safety_pilot_positions(tifs_trim)})


def build_feel_system(settings: Settings, batch_shape: tuple[int, ...] = ()) -> feel_mod.FeelSystem:
    """The evaluation cockpit's feel system (Section VII, Tables 7.1 to 7.3)."""
    return feel_mod.FeelSystem(feel_mod.load_config(settings.feel_config), batch_shape=batch_shape)


def build_gust_estimator(sc: scenario_mod.Scenario, settings: Settings) -> gust_mod.GustEstimator:
    """The gust estimator (Section 6.1), in the mode that feeds the scenario's model gust source (Section 2.5)."""
    est = gust_mod.load_gust_estimator_settings(settings.gust_estimator_config, settings.sensors_config)
    return gust_mod.GustEstimator(dataclasses.replace(est, mode=gust_mod.mode_for(sc.gust.model_source)))


def build_model_computer(
    sc: scenario_mod.Scenario,
    settings: Settings,
    tifs: AircraftModel | None = None,
    batch_shape: tuple[int, ...] = (),
) -> ModelComputer | EnsembleModelComputer:
    """The model computer (Sections 2.3 to 2.5) flying the scenario's model; an ensemble's engages per member."""
    tifs = _tifs(settings, tifs)

    def make() -> ModelComputer:
        return ModelComputer(
            str(sc.model_file), equations=settings.equations, tifs=tifs, controls=settings.model_controls
        )

    return make() if not batch_shape else EnsembleModelComputer(make, batch_shape)


def gain_file(name: str) -> Path:
    """A gain set by name (config/gains/<name>.yaml) or path; ConfigError if there is none."""
    p = Path(name)
    if p.suffix in (".yaml", ".yml") or p.exists():
        candidate = p if p.is_absolute() or p.exists() else config_dir() / p
    else:
        candidate = config_dir() / "gains" / f"{name}.yaml"
    if not candidate.exists():
        known = sorted(q.stem for q in (config_dir() / "gains").glob("*.yaml"))
        raise ConfigError("<settings>", "gains", name, f"a gain file (config/gains: {known}) or a path")
    return candidate


def build_gains(sc: scenario_mod.Scenario, settings: Settings) -> tuple[Any, Any]:
    """(gain set, synthesis or None): the named gain file (settings, else the scenario's ``gains``), else gains
    synthesized for the scenario's condition and model (:func:`.gain_synthesis.synthesize`, Section V)."""
    from ..blocks import gain_set
    from ..design import gain_synthesis

    name = settings.gains or getattr(sc, "gains", None)
    if name:
        return gain_set.load_gain_set(gain_file(name)), None
    syn = gain_synthesis.synthesize(
        sc.flight_condition(), aircraft=settings.tifs_config, model=str(sc.model_file), equations=settings.equations
    )
    return syn.gains, syn


def build_model_following(gains: Any, settings: Settings, tifs: AircraftModel | None = None) -> Any:
    """The model-following controller (eqs. 5.1 to 5.5) flying ``gains``, with the TIFS travel limits and
    control shapes."""
    from ..blocks import model_following as mf_mod

    tifs = _tifs(settings, tifs)
    travel = {c: tuple(tifs.controls[c].travel) for c in mf_mod.CONTROLS}
    shapes = mf_mod.control_shapes(tifs)
    return mf_mod.ModelFollowing(gains, mf_mod.ModelFollowingSettings(travel=travel, shapes=shapes))


def build_safety_trip(
    settings: Settings, tifs: AircraftModel | None = None, batch_shape: tuple[int, ...] = (), servo_config: Any = None
) -> SafetyTrip:
    """The safety trip (Section VIII) with the servos' travel and hinge-moment limits (Table 4.1)."""
    return SafetyTrip(
        settings.safety_config,
        servo_config=servo_mod.load_config(settings.servo_config) if servo_config is None else servo_config,
        aircraft=_tifs(settings, tifs),
        batch_shape=batch_shape,
    )


def build_servo_emulator(
    settings: Settings, batch_shape: tuple[int, ...] = (), servo_config: Any = None
) -> servo_mod.ServoEmulator:
    """The servo emulation (Table 4.1) with the TIFS thrust fit (eq. 3.21) behind the throttle lever."""
    return servo_mod.ServoEmulator(
        servo_mod.load_config(settings.servo_config) if servo_config is None else servo_config,
        thrust=servo_mod.tifs_thrust(settings.tifs_config),
        batch_shape=batch_shape,
    )


# ---------------------------------------------------------------------------------------------------------
# Every block of a run
# ---------------------------------------------------------------------------------------------------------
@dataclass
class Blocks:
    """Every block of one run (or one vectorized ensemble), built from config by :func:`build_blocks`."""

    scenario: scenario_mod.Scenario
    settings: Settings
    tifs: AircraftModel
    tifs_trim: TrimResult
    safety_pilot: Any  # SurfaceCommands at the TIFS trim
    airframe: Airframe
    natural_turbulence: turbulence.TurbulenceSource
    sensors: AirDataSensors
    player: scenario_mod.InputPlayer
    canned: turbulence.TurbulenceSource | None
    feel: feel_mod.FeelSystem
    gust_estimator: gust_mod.GustEstimator
    model_computer: Any
    model_following: Any
    gains: Any
    safety: SafetyTrip
    servos: servo_mod.ServoEmulator
    batch_shape: tuple[int, ...] = ()
    synthesis: Any = None  # the gain synthesis, when the gains were synthesized

    @property
    def tifs_controls(self) -> dict[str, float]:
        return dict(self.tifs_trim.controls)


def build_blocks(
    scenario: Any, settings: Settings | None = None, *, ensemble: int | None = None, gains: tuple | None = None
) -> Blocks:
    """Every block of a run from config, each as its node builds it (nodes/*.py ``configure_block``).
    ``gains``: the (gain set, synthesis) of :func:`build_gains` for this scenario and settings, when a caller
    flying many runs of one condition has it already (a campaign); default: built here."""
    s = settings or Settings()
    sc = prepare_scenario(scenario, s)
    if ensemble is not None and not (isinstance(ensemble, (int, np.integer)) and ensemble >= 1):
        raise ConfigError("<settings>", "ensemble", ensemble, "a number of members >= 1")
    if s.member_seeds is not None and (ensemble is None or len(s.member_seeds) != ensemble):
        raise ConfigError("<settings>", "member_seeds", len(s.member_seeds), f"one seed per member ({ensemble})")
    shape: tuple[int, ...] = () if ensemble is None else (int(ensemble),)
    n = None if ensemble is None else int(ensemble)
    tifs = load_aircraft(s.tifs_config)
    tifs_trim = trim_tifs(sc, s, tifs)
    airframe = build_airframe(sc, s, tifs, n)
    gains, synthesis = gains if gains is not None else build_gains(sc, s)
    servo_config = servo_mod.load_config(s.servo_config)
    return Blocks(
        scenario=sc,
        settings=s,
        tifs=tifs,
        tifs_trim=tifs_trim,
        safety_pilot=safety_pilot_positions(tifs_trim),
        airframe=airframe,
        natural_turbulence=airframe.turbulence,
        sensors=airframe.sensors,
        player=build_input_player(sc, tifs_trim),
        canned=build_canned_turbulence(sc, s, n),
        feel=build_feel_system(s, shape),
        gust_estimator=build_gust_estimator(sc, s),
        model_computer=build_model_computer(sc, s, tifs, shape),
        model_following=build_model_following(gains, s, tifs),
        gains=gains,
        safety=build_safety_trip(s, tifs, shape, servo_config),
        servos=build_servo_emulator(s, shape, servo_config),
        batch_shape=shape,
        synthesis=synthesis,
    )
