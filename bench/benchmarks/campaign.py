"""``campaign``: ``tifs campaign`` throughput, the Section 4.4.4 Monte Carlo on a Dask LocalCluster of 2 workers
against 1, in interleaved rounds (bench/campaign_throughput.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .common import Plan, Progress, load_bench_script, target


def bench_campaign(plan: Plan, work: Path, progress: Progress, memory_out: dict | None = None) -> dict[str, Any]:
    """bench/campaign_throughput.py: the Rice campaign on a LocalCluster of 2 workers against 1."""
    mod = load_bench_script("campaign_throughput.py")
    progress(f"{plan.campaign_rounds} round(s) of 1 and 2 workers, {plan.campaign_seeds} seeds each")
    res = mod.compare(plan.campaign_seeds, plan.campaign_members, plan.campaign_duration, plan.campaign_rounds)
    res["targets"] = [
        target(
            "campaign throughput, LocalCluster of 2 workers against 1 (Section 4.4.4 Monte Carlo)",
            res["ratio"],
            mod.TARGET,
            unit="x",
            baseline=res["flights_per_second"]["1"],
            baseline_name="1 worker, flights/s",
            baseline_unit="flights/s",
            target_text=f">= {mod.TARGET:g} x one worker",
            higher_is_better=True,
            note=f"{res['flights_per_second']['2']:.3g} flights/s on 2 workers",
        )
    ]
    return res
