"""The fault-injection campaign: every node and fault, trials cycled through one graph (reliability_graph.py),
the results kept after every trial, summarized as the table of docs/reliability.md.

Usable outside pytest: ``python test/reliability_harness.py --trials 2 --nodes gust_estimator --faults stop``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from reliability_bounds import ENGAGE_FRAME, FAULTS, FLOOD, NODES, Trial, problems
from reliability_graph import FaultGraph

HERE = Path(__file__).resolve().parent


def plan(trials: int, nodes=NODES, faults=FAULTS, done: list[Trial] = ()) -> list[tuple[int, str, str]]:
    """The (round, node, fault) still to fly for ``trials`` flown trials of every node and fault, round by round
    (every pair gets its n-th trial before any gets its n+1-th). A trial the harness could not fly (``harness
    error``) is flown again."""
    flown: dict[tuple[str, str], int] = {}
    for t in done:
        if not any(n.startswith("harness error") for n in t.notes):
            flown[(t.node, t.fault)] = flown.get((t.node, t.fault), 0) + 1
    return [
        (i, node, fault)
        for i in range(trials)
        for node in nodes
        for fault in faults
        if flown.get((node, fault), 0) <= i
    ]


def campaign(
    env: dict[str, str],
    out_dir: Path,
    trials: int,
    nodes=NODES,
    faults=FAULTS,
    seed: int = 11,
    progress=None,
    resume: bool = False,
) -> list[Trial]:
    """``trials`` trials of every node and fault on one graph; results also written to out_dir/faults.json, after
    every trial. ``resume``: the trials already in that file are kept and only the missing ones flown (a new
    seed per resumption: the file's length, so the fault frames differ from those already flown)."""
    import numpy as np

    results: list[Trial] = []
    file = Path(out_dir) / "faults.json"
    if resume and file.exists():
        results = [Trial(**t) for t in json.loads(file.read_text())]
    todo = plan(trials, nodes, faults, results)
    rng = np.random.default_rng([seed, len(results)] if results else seed)
    g: FaultGraph | None = None
    graphs = len(list(Path(out_dir).glob("graph*"))) if resume else 0
    commit = _commit()
    try:
        for i, node, fault in todo:
            if g is None:  # (again, after a harness error: a new graph, as the rig would start it)
                graphs += 1
                g = FaultGraph(env, Path(out_dir) / f"graph{graphs}")
                g.up()
                if "flood" in faults or "clock_step" in faults:
                    g.reference_flight(ENGAGE_FRAME + 100 + int(FLOOD * 100) + 200)
            start = time.monotonic()
            try:
                t = g.trial(node, fault, rng)
            except RuntimeError as exc:  # the harness could not fly the trial: recorded, graph renewed
                t = Trial(node, fault, notes=[f"harness error: {exc}"])
                g.down()
                g = None
            t.wall_s = time.monotonic() - start
            t.commit = commit
            results.append(t)
            if progress:
                progress(i, t)
            file.parent.mkdir(parents=True, exist_ok=True)
            tmp = file.with_suffix(".json.tmp")  # never a half-written file: a campaign takes hours
            tmp.write_text(json.dumps([asdict(r) for r in results], indent=1))
            os.replace(tmp, file)
    finally:
        if g is not None:
            g.down()
    return results


def _commit() -> str:
    root = HERE.parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True)  # fmt: skip
    except OSError:
        return ""
    return head.stdout.strip() + ("+" if dirty.stdout.strip() else "")


def _cause(message: str) -> str:
    """The trip's kind from its status message: 'TRIP frame 52: cmd stale: 3 frames old' -> 'cmd stale'."""
    parts = [p.strip() for p in message.split(":")]
    if parts[0].startswith("TRIP frame") and len(parts) > 1:
        return parts[1]
    return parts[0]


def summarize(results: list[Trial]) -> list[dict[str, Any]]:
    """Per node and fault: trials, disengages, fault-to-disengage (median, max) against the bound, trips, and the
    trials whose VSS re-engaged without reset (must be 0) or could not be reset and engaged again."""
    import numpy as np

    rows = []
    keys = sorted({(t.node, t.fault) for t in results}, key=lambda k: (NODES.index(k[0]), FAULTS.index(k[1])))
    for node, fault in keys:
        every = [t for t in results if (t.node, t.fault) == (node, fault)]
        ts = [t for t in every if not any(n.startswith("harness error") for n in t.notes)]
        if not ts:
            continue
        d = np.array([t.disengage_s for t in ts if math.isfinite(t.disengage_s)])
        causes = sorted({_cause(t.message) for t in ts if t.tripped})
        rows.append(
            {
                "node": node,
                "fault": fault,
                "trials": len(ts),
                "disengaged": int(d.size),
                "tripped": sum(t.tripped for t in ts),
                "median_s": float(np.median(d)) if d.size else math.nan,
                "max_s": float(d.max()) if d.size else math.nan,
                "bound_s": ts[0].bound_s,
                "within_bound": int(np.sum(d <= ts[0].bound_s)) if d.size else 0,
                "reengaged_without_reset": sum(t.reengaged_without_reset for t in ts),
                "reset_and_engage": sum(t.reset_and_engage for t in ts),
                "unaffected": sum(t.flight_unaffected is True for t in ts),
                "changed": sum(t.flight_unaffected is False for t in ts),
                "attempts": sum(t.attempts for t in ts),
                "reflown": sum(len(t.reflown) for t in ts),
                "harness_errors": len(every) - len(ts),
                "kept_every_promise": sum(not problems(t) for t in ts),
                "causes": causes,
            }
        )
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """The summary as the table of docs/reliability.md."""
    out = [
        "| node | fault | trials | disengaged | median [s] | max [s] | bound [s] | within | re-engaged w/o reset "
        "| reset + engage | re-flown | every promise kept | causes |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        bound = "none" if math.isinf(r["bound_s"]) else f"{r['bound_s']:.2f}"
        extra = f"; flight unchanged {r['unaffected']}" if r["fault"] in ("clock_step", "flood") else ""
        if r["fault"] == "flood" and r.get("changed"):
            extra += f", changed without a trip {r['changed']}"
        out.append(
            f"| {r['node']} | {r['fault']} | {r['trials']} | {r['disengaged']} | {r['median_s']:.3f} | "
            f"{r['max_s']:.3f} | {bound} | {r['within_bound']} | {r['reengaged_without_reset']} | "
            f"{r['reset_and_engage']} | {r.get('reflown', 0)} | {r['kept_every_promise']} | "
            f"{', '.join(r['causes']) or '-'}{extra} |"
        )
    return "\n".join(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=1)
    p.add_argument("--nodes", nargs="*", default=list(NODES))
    p.add_argument("--faults", nargs="*", default=list(FAULTS))
    p.add_argument("--out", default="out/reliability/faults")
    p.add_argument("--resume", action="store_true", help="keep the trials of --out's faults.json, fly the missing")
    p.add_argument("--summarize", metavar="FAULTS_JSON", help="only print the table of a (partial) campaign's file")
    args = p.parse_args(argv)
    if args.summarize:
        trials = [Trial(**t) for t in json.loads(Path(args.summarize).read_text())]
        print(markdown(summarize(trials)))
        return 0

    done = [0]

    def show(i, t):
        done[0] += 1
        print(
            f"[{done[0]}, round {i + 1}] {t.node:16s} {t.fault:10s} disengage {t.disengage_s:7.3f} s "
            f"trip {t.trip_s:7.3f} s "
            f"cause {t.cause} stayed {t.stayed_tripped_frames} reengage {t.reset_and_engage} "
            f"same {t.flight_unaffected} timers {t.timers_alive} re-flown {len(t.reflown)} [{t.wall_s:.0f} s] "
            f"{t.message[:60]} {t.notes} {t.reflown}",
            flush=True,
        )

    results = campaign(
        dict(os.environ), Path(args.out), args.trials, args.nodes, args.faults, progress=show, resume=args.resume
    )
    print(markdown(summarize(results)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
