"""`tifs plan --monte-carlo --verify --workers K` (Section 4.4.4's exceedances, the predicted edges flown) on a
Dask cluster: the same numbers as the same runs flown in this process, seed for seed.

With a cluster the Monte Carlo is the single runs of the seeds seed..seed+N-1, flown in vectorized pieces of
``planner.MC_PIECE`` members. Each member draws what the single run of its seed draws (core/blocks/streams.py) and
flies independently of the others -- a member that trips and slows down retunes no other member's turbulence
filters and changes no other member's readiness -- so a piece's members are those of the whole ensemble, bit
for bit. The cluster is a real LocalCluster of worker processes on loopback."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tifs_vss import cli
from tifs_vss.cli import campaign_runner
from tifs_vss.core import planner
from tifs_vss.core.planner.simulation import MC_SURFACES, fly_monte_carlo

MODEL = "models/bomber_table_3_1.yaml"
CONDITION = "conditions/section_3_3_190kt_sea_level.yaml"
KEYS = ("points", "tables", "trips", "exposure_s", "members_engaged_throughout", "member_seeds")


def _settings(tmp_path, ensemble):
    """config/planner.yaml with a small Monte Carlo (``ensemble`` runs x 5 s) and short verify runs (3 s)."""
    from tifs_vss.core.contract.config import config_dir

    text = (config_dir() / "planner.yaml").read_text()
    text = text.replace("ensemble: {value: 16,", f"ensemble: {{value: {ensemble},").replace(
        "duration: {value: 120.0,", "duration: {value: 5.0,"
    )
    text = text.replace("duration: {value: 6.0,", "duration: {value: 3.0,")
    path = tmp_path / "planner.yaml"
    path.write_text(text)
    return path


def _json(x):
    return json.loads(json.dumps(x, default=float))


@pytest.mark.slow
def test_section_4_4_4_ensemble_members_fly_as_in_the_whole_ensemble_when_another_member_trips():
    inputs = planner.PlanInputs.load(MODEL, CONDITION)
    whole = fly_monte_carlo(inputs, seed=409, duration=5.0, member_seeds=[409, 410, 411, 412])
    first = fly_monte_carlo(inputs, seed=409, duration=5.0, member_seeds=[409, 410])
    last = fly_monte_carlo(inputs, seed=409, duration=5.0, member_seeds=[411, 412], first_member=2)
    assert [r[0] for r in whole.trips] == [3] and whole.trips[0][2] == "cmd.direct_lift_flap", whole.trips
    assert whole.trips == first.trips + last.trips
    assert np.array_equal(whole.engaged, np.concatenate([first.engaged, last.engaged], axis=1))
    for s in MC_SURFACES:
        assert np.array_equal(whole.rate[s], np.concatenate([first.rate[s], last.rate[s]], axis=1)), s


@pytest.mark.slow
def test_section_4_4_4_monte_carlo_and_verify_on_a_cluster_give_the_serial_numbers_seed_for_seed(tmp_path):
    path = _settings(tmp_path, 2 * planner.MC_PIECE)  # two pieces, one a worker
    inputs = planner.PlanInputs.load(MODEL, CONDITION, settings=planner.load_settings(str(path)))
    report = planner.plan(inputs, sections=["cg_offset", "rice"], with_trims=False)
    serial = planner.monte_carlo(inputs, report, runner=campaign_runner.serial_map)
    verify = planner.verify(inputs, report)

    out = tmp_path / "rep"
    args = ["plan", "--model", MODEL, "--condition", CONDITION, "--sections", "cg_offset,rice", "--quick"]
    args += ["--settings", str(path), "--monte-carlo", "--verify", "--workers", "2", "--out", str(out)]
    assert cli.main(args) == 0
    doc = json.loads((out / "plan.json").read_text())
    mc = doc["monte_carlo"]
    for key in KEYS:
        assert mc[key] == _json(serial[key]), key
    assert mc["member_seeds"] == [409, 409 + 2 * planner.MC_PIECE - 1] and mc["exposure_s"] > 0 and mc["points"]
    assert _json(doc["verify"]["cases"]) == _json(verify["cases"])
    page = (out / "plan.html").read_text()
    assert "Monte Carlo exceedance rates" in page and "(seeds 409..424)" in page


@pytest.mark.parametrize(
    "extra, says",
    [
        (["--workers", "2"], "--monte-carlo or --verify"),
        (["--monte-carlo", "--workers", "0"], "a number of workers in [1, 256]"),
        (["--verify", "--scheduler", "localhost:8786"], "tcp://host:port"),
    ],
)
def test_cluster_options_are_checked_before_anything_is_flown(extra, says, capsys):
    rc = cli.main(["plan", "--model", MODEL, "--condition", CONDITION, "--no-report", "--quick", *extra])
    err = capsys.readouterr().err
    assert rc == 2 and says in err and len(err.strip().splitlines()) == 1, err
