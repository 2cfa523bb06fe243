"""Simulation in the loop: the planner's own batch scenarios, and the control-rate exceedances of Section 4.4.4
measured by a Monte Carlo ensemble beside Rice's. The batch simulator is imported inside the functions, to
keep it out of the start-up of a plan that does not fly it."""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..contract import signals
from ..contract.units import DEG, KT
from ..data.analysis import poisson_interval
from ..physics import trim
from ..sim import scenario as scenario_mod
from .inputs import FRAME_RATE, PlanInputs
from .operating_points import matched_trim, model_condition, trim_operating_point
from .results import PlanReport, PlanSection
from .rice import rice_section, shaped_flap_rate


def planned_scenario(
    inputs: PlanInputs,
    condition: trim.FlightCondition,
    *,
    name: str,
    duration: float,
    inputs_: Sequence[Any] = (),
    gust: Any = None,
    seed: int = 0,
    frame_rate: float = FRAME_RATE,
    engage_time: float = 1.0,
) -> Any:
    """A batch-simulator scenario for the plan's model and a condition of the planner's own (not a config file):
    the scenario schema names its model and condition files, so this subclass answers both from the plan."""

    @dataclass(frozen=True)
    class PlannedScenario(scenario_mod.Scenario):
        planned_condition: Any = None
        planned_model_file: str = ""

        def flight_condition(self):
            return self.planned_condition

        @property
        def model_file(self):
            return Path(self.planned_model_file)

    return PlannedScenario(
        name=name,
        description=f"tifs plan: {name}",
        source="tifs_vss/core/planner/simulation.py",
        model=inputs.model.name,
        condition=condition.name or "planned",
        duration=duration,
        frame_rate=frame_rate,
        seed=seed,
        engage_time=engage_time,
        gust=gust or scenario_mod.GustSettings(),
        inputs=tuple(inputs_),
        planned_condition=condition,
        planned_model_file=inputs.model.file,
    )


def one_to_one_condition(inputs: PlanInputs, ve: float | None = None) -> trim.FlightCondition:
    """The plan's condition at ``ve`` with the TIFS's alpha matched to the model's (the DLF solved, the SFS at
    zero): what the batch simulator trims the TIFS at before engaging (3.9)-(3.11)."""
    ve = inputs.equivalent_airspeed if ve is None else ve
    mt = trim.require_converged(trim.trim(inputs.model, model_condition(inputs, ve)))
    c = model_condition(inputs, ve).replace(
        alpha=mt.outputs["alpha"],
        configuration=dict(inputs.configuration),
        fixed={"side_force_surface": 0.0},
        name=f"one-to-one at {ve / KT:.1f} KEAS",
    )
    return c


_poisson_interval = poisson_interval


def monte_carlo_scenario(inputs: PlanInputs, *, seed: int, duration: float, settle: float = 2.0) -> tuple[Any, int]:
    """(the scenario of :func:`monte_carlo`, the first frame its exceedances count): engaged at 1 s in the
    one-to-one condition, the model in the plan's canned turbulence, ``settle`` [s] and then ``duration`` [s]."""
    engage = 1.0
    sc = planned_scenario(
        inputs,
        one_to_one_condition(inputs),
        name="plan_monte_carlo",
        duration=engage + settle + duration,
        gust=_canned_gust(inputs),
        seed=int(seed),
        engage_time=engage,
    )
    return sc, int(round((engage + settle) / sc.dt))


@dataclass
class MonteCarloFlight:
    """The signals :func:`monte_carlo` reduces, of some members, from the first counted frame: engaged
    (frames, members), each surface's rate and rate-saturated flag, the members that tripped (trip rows of
    :func:`_trip_rows`, member numbers of the whole ensemble), the TIFS trim DLF, the frame period [s], the
    frames flown and the flight's frames/s."""

    engaged: np.ndarray
    rate: dict[str, np.ndarray]
    saturated: dict[str, np.ndarray]
    trips: list[list[Any]]
    dlf_trim: float
    dt: float
    frames: int
    frames_per_second: float

    @classmethod
    def join(cls, parts: Sequence[MonteCarloFlight], frames_per_second: float) -> MonteCarloFlight:
        """The members of ``parts`` side by side, in order (one ensemble flown in pieces)."""
        first = parts[0]
        return cls(
            np.concatenate([p.engaged for p in parts], axis=1),
            {s: np.concatenate([p.rate[s] for p in parts], axis=1) for s in first.rate},
            {s: np.concatenate([p.saturated[s] for p in parts], axis=1) for s in first.saturated},
            [r for p in parts for r in p.trips],
            first.dlf_trim,
            first.dt,
            first.frames,
            frames_per_second,
        )


MC_SURFACES = ("direct_lift_flap", "side_force_surface")


def fly_monte_carlo(
    inputs: PlanInputs,
    *,
    seed: int,
    duration: float,
    ensemble: int | None = None,
    member_seeds: Sequence[int] | None = None,
    first_member: int = 0,
    settle: float = 2.0,
) -> MonteCarloFlight:
    """The closed loop of :func:`monte_carlo` flown as one vectorized ensemble: ``ensemble`` realizations of
    ``seed``, or one member for each of ``member_seeds`` (member i draws what the single run of its seed draws,
    so an ensemble of seeds flown in pieces is the same ensemble, seed for seed); ``first_member`` numbers the
    trip rows of a piece within the whole."""
    from ..sim import batch

    sc, k0 = monte_carlo_scenario(inputs, seed=seed, duration=duration, settle=settle)
    names = [f"servo.{s}.{f}" for s in MC_SURFACES for f in ("rate", "rate_saturated")]
    settings = batch.Settings(member_seeds=tuple(member_seeds)) if member_seeds else None
    n = len(member_seeds) if member_seeds else ensemble
    sim = batch.BatchSimulator(
        sc,
        settings,
        ensemble=n,
        signals=[*names, "vss.state", "vss.trip_latched", "vss.trip_frame", "vss.cause", "vss.value", "vss.limit"],
        keep_records=False,
    )
    res = sim.run()

    def members(x):
        x = np.asarray(x)[k0:]
        return x if x.ndim > 1 else x[:, None]

    trips = [[r[0] + first_member, *r[1:]] for r in _trip_rows(res, sim.blocks.safety, sc.dt)]
    return MonteCarloFlight(
        members(res.engaged).astype(bool),
        {s: members(res.signals[f"servo.{s}.rate"]) for s in MC_SURFACES},
        {s: members(res.signals[f"servo.{s}.rate_saturated"]) > 0.5 for s in MC_SURFACES},
        trips,
        float(sim.blocks.tifs_trim.controls["direct_lift_flap"]),
        sc.dt,
        res.n_frames,
        res.frames_per_second,
    )


Runner = Callable[[Callable[[Any], Any], Sequence[Any]], list[Any]]  # map(fn, items) in order: serial or a cluster
MC_PIECE = 8  # members per vectorized piece on a cluster: the same pieces (so the same numbers) on any cluster


def monte_carlo(
    inputs: PlanInputs,
    report: PlanReport | None = None,
    *,
    ensemble: int | None = None,
    duration: float | None = None,
    seed: int | None = None,
    settle: float = 2.0,
    progress: Callable[[str], None] | None = None,
    runner: Runner | None = None,
    piece: int = MC_PIECE,
) -> dict[str, Any]:
    """Section 4.4.4's exceedance rates measured: the closed loop flown by the batch simulator as one
    vectorized ensemble, the model in the canned turbulence of the plan (Dryden, sigma and L of
    config/planner.yaml; v and w; no output filter, as (4.35)), the TIFS in still air, velocity matched --
    the gust simulation of (4.36), (4.37). The DLF and SFS surface rates are counted against each level and
    shown beside Rice's prediction for the same levels (from the plan's ``rice`` section, or computed), and
    beside Rice's equation with the measured sigma and N_0 (is the measured process Gaussian?).

    With a ``runner`` (``tifs plan --workers``: a Dask cluster) the ensemble is the single runs of the seeds
    seed..seed+N-1, flown by ``runner`` in vectorized pieces of ``piece`` members; the members are independent
    (each draws and flies as the single run of its seed), and the pieces are cut the same on any cluster, so a
    serial runner gives the same numbers, seed for seed."""
    st = inputs.settings
    n = st.mc_ensemble if ensemble is None else int(ensemble)
    dur = st.mc_duration if duration is None else float(duration)
    seed = st.mc_seed if seed is None else int(seed)
    fly = functools.partial(fly_monte_carlo, inputs, seed=seed, duration=dur, settle=settle)
    if runner is None:
        if progress:
            progress(f"Monte Carlo: {n} runs x {dur:g} s in turbulence (one vectorized batch)")
        flight = fly(ensemble=n)
    else:
        seeds = [seed + i for i in range(n)]
        size = max(1, int(piece))
        starts = list(range(0, n, size))
        if progress:
            progress(
                f"Monte Carlo: {n} runs x {dur:g} s in turbulence (seeds {seed}..{seed + n - 1}, {len(starts)} pieces)"
            )
        t0 = time.perf_counter()
        parts = runner(lambda i: fly(member_seeds=seeds[i : i + size], first_member=i), starts)
        flight = MonteCarloFlight.join(parts, parts[0].frames / max(time.perf_counter() - t0, 1e-9))
    return _monte_carlo_section(inputs, report, flight, n, dur, None if runner is None else (seed, seed + n - 1))


def _monte_carlo_section(
    inputs: PlanInputs,
    report: PlanReport | None,
    flight: MonteCarloFlight,
    n: int,
    dur: float,
    seeds: tuple[int, int] | None,
) -> dict[str, Any]:
    """The ``monte_carlo`` extra of the plan from a flown ensemble: exceedances beside Rice's, trips, summary
    (``seeds``: the first and last seed of an ensemble of single runs; None: realizations of one seed)."""
    engaged = flight.engaged
    exposure = float(np.sum(engaged)) * flight.dt  # engaged time only: a tripped run counts until its trip
    if report is not None and "rice" in report.sections and not report["rice"].error:
        rice = report["rice"]
    else:
        rice = rice_section(inputs, trim_operating_point(matched_trim(inputs, inputs.equivalent_airspeed)[1]))
    rows, points, summary = _exceedances(inputs, flight, rice, exposure)
    trip_rows = flight.trips
    whole = int(np.sum(engaged.all(axis=0)))
    trip_text = ", ".join(f"{r[2]} ({r[1]}) at {r[5]:.1f} s" for r in trip_rows) or "none"
    runs = f"runs (seeds {seeds[0]}..{seeds[1]})" if seeds else "runs"
    return {
        "title": "Monte Carlo exceedance rates (batch simulator) beside Rice's equation (Section 4.4.4)",
        "ensemble": n,
        "member_seeds": list(seeds) if seeds else None,
        "duration_s": dur,
        "exposure_s": exposure,
        "members_engaged_throughout": whole,
        "members_tripped": len(trip_rows),
        "trips": trip_rows,
        "frames_per_second": flight.frames_per_second,
        "points": points,
        "summary": [
            *summary,
            f"{whole} of {n} {runs} engaged throughout; trips: {trip_text}; "
            f"{flight.frames_per_second:.0f} frames/s for the whole ensemble",
        ],
        "tables": _exceedance_tables(rows, trip_rows),
        "notes": [
            "The TIFS flies the model-following law of core/blocks/model_following.py with gains synthesized for the "
            "condition; Rice's (4.36)/(4.37) assume the DLF cancels the gust lift through its servo alone. The "
            "difference between the two columns is what the real law adds (feedback, the model's short-period "
            "response to the gust, the servo's load-dependent rate).",
            "Levels at or above a servo's rate limit cannot be exceeded by the surface itself: the encounters of "
            "its rate limit (rate_saturated onsets) are given in the summary.",
        ],
    }


def _exceedance_tables(rows: list, trip_rows: list) -> list[dict[str, Any]]:
    """The two tables of :func:`monte_carlo`: exceedances beside Rice's, and the runs that tripped."""
    return [
        {
            "caption": "Exceedances of |surface rate| per second: measured (counts, 95 % Poisson interval, over "
            "the engaged time), Rice from the (4.37) transfer function, Rice with the measured sigma and N_0",
            "columns": [
                "surface",
                "level [deg/s]",
                "count",
                "measured [1/s]",
                "low",
                "high",
                "Rice (4.37) [1/s]",
                "Rice, measured sigma, N_0 [1/s]",
                "Rice (4.37) through the (3.12) flap [1/s]",
            ],
            "rows": rows,
        },
        {
            "caption": "Runs that tripped (their exceedances count until the trip)",
            "columns": ["member", "cause", "signal", "value [SI]", "limit [SI]", "time [s]"],
            "rows": trip_rows,
        },
    ]


def _canned_gust(inputs: PlanInputs) -> Any:
    """The model's canned Dryden turbulence of :func:`monte_carlo` (v and w, no output filter, as (4.35))."""
    st = inputs.settings
    gust = scenario_mod.GustSettings(
        natural_turbulence=False,
        model_source="canned",
        turbulence={
            "canned": {
                "enabled": {"value": True},
                "model": {"value": "dryden"},
                "intensity": {"value": "given"},
                "sigma": {"value": st.gust_sigma, "unit": "m/s"},
                "scale_length": {"value": st.gust_scale_length, "unit": "m"},
                "wingspan": {"value": inputs.model.span, "unit": "m"},
                "components": {"value": ["v", "w"]},
                "output_filter": {"enabled": {"value": False}},
                "discrete_gusts": [],
            }
        },
    )
    return gust


def _exceedances(
    inputs: PlanInputs, flight: MonteCarloFlight, rice: PlanSection, exposure: float
) -> tuple[list, list, list]:
    """The DLF and SFS rate exceedances of :func:`monte_carlo` per level (the counted engaged frames), beside
    Rice's (4.37) and, for the DLF at its trim, Rice's through the (3.12) lift shape (:func:`shaped_flap_rate`)."""
    st = inputs.settings
    engaged = flight.engaged
    pair = engaged[1:] & engaged[:-1]
    dlf_trim = flight.dlf_trim
    rows, points, summary = [], [], []
    for surface, tag in (("direct_lift_flap", "dlf"), ("side_force_surface", "sfs")):
        rate, sat = flight.rate[surface], flight.saturated[surface]
        live = rate[engaged]
        sigma = float(np.sqrt(np.mean(live**2))) if live.size else math.nan
        zero_up = float(np.sum((rate[1:] > 0) & (rate[:-1] <= 0) & pair)) / exposure if exposure > 0 else math.nan
        n_sat = int(np.sum(sat[1:] & ~sat[:-1] & pair))
        p = inputs.servos.hydraulic[surface]
        fixed = {*st.rate_levels, float(p.rate_design_load), float(p.rate_no_load)}
        levels = sorted(fixed | ({0.5 * sigma, sigma, 2 * sigma, 3 * sigma} if math.isfinite(sigma) else set()))
        q = rice.data["cases"][0 if tag == "dlf" else 1]
        shaped = shaped_flap_rate(inputs, q, dlf_trim, levels) if tag == "dlf" else None
        for i, lv in enumerate(levels):
            above = np.abs(rate) > lv
            k = int(np.sum(above[1:] & ~above[:-1] & pair))
            r = k / exposure if exposure > 0 else math.nan
            lo, hi = _poisson_interval(k, exposure) if exposure > 0 else (math.nan, math.nan)
            rice_plan = 2 * q["n0"] * math.exp(-(lv**2) / (2 * q["sigma"] ** 2))
            rice_meas = 2 * zero_up * math.exp(-(lv**2) / (2 * sigma**2)) if sigma > 0 else math.nan
            rice_shaped = shaped["exceedance_rate"][i] if shaped else None  # the (3.12) shape is the flaps' alone
            rows.append([surface, lv / DEG, k, r, lo, hi, rice_plan, rice_meas, rice_shaped])
            if tag == "dlf":
                points.append(
                    {
                        "level_deg_s": lv / DEG,
                        "rate": r,
                        "low": lo,
                        "high": hi,
                        "count": k,
                        "rice": rice_plan,
                        "rice_shaped": rice_shaped,
                    }
                )
        summary.append(
            f"{surface}: measured sigma_rate {sigma / DEG:.3g} deg/s (Rice/plan {q['sigma'] / DEG:.3g}), "
            f"N_0 {zero_up:.3g}/s (plan {q['n0']:.3g}/s), rate-limit encounters {n_sat} in {exposure:.0f} s"
            + (f"; through the (3.12) flap: sigma_rate {shaped['sigma'] / DEG:.3g} deg/s" if shaped else "")
        )
    return rows, points, summary


def _trip_rows(res: Any, safety: Any, dt: float) -> list[list[Any]]:
    """The members of a batch result ``res`` that tripped: member, cause, check, value, limit, time [s]."""
    trips = res.trip_summary()
    tripped = np.atleast_1d(trips["tripped"])
    causes = {v: k[len("CAUSE_") :].lower() for k, v in vars(signals.VssStatus).items() if k.startswith("CAUSE_")}
    cols = [np.atleast_1d(trips[x]) for x in ("cause", "value", "limit", "trip_frame")]
    trip_rows = [
        [
            int(i),
            causes.get(int(cols[0][i]), str(cols[0][i])),
            safety.names[int(np.atleast_1d(safety.trip_index)[i])],
            float(cols[1][i]),
            float(cols[2][i]),
            int(cols[3][i]) * dt,
        ]
        for i in np.nonzero(tripped)[0]
    ]
    return trip_rows
