"""Monte Carlo campaigns: a YAML grid of batch-simulator flights, checked once, expanded into tasks, each task
flown by :func:`run_task` into one row of scalars (the following errors, the trip, the exceedance counts of
Section 4.4.4).

A task is a pure function of its parameters, keyed by their hash; the runner (``tifs_vss.cli.campaign``)
schedules and stores. The file format and design notes: docs/batch.md.

The planner is imported late, by the plan_monte_carlo functions, for the start-up of a worker that flies scenarios.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..blocks import servo
from ..contract import patch_panel, units
from ..contract.config import ConfigError, Section, config_dir, resolve
from ..data.analysis import poisson_interval
from . import batch, factory
from . import scenario as scenario_mod

KINDS = ("scenario", "plan_monte_carlo")
TURBULENCE = ("scenario", "on", "off")
FAILURES = {
    "stuck": servo.FAILURE_STUCK,
    "hardover": servo.FAILURE_HARDOVER,
    "float": servo.FAILURE_FLOAT,
    "hydraulics": servo.FAILURE_HYDRAULICS,
    "slow": servo.FAILURE_SLOW,
}
SYNTHESIZED = "synthesized"
# the signals every task records: the following summary and the trip
_BASE_SIGNALS = ("err", "model_tcg", "vss")
# the settle time of a planned Monte Carlo flight before its exceedances count (planner.monte_carlo's default)
PLAN_SETTLE = 2.0  # [s]
MAX_TASKS = 1_000_000


@dataclass(frozen=True)
class ServoFailure:
    """A servo failure injected before frame ``round(at / dt)``: ``failure`` one of :data:`FAILURES`."""

    channel: str
    failure: str
    direction: float = 1.0
    at: float = 0.0  # [s]

    @property
    def label(self) -> str:
        sign = "+" if self.direction >= 0 else "-"
        return f"{self.channel}:{self.failure}{sign if self.failure == 'hardover' else ''}@{self.at:g}s"


@dataclass(frozen=True)
class Exceedance:
    """What a task counts: onsets of |signal| > level [SI of the signal] over the engaged frames from ``after``."""

    signals: tuple[str, ...] = ()
    levels: tuple[float, ...] = ()
    unit: str = "1"  # the unit the file gave the levels in (for display)
    after: float = 0.0  # [s]


@dataclass(frozen=True)
class Task:
    """One flight of a campaign (docs/batch.md). Only its parameters; ``key`` identifies it in a store."""

    index: int
    kind: str
    scenario: str
    seeds: tuple[int, ...]  # one single run, or a vectorized ensemble whose member i flies seeds[i]
    condition: str | None = None
    model: str | None = None
    gains: str = SYNTHESIZED
    duration: float | None = None  # [s]
    turbulence: str = "scenario"
    failure: ServoFailure | None = None
    exceedance: Exceedance = field(default_factory=Exceedance)
    plan: tuple[str, str, str] | None = None  # (model file, condition file, settings file) of kind plan_monte_carlo

    def parameters(self) -> dict[str, Any]:
        """Every parameter but the index, as JSON types."""
        d = dataclasses.asdict(self)
        d.pop("index")
        return d

    @property
    def key(self) -> str:
        blob = json.dumps(self.parameters(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()[:20]

    @property
    def seed(self) -> int:
        return self.seeds[0]

    @property
    def members(self) -> int:
        return len(self.seeds)

    def point(self) -> dict[str, Any]:
        """The grid point, for a row: what varies between tasks."""
        return {
            "condition": self.condition,
            "model": self.model,
            "gains": self.gains,
            "seed": self.seed,
            "seeds": list(self.seeds),
            "failure": self.failure.label if self.failure else "none",
        }


@dataclass(frozen=True)
class Campaign:
    """A checked campaign file: its tasks, in grid order."""

    name: str
    description: str
    file: str
    kind: str
    tasks: tuple[Task, ...]
    exceedance: Exceedance
    plan: tuple[str, str, str] | None = None

    @property
    def fingerprint(self) -> str:
        """A hash of every task's key: two files with the same tasks have the same fingerprint."""
        return hashlib.sha256("".join(t.key for t in self.tasks).encode()).hexdigest()[:20]


# ---------------------------------------------------------------------------------------------------------
# Loading and checking
# ---------------------------------------------------------------------------------------------------------
def _names(sec: Section, name: str, folder: str, default: list[Any]) -> list[Any]:
    raw = sec.raw(name, required=False, default=None)
    if raw is None:
        return default
    if not isinstance(raw, list) or not raw or not all(isinstance(x, str) for x in raw):
        raise sec.error(name, raw, f"a non-empty list of config/{folder} names")
    if len(set(raw)) != len(raw):
        raise sec.error(name, raw, "names given once each")
    for x in raw:
        if folder == "gains" and x == SYNTHESIZED:
            continue
        if not (config_dir() / folder / f"{x}.yaml").exists():
            known = sorted(p.stem for p in (config_dir() / folder).glob("*.yaml"))
            extra = [SYNTHESIZED] if folder == "gains" else []
            raise sec.error(name, x, f"one of {extra + known}")
    return list(raw)


def _seeds(sec: Section) -> list[int]:
    raw = sec.raw("seeds")
    if isinstance(raw, dict):
        s = Section(raw, sec.file, sec.key("seeds"))
        first, count = s.integer("first", bounds=(0, 2**62)), s.integer("count", bounds=(1, MAX_TASKS))
        s.finish()
        return list(range(first, first + count))
    ok = isinstance(raw, list) and raw and all(isinstance(x, int) and not isinstance(x, bool) for x in raw)
    if not ok or not all(0 <= x < 2**62 for x in raw) or len(set(raw)) != len(raw):
        raise sec.error("seeds", raw, "{first: N, count: M} or a list of distinct integers in [0, 2^62)")
    return list(raw)


def _failures(sec: Section) -> list[ServoFailure | None]:
    raw = sec.raw("servo_failures", required=False, default=None)
    if raw is None:
        return [None]
    if not isinstance(raw, list) or not raw:
        raise sec.error("servo_failures", raw, "a non-empty list of 'none' or {channel, failure, at}")
    out: list[ServoFailure | None] = []
    for i, item in enumerate(raw):
        if item == "none":
            out.append(None)
            continue
        s = Section(item, sec.file, sec.key(f"servo_failures[{i}]"))
        channel = s.choice("channel", servo.CHANNELS)
        failure = s.choice("failure", tuple(FAILURES))
        direction = s.number("direction", default=1.0)
        if direction not in (1.0, -1.0):
            raise s.error("direction", direction, "+1 or -1")
        at = s.si("at", "time", bounds=(0.0, 86400.0), bounds_unit="s")
        s.finish()
        out.append(ServoFailure(channel, failure, direction, at))
    if len(set(out)) != len(out):
        raise sec.error("servo_failures", raw, "each failure given once")
    return out


def _exceedance(sec: Section) -> Exceedance:
    if not sec.has("exceedances"):
        return Exceedance()
    s = sec.section("exceedances")
    names = s.raw("signals")
    panel = patch_panel.default()
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise s.error("signals", names, "a non-empty list of patch-panel signal names")
    dims = set()
    for n in names:
        if n not in panel.signals:
            raise s.error("signals", n, "a patch-panel signal (tifs patch-panel lists them)")
        dims.add(units.dimension(panel.signals[n].unit or "1"))
    if len(dims) != 1:
        raise s.error("signals", names, "signals of one dimension (one unit for the levels)")
    levels = s.array("levels", dims.pop())
    raw = s.raw("levels")
    if not levels or any(v <= 0 for v in levels) or sorted(set(levels)) != levels:
        raise s.error("levels", raw["value"], "positive levels, increasing")
    unit = raw.get("unit", "1")
    after = s.si("after", "time", default=0.0, default_unit="s", bounds=(0.0, 86400.0), bounds_unit="s")
    return Exceedance(tuple(names), tuple(levels), str(unit), after)


def _flight(sec: Section) -> dict[str, Any]:
    f = sec.section("flight")
    kind = f.choice("kind", KINDS, default="scenario")
    out: dict[str, Any] = {"kind": kind}
    has = f.has("duration")
    out["duration"] = f.si("duration", "time", bounds=(0.01, 86400.0), bounds_unit="s") if has else None
    out["members"] = f.integer("members", default=1, bounds=(1, 4096))
    if kind == "scenario":
        name = f.text("scenario")
        try:
            scenario_mod.load(name)
        except ConfigError as exc:
            raise f.error("scenario", name, f"a scenario that loads ({exc})") from None
        out["scenario"] = name
        raw = f.raw("turbulence", required=False, default="scenario")
        raw = {True: "on", False: "off"}.get(raw, raw) if isinstance(raw, bool) else raw  # YAML 1.1 reads on/off
        if raw not in TURBULENCE:
            raise f.error("turbulence", raw, f"one of {list(TURBULENCE)}")
        out["turbulence"] = raw
        out["plan"] = None
    else:
        files = []
        for key, default in (("model", None), ("condition", None), ("settings", "planner.yaml")):
            name = f.text(key, default=default)
            if not resolve(name).exists():
                raise f.error(key, name, "a file (a path, or relative to config/)")
            files.append(name)
        out["scenario"], out["turbulence"], out["plan"] = "plan_monte_carlo", "scenario", tuple(files)
    return out


def load(path: str | Path) -> Campaign:
    """Read and check a campaign file; ConfigError (one line, exit 2) on the first bad value."""
    p = resolve(path)
    if not p.is_file():
        raise ConfigError(str(path), "<file>", str(path), "a campaign file (a path, or relative to config/)")
    sec = Section.open(p)
    name = sec.text("name")
    description = sec.text("description", default="")
    sec.skip("source", "notes")
    fl = _flight(sec)
    g = sec.section("grid")
    scenario_kind = fl["kind"] == "scenario"
    for axis in ("conditions", "models", "gains", "servo_failures"):
        if not scenario_kind and g.has(axis):
            raise g.error(axis, g.raw(axis), "no such axis for a plan_monte_carlo campaign (seeds only)")
    conditions = _names(g, "conditions", "conditions", [None])
    models = _names(g, "models", "models", [None])
    gains = _names(g, "gains", "gains", [SYNTHESIZED])
    seeds = _seeds(g)
    failures = _failures(g) if scenario_kind else [None]
    exc = _exceedance(sec)
    if not scenario_kind and not exc.signals:
        raise sec.error("exceedances", None, "the signals and levels a plan_monte_carlo campaign counts")
    sec.finish()
    n = len(conditions) * len(models) * len(gains) * math.ceil(len(seeds) / fl["members"]) * len(failures)
    if n > MAX_TASKS:
        raise g.error("seeds", f"{n} tasks", f"at most {MAX_TASKS} tasks")
    tasks = []
    k = fl["members"]
    chunks = [tuple(seeds[i : i + k]) for i in range(0, len(seeds), k)]
    for i, (c, m, gn, fail, chunk) in enumerate(itertools.product(conditions, models, gains, failures, chunks)):
        common = {key: fl[key] for key in ("kind", "scenario", "duration", "turbulence", "plan")}
        tasks.append(Task(i, seeds=chunk, condition=c, model=m, gains=gn, failure=fail, exceedance=exc, **common))
    keys = {t.key for t in tasks}
    if len(keys) != len(tasks):
        raise g.error("seeds", "<duplicate tasks>", "grid points that differ")
    return Campaign(name, description, str(p), fl["kind"], tuple(tasks), exc, fl["plan"])


def seed_ensemble(
    scenario: str,
    seeds: list[int],
    *,
    members: int = 1,
    duration: float | None = None,
    model: str | None = None,
    gains: str | None = None,
    turbulence: str = "scenario",
) -> Campaign:
    """A campaign of one scenario over ``seeds`` (``tifs sim --ensemble N --workers``): tasks of ``members``
    consecutive seeds, each seed flying its single run."""
    chunks = [tuple(seeds[i : i + members]) for i in range(0, len(seeds), members)]
    common = {"kind": "scenario", "scenario": scenario, "duration": duration, "turbulence": turbulence}
    tasks = tuple(
        Task(i, seeds=c, model=model, gains=gains or SYNTHESIZED, plan=None, **common) for i, c in enumerate(chunks)
    )
    return Campaign(f"ensemble_{Path(scenario).stem}", "", "<tifs sim --ensemble>", "scenario", tasks, Exceedance())


# ---------------------------------------------------------------------------------------------------------
# Flying a task
# ---------------------------------------------------------------------------------------------------------
def _scenario_flight(task: Task) -> tuple[Any, int]:
    """(a batch simulator ready to fly, the first frame the exceedances count) of a kind-scenario task."""
    sc = scenario_mod.load(task.scenario)
    if task.condition:
        sc = dataclasses.replace(sc, condition=task.condition)
    settings = batch.Settings(
        seed=task.seed,
        member_seeds=task.seeds if task.members > 1 else None,
        duration=task.duration,
        model=task.model,
        gains=None if task.gains == SYNTHESIZED else task.gains,
        natural_turbulence={"scenario": None, "on": True, "off": False}[task.turbulence],
    )
    return _simulator(task, sc, settings), round(task.exceedance.after * sc.frame_rate)


@functools.cache
def _plan_inputs(plan: tuple[str, str, str]) -> Any:
    """The plan's inputs, loaded once per process (the files are the same for every task of a campaign)."""
    from .. import planner

    model, condition, settings = plan
    return planner.PlanInputs.load(model, condition, settings=settings)


def _plan_flight(task: Task) -> tuple[Any, int]:
    """The planner's Monte Carlo flight (``planner.monte_carlo_scenario``) of a kind-plan_monte_carlo task."""
    from .. import planner

    inputs = _plan_inputs(task.plan)
    duration = task.duration if task.duration is not None else inputs.settings.mc_duration
    sc, k0 = planner.monte_carlo_scenario(inputs, seed=task.seed, duration=duration, settle=PLAN_SETTLE)
    k0 = max(k0, round(task.exceedance.after * sc.frame_rate))
    settings = batch.Settings(member_seeds=task.seeds if task.members > 1 else None)
    return _simulator(task, sc, settings), k0


# (gain set, synthesis) per condition, model and gains of the tasks this process flew: the synthesis (2 s)
# depends on no seed, so it is done once per grid point and process; the same numbers as done per task
_GAINS: dict[tuple, tuple] = {}


def _gains(task: Task, sc: Any, settings: Any) -> tuple:
    s = settings or factory.Settings()
    key = (task.kind, task.plan, sc.condition, task.model or sc.model, s.gains, s.equations, s.tifs_config)
    if key not in _GAINS:
        _GAINS[key] = factory.build_gains(factory.prepare_scenario(sc, s), s)
    return _GAINS[key]


def _simulator(task: Task, sc: Any, settings: Any) -> Any:
    names = [*batch.signal_names(_BASE_SIGNALS), *task.exceedance.signals]
    members = None if task.members == 1 else task.members
    gains = _gains(task, sc, settings)
    sim = batch.BatchSimulator(sc, settings, ensemble=members, signals=names, keep_records=False, gains=gains)
    f = task.failure
    if f is not None:
        code = FAILURES[f.failure]
        sim.at(round(f.at / sim.dt), lambda s: s.blocks.servos.set_failure(f.channel, code, direction=f.direction))
    return sim


def run_task(task: Task) -> dict[str, Any]:
    """Fly ``task``; its row: the key, the grid point, the trip, the following summary and the exceedance
    counts (for an ensemble task, the counts and the exposure summed over its members, the rest per member)."""
    sim, k0 = (_scenario_flight if task.kind == "scenario" else _plan_flight)(task)
    res = sim.run()
    trips = res.trip_summary()
    following = res.following_summary()
    row: dict[str, Any] = {"key": task.key, "index": task.index, **task.point(), "members": task.members}
    row["frames"] = res.n_frames
    row["engaged_frames"] = _json(np.sum(res.engaged, axis=0))
    row.update({k if k in ("tripped", "trip_frame") else f"trip_{k}": _json(v) for k, v in trips.items()})
    for q, stats in following.items():
        if not q.startswith("_"):
            row.update({f"{q}_{s}": _json(stats[s]) for s in ("rms", "peak", "model_peak")})
    if task.exceedance.signals:
        row["exceedances"] = exceedance_counts(res, task.exceedance, k0)
    return row


def exceedance_counts(res: Any, exc: Exceedance, k0: int) -> dict[str, Any]:
    """Per signal: onsets of |x| > each level over pairs of engaged frames from ``k0`` (a tripped member counts
    until its trip), the exposure [s], the sum of x^2 and the zero up-crossings (for sigma and N_0), summed
    over an ensemble's members -- the counts of ``planner.monte_carlo``."""
    engaged = np.asarray(res.engaged)[k0:]
    engaged = engaged if engaged.ndim > 1 else engaged[:, None]
    pair = engaged[1:] & engaged[:-1]
    out: dict[str, Any] = {"exposure": float(np.sum(engaged)) * res.dt, "frames": int(np.sum(engaged))}
    for name in exc.signals:
        x = np.asarray(res.signals[name])[k0:]
        x = x if x.ndim > 1 else x[:, None]
        counts = []
        for lv in exc.levels:
            above = np.abs(x) > lv
            counts.append(int(np.sum(above[1:] & ~above[:-1] & pair)))
        out[name] = {
            "counts": counts,
            "sum_squares": float(np.sum(np.where(engaged, x, 0.0) ** 2)),
            "zero_up": int(np.sum((x[1:] > 0) & (x[:-1] <= 0) & pair)),
        }
    return out


def _json(x: Any) -> Any:
    """A JSON value of a scalar or an array (NaN as None: the store is strict JSON)."""
    a = np.asarray(x)
    if a.ndim:
        return [_json(v) for v in a]
    v = a.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


# ---------------------------------------------------------------------------------------------------------
# Summing the rows
# ---------------------------------------------------------------------------------------------------------
def exceedance_totals(campaign: Campaign, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The exceedance counts of every row summed: per signal, the measured rate of each level with its exact
    95 % Poisson interval, the rms, N_0, and Rice's (4.28) with the measured sigma and N_0."""
    exc = campaign.exceedance
    done = [r for r in rows if "exceedances" in r]
    exposure = sum(r["exceedances"]["exposure"] for r in done)
    frames = sum(r["exceedances"]["frames"] for r in done)
    out: dict[str, Any] = {"exposure": exposure, "tasks": len(done), "signals": {}}
    for name in exc.signals:
        counts = np.sum([r["exceedances"][name]["counts"] for r in done], axis=0) if done else np.zeros(0)
        ss = sum(r["exceedances"][name]["sum_squares"] for r in done)
        zu = sum(r["exceedances"][name]["zero_up"] for r in done)
        sigma = math.sqrt(ss / frames) if frames else math.nan
        n0 = zu / exposure if exposure > 0 else math.nan
        levels = []
        for lv, k in zip(exc.levels, counts, strict=False):
            lo, hi = poisson_interval(int(k), exposure) if exposure > 0 else (math.nan, math.nan)
            rice = 2 * n0 * math.exp(-(lv**2) / (2 * sigma**2)) if sigma > 0 else math.nan
            levels.append({"level": lv, "count": int(k), "rate": k / exposure, "low": lo, "high": hi, "rice": rice})
        out["signals"][name] = {"sigma": sigma, "n0": n0, "levels": levels}
    return out


def rice_predictions(campaign: Campaign) -> dict[str, dict[str, Any]]:
    """The plan's analytic rates beside a plan_monte_carlo campaign's counts: Rice's (4.28) from the (4.37)
    transfer function and, for the DLF, Rice's integral through the (3.12) flap (``planner.shaped_flap_rate``)."""
    if campaign.plan is None:
        return {}
    from .. import planner

    model, condition, settings = campaign.plan
    inputs = planner.PlanInputs.load(model, condition, settings=settings)
    op = planner.trim_operating_point(planner.matched_trim(inputs, inputs.equivalent_airspeed)[1])
    rice = planner.rice_section(inputs, op)
    sc, _ = planner.monte_carlo_scenario(inputs, seed=0, duration=1.0, settle=PLAN_SETTLE)
    dlf_trim = float(factory.trim_tifs(sc, factory.Settings(), inputs.tifs).controls["direct_lift_flap"])
    out = {}
    levels = np.asarray(campaign.exceedance.levels)
    for name in campaign.exceedance.signals:
        surface = name.split(".")[1]
        cases = {c["surface"]: c for c in rice.data["cases"][:2]}
        if surface not in cases:
            continue
        c = cases[surface]
        rates = 2 * c["n0"] * np.exp(-(levels**2) / (2 * c["sigma"] ** 2))
        entry = {"rice_sigma": c["sigma"], "rice_n0": c["n0"], "rice": rates.tolist()}
        if surface == "direct_lift_flap":
            shaped = planner.shaped_flap_rate(inputs, c, dlf_trim, levels)
            entry.update(shaped_sigma=shaped["sigma"], shaped=shaped["exceedance_rate"])
        out[name] = entry
    return out
