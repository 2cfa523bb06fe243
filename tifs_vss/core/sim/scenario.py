"""Scenarios: what a run flies, and the input player shared by the batch simulator and the pilot source.

A scenario is ``config/scenarios/<name>.yaml``: the model and flight condition it names, duration, frame rate
(Section VIII: 100 samples/s), seed, engage time, gust sources and the input shapes on patch-panel channels,
every value with its unit, checked into SI (a bad file is one ``ConfigError``).
Design notes (the file format, channels, shapes and the API): docs/batch.md.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..contract import msgdef, signals, units
from ..contract.config import ConfigError, Section, config_dir
from ..physics.trim import load_condition

# channel prefix -> record type (the patch panel's prefixes of the pilot source's outputs)
CHANNEL_TYPES = {"pilot": "PilotForces", "auto": "ModelControls", "safety_pilot": "SurfaceCommands"}
SHAPES = ("step", "pulse", "doublet", "ramp", "sine", "sweep", "3211", "table")
MODEL_GUST_SOURCES = ("measured", "canned", "none")
EDGE = 1e-9  # [s] tolerance on segment edges
SCENARIO_DIR = "scenarios"


@dataclass(frozen=True)
class GustSettings:
    natural_turbulence: bool = False
    model_source: str = "none"  # measured | canned | none
    turbulence: Mapping[str, Any] = field(default_factory=dict)  # raw settings for the turbulence block


@dataclass(frozen=True)
class InputSignal:
    """One shaped input on one channel. Times [s], frequencies [Hz], angles [rad], amplitude SI."""

    channel: str
    shape: str
    start: float = 0.0
    amplitude: float = 0.0
    width: float = 0.0
    duration: float = math.inf
    frequency: float = 0.0
    phase: float = 0.0
    f_start: float = 0.0
    f_end: float = 0.0
    law: str = "linear"
    times: tuple[float, ...] = ()
    values: tuple[float, ...] = ()
    interpolation: str = "linear"

    @property
    def prefix(self) -> str:
        return self.channel.split(".", 1)[0]

    @property
    def field(self) -> str:
        return self.channel.split(".", 1)[1]

    def value(self, t: Any) -> np.ndarray:
        """u(t) for a scalar or an array of times [s]."""
        t = np.asarray(t, dtype=float)
        tp = t - self.start
        on = tp >= -EDGE
        a = self.amplitude
        if self.shape == "step":
            return np.where(on, a, 0.0)
        if self.shape == "pulse":
            return np.where(on & (tp < self.width - EDGE), a, 0.0)
        if self.shape == "doublet":
            w = self.width
            return np.where(on & (tp < w - EDGE), a, np.where((tp >= w - EDGE) & (tp < 2 * w - EDGE), -a, 0.0))
        if self.shape == "ramp":
            return np.where(on, a * np.clip(tp / self.duration, 0.0, 1.0), 0.0)
        if self.shape == "sine":
            live = on & (tp < self.duration - EDGE)
            return np.where(live, a * np.sin(2 * np.pi * self.frequency * np.maximum(tp, 0.0) + self.phase), 0.0)
        if self.shape == "sweep":
            live = on & (tp < self.duration - EDGE)
            return np.where(live, a * np.sin(self._sweep_phase(np.clip(tp, 0.0, self.duration))), 0.0)
        if self.shape == "3211":
            w = self.width
            edges = np.array([0.0, 3 * w, 5 * w, 6 * w, 7 * w]) - EDGE
            signs = np.array([0.0, 1.0, -1.0, 1.0, -1.0, 0.0])
            return a * signs[np.searchsorted(edges, tp, side="right")]
        if self.shape == "table":
            xs, ys = np.asarray(self.times), np.asarray(self.values)
            if self.interpolation == "linear":
                return np.interp(t, xs, ys)
            idx = np.clip(np.searchsorted(xs - EDGE, t, side="right") - 1, 0, len(xs) - 1)
            return ys[idx]
        raise ValueError(f"unknown shape {self.shape!r}")

    def _sweep_phase(self, tp: np.ndarray) -> np.ndarray:
        """Phase [rad] of the sweep: the integral of 2 pi f(t') dt'."""
        f0, f1, T = self.f_start, self.f_end, self.duration
        if self.law == "linear":
            return 2 * np.pi * (f0 * tp + 0.5 * (f1 - f0) / T * tp**2)
        k = math.log(f1 / f0) / T  # logarithmic: f = f0 exp(k t')
        return 2 * np.pi * f0 * np.expm1(k * tp) / k


@dataclass(frozen=True)
class Scenario:
    """A scenario as loaded: SI throughout. ``model`` and ``condition`` name files in config/models and
    config/conditions."""

    name: str
    description: str
    source: str
    model: str
    condition: str
    duration: float  # [s]
    frame_rate: float  # [Hz]
    seed: int
    engage_time: float  # [s]
    gust: GustSettings
    inputs: tuple[InputSignal, ...]
    file: str = ""

    @property
    def dt(self) -> float:
        """Frame period [s]."""
        return 1.0 / self.frame_rate

    @property
    def n_frames(self) -> int:
        """Frames in the run: k = 0 .. n_frames - 1."""
        return int(round(self.duration * self.frame_rate))

    @property
    def engage_frame(self) -> int:
        """The Engage.srv ``at_frame`` of this scenario (the batch simulator engages on the same frame)."""
        return int(round(self.engage_time * self.frame_rate))

    @property
    def model_file(self) -> Path:
        return config_dir() / "models" / f"{self.model}.yaml"

    @property
    def condition_file(self) -> Path:
        return config_dir() / "conditions" / f"{self.condition}.yaml"

    def flight_condition(self) -> Any:
        """The flight condition to trim at (a :class:`tifs_vss.core.physics.trim.FlightCondition`)."""
        return load_condition(self.condition_file)

    def turbulence_overrides(self, section: str) -> dict:
        """Overrides of config/turbulence.yaml for one section (``natural`` or ``canned``): the scenario's
        ``gust.turbulence`` plus, for ``natural``, its ``natural_turbulence`` switch."""
        raw = dict(self.gust.turbulence)
        if section == "natural":
            raw["natural"] = {**raw.get("natural", {}), "enabled": self.gust.natural_turbulence}
        return raw

    def times(self) -> np.ndarray:
        """t_k = k dt for every frame [s]."""
        return np.arange(self.n_frames) * self.dt

    def channels(self) -> list[str]:
        return sorted({i.channel for i in self.inputs})

    def channel_values(self, t: Any) -> dict[str, np.ndarray]:
        """The summed input of every channel that has one, at time(s) t [s]: ``{channel: array}``."""
        out: dict[str, np.ndarray] = {}
        for sig in self.inputs:
            v = sig.value(t)
            out[sig.channel] = out[sig.channel] + v if sig.channel in out else v
        return out


# ----------------------------------------------------------------------------------------------------------
# Loading
# ----------------------------------------------------------------------------------------------------------
def scenario_dir() -> Path:
    return config_dir() / SCENARIO_DIR


def names() -> list[str]:
    """Every scenario in config/scenarios."""
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


def path_of(name_or_path: str | os.PathLike) -> Path:
    """A scenario name (``elevator_step``) or a path to a YAML file."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    candidate = scenario_dir() / f"{p.name}.yaml"
    if not candidate.exists():
        raise ConfigError(candidate, "", str(name_or_path), f"a scenario name, one of {names()}")
    return candidate


def _field_dimension(type_name: str, field_name: str) -> str:
    for f in msgdef.load(type_name).fields:
        if f.name == field_name:
            try:
                return units.dimension(f.unit) if f.unit else "dimensionless"
            except KeyError:
                return "dimensionless"  # e.g. trim switches "[-1, 1]"
    raise KeyError(field_name)


def channel_fields(prefix: str) -> list[str]:
    """The float fields a channel prefix may drive."""
    rec = signals.RECORDS[CHANNEL_TYPES[prefix]]
    return [f.name for f in msgdef.load(rec.__name__).fields if f.type in ("float64", "float32")]


def _channel(sec: Section, name: str) -> tuple[str, str]:
    channel = sec.text(name)
    prefix, _, fname = channel.partition(".")
    if prefix not in CHANNEL_TYPES or not fname:
        raise sec.error(name, channel, f"<prefix>.<field> with prefix one of {sorted(CHANNEL_TYPES)}")
    allowed = channel_fields(prefix)
    if fname not in allowed:
        raise sec.error(name, channel, f"a field of {CHANNEL_TYPES[prefix]}: {allowed}")
    return channel, _field_dimension(CHANNEL_TYPES[prefix], fname)


def _input(sec: Section) -> InputSignal:
    channel, dim = _channel(sec, "channel")
    shape = sec.choice("shape", SHAPES)
    time_ = {"bounds": (0.0, None), "bounds_unit": "s"}
    kw: dict[str, Any] = {"channel": channel, "shape": shape}
    if shape != "table":
        kw["start"] = sec.si("start", "time", **time_)
        kw["amplitude"] = sec.si("amplitude", dim, allow_nan=False)
    positive = {"bounds": (1e-6, None), "bounds_unit": "s"}
    if shape in ("pulse", "doublet", "3211"):
        kw["width"] = sec.si("width", "time", **positive)
    if shape == "ramp":
        kw["duration"] = sec.si("duration", "time", **positive)
    if shape == "sine":
        kw["frequency"] = sec.si("frequency", "frequency", bounds=(0.0, None), bounds_unit="Hz")
        kw["phase"] = sec.si("phase", "angle", default=0.0, default_unit="rad")
        kw["duration"] = sec.si("duration", "time", **positive) if sec.has("duration") else math.inf
    if shape == "sweep":
        kw["duration"] = sec.si("duration", "time", **positive)
        kw["f_start"] = sec.si("f_start", "frequency", bounds=(1e-6, None), bounds_unit="Hz")
        kw["f_end"] = sec.si("f_end", "frequency", bounds=(1e-6, None), bounds_unit="Hz")
        kw["law"] = sec.choice("law", ("linear", "logarithmic"), default="linear")
    if shape == "table":
        times = sec.array("time", "time")
        values = sec.array("value", dim)
        if len(times) < 1 or len(times) != len(values):
            raise sec.error("value", values, f"as many values as times ({len(times)})")
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise sec.error("time", times, "strictly increasing times")
        kw["times"], kw["values"] = tuple(times), tuple(values)
        kw["interpolation"] = sec.choice("interpolation", ("linear", "hold"), default="linear")
    sec.skip("description", "source")
    return InputSignal(**kw)


def _named_file(sec: Section, key: str, folder: str) -> str:
    name = sec.text(key)
    path = config_dir() / folder / f"{name}.yaml"
    if not path.exists():
        known = sorted(p.stem for p in (config_dir() / folder).glob("*.yaml"))
        raise sec.error(key, name, f"a file in config/{folder}: one of {known}")
    return name


def load(name_or_path: str | os.PathLike) -> Scenario:
    """Load and check a scenario (name in config/scenarios or a path). Raises ConfigError on any problem."""
    path = path_of(name_or_path)
    sec = Section.open(path)
    name = sec.text("name")
    if name != path.stem:
        raise sec.error("name", name, f"the file name {path.stem!r}")
    duration = sec.si("duration", "time", bounds=(0.01, 86400.0), bounds_unit="s")
    frame_rate = sec.si("frame_rate", "frequency", bounds=(1.0, 1000.0), bounds_unit="Hz")
    engage_time = sec.si("engage_time", "time", bounds=(0.0, None), bounds_unit="s")
    if engage_time >= duration:
        raise sec.error("engage_time", engage_time, f"a time before the end of the run ({duration:g} s)")
    g = sec.section("gust", required=False)
    gust = GustSettings(
        natural_turbulence=g.flag("natural_turbulence", default=False),
        model_source=g.choice("model_source", MODEL_GUST_SOURCES, default="none"),
        turbulence=copy.deepcopy(g.raw("turbulence", required=False, default={}) or {}),
    )
    if not isinstance(gust.turbulence, dict):
        raise g.error("turbulence", gust.turbulence, "a mapping of turbulence settings")
    raw_inputs = sec.raw("inputs", required=False, default=[]) or []
    if not isinstance(raw_inputs, list):
        raise sec.error("inputs", raw_inputs, "a list of inputs")
    inputs = []
    for i, item in enumerate(raw_inputs):
        isec = Section(item, sec.file, sec.key(f"inputs[{i}]"))
        inputs.append(_input(isec))
        isec.finish()
    sc = Scenario(
        name=name,
        description=sec.text("description", default=""),
        source=sec.text("source", default=""),
        model=_named_file(sec, "model", "models"),
        condition=_named_file(sec, "condition", "conditions"),
        duration=duration,
        frame_rate=frame_rate,
        seed=sec.integer("seed", bounds=(0, 2**63 - 1)),
        engage_time=engage_time,
        gust=gust,
        inputs=tuple(inputs),
        file=str(path),
    )
    for i, sig in enumerate(sc.inputs):
        if sig.shape == "sweep" and max(sig.f_start, sig.f_end) >= 0.5 * frame_rate:
            raise ConfigError(
                path, f"inputs[{i}].f_end", sig.f_end, f"below the Nyquist frequency {frame_rate / 2:g} Hz"
            )
    sec.finish()
    return sc


# ----------------------------------------------------------------------------------------------------------
# The player
# ----------------------------------------------------------------------------------------------------------
def default_base(scenario: Scenario) -> dict[str, Any]:
    """Records the inputs add to: no pilot force (throttle lever NaN: the feel system holds its trim), no
    automatic input, and the safety pilot's positions unknown (NaN) until the caller supplies the trim."""
    pilot = signals.PilotForces(
        column_force=0.0,
        wheel_force=0.0,
        pedal_force=0.0,
        throttle_lever=math.nan,
        pitch_trim=0.0,
        roll_trim=0.0,
        yaw_trim=0.0,
        source=f"scenario:{scenario.name}",
    )
    auto = signals.ModelControls(
        elevator=0.0, aileron=0.0, rudder=0.0, throttle=0.0, flap=0.0, source=f"auto_input:{scenario.name}"
    )
    safety = signals.SurfaceCommands(source="safety_pilot")
    return {"pilot": pilot, "auto": auto, "safety_pilot": safety}


class InputPlayer:
    """Plays a scenario's inputs frame by frame onto base records (the same numbers in batch and graph).

    :param scenario: the loaded scenario.
    :param base: records per prefix to add the inputs to (``"safety_pilot"``: the TIFS trim positions);
        missing prefixes take :func:`default_base`.
    """

    def __init__(self, scenario: Scenario, base: Mapping[str, Any] | None = None):
        self.scenario = scenario
        self.base = default_base(scenario)
        for prefix, rec in (base or {}).items():
            if prefix not in CHANNEL_TYPES:
                raise KeyError(f"no channel prefix {prefix!r}: expected one of {sorted(CHANNEL_TYPES)}")
            self.base[prefix] = copy.deepcopy(rec)
        self._by_prefix: dict[str, list[InputSignal]] = {p: [] for p in CHANNEL_TYPES}
        for sig in scenario.inputs:
            self._by_prefix[sig.prefix].append(sig)

    def frame(self, k: int, stamp: float | None = None) -> dict[str, Any]:
        """The pilot, auto and safety-pilot records of frame k (``stamp`` defaults to k dt)."""
        t = k * self.scenario.dt
        out = {}
        for prefix, base in self.base.items():
            rec = copy.copy(base)
            for sig in self._by_prefix[prefix]:
                setattr(rec, sig.field, getattr(rec, sig.field) + float(sig.value(t)))
            rec.frame = k
            rec.stamp = t if stamp is None else stamp
            out[prefix] = rec
        return out

    def arrays(self, prefix: str, t: Any) -> dict[str, np.ndarray]:
        """Every driven field of one prefix over an array of times, base included: ``{field: array}``."""
        t = np.asarray(t, dtype=float)
        base = self.base[prefix]
        out: dict[str, np.ndarray] = {}
        for sig in self._by_prefix[prefix]:
            start = out.get(sig.field, np.full(t.shape, float(getattr(base, sig.field))))
            out[sig.field] = start + sig.value(t)
        return out
