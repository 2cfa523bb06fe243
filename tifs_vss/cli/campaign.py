"""``tifs campaign FILE``: a Monte Carlo campaign of batch-simulator flights (:mod:`tifs_vss.core.sim.campaign`) on
``dask.distributed``, streamed to a store, resumable, summarized with its exceedance plots (report Section 4.4.4).

Examples, the store, resuming and the exit statuses: docs/batch.md, `tifs campaign`.

matplotlib is imported by the plot, to keep it out of every ``tifs`` command's start-up.
"""

from __future__ import annotations

import argparse
import html
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..core.contract import units
from ..core.contract.config import ConfigError, exit_on_config_error
from ..core.sim import campaign as campaign_mod
from . import campaign_runner as runner
from . import progress as progress_mod

HELP = "run a Monte Carlo campaign (a YAML grid of flights) on Dask; resumable store; exceedance report"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="campaign file (YAML grid: docs/batch.md, 'tifs campaign')")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://host:8786")
    where.add_argument("--serial", action="store_true", help="fly every task in this process, without Dask")
    p.add_argument("--workers", type=int, default=2, metavar="N", help="LocalCluster workers (default: %(default)s)")
    p.add_argument("-o", "--out", metavar="DIR", help="store and report directory (default: out/campaign/<name>)")
    p.add_argument("--check", action="store_true", help="check the file, print the number of tasks, fly nothing")
    p.add_argument("--no-report", action="store_true", help="do not write the summary report")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    progress_mod.add_argument(p)


@exit_on_config_error
def run(args: argparse.Namespace) -> int:
    if not 1 <= args.workers <= 256:
        raise ConfigError("<command line>", "--workers", args.workers, "a number of workers in [1, 256]")
    if args.scheduler:
        runner.check_scheduler(args.scheduler)
    camp = campaign_mod.load(args.file)
    if args.check:
        print(f"{camp.name}: {len(camp.tasks)} tasks ({camp.kind}), fingerprint {camp.fingerprint}")
        return 0
    out = Path(args.out or Path("out") / "campaign" / camp.name)
    store = runner.Store(out, camp)
    stored, keys = store.keys, [t.key for t in camp.tasks]
    todo = [t for t, k in zip(camp.tasks, keys, strict=True) if k not in stored]
    where = "serial" if args.serial else (args.scheduler or f"LocalCluster of {args.workers} workers")
    say = (lambda s: None) if args.json else (lambda s: print(s, file=sys.stderr, flush=True))
    done = len(camp.tasks) - len(todo)
    say(f"{camp.name}: {len(camp.tasks)} tasks, {done} in {store.path}; flying {len(todo)} ({where})")
    t0 = time.perf_counter()
    lost: list[Any] = []
    bar = progress_mod.Progress(camp.name, total=len(camp.tasks), unit="task", show=args.progress)
    bar.to(done)

    def on_row(row: dict[str, Any]) -> None:
        if store.append(row):
            bar.step(f"seed {row['seed']}")

    try:
        if args.serial:
            runner.run_serial(todo, on_row)
        elif todo:
            client, cluster = runner.connect(args.scheduler, args.workers)
            try:
                lost = runner.run_distributed(todo, on_row, client)
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    except KeyboardInterrupt:
        bar.close(complete=False)
        store.close()
        print(f"interrupted: {len(store.keys)} of {len(camp.tasks)} tasks in {store.path}; run again to resume")
        return 130
    bar.close(complete=not lost)
    store.close()
    wall = time.perf_counter() - t0
    ours = set(keys)
    rows = [r for r in store.rows() if r["key"] in ours]
    summary = summarize(camp, rows, flown=len(todo) - len(lost), wall=wall)
    if not args.no_report:
        write_report(camp, summary, out)
        say(f"report: {out / 'summary.html'} (data {out / 'summary.json'}, rows {store.path})")
    if args.json:
        json.dump(summary, sys.stdout, indent=1, allow_nan=False)
        print()
    else:
        print(summary_text(summary))
    if lost:
        print(f"{len(lost)} tasks lost by the cluster (not in the store): run again to fly them")
    return 1 if lost or summary["errors"] else 0


# ---------------------------------------------------------------------------------------------------------
# Summary
# ---------------------------------------------------------------------------------------------------------
def summarize(camp: campaign_mod.Campaign, rows: list[dict[str, Any]], *, flown: int, wall: float) -> dict[str, Any]:
    """Counts, trips per grid point, the following errors over seeds and the exceedances beside Rice's."""
    errors = [r for r in rows if "error" in r]
    good = [r for r in rows if "error" not in r]
    members = sum(r["members"] for r in good)
    tripped = sum(int(np.sum(r["tripped"])) for r in good)
    frames = sum(r["frames"] * r["members"] for r in good)
    out: dict[str, Any] = {
        "name": camp.name,
        "description": camp.description,
        "tasks": len(camp.tasks),
        "done": len(rows),
        "flown_now": flown,
        "wall_time_s": wall,
        "members": members,
        "tripped": tripped,
        "errors": [{"key": r["key"], "seed": r["seed"], "error": r["error"]} for r in errors],
        "points": _points(good),
        "member_frames": frames,
    }
    if camp.exceedance.signals:
        totals = campaign_mod.exceedance_totals(camp, good)
        rice = campaign_mod.rice_predictions(camp)
        for name, sig in totals["signals"].items():
            sig.update({k: v for k, v in rice.get(name, {}).items()})
        totals["unit"] = camp.exceedance.unit
        out["exceedances"] = totals
    return out


def _points(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per grid point (every axis but the seed): tasks, members tripped, and the rms errors' mean and worst."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["condition"], r["model"], r["gains"], r["failure"]), []).append(r)
    out = []
    for (c, m, g, f), rs in groups.items():
        entry: dict[str, Any] = {"condition": c, "model": m, "gains": g, "failure": f, "tasks": len(rs)}
        entry["tripped"] = sum(int(np.sum(r["tripped"])) for r in rs)
        for q in ("q", "theta", "alpha", "n_z", "p", "phi", "beta", "r"):
            v = np.array([x for r in rs for x in np.atleast_1d(r.get(f"{q}_rms")) if x is not None], dtype=float)
            entry[f"{q}_rms_mean"] = float(v.mean()) if v.size else None
            entry[f"{q}_rms_max"] = float(v.max()) if v.size else None
        out.append(entry)
    return out


def summary_text(s: dict[str, Any]) -> str:
    lines = [
        f"{s['name']}: {s['done']} of {s['tasks']} tasks in the store ({s['flown_now']} flown now, "
        f"{s['wall_time_s']:.1f} s), {s['members']} flights, {s['tripped']} tripped, {len(s['errors'])} failed"
    ]
    for p in s["points"]:
        lines.append(
            f"  {p['condition'] or '-'} / {p['model'] or '-'} / gains {p['gains']} / failure {p['failure']}: "
            f"{p['tasks']} tasks, {p['tripped']} tripped; rms q {_f(p['q_rms_mean'])} deg/s (worst "
            f"{_f(p['q_rms_max'])}), n_z {_f(p['n_z_rms_mean'])} g"
        )
    for e in s["errors"][:5]:
        lines.append(f"  failed: seed {e['seed']}: {e['error']}")
    exc = s.get("exceedances")
    if exc:
        unit = exc["unit"]
        f = units.to_si(1.0, unit)
        lines.append(f"exceedances over {exc['exposure']:.0f} s engaged ({exc['tasks']} tasks):")
        for name, sig in exc["signals"].items():
            plan = ""
            if "rice_sigma" in sig:
                plan = f" (Rice (4.37): {sig['rice_sigma'] / f:.4g} {unit}, {sig['rice_n0']:.4g}/s"
                plan += f"; through (3.12): {sig['shaped_sigma'] / f:.4g} {unit})" if "shaped_sigma" in sig else ")"
            lines.append(f"  {name}: measured sigma {sig['sigma'] / f:.4g} {unit}, N_0 {sig['n0']:.4g}/s{plan}")
            for i, lv in enumerate(sig["levels"]):
                extra = "".join(
                    f", {label} {sig[key][i]:.4g}/s"
                    for key, label in (("rice", "Rice (4.37)"), ("shaped", "Rice through (3.12)"))
                    if key in sig
                )
                lines.append(
                    f"    |x| > {lv['level'] / f:g} {unit}: {lv['count']} ({lv['rate']:.4g}/s [{lv['low']:.4g}, "
                    f"{lv['high']:.4g}]), Rice with measured sigma, N_0 {lv['rice']:.4g}/s{extra}"
                )
    return "\n".join(lines)


def _f(x: float | None) -> str:
    return "--" if x is None or not math.isfinite(x) else f"{x:.3g}"


# ---------------------------------------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------------------------------------
def exceedance_figure(s: dict[str, Any], path: Path) -> bool:
    """The exceedance rates per level: measured with the 95 % interval, Rice with the measured sigma and N_0,
    and the plan's Rice (4.37) and through (3.12) where the campaign is the planner's (Section 4.4.4)."""
    exc = s.get("exceedances")
    if not exc:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    unit, f = exc["unit"], units.to_si(1.0, exc["unit"])
    sigs = exc["signals"]
    fig, axes = plt.subplots(1, len(sigs), figsize=(6.0 * len(sigs), 4.2), squeeze=False)
    for ax, (name, sig) in zip(axes[0], sigs.items(), strict=False):
        lv = np.array([x["level"] for x in sig["levels"]]) / f
        rate = np.array([x["rate"] for x in sig["levels"]])
        lo = np.array([x["low"] for x in sig["levels"]])
        hi = np.array([x["high"] for x in sig["levels"]])
        seen = rate > 0
        ax.errorbar(
            lv[seen], rate[seen], yerr=[(rate - lo)[seen], (hi - rate)[seen]], fmt="o", capsize=3,
            label="measured (95 % interval)",
        )  # fmt: skip
        if not seen.all():
            ax.plot(lv[~seen], hi[~seen], "v", color="C0", label="none counted: 95 % upper bound")
        ax.plot(lv, [x["rice"] for x in sig["levels"]], "--", label="Rice, measured sigma and N_0")
        if "rice" in sig:
            ax.plot(lv, sig["rice"], "-", label="Rice (4.37)")
        if "shaped" in sig:
            ax.plot(lv, sig["shaped"], "-.", label="Rice through the (3.12) flap")
        ax.set_yscale("log")
        top = 3.0 * max([*hi, *rate, 1e-300])
        ax.set_ylim(0.1 / exc["exposure"] if exc["exposure"] > 0 else None, top)  # from a tenth of one count
        ax.set_xlabel(f"level of |{name}| [{unit}]")
        ax.set_ylabel("exceedances per second [1/s]")
        ax.set_title(f"{name} ({exc['exposure']:.0f} s engaged)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def write_report(camp: campaign_mod.Campaign, s: dict[str, Any], out: Path) -> None:
    """``summary.json``, ``exceedances.png`` and ``summary.html`` in ``out``."""
    (out / "summary.json").write_text(json.dumps(s, indent=1, allow_nan=False) + "\n")
    fig = exceedance_figure(s, out / "exceedances.png")
    body = [f"<h1>Campaign {html.escape(s['name'])}</h1>", f"<p>{html.escape(s['description'])}</p>"]
    body.append(f"<pre>{html.escape(summary_text(s))}</pre>")
    if fig:
        body.append('<img src="exceedances.png" alt="exceedance rates per level">')
    body.append(f"<p>Campaign file {html.escape(camp.file)}; rows in {runner.STORE} (one JSON object a line).</p>")
    page = "<!doctype html><html><head><meta charset='utf-8'><title>{}</title></head><body>{}</body></html>\n"
    (out / "summary.html").write_text(page.format(html.escape(s["name"]), "\n".join(body)))
