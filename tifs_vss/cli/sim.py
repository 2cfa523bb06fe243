"""``tifs sim``: fly scenarios through the closed loop in one process, no ROS (:mod:`tifs_vss.core.sim.batch`).

For each scenario (the Figure 5.1 to 5.7 inputs of report Section V, and more) it prints the run, any safety
trip and the following-error summary over the engaged frames, and with ``-o/--out DIR`` writes the recorder's
bag format (:mod:`tifs_vss.io.bag`). Options, output and exit statuses: docs/batch.md.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from ..core.contract.config import ConfigError, exit_on_config_error
from ..core.contract.signals import VssStatus
from ..core.sim import batch, campaign, factory
from ..core.sim import scenario as scenario_mod
from ..io.bag.batch_run import jsonable, write_bag
from . import campaign_runner
from . import progress as progress_mod

HELP = "fly scenarios through the closed-loop batch simulator (no ROS); print following errors; write bags"

CAUSES = {v: k[len("CAUSE_") :].lower() for k, v in vars(VssStatus).items() if k.startswith("CAUSE_")}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scenario", nargs="+", default=[], metavar="NAME|FILE", help="scenarios (config/scenarios name or file)"
    )
    p.add_argument("--all", action="store_true", help="every scenario in config/scenarios")
    p.add_argument("--seed", type=int, help="seed of every random stream (default: the scenario's)")
    p.add_argument("--rate", type=float, metavar="HZ", help="frame rate [Hz] (default: the scenario's, 100 Hz)")
    p.add_argument("--duration", type=float, metavar="S", help="fly this many seconds (default: the scenario's)")
    p.add_argument("--model", metavar="NAME", help="model aircraft (config/models name) instead of the scenario's")
    p.add_argument("--gains", metavar="NAME|FILE", help="gain file (config/gains) instead of synthesized gains")
    p.add_argument("--turbulence", choices=("scenario", "on", "off"), default="scenario", help="natural turbulence")
    p.add_argument("--no-engage", action="store_true", help="fly disengaged (the safety pilot's controls)")
    p.add_argument("--ensemble", type=int, metavar="N", help="N vectorized members (Monte Carlo); no bag")
    dask = p.add_mutually_exclusive_group()
    dask.add_argument(
        "--workers",
        type=int,
        metavar="K",
        help="with --ensemble: the single runs of seeds seed..seed+N-1 on a Dask LocalCluster of K workers",
    )
    dask.add_argument(
        "--scheduler", metavar="ADDRESS", help="as --workers, on a running Dask scheduler (tcp://host:port)"
    )
    p.add_argument(
        "-o", "--out", metavar="DIR", help="write DIR/<scenario>/ as a rosbag2 MCAP bag (the recorder's format)"
    )
    p.add_argument("--bag", dest="out", help=argparse.SUPPRESS)  # the option's earlier name
    p.add_argument("--json", action="store_true", help="print JSON for machines")
    progress_mod.add_argument(p)


def settings_from_args(args: argparse.Namespace) -> batch.Settings:
    turbulence = {"scenario": None, "on": True, "off": False}[args.turbulence]
    return batch.Settings(
        frame_rate=args.rate,
        seed=args.seed,
        duration=args.duration,
        model=args.model,
        gains=args.gains,
        natural_turbulence=turbulence,
        engage=not args.no_engage,
    )


def run_report(result: batch.Result, bag_path: Path | None = None) -> dict[str, Any]:
    """The JSON report of one run."""
    sc = result.scenario
    trips = [
        {
            "frame": t.frame,
            "time_s": t.stamp,
            "cause": CAUSES.get(t.cause, str(t.cause)),
            "signal": t.signal,
            "value": t.value,
            "limit": t.limit,
            "message": t.message,
        }
        for t in result.trips
    ]
    out = {
        "scenario": sc.name,
        "description": sc.description,
        "model": sc.model,
        "condition": sc.condition,
        "seed": sc.seed,
        "frame_rate_hz": sc.frame_rate,
        "frames": result.n_frames,
        "duration_s": result.n_frames * result.dt,
        "gains": result.gains_name or "synthesized",
        "engage_frame_requested": sc.engage_frame,
        "engaged_frame": result.first_following_frame - 1 if result.first_following_frame > 0 else -1,
        "trips": trips,
        "following_errors": jsonable(result.following_summary()),
        "wall_time_s": result.wall_time,
        "frames_per_second": result.frames_per_second,
        "real_time_factor": result.real_time_factor,
        "warnings": result.warnings,
    }
    if bag_path is not None:
        out["bag"] = str(bag_path)
    return out


def ensemble_report(ens: batch.EnsembleResult) -> dict[str, Any]:
    r = ens.result
    assert r is not None
    trips = r.trip_summary()
    fs = r.following_summary()
    summary = {}
    for q, v in fs.items():
        if q.startswith("_"):
            continue
        summary[q] = {
            "unit": v["unit"],
            "rms_mean": _nan_stat(np.nanmean, v["rms"]),
            "rms_max": _nan_stat(np.nanmax, v["rms"]),
            "peak_max": _nan_stat(np.nanmax, v["peak"]),
            "model_peak_max": _nan_stat(np.nanmax, v["model_peak"]),
        }
    causes: dict[str, int] = {}
    for c in np.asarray(trips["cause"])[np.asarray(trips["tripped"], dtype=bool)]:
        causes[CAUSES.get(int(c), str(c))] = causes.get(CAUSES.get(int(c), str(c)), 0) + 1
    return {
        "scenario": ens.scenario.name,
        "members": ens.n,
        "seed": ens.scenario.seed,
        "frames": r.n_frames,
        "tripped": int(np.sum(trips["tripped"])),
        "trip_causes": causes,
        "following_errors": summary,
        "wall_time_s": ens.wall_time,
        "frames_per_second": r.n_frames / ens.wall_time,
        "member_frames_per_second": ens.frames_per_second,
        "real_time_factor_aggregate": ens.frames_per_second * r.dt,
    }


def _nan_stat(fn, x) -> float:
    a = np.asarray(x, dtype=float)
    return float(fn(a)) if np.any(np.isfinite(a)) else math.nan


def print_run(rep: dict[str, Any], out: TextIO) -> None:
    print(f"{rep['scenario']}: {rep['description']}", file=out)
    print(
        f"  model {rep['model']} at {rep['condition']}; {rep['frames']} frames at {rep['frame_rate_hz']:g} Hz "
        f"({rep['duration_s']:g} s), seed {rep['seed']}, gains {rep['gains']}",
        file=out,
    )
    eng = rep["engaged_frame"]
    print(f"  engage requested at frame {rep['engage_frame_requested']}; "
          + (f"engaged at frame {eng}" if eng >= 0 else "never engaged"), file=out)  # fmt: skip
    for t in rep["trips"]:
        print(f"  TRIP at frame {t['frame']} (t = {t['time_s']:.2f} s): {t['cause']}: {t['message']}", file=out)
    if not rep["trips"]:
        print("  no safety trip", file=out)
    fe = rep["following_errors"]
    n = fe.get("_frames", {}).get("following", 0)
    print(f"  following errors over {n} engaged frames (model minus TIFS, increments from engage):", file=out)
    print(f"    {'':6s} {'unit':6s} {'rms':>10s} {'peak':>10s} {'model peak':>11s}", file=out)
    for q, v in fe.items():
        if not q.startswith("_"):
            print(f"    {q:6s} {v['unit']:6s} {v['rms']:10.4f} {v['peak']:10.4f} {v['model_peak']:11.4f}", file=out)
    print(
        f"  speed: {rep['frames_per_second']:.0f} frames/s, {rep['real_time_factor']:.2f} x real time "
        f"({rep['wall_time_s']:.1f} s wall)",
        file=out,
    )
    for w in rep["warnings"]:
        print(f"  note: {w}", file=out)
    if "bag" in rep:
        print(f"  bag: {rep['bag']}", file=out)


def print_ensemble(rep: dict[str, Any], out: TextIO) -> None:
    print(
        f"{rep['scenario']}: ensemble of {rep['members']} members (seed {rep['seed']}), {rep['frames']} frames",
        file=out,
    )
    print(f"  tripped: {rep['tripped']} of {rep['members']} {rep['trip_causes'] or ''}".rstrip(), file=out)
    print(f"    {'':6s} {'unit':6s} {'rms mean':>10s} {'rms max':>10s} {'peak max':>10s} {'model peak':>11s}", file=out)
    for q, v in rep["following_errors"].items():
        print(
            f"    {q:6s} {v['unit']:6s} {v['rms_mean']:10.4f} {v['rms_max']:10.4f} {v['peak_max']:10.4f} "
            f"{v['model_peak_max']:11.4f}",
            file=out,
        )
    print(
        f"  speed: {rep['frames_per_second']:.1f} frames/s x {rep['members']} members = "
        f"{rep['member_frames_per_second']:.0f} member-frames/s ({rep['real_time_factor_aggregate']:.1f} x real time)",
        file=out,
    )


def run(args: argparse.Namespace) -> int:
    names = list(args.scenario) + (scenario_mod.names() if args.all else [])
    if not names:
        raise ConfigError("<command line>", "--scenario", None, "at least one scenario (or --all)")
    if args.ensemble is not None and args.ensemble < 1:
        raise ConfigError("<command line>", "--ensemble", args.ensemble, "a number of members >= 1")
    if args.ensemble is not None and args.out:
        raise ConfigError("<command line>", "-o/--out", args.out, "a single run (not with --ensemble): no bag")
    on_dask = args.workers is not None or args.scheduler is not None
    if on_dask:
        _check_dask_args(args)
    settings = settings_from_args(args)
    scenarios = [batch.prepare_scenario(n, settings) for n in names]  # every input checked before flying
    if settings.gains:
        factory.gain_file(settings.gains)
    reports, status = [], 0
    for sc in scenarios:
        with progress_mod.Progress(sc.name, sc.n_frames, unit="frame", show=args.progress) as bar:
            rep, tripped = _fly(sc, args, settings, bar.to if bar.shown else None)
        if not args.json:
            (print_ensemble if args.ensemble is not None else print_run)(rep, sys.stdout)
        status = 1 if tripped else status
        reports.append(rep)
    if args.json:
        print(json.dumps({"runs": reports, "status": status}, indent=1, default=jsonable, allow_nan=True))
    return status


def _fly(sc, args: argparse.Namespace, settings: batch.Settings, progress) -> tuple[dict[str, Any], bool]:
    """One scenario (or its ensemble) flown: (its report, whether it tripped or did not engage)."""
    if args.workers is not None or args.scheduler is not None:
        rep = campaign_ensemble(sc, args, settings)
        return rep, bool(rep["tripped"])
    if args.ensemble is not None:
        ens = batch.run_ensemble(sc, args.ensemble, settings, progress=progress)
        rep = ensemble_report(ens)
        return rep, bool(rep["tripped"])
    result = batch.run_scenario(sc, settings, progress=progress, keep_records=bool(args.out))
    bag_path = write_bag(result, Path(args.out) / sc.name) if args.out else None
    rep = run_report(result, bag_path)
    return rep, bool(rep["trips"] or (settings.engage and rep["engaged_frame"] < 0))


def _check_dask_args(args: argparse.Namespace) -> None:
    """--workers/--scheduler: only with --ensemble, and only with what a campaign task sets (one line, exit 2)."""
    opt = "--workers" if args.workers is not None else "--scheduler"
    if args.ensemble is None:
        raise ConfigError("<command line>", opt, args.workers or args.scheduler, "--ensemble N with it")
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise ConfigError("<command line>", "--workers", args.workers, "a number of workers in [1, 256]")
    if args.scheduler is not None:
        campaign_runner.check_scheduler(args.scheduler)
    for flag, given in (("--rate", args.rate is not None), ("--no-engage", args.no_engage)):
        if given:
            raise ConfigError("<command line>", flag, "given", f"no {flag} with {opt} (a campaign task's settings)")


def campaign_ensemble(sc, args: argparse.Namespace, settings: batch.Settings) -> dict[str, Any]:
    """The ensemble as the single runs of seeds seed..seed+N-1, flown by the campaign runner on Dask: the report
    of :func:`ensemble_report` from the rows (rms and peaks per member, trips and their causes)."""
    seeds = [sc.seed + i for i in range(args.ensemble)]
    workers = args.workers or 1
    per_task = max(1, math.ceil(len(seeds) / (4 * workers)))  # a few tasks a worker: balance, a lost one is small
    scenario = sc.file if sc.file and Path(sc.file).exists() else sc.name
    camp = campaign.seed_ensemble(
        str(scenario), seeds, members=per_task, duration=settings.duration, model=settings.model,
        gains=settings.gains, turbulence=args.turbulence,
    )  # fmt: skip
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    client, cluster = campaign_runner.connect(args.scheduler, workers)
    try:
        lost = campaign_runner.run_distributed(list(camp.tasks), rows.append, client)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    wall = time.perf_counter() - t0
    if lost or any("error" in r for r in rows):
        why = next((r["error"] for r in rows if "error" in r), f"{len(lost)} tasks lost by the cluster")
        raise ConfigError("<command line>", "--ensemble", args.ensemble, f"every member flown ({why})")
    return rows_report(sc, rows, wall)


def rows_report(sc, rows: list[dict[str, Any]], wall: float) -> dict[str, Any]:
    """:func:`ensemble_report`'s fields from campaign rows (one row per task, per-member lists or scalars)."""
    rows = sorted(rows, key=lambda r: r["seed"])

    def per_member(key: str) -> np.ndarray:
        return np.array([x for r in rows for x in np.atleast_1d(r[key])], dtype=float)

    summary = {}
    for _, q, unit, _ in batch.SUMMARY_QUANTITIES:
        rms, peak, mpeak = (per_member(f"{q}_{s}") for s in ("rms", "peak", "model_peak"))
        summary[q] = {
            "unit": unit,
            "rms_mean": _nan_stat(np.nanmean, rms),
            "rms_max": _nan_stat(np.nanmax, rms),
            "peak_max": _nan_stat(np.nanmax, peak),
            "model_peak_max": _nan_stat(np.nanmax, mpeak),
        }
    tripped = per_member("tripped").astype(bool)
    causes: dict[str, int] = {}
    for c in per_member("trip_cause")[tripped]:
        causes[CAUSES.get(int(c), str(c))] = causes.get(CAUSES.get(int(c), str(c)), 0) + 1
    n, frames = int(tripped.size), int(rows[0]["frames"])
    return {
        "scenario": sc.name,
        "members": n,
        "seed": sc.seed,
        "seeds": "single runs of seeds seed..seed+N-1 (tifs campaign runner, Dask)",
        "frames": frames,
        "tripped": int(np.sum(tripped)),
        "trip_causes": causes,
        "following_errors": summary,
        "wall_time_s": wall,
        "frames_per_second": frames / wall,
        "member_frames_per_second": n * frames / wall,
        "real_time_factor_aggregate": n * frames / wall * sc.dt,
    }


@exit_on_config_error
def main(argv: list[str] | None = None) -> int:
    """``python -m tifs_vss.cli.sim`` (the same as ``tifs sim``); a ConfigError exits with status 2."""
    parser = argparse.ArgumentParser(prog="tifs sim", description=HELP)
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
