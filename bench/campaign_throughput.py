"""Campaign throughput on a LocalCluster of 2 workers against 1, measured in the same run (docs/performance.md,
"Campaigns on Dask").

The campaign is config/campaigns/rice_section_4_4_4.yaml cut to ``seeds`` seeds of ``duration`` counted seconds,
``members`` seeds a task (the Section 4.4.4 Monte Carlo flight). For each worker count a LocalCluster is started,
each worker warmed (imports, the plan's inputs) by one task that is not timed, and then every task is flown
through the campaign runner (``tifs_vss.cli.campaign_runner.run_distributed``): throughput = member-flights per second
of wall time from the first submit to the last row. The rounds interleave the worker counts, so a noisy
neighbour on the shared machine hits both; the ratio is of medians over the rounds::

    python bench/campaign_throughput.py [--seeds 40] [--members 5] [--duration 2] [--rounds 2]

prints JSON (and a line a measurement on stderr). Target: 2 workers >= 1.6 x one worker's throughput.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

from tifs_vss.cli import campaign_runner as runner
from tifs_vss.core.contract.config import config_dir
from tifs_vss.core.sim import campaign

TARGET = 1.6  # 2 local workers >= 1.6 x one worker
SOURCE = "campaigns/rice_section_4_4_4.yaml"


def bench_campaign(directory: Path, seeds: int, members: int, duration: float) -> campaign.Campaign:
    """The shipped Rice campaign with ``seeds`` seeds (plus one warm-up task per worker) of ``duration`` s."""
    doc = yaml.safe_load((config_dir() / SOURCE).read_text())
    doc["name"] = "bench_campaign"
    doc["flight"]["duration"]["value"] = float(duration)
    doc["flight"]["members"]["value"] = int(members)
    doc["grid"]["seeds"] = {"first": 1, "count": int(seeds)}
    path = directory / "bench_campaign.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return campaign.load(path)


def _warm_up_task(camp: campaign.Campaign, i: int) -> campaign.Task:
    """A task of a seed outside the campaign, one per worker: its imports and per-process set-up."""
    return dataclasses.replace(camp.tasks[0], index=10**9 + i, seeds=(10**6 + i,))


def measure(camp: campaign.Campaign, workers: int) -> dict[str, Any]:
    """One LocalCluster of ``workers``: warmed, then every task of ``camp`` flown; its throughput."""
    client, cluster = runner.connect(None, workers)
    try:
        warm = [client.submit(runner.fly, _warm_up_task(camp, i), workers=[w], pure=False)
                for i, w in enumerate(client.scheduler_info()["workers"])]  # fmt: skip
        client.gather(warm)
        rows: list[dict[str, Any]] = []
        t0 = time.perf_counter()
        lost = runner.run_distributed(list(camp.tasks), rows.append, client)
        wall = time.perf_counter() - t0
    finally:
        client.close()
        cluster.close()
    flights = sum(r["members"] for r in rows)
    errors = [r["error"] for r in rows if "error" in r]
    return {
        "workers": workers,
        "tasks": len(rows),
        "flights": flights,
        "lost": len(lost),
        "errors": errors[:3],
        "wall_s": wall,
        "flights_per_second": flights / wall if wall > 0 else None,
        "load_average": os.getloadavg(),
    }


def compare(seeds: int = 40, members: int = 5, duration: float = 2.0, rounds: int = 2) -> dict[str, Any]:
    """Interleaved rounds of 1 and 2 workers; the ratio of the median throughputs."""
    runs: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        camp = bench_campaign(Path(tmp), seeds, members, duration)
        for _ in range(rounds):
            for workers in (1, 2):
                r = measure(camp, workers)
                print(
                    f"  {workers} worker(s): {r['flights']} flights in {r['wall_s']:.1f} s = "
                    f"{r['flights_per_second']:.3f}/s (load average {r['load_average'][0]:.1f})",
                    file=sys.stderr,
                    flush=True,
                )
                runs.append(r)
    med = {w: statistics.median(r["flights_per_second"] for r in runs if r["workers"] == w) for w in (1, 2)}
    return {
        "benchmark": "campaign",
        "campaign": SOURCE,
        "seeds": seeds,
        "members_per_task": members,
        "counted_duration_s": duration,
        "rounds": rounds,
        "runs": runs,
        "flights_per_second": {str(w): v for w, v in med.items()},
        "ratio": med[2] / med[1] if med[1] else None,
        "cpus": os.cpu_count(),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=40)
    p.add_argument("--members", type=int, default=5)
    p.add_argument("--duration", type=float, default=2.0)
    p.add_argument("--rounds", type=int, default=2)
    a = p.parse_args(argv)
    res = compare(a.seeds, a.members, a.duration, a.rounds)
    print(json.dumps(res, indent=1))
    print(f"ratio 2 workers / 1 worker: {res['ratio']:.3f} (target >= {TARGET:g})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
