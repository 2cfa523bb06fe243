"""The closed-loop batch simulator: every VSS block in one process, in the frame order of docs/architecture.md.

From a scenario (:mod:`.scenario`) it builds every block through the block factory (:mod:`.factory`) and flies the
closed loop at the scenario's frame rate (100 Hz by default, Section VIII). It is the reference the lockstep node
graph must reproduce frame for frame; each step of a frame is a public function here, which a node calls with the
same inputs. Design notes and public API: docs/batch.md.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import multiprocessing
import operator
import os
import time
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..blocks import feel as feel_mod
from ..blocks import gust_estimator as gust_mod
from ..blocks import servo as servo_mod
from ..blocks.airframe import Airframe
from ..blocks.model_computer import EnsembleModelComputer
from ..blocks.safety import SafetyTrip, TripRecord, pending_engage_frame
from ..contract import patch_panel, signals
from ..contract.config import ConfigError
from ..contract.units import DEG
from ..contract.values import record_value
from ..data import analysis
from . import scenario as scenario_mod
from .factory import Settings, build_blocks, prepare_scenario

ENGAGED = signals.VssStatus.STATE_ENGAGED
ENGAGE_STATION = "rig"  # the station `tifs rig` engages from
# the safety trip reads these only for the age of their source node's data (nodes/safety_trip.py)
SUPERVISED = ("model_ctl", "model_tcg", "gust")
# the outputs of one frame, in the order the blocks produce them
FRAME_PREFIXES = (
    "tifs",
    "air",
    "pilot",
    "safety_pilot",
    "auto",
    "canned_gust",
    "cockpit",
    "model_ctl",
    "gust",
    "model_gust",
    "model",
    "model_tcg",
    "cmd",
    "err",
    "vss",
    "enable",
    "servo",
)
# what an ensemble records by default: the following errors, the model at the TIFS c.g. and the VSS status
ENSEMBLE_SIGNALS = ("err", "model_tcg", "vss")
# the model-following quantities of the summary: (error field, model field, display unit, factor from SI)
SUMMARY_QUANTITIES = (
    ("e_q", "q", "deg/s", 1.0 / DEG),
    ("e_theta", "theta", "deg", 1.0 / DEG),
    ("e_alpha", "alpha", "deg", 1.0 / DEG),
    ("e_n_z", "n_z", "g", 1.0),
    ("e_p", "p", "deg/s", 1.0 / DEG),
    ("e_phi", "phi", "deg", 1.0 / DEG),
    ("e_beta", "beta", "deg", 1.0 / DEG),
    ("e_r", "r", "deg/s", 1.0 / DEG),
)


# ---------------------------------------------------------------------------------------------------------
# One function per step of the frame protocol (docs/architecture.md): the nodes call the same functions
# ---------------------------------------------------------------------------------------------------------
def airframe_output(airframe: Airframe, k: int, dt: float) -> tuple[Any, Any]:
    """Step 0: ``(tifs[k], air[k])`` at the held state x_p[k] (the natural gust of frame k is latched)."""
    return airframe.output(k, k * dt)


def pilot_source_output(player: scenario_mod.InputPlayer, canned: Any, k: int, dt: float, tifs: Any) -> dict[str, Any]:
    """Step 1: ``pilot[k]``, ``safety_pilot[k]``, ``auto[k]`` from the scenario at t_k, and ``canned_gust[k]``
    (the taped turbulence, run at the flight's airspeed and altitude of ``tifs[k]``) when ``canned`` is a
    :class:`~.turbulence.TurbulenceSource` (the scenario patches canned turbulence to the model)."""
    out = player.frame(k, k * dt)
    if canned is not None:
        out["canned_gust"] = canned.step(dt, tifs.airspeed, tifs.altitude, frame=k, stamp=k * dt)
    return out


def feel_system_step(feel: feel_mod.FeelSystem, dt: float, pilot: Any, model_previous: Any) -> tuple[Any, Any]:
    """Step 2: ``(cockpit[k], model_ctl[k])`` from ``pilot[k]`` and the model state of frame k-1 (None on the
    first frame: no bobweight)."""
    return feel.step(dt, pilot, model_previous)


def gust_estimator_step(estimator: gust_mod.GustEstimator, dt: float, tifs: Any, air: Any) -> Any:
    """Step 3: the measured gust ``gust[k]`` (vane minus inertial, Section 6.1)."""
    return estimator.step(dt, tifs, air)


def model_gust_input(source: str, gust: Any, canned_gust: Any) -> Any:
    """The patch panel's ``model_gust`` (``model_gust_source``): the measured gust, the canned tape or None.

    The record is passed as the topic carries it (the rig remaps /model/gust_input to the source topic)."""
    if source == "measured":
        return gust
    if source == "canned":
        return canned_gust
    return None


def engaged_members(vss: Any, shape: tuple[int, ...] = ()) -> Any:
    """ENGAGED in ``vss`` (frame k-1), per member: a bool for a single run, a bool array for an ensemble."""
    if vss is None:
        return False if not shape else np.zeros(shape, dtype=bool)
    e = np.asarray(vss.state) == ENGAGED
    return bool(e) if not shape else np.broadcast_to(e, shape)


def engage_requests(vss: Any, shape: tuple[int, ...] = ()) -> Any:
    """The frame an engage request pending in ``vss`` (frame k-1) is for, -1 if none, per member."""
    if vss is None:
        return -1 if not shape else np.full(shape, -1, dtype=np.int64)
    p = pending_engage_frame(vss)
    return int(p) if not shape else np.broadcast_to(p, shape)


def model_computer_step(
    computer: Any, dt: float, k: int, model_ctl: Any, auto: Any, model_gust: Any, vss_previous: Any, tifs: Any,
    tifs_controls: Mapping[str, float],
) -> tuple[Any, Any]:  # fmt: skip
    """Step 4: ``(model[k], model_tcg[k])``. Engaged is ``vss[k-1]`` ENGAGED; on its first engaged frame the
    model initializes from ``tifs[k]`` in its own trim (smooth engagement, Section 2.5), while disengaged it
    tracks the TIFS; the trim is computed ahead, for the engage request pending in ``vss[k-1]``.
    ``tifs_controls`` are the TIFS trim positions of the controls the model file holds."""
    shape = getattr(computer, "batch_shape", ())
    return computer.step(
        dt,
        model_ctl,
        auto,
        model_gust,
        frame=k,
        stamp=k * dt,
        engaged=engaged_members(vss_previous, shape),
        tifs_state=tifs,
        tifs_controls=tifs_controls,
        engage_frame=engage_requests(vss_previous, shape),
    )


def model_following_step(
    controller: Any, dt: float, model_tcg: Any, tifs: Any, gust: Any, vss_previous: Any, safety_pilot: Any
) -> tuple[Any, Any]:
    """Step 5: ``(cmd[k], err[k])``, the surface commands (eqs. 5.1 to 5.5) and the following errors."""
    return controller.step(dt, model_tcg, tifs, gust, vss_previous, safety_pilot)


def safety_trip_step(
    trip: SafetyTrip, k: int, dt: float, *, cmd: Any, tifs: Any, air: Any, err: Any, servo_previous: Any,
    supervised: Mapping[str, Any] | None = None, input_ages: Mapping[str, int] | None = None,
    nodes_active: Mapping[str, bool] | None = None,
) -> tuple[Any, Any]:  # fmt: skip
    """Step 6: ``(vss[k], enable[k])`` from ``cmd[k]``, ``tifs[k]``, ``air[k]``, ``err[k]`` and ``servo[k-1]``.

    ``supervised``: the records the node reads only for their age (model_ctl, model_tcg, gust). The batch
    simulator passes no ``input_ages`` (the block takes them from the records' frame counters: all fresh in
    one process) and no ``nodes_active`` (no node supervision: every block is in this loop)."""
    return trip.step(
        k,
        k * dt,
        cmd=cmd,
        tifs=tifs,
        air=air,
        err=err,
        servo=servo_previous,
        others=dict(supervised or {}),
        input_ages=input_ages,
        nodes_active=nodes_active,
    )


def servo_emulator_step(
    servos: servo_mod.ServoEmulator, dt: float, k: int, cmd: Any, enable: Any, safety_pilot: Any, tifs: Any
) -> Any:
    """Step 7: ``servo[k]``. The servos obey ``cmd`` only while the heartbeat ``enable`` is fresh (None: it did
    not arrive this frame); otherwise they drive to the safety pilot's positions under their rate limits. The
    hinge moments take q-bar and alpha, the thrust lag airspeed and altitude, from ``tifs[k]``."""

    def field_of(name: str) -> Any:
        return math.nan if tifs is None else getattr(tifs, name)

    return servos.step(
        dt,
        cmd,
        enable,
        safety_pilot,
        field_of("dynamic_pressure"),
        field_of("alpha"),
        airspeed=field_of("airspeed"),
        altitude=field_of("altitude"),
        frame=k,
        stamp=k * dt,
    )


def airframe_step(airframe: Airframe, dt: float, servo: Any) -> None:
    """Step 8: integrate x_p[k] -> x_p[k+1] with the surface positions and thrust of ``servo[k]`` held."""
    airframe.step(dt, servo)


# ---------------------------------------------------------------------------------------------------------
# Recording
# ---------------------------------------------------------------------------------------------------------
def signal_names(prefixes: Sequence[str] | None = None) -> list[str]:
    """Every patch-panel signal name (of ``prefixes``, default all), in the panel's order."""
    panel = patch_panel.default()
    keep = None if prefixes is None else set(prefixes)
    return [n for n in panel.signals if keep is None or n.split(".", 1)[0] in keep]


def _select(names: Sequence[str] | None) -> list[str]:
    """Signal names from a selection of names, prefixes (``"err"``) and globs ending in ``*``."""
    every = signal_names()
    if names is None:
        return every
    out: list[str] = []
    for item in names:
        if item in patch_panel.default().signals:
            hits = [item]
        elif item.endswith("*"):
            hits = [n for n in every if n.startswith(item[:-1])]
        else:
            hits = [n for n in every if n.split(".", 1)[0] == item]
        if not hits:
            raise ConfigError("<settings>", "signals", item, "a patch-panel signal, prefix or prefix glob")
        out += [h for h in hits if h not in out]
    return out


class Recorder:
    """Time histories of chosen patch-panel signals, preallocated: (frames, *batch_shape) per signal.

    Float signals start NaN (a frame without the record stays NaN), integer ones 0 and bool ones False."""

    def __init__(self, n_frames: int, batch_shape: tuple[int, ...], names: Sequence[str] | None = None):
        self.n_frames, self.batch_shape = n_frames, tuple(batch_shape)
        panel = patch_panel.default()
        self.by_prefix: dict[str, list[tuple[str, Callable[[Any], Any]]]] = {}
        for name in _select(names):
            prefix = name.split(".", 1)[0]
            self.by_prefix.setdefault(prefix, []).append((name, operator.attrgetter(panel.signals[name].field)))
        self.arrays: dict[str, np.ndarray] = {}
        self.seen: set[str] = set()

    def _allocate(self, name: str, value: Any) -> np.ndarray:
        kind = np.asarray(value).dtype.kind
        shape = (self.n_frames, *self.batch_shape)
        if kind == "b":
            arr = np.zeros(shape, dtype=bool)
        elif kind in "iu":
            arr = np.zeros(shape, dtype=np.int64)
        else:
            arr = np.full(shape, np.nan)
        self.arrays[name] = arr
        return arr

    def add(self, k: int, records: Mapping[str, Any]) -> None:
        arrays = self.arrays
        for prefix, rec in records.items():
            getters = self.by_prefix.get(prefix)
            if rec is None or getters is None:
                continue
            self.seen.add(prefix)
            for name, get in getters:
                value = get(rec)
                arr = arrays.get(name)
                if arr is None:
                    arr = self._allocate(name, value)
                arr[k] = value

    def finish(self, n: int) -> dict[str, np.ndarray]:
        """The histories of the first ``n`` frames, for the prefixes that produced records."""
        return {name: arr[:n] for name, arr in self.arrays.items()}


# ---------------------------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------------------------
@dataclass
class Result:
    """A flown run (or a vectorized ensemble: every array has a trailing member axis).

    ``signals[name]``: the time history of a patch-panel signal, shape (frames,) or (frames, N).
    ``records[prefix][k]``: the record of frame k (single runs with ``keep_records``; for a bag).
    """

    scenario: scenario_mod.Scenario
    settings: Settings
    dt: float
    n_frames: int
    signals: dict[str, np.ndarray]
    records: dict[str, list] | None
    trips: list[TripRecord]
    wall_time: float
    batch_shape: tuple[int, ...] = ()
    engage_frame: int = 0
    gains_name: str = ""
    warnings: list[str] = field(default_factory=list)

    @property
    def time(self) -> np.ndarray:
        """t_k = k dt [s]."""
        return np.arange(self.n_frames) * self.dt

    @property
    def frames_per_second(self) -> float:
        """Frames flown per second of wall time (an ensemble's frames count once, not N times)."""
        return self.n_frames / self.wall_time if self.wall_time > 0 else math.inf

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second."""
        return self.frames_per_second * self.dt

    @property
    def engaged(self) -> np.ndarray:
        """vss.state == ENGAGED per frame (and member)."""
        return self.signals["vss.state"] == ENGAGED

    @property
    def tripped(self) -> np.ndarray:
        """Whether each member tripped (latched) at any frame: bool, or (N,)."""
        latched = self.signals["vss.trip_latched"]
        return latched.any(axis=0) if latched.ndim > 1 else bool(latched.any())

    @property
    def following(self) -> np.ndarray:
        """Frames the control law flew engaged: vss[k-1] ENGAGED (the model computer and the controller see
        the engage state of the previous frame, docs/architecture.md), per frame (and member)."""
        return analysis.law_engaged(self.engaged)

    @property
    def first_following_frame(self) -> Any:
        """The first frame the law flew engaged (per member; -1 if never): the model's engage frame."""
        e = self.following
        first = np.where(e.any(axis=0), np.argmax(e, axis=0), -1)
        return int(first) if np.ndim(first) == 0 else first

    def member(self, i: int) -> Result:
        """Member ``i`` of an ensemble as a single run's Result (signals indexed; no records)."""
        if not self.batch_shape:
            raise ValueError("not an ensemble")
        return dataclasses.replace(
            self, signals={n: a[:, i] for n, a in self.signals.items()}, records=None, batch_shape=(), trips=[]
        )

    def trip_summary(self) -> dict[str, Any]:
        """Per member (arrays for an ensemble): ``tripped``, the first ``trip_frame`` (-1: none), its ``cause``
        (VssStatus.CAUSE_*), ``value`` and ``limit`` (SI of the signal). The single run's trip log with signal
        names and crew messages is :attr:`trips`."""
        latched = self.signals["vss.trip_latched"]
        any_ = latched.any(axis=0)
        k = np.argmax(latched, axis=0)
        pick = (lambda a: a[k]) if latched.ndim == 1 else (lambda a: a[k, np.arange(latched.shape[1])])
        return {
            "tripped": record_value(any_),
            "trip_frame": record_value(np.where(any_, pick(self.signals["vss.trip_frame"]), -1)),
            "cause": record_value(np.where(any_, pick(self.signals["vss.cause"]), 0)),
            "value": record_value(np.where(any_, pick(self.signals["vss.value"]), np.nan)),
            "limit": record_value(np.where(any_, pick(self.signals["vss.limit"]), np.nan)),
        }

    def iter_records(self) -> Iterator[tuple[int, str, Any]]:
        """(frame, prefix, record) in frame order and, within a frame, in the order the blocks produce them."""
        if self.records is None:
            raise ValueError("no records kept (run with keep_records=True)")
        for k in range(self.n_frames):
            for prefix in FRAME_PREFIXES:
                recs = self.records.get(prefix)
                if recs is not None and recs[k] is not None:
                    yield k, prefix, recs[k]

    def following_summary(self) -> dict[str, dict[str, Any]]:
        """RMS and peak following errors of q, theta, alpha, n_z, p, phi, beta and r, beside the model's own peak.

        Over the frames the law flew engaged (:attr:`following`): ``rms`` and ``peak`` = max |err.e_x| (the
        controller's errors, model-minus-TIFS increments from the engage values) and ``model_peak`` =
        max |model_tcg.x - model_tcg.x at the model's engage frame|: the model's own excursion, the motion that
        was to be followed. Display units (deg, deg/s, g); for an ensemble, arrays over the members.
        ``_frames`` gives the number of frames used."""
        mask = self.following
        first = np.clip(self.first_following_frame, 0, None)
        rows = [(err, q, u, f) for err, q, u, f in SUMMARY_QUANTITIES if f"err.{err}" in self.signals]
        rows = [r for r in rows if f"model_tcg.{r[1]}" in self.signals]
        stats = analysis.engaged_error_statistics(
            {q: self.signals[f"err.{err}"] * f for err, q, _, f in rows}, self.engaged
        )
        out: dict[str, dict[str, Any]] = {}
        for _, quantity, unit, factor in rows:
            m = self.signals[f"model_tcg.{quantity}"]
            ref = m[first] if m.ndim == 1 else m[first, np.arange(m.shape[1])]
            dm = np.where(mask, m - ref, np.nan) * factor
            with warnings.catch_warnings():  # an all-NaN member (never engaged) gives NaN, quietly
                warnings.simplefilter("ignore", RuntimeWarning)
                mpeak = np.nanmax(np.abs(dm), axis=0)
            out[quantity] = {"unit": unit, **stats[quantity], "model_peak": record_value(mpeak)}
        out["_frames"] = {**stats["_frames"], "total": self.n_frames}
        return out


# ---------------------------------------------------------------------------------------------------------
# The simulator
# ---------------------------------------------------------------------------------------------------------
class BatchSimulator:
    """The closed loop of one scenario (docs/batch.md). ``step()`` flies one frame; ``run()`` the whole scenario.

    :param scenario: a Scenario, a scenario name (config/scenarios) or a path.
    :param settings: overrides and config files (:class:`Settings`).
    :param ensemble: None for one run, N for N vectorized members.
    :param signals: the patch-panel signals to record (names, prefixes or ``prefix.*``); default all.
    :param keep_records: keep every record for a bag (default: single runs yes, ensembles no).
    :param gains: (gain set, synthesis) of :func:`.factory.build_gains` for this scenario, if known (default: built).
    """

    def __init__(
        self,
        scenario: Any,
        settings: Settings | None = None,
        *,
        ensemble: int | None = None,
        signals: Sequence[str] | None = None,
        keep_records: bool | None = None,
        gains: tuple | None = None,
    ):
        self.blocks = build_blocks(scenario, settings, ensemble=ensemble, gains=gains)
        self.scenario = self.blocks.scenario
        self.settings = self.blocks.settings
        self.batch_shape = self.blocks.batch_shape
        self.dt = self.scenario.dt
        self.n_frames = self.scenario.n_frames
        self.keep_records = (not self.batch_shape) if keep_records is None else bool(keep_records)
        self._signal_selection = signals
        self._events: dict[int, list[Callable[[BatchSimulator], None]]] = {}
        self._taps: dict[str, list[Callable[[int, Any], Any]]] = {}
        self.reset()

    # -- set-up ------------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Every block to its start: the TIFS at its trim, the servos at the safety pilot's positions, the
        safety trip powered up and disengaged, every random stream at its seed. Scheduled events stay."""
        b = self.blocks
        b.airframe.reset(b.tifs_trim)
        if self.batch_shape:
            b.airframe.x = np.broadcast_to(b.airframe.x, self.batch_shape + b.airframe.x.shape).copy()
        if b.canned is not None:
            b.canned.reset()
        b.feel.reset()
        b.gust_estimator.reset()
        b.safety.initialize()
        b.servos.reset(b.safety_pilot)
        b.model_following.reset()
        if isinstance(b.model_computer, EnsembleModelComputer):
            b.model_computer.reset()
        else:
            b.model_computer.engaged = False  # tracks the TIFS until vss[k-1] says ENGAGED, then initializes
        self.k = 0
        self._wall = 0.0
        self.previous: dict[str, Any] = {"vss": None, "servo": None, "model": None}
        self.recorder = Recorder(self.n_frames, self.batch_shape, self._signal_selection)
        self.records: dict[str, list] = {}
        self.last: dict[str, Any] = {}

    def at(self, frame: int, fn: Callable[[BatchSimulator], None]) -> None:
        """Call ``fn(sim)`` before frame ``frame`` is computed (e.g. ``sim.blocks.safety.dump("rig")``, a servo
        failure, a sensor failure). Requests to the safety trip act on that frame, as a service call between
        frames does."""
        self._events.setdefault(int(frame), []).append(fn)

    def tap(self, prefix: str, fn: Callable[[int, Any], Any]) -> None:
        """Pass ``prefix``'s record through ``fn(k, record) -> record`` as it leaves its block, before any later
        block reads it (signal injection: a runaway command, a frozen sensor)."""
        if prefix not in FRAME_PREFIXES:
            raise ValueError(f"no frame output {prefix!r}: expected one of {FRAME_PREFIXES}")
        self._taps.setdefault(prefix, []).append(fn)

    # -- one frame ---------------------------------------------------------------------------------------
    def _emit(self, out: dict[str, Any], prefix: str, record: Any, k: int, t: float) -> Any:
        if record is None:
            return None
        for fn in self._taps.get(prefix, ()):
            record = fn(k, record)
        record.frame = k
        record.stamp = t
        out[prefix] = record
        return record

    def step(self) -> dict[str, Any]:
        """Fly frame k (steps 0 to 8 of docs/architecture.md); returns its records by patch-panel prefix."""
        k, dt, b = self.k, self.dt, self.blocks
        if k >= self.n_frames:
            raise RuntimeError(f"all {self.n_frames} frames of {self.scenario.name} are flown: reset() to fly again")
        t = k * dt
        for fn in self._events.pop(k, ()):
            fn(self)
        prev = self.previous
        out: dict[str, Any] = {}
        emit = self._emit
        tifs_rec, air_rec = airframe_output(b.airframe, k, dt)
        tifs = emit(out, "tifs", tifs_rec, k, t)
        air = emit(out, "air", air_rec, k, t)
        src = pilot_source_output(b.player, b.canned, k, dt, tifs)
        pilot = emit(out, "pilot", src["pilot"], k, t)
        sp = emit(out, "safety_pilot", src["safety_pilot"], k, t)
        auto = emit(out, "auto", src["auto"], k, t)
        canned = emit(out, "canned_gust", src.get("canned_gust"), k, t)
        cockpit_rec, model_ctl_rec = feel_system_step(b.feel, dt, pilot, prev["model"])
        emit(out, "cockpit", cockpit_rec, k, t)
        model_ctl = emit(out, "model_ctl", model_ctl_rec, k, t)
        gust = emit(out, "gust", gust_estimator_step(b.gust_estimator, dt, tifs, air), k, t)
        model_gust = model_gust_input(self.scenario.gust.model_source, gust, canned)
        if model_gust is not None:
            out["model_gust"] = model_gust
        model_rec, tcg_rec = model_computer_step(
            b.model_computer, dt, k, model_ctl, auto, model_gust, prev["vss"], tifs, b.tifs_trim.controls
        )
        model = emit(out, "model", model_rec, k, t)
        model_tcg = emit(out, "model_tcg", tcg_rec, k, t)
        cmd_rec, err_rec = model_following_step(b.model_following, dt, model_tcg, tifs, gust, prev["vss"], sp)
        cmd = emit(out, "cmd", cmd_rec, k, t)
        err = emit(out, "err", err_rec, k, t)
        vss_rec, enable_rec = safety_trip_step(
            b.safety, k, dt, cmd=cmd, tifs=tifs, air=air, err=err, servo_previous=prev["servo"],
            supervised={"model_ctl": model_ctl, "model_tcg": model_tcg, "gust": gust},
        )  # fmt: skip
        vss = emit(out, "vss", vss_rec, k, t)
        enable = emit(out, "enable", enable_rec, k, t)
        servo = emit(out, "servo", servo_emulator_step(b.servos, dt, k, cmd, enable, sp, tifs), k, t)
        airframe_step(b.airframe, dt, servo)
        if k == 0 and self.settings.engage:
            b.safety.request_engage(self.scenario.engage_frame, ENGAGE_STATION)
        self.previous = {"vss": vss, "servo": servo, "model": model}
        self.recorder.add(k, out)
        if self.keep_records:
            for prefix, rec in out.items():
                self.records.setdefault(prefix, [None] * self.n_frames)[k] = rec
        self.last = out
        self.k = k + 1
        return out

    def run(self, n_frames: int | None = None, *, progress: Callable[[int, int], None] | None = None) -> Result:
        """Fly ``n_frames`` (default: the rest of the scenario) and return the :class:`Result` so far.

        ``progress(k, n)`` is called about every 1 % of the run."""
        n = self.n_frames - self.k if n_frames is None else int(n_frames)
        end = min(self.k + n, self.n_frames)
        every = max(1, (end - self.k) // 100)
        t0 = time.perf_counter()
        while self.k < end:
            self.step()
            if progress is not None and (self.k % every == 0 or self.k == end):
                progress(self.k, end)
        self._wall += time.perf_counter() - t0
        return self.result()

    def result(self) -> Result:
        """The run so far as a :class:`Result`."""
        n = self.k
        records = None
        if self.keep_records:
            records = {p: r[:n] for p, r in self.records.items()}
        syn = self.blocks.synthesis
        return Result(
            scenario=self.scenario,
            settings=self.settings,
            dt=self.dt,
            n_frames=n,
            signals=self.recorder.finish(n),
            records=records,
            trips=list(self.blocks.safety.trip_log),
            wall_time=self._wall,
            batch_shape=self.batch_shape,
            engage_frame=self.scenario.engage_frame,
            gains_name=getattr(self.blocks.gains, "name", ""),
            warnings=list(getattr(syn, "warnings", []) or []),
        )


# ---------------------------------------------------------------------------------------------------------
# Runs
# ---------------------------------------------------------------------------------------------------------
def run_scenario(
    scenario: Any,
    settings: Settings | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
    signals: Sequence[str] | None = None,
    keep_records: bool = True,
) -> Result:
    """Fly one scenario from start to end."""
    return BatchSimulator(scenario, settings, signals=signals, keep_records=keep_records).run(progress=progress)


@dataclass
class EnsembleResult:
    """N runs of one scenario: ``result`` holds (frames, N) histories (vectorized mode), or ``members`` the
    per-member outputs of ``reduce`` (processes mode). ``wall_time`` [s] for all members together."""

    scenario: scenario_mod.Scenario
    n: int
    mode: str
    wall_time: float
    result: Result | None = None
    members: list[Any] = field(default_factory=list)
    seeds: list[int] = field(default_factory=list)

    @property
    def frames_per_second(self) -> float:
        """Aggregate member-frames per second of wall time."""
        return self.n * self.scenario.n_frames / self.wall_time if self.wall_time > 0 else math.inf


def _process_member(args: tuple) -> Any:
    scenario, settings, reduce, signals = args
    result = run_scenario(scenario, settings, signals=signals, keep_records=False)
    return result if reduce is None else reduce(result)


def run_ensemble(
    scenario: Any,
    n: int,
    settings: Settings | None = None,
    *,
    mode: str = "vectorized",
    signals: Sequence[str] | None = ENSEMBLE_SIGNALS,
    reduce: Callable[[Result], Any] | None = None,
    processes: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> EnsembleResult:
    """N runs of a scenario for Monte Carlo work.

    ``mode="vectorized"``: one loop over (N, ...) arrays (docs/batch.md: the members differ in their random
    streams). ``mode="processes"``: single runs with seeds ``seed + i`` in ``processes`` worker processes
    (default: the CPU count), each returning ``reduce(result)`` (default: the Result without records).
    ``signals`` limits what is recorded (default :data:`ENSEMBLE_SIGNALS`: what the following and trip
    summaries read, about 80 signals, 0.5 GB for N = 256 and a 30 s run; None records every signal, about
    300: 1.8 GB)."""
    s = settings or Settings()
    sc = prepare_scenario(scenario, s)
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ConfigError("<settings>", "ensemble", n, "a number of members >= 1")
    t0 = time.perf_counter()
    if mode == "vectorized":
        sim = BatchSimulator(sc, s, ensemble=int(n), signals=signals, keep_records=False)
        result = sim.run(progress=progress)
        out = EnsembleResult(sc, int(n), mode, time.perf_counter() - t0, result=result, seeds=[sc.seed])
        if reduce is not None:
            out.members = [reduce(result.member(i)) for i in range(int(n))]
        return out
    if mode != "processes":
        raise ConfigError("<settings>", "mode", mode, "'vectorized' or 'processes'")
    seeds = [sc.seed + i for i in range(int(n))]
    jobs = [(sc, dataclasses.replace(s, seed=seed), reduce, signals) for seed in seeds]
    workers = processes or os.cpu_count() or 1
    members: list[Any] = []
    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        for i, r in enumerate(pool.map(_process_member, jobs)):
            members.append(r)
            if progress is not None:
                progress(i + 1, int(n))
    return EnsembleResult(sc, int(n), mode, time.perf_counter() - t0, members=members, seeds=seeds)


def copy_record(record: Any) -> Any:
    """A deep copy of a record (for taps that must not alter what a block keeps)."""
    return copy.deepcopy(record)
