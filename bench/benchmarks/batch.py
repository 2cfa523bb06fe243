"""``batch_vs_jsbsim``: the batch simulator, one closed-loop run and a vectorized ensemble, against JSBSim c172x
at the same frame rate in the same process (bench/batch_vs_jsbsim.py, interleaved rounds)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .common import Plan, Progress, load_bench_script, target


def bench_batch_vs_jsbsim(plan: Plan, work: Path, progress: Progress, memory_out: dict | None = None) -> dict[str, Any]:
    """Figure 3: bench/batch_vs_jsbsim.py's interleaved comparison."""
    mod = load_bench_script("batch_vs_jsbsim.py")
    progress(f"{plan.batch_rounds} round(s): JSBSim c172x, one run, ensembles {list(plan.batch_ensembles)}")
    res = mod.compare("elevator_step", plan.batch_duration, list(plan.batch_ensembles), plan.batch_rounds)
    jsb = res["jsbsim"]["frames_per_second"]
    res["targets"] = [
        target(
            "one run (2 airframes, controller, servos, feel, safety trip)",
            res["single"]["frames_per_second"],
            mod.SINGLE_TARGET * jsb,
            unit="frames/s",
            baseline=jsb,
            baseline_name="JSBSim c172x",
            target_text=f">= {mod.SINGLE_TARGET:g} x JSBSim",
            higher_is_better=True,
            note=f"{res['single']['ratio_to_jsbsim']:.4f} x JSBSim",
        )
    ]
    for e in res["ensembles"]:
        res["targets"].append(
            target(
                f"ensemble of {e['members']}, vectorized",
                e["member_frames_per_second"],
                mod.ENSEMBLE_TARGET * jsb if e["members"] >= mod.MIN_ENSEMBLE else None,
                unit="member-frames/s",
                baseline=jsb,
                baseline_name="JSBSim c172x",
                baseline_unit="frames/s",
                target_text=f">= {mod.ENSEMBLE_TARGET:g} x JSBSim (>= {mod.MIN_ENSEMBLE} members)",
                higher_is_better=True,
                note=f"{e['ratio_to_jsbsim']:.3f} x JSBSim",
            )
        )
    return res
