"""Kill -9 and restart of one node, then the next flight (test_reliability_faults.py; docs/reliability.md).

A restart trial on the fault harness's graph (:class:`reliability_graph.FaultGraph`, every node its own process
over real DDS on loopback, lockstep):

1. a clean flight engaged at ``ENGAGE_FRAME`` flies to a random frame 40 to 100 (seeded);
2. the node is killed (SIGKILL) and started again with the rig's command line (``tifs_vss.rig.bringup.node_command``,
   the executable ``ros2 run tifs_vss <node>`` runs) and configured, as a lifecycle manager would;
3. the next flight: every node deactivated and activated again (the frame master last, held at frame 0). It must
   compute frame 0 on every node, engage at ``ENGAGE_FRAME``, and fly to ``RESTART_FRAMES`` without a stall,
   with following errors bit-identical to a clean flight's.

A restarted process is a new DDS participant and every activation creates new publishers: until their endpoints
match, samples are lost. The frame protocol recovers them (the frame master re-sends its frame until the graph
answers it; docs/nodes_and_rig.md), so the wait for frame 0 and the master's re-sends are recorded too.

Usable outside pytest: ``python test/restart_harness.py --rounds 20 --out out/reliability/restarts``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from reliability_bounds import ENGAGE_FRAME, NODES
from reliability_graph import FaultGraph
from reliability_harness import _commit

RESTART_FRAMES = 120  # the next flight flies engaged to this frame, compared with a clean one


@dataclass
class RestartTrial:
    """A node killed mid-flight and restarted, and the next flight (:func:`restart_trial`)."""

    node: str
    kill_frame: int = -1  # the frame master's frame at the kill
    restart_s: float = math.nan  # kill to the new process configured [s]
    started: bool = False  # the next flight computed frame 0 on every node
    frame0_s: float = math.nan  # the master's activation answered to every node reporting frame 0 (diagnostics) [s]
    engaged: bool = False  # the next flight engaged at ENGAGE_FRAME and flew to RESTART_FRAMES
    same_as_clean: bool | None = None  # its following errors bit-identical to a clean flight's (None: no reference)
    compared_frames: int = 0  # frames of the following errors compared with the clean flight's
    stalls: dict[str, int] = field(default_factory=dict)  # lockstep stalls in the next flight, by node
    master_resends: int = -1  # the frame master's re-sends in the next flight (frames the graph answered late)
    reflown: list[str] = field(default_factory=list)  # clean flights that failed, before the kill or after (a problem)
    error: str = ""
    wall_s: float = math.nan
    commit: str = ""


def restart_trial(g: FaultGraph, node: str, rng: Any) -> RestartTrial:
    """One restart trial of ``node`` on the graph ``g`` (see the module's docstring)."""
    from tifs_vss.rig.graph_client import wait_for

    tr = RestartTrial(node)
    tr.reflown = g.engaged_flight(ENGAGE_FRAME + int(rng.integers(20, 80)), attempts=g.attempts)
    tr.kill_frame = g.observer.frame("tifs")
    t0 = time.monotonic()
    os.kill(g.pid(node), signal.SIGKILL)
    g.restart(node, activate=False)
    tr.restart_s = time.monotonic() - t0
    before = 0 if node == "airframe" else int(g.fresh_diagnostic("airframe").get("resends", 0))
    try:
        tr.frame0_s = g.new_flight()
        tr.started = True
        # a false disengage of this flight under load is recorded and the flight flown again (a problem, counted)
        tr.reflown += [f"after the restart: {why}" for why in g.engaged_flight(RESTART_FRAMES, None, g.attempts, True)]
        tr.engaged = True
    except RuntimeError as exc:
        tr.error = str(exc)
        return tr
    tr.master_resends = int(g.fresh_diagnostic("airframe").get("resends", -1)) - before
    tr.stalls = g._stalls()
    if g.reference_err is not None:
        last = min(RESTART_FRAMES, max(g.reference_err))
        wait_for(lambda: g.observer.frame("err") >= last, 30.0)
        with g.observer.lock:
            got = dict(g.observer.err)
        # the frames this process received: its reader may have matched after frame 0 was sent, and on a loaded
        # machine it drops from a full queue (it takes every topic); the graph's nodes lose none
        both = [k for k in g.reference_err if k <= last and k in got]
        diff = [k for k in both if got[k] != g.reference_err[k]]
        tr.compared_frames = len(both)
        tr.same_as_clean = not diff if both else None
        if diff:
            tr.error = f"err differs from the clean flight from frame {min(diff)}"
    return tr


def restart_problems(t: RestartTrial) -> list[str]:
    """What a restart trial got wrong (empty: the next flight started and flew as a clean one)."""
    out = [f"a clean engaged flight failed, flown again: {why}" for why in t.reflown]
    if not t.started:
        out.append(f"the next flight after the restart of {t.node} did not start: {t.error}")
    elif not t.engaged:
        out.append(f"the next flight after the restart of {t.node} did not engage: {t.error}")
    if t.stalls:
        out.append(f"stalls in the next flight after the restart of {t.node}: {t.stalls}")
    if t.same_as_clean is False:
        out.append(f"the next flight after the restart of {t.node}: {t.error}")
    elif t.engaged and t.same_as_clean is None:
        out.append(f"the next flight after the restart of {t.node}: no frame compared with a clean flight")
    return out


def summarize_restarts(results: list[RestartTrial]) -> str:
    """Per node: restarts, next flights started, engaged, bit-identical to a clean flight, with a stall, re-flown,
    the wait until every node reported frame 0 (median, max; /diagnostics come once a second) and the frame
    master's re-sends in the next flights (total, max; each one is resend_period of waiting for an answer)."""
    import numpy as np

    out = [
        "| node | restarts | next flight started | engaged | same as a clean flight | with a stall | re-flown "
        "| frame 0 reported after [s] median / max | master re-sends total / max |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for node in [n for n in NODES if any(t.node == n for t in results)]:
        ts = [t for t in results if t.node == node]
        f0 = np.array([t.frame0_s for t in ts if math.isfinite(t.frame0_s)])
        span = f"{np.median(f0):.2f} / {f0.max():.2f}" if f0.size else "-"
        out.append(
            f"| {node} | {len(ts)} | {sum(t.started for t in ts)} | {sum(t.engaged for t in ts)} | "
            f"{sum(t.same_as_clean is True for t in ts)} | {sum(bool(t.stalls) for t in ts)} | "
            f"{sum(len(t.reflown) for t in ts)} | {span} | {sum(max(0, t.master_resends) for t in ts)} / "
            f"{max(t.master_resends for t in ts)} |"
        )
    return "\n".join(out)


def fly_restarts(g: FaultGraph, nodes: list[str], rng: Any, file: Path | None = None, progress=None) -> list:
    """One restart trial of each of ``nodes`` in turn on ``g``; written to ``file`` after every trial. A next
    flight that does not start leaves the graph unusable: the rest are not flown (the caller brings up another)."""
    if g.reference_err is None:
        g.reference_flight(RESTART_FRAMES)
    commit = _commit()
    results: list[RestartTrial] = []
    for node in nodes:
        start = time.monotonic()
        t = restart_trial(g, node, rng)
        t.wall_s, t.commit = time.monotonic() - start, commit
        results.append(t)
        if progress:
            progress(t)
        if file is not None:
            file.parent.mkdir(parents=True, exist_ok=True)
            tmp = file.with_suffix(".json.tmp")
            tmp.write_text(json.dumps([asdict(r) for r in results], indent=1))
            os.replace(tmp, file)
        if not t.started:
            break
    return results


def main(argv=None) -> int:
    import numpy as np

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=1, help="restarts of every node (each node in turn, round by round)")
    p.add_argument("--nodes", nargs="*", default=list(NODES))
    p.add_argument("--out", default="out/reliability/restarts")
    p.add_argument("--summarize", metavar="RESTARTS_JSON", help="only print the table of a campaign's file")
    args = p.parse_args(argv)
    if args.summarize:
        print(summarize_restarts([RestartTrial(**t) for t in json.loads(Path(args.summarize).read_text())]))
        return 0

    def show(t: RestartTrial) -> None:
        print(
            f"{t.node:16s} killed at frame {t.kill_frame}, restarted in {t.restart_s:.1f} s; next flight: started "
            f"{t.started}, frame 0 after {t.frame0_s:.2f} s, engaged {t.engaged}, same {t.same_as_clean}, stalls "
            f"{t.stalls or 0}, master re-sends {t.master_resends}, re-flown {len(t.reflown)} [{t.wall_s:.0f} s] "
            f"{t.error[:200]}",
            flush=True,
        )

    out = Path(args.out)
    with FaultGraph(dict(os.environ), out / "graph") as g:
        results = fly_restarts(g, args.nodes * args.rounds, np.random.default_rng(13), out / "restarts.json", show)
    print(summarize_restarts(results))
    return 0 if not any(restart_problems(t) for t in results) else 1


if __name__ == "__main__":
    sys.exit(main())
