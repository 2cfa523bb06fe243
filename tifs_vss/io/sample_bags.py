"""The sample bags in ``bags/``: short flights made by the project's own runs, small enough for git.

``python -m tifs_vss.io.sample_bags [NAME ...] [--out bags]`` makes them again (all by default); bags/README.md
says what each is. Each bag is what the run wrote (the rig's recorder over DDS, or the batch simulator's
writer), copied with lz4 chunks (:func:`tifs_vss.io.bag.copy_bag`: the same CDR bytes and times) and labelled
in its custom data. The rig bags need a ROS 2 domain of their own: set ``ROS_DOMAIN_ID`` and
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` as ``scripts/env.sh`` does.

:func:`q_limit_safety_config` writes the safety-trip configuration of the tripped sample: config/safety.yaml
with one monitor more, |tifs.q| <= a test limit. The same function makes the configuration of the replay test
(test/test_replay_trip.py), so the recorded trip and the replayed one use one definition.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import yaml

from ..core.blocks import model_following
from ..core.contract.config import repo_root, resolve
from ..core.sim import batch
from . import bag
from .bag.batch_run import write_bag

Q_TRIP_LIMIT = 1.0  # [deg/s] the test limit of the tripped sample: the elevator step's q peaks at 1.24 deg/s


def q_limit_safety_config(path: str | os.PathLike, limit_deg_s: float = Q_TRIP_LIMIT) -> Path:
    """config/safety.yaml plus a monitor |tifs.q| <= ``limit_deg_s`` [deg/s], written to ``path``."""
    cfg = yaml.safe_load(resolve("safety.yaml").read_text())
    cfg.setdefault("monitors", [])
    cfg["monitors"].append(
        {
            "signal": "tifs.q",
            "min": {"value": -float(limit_deg_s), "unit": "deg/s", "source": "flight-test limit of the sample"},
            "max": {
                "value": float(limit_deg_s),
                "unit": "deg/s",
                "source": "flight-test limit of the sample",
                "description": "pitch-rate limit of a test card (a tighter monitor than the built-in ones)",
            },
        }
    )
    path = Path(path)
    path.write_text(
        f"# config/safety.yaml with |tifs.q| <= {limit_deg_s:g} deg/s added (tifs_vss.io.sample_bags)\n"
        + yaml.safe_dump(cfg, sort_keys=False)
    )
    return path


@dataclass(frozen=True)
class Sample:
    name: str
    command: str  # how it is made, as bags/README.md says
    make: Callable[[Path, Path], Path]  # (work directory, output bag) -> output bag


def _rig(scenario: str, duration: float, *params: str) -> Callable[[Path, Path], Path]:
    def make(work: Path, out: Path) -> Path:
        run = work / "rig"
        cmd = [sys.executable, "-m", "tifs_vss.cli", "rig", "--scenario", scenario, "--duration", f"{duration:g}"]
        cmd += ["--out", str(run)]
        for p in params:
            cmd += ["--param", p.format(work=work)]
        if "{work}/safety_q_limit.yaml" in " ".join(params):
            q_limit_safety_config(work / "safety_q_limit.yaml")
        proc = subprocess.run(cmd, text=True, capture_output=True)
        if not (run / "bag").is_dir():
            raise RuntimeError(f"tifs rig wrote no bag (status {proc.returncode}):\n{proc.stdout}{proc.stderr}")
        label = f"{scenario} (tifs rig, lockstep{', q limit ' + str(Q_TRIP_LIMIT) + ' deg/s' if params else ''})"
        bag.copy_bag(run / "bag", out, custom_data={"label": label}, overwrite=True)
        return out

    return make


def _sim(scenario: str, duration: float | None, alleviation: bool | None = None, topics=None):
    def make(work: Path, out: Path) -> Path:
        sim = batch.BatchSimulator(scenario, batch.Settings(duration=duration))
        if alleviation is False:  # the VSS's gust-compensation switches open (model following, eq. 5.5)
            for c in model_following.CONTROLS:
                sim.blocks.model_following.set_loop(c, "gust", closed=False)
        result = sim.run()
        src = write_bag(result, work / "sim" / scenario)
        custom = {}
        if alleviation is not None:
            custom["tifs.gust_alleviation"] = "on" if alleviation else "off"
        bag.copy_bag(src, out, topics=topics, custom_data=custom, overwrite=True)
        return out

    return make


# what tifs reduce reads (time histories, spectra, fits, exceedances): the bags of the spectra pair keep these
REDUCE_TOPICS = [
    "/tifs/state",
    "/model/state_tcg",
    "/model/state",
    "/model/auto_input",
    "/model/controls",
    "/gust/estimate",
    "/vss/servo_states",
    "/vss/status",
    "/vss/following_errors",
]
GUST_SCENARIO = "rudder_doublet_flight_1"  # light turbulence (sigma 1 ft/s), Section 5.3 condition

SAMPLES = [
    Sample(
        "elevator_step_rig",
        "tifs rig --scenario elevator_step --duration 10",
        _rig("elevator_step", 10.0),
    ),
    Sample(
        "elevator_step_q_trip_rig",
        "tifs rig --scenario elevator_step --duration 6 --param safety_trip:safety_config=safety_q_limit.yaml "
        f"(config/safety.yaml plus |tifs.q| <= {Q_TRIP_LIMIT:g} deg/s, from sample_bags.q_limit_safety_config)",
        _rig("elevator_step", 6.0, "safety_trip:safety_config={work}/safety_q_limit.yaml"),
    ),
    Sample(
        "aileron_step_sim",
        "tifs sim --scenario aileron_step -o DIR",
        _sim("aileron_step", None),
    ),
    Sample(
        "turbulence_alleviation_on_sim",
        f"tifs sim --scenario {GUST_SCENARIO} --duration 12 -o DIR (topics tifs reduce reads)",
        _sim(GUST_SCENARIO, 12.0, alleviation=True, topics=REDUCE_TOPICS),
    ),
    Sample(
        "turbulence_alleviation_off_sim",
        "the same with every gust-compensation loop open (ModelFollowing.set_loop(c, 'gust', closed=False))",
        _sim(GUST_SCENARIO, 12.0, alleviation=False, topics=REDUCE_TOPICS),
    ),
]


def make(names: list[str] | None = None, out: str | os.PathLike | None = None) -> list[Path]:
    """Make the named samples (all by default) in ``out`` (default bags/ of the checkout)."""
    chosen = [s for s in SAMPLES if not names or s.name in names]
    unknown = set(names or ()) - {s.name for s in SAMPLES}
    if unknown:
        raise SystemExit(f"sample_bags: unknown {sorted(unknown)}; known: {[s.name for s in SAMPLES]}")
    out_dir = Path(out) if out else repo_root() / "bags"
    made = []
    for s in chosen:
        with tempfile.TemporaryDirectory(prefix=f"sample_{s.name}_") as tmp:
            path = s.make(Path(tmp), out_dir / s.name)
        size = sum(f.stat().st_size for f in path.glob("*.mcap"))
        print(f"{path}: {size / 1e6:.2f} MB  ({s.command})", flush=True)
        made.append(path)
    return made


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m tifs_vss.io.sample_bags", description=__doc__.splitlines()[0])
    p.add_argument("names", nargs="*", help=f"samples to make (default all): {[s.name for s in SAMPLES]}")
    p.add_argument("--out", help="directory (default bags/ of the checkout)")
    args = p.parse_args(argv)
    make(args.names, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
