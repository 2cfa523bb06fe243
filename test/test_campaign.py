"""``tifs campaign`` (tifs_vss/cli/campaign.py, campaign_runner.py, core/sim/campaign.py) on real parts: the campaign
file checked once with one line; a LocalCluster of 2 worker processes equal to the serial run seed for seed; a
``dask scheduler`` and ``dask worker`` processes started as a user starts them (127.0.0.1, explicit ports, no
dashboard), one worker SIGKILLed while it flies a task, the task flown again elsewhere and written once; a
real SIGINT mid-campaign and the resumed run flying only what is missing. Every wait is on a condition (rows
in the store, a task on a worker, a process's exit), with a bound only against a hang."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tifs_vss.cli.campaign_runner import STORE
from tifs_vss.rig.graph_client import wait_for

ROOT = Path(__file__).resolve().parents[1]
HANG = 600.0  # [s] a bound against a hang only (a loaded 2-core machine), never a timing requirement

# Small: 2 failure cases x 3 seeds of a 1.5-s elevator step in natural turbulence (the seed matters), gains
# from a file (no synthesis per task); the elevator hardover trips, the others fly engaged.
GRID = {
    "name": "test_grid",
    "description": "elevator step in turbulence, with and without an elevator hardover",
    "flight": {
        "kind": "scenario",
        "scenario": "elevator_step",
        "duration": {"value": 1.5, "unit": "s"},
        "turbulence": "on",
    },
    "grid": {
        "gains": ["phase_i"],
        "seeds": {"first": 11, "count": 3},
        "servo_failures": ["none", {"channel": "elevator", "failure": "hardover", "at": {"value": 1.2, "unit": "s"}}],
    },
    "exceedances": {
        "signals": ["servo.elevator.rate"],
        "levels": {"value": [0.5, 2.0, 8.0], "unit": "deg/s"},
        "after": {"value": 1.0, "unit": "s"},
    },
}


def write_grid(tmp: Path, grid: dict, name: str = "grid.yaml") -> Path:
    p = tmp / name
    p.write_text(yaml.safe_dump(grid, sort_keys=False))
    return p


def tifs(*args: str) -> list[str]:
    return [sys.executable, "-m", "tifs_vss.cli", "campaign", *args, "--progress", "off"]


def rows(directory: Path) -> list[dict]:
    p = directory / STORE
    if not p.exists():
        return []
    return [json.loads(line) for line in p.read_text().splitlines() if line.strip()]


def by_key(rs: list[dict]) -> dict[str, dict]:
    out = {r["key"]: r for r in rs}
    assert len(out) == len(rs), "a row written twice"
    return out


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def finish(p: subprocess.Popen) -> tuple[int, str, str]:
    out, err = p.communicate(timeout=HANG)
    return p.returncode, out, err


@pytest.fixture(scope="module")
def oracle(tmp_path_factory) -> dict[str, dict]:
    """The serial run (no Dask) of GRID: the rows every distributed run must equal."""
    tmp = tmp_path_factory.mktemp("oracle")
    grid = write_grid(tmp, GRID)
    rc, out, err = finish(
        subprocess.Popen(
            tifs(str(grid), "--serial", "-o", str(tmp / "out")),
            cwd=ROOT,
            text=True,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
    )
    assert rc == 0, err
    rs = by_key(rows(tmp / "out"))
    assert len(rs) == 6
    tripped = [r for r in rs.values() if r["failure"] != "none"]
    assert all(r["tripped"] for r in tripped) and not any(r["tripped"] for r in rs.values() if r["failure"] == "none")
    assert len({r["q_rms"] for r in rs.values()}) == 6  # the seeds differ
    assert (tmp / "out" / "summary.html").exists() and (tmp / "out" / "exceedances.png").exists()
    return rs


# ---------------------------------------------------------------------------------------------------------
# The file, checked once
# ---------------------------------------------------------------------------------------------------------
AT = {"value": 1, "unit": "s"}
BAD = [
    (("flight", "scenario"), "no_such_scenario", "scenario"),
    (("grid", "gains"), ["phase_i", "no_such_gains"], "gains"),
    (("grid", "seeds"), {"first": 1, "count": 0}, "count"),
    (("grid", "servo_failures"), [{"channel": "wing", "failure": "stuck", "at": AT}], "channel"),
    (("grid", "servo_failures"), [{"channel": "rudder", "failure": "melt", "at": AT}], "failure"),
    (("flight", "duration"), {"value": 2, "unit": "kg"}, "duration"),
    (("exceedances", "signals"), ["servo.no_such.rate"], "signals"),
    (("exceedances", "levels"), {"value": [1.0], "unit": "m"}, "levels"),
    (("grid", "colours"), ["red"], "colours"),
]


@pytest.mark.parametrize(("path", "value", "key"), BAD, ids=[b[2] + str(i) for i, b in enumerate(BAD)])
def test_a_bad_value_stops_with_one_line(path, value, key, tmp_path, monkeypatch, capsys):
    from tifs_vss import cli

    grid = json.loads(json.dumps(GRID))
    grid[path[0]][path[1]] = value
    f = write_grid(tmp_path, grid)
    with pytest.raises(SystemExit) as exc:
        cli.main(["campaign", str(f), "-o", str(tmp_path / "out")])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0] and "expected" in err[0], err
    assert not (tmp_path / "out").exists()  # nothing started


def test_a_bad_scheduler_address_and_a_store_of_another_campaign_stop_with_one_line(tmp_path):
    f = write_grid(tmp_path, GRID)
    p = subprocess.run(tifs(str(f), "--scheduler", "127.0.0.1:8786"), cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "--scheduler" in p.stderr
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "campaign.json").write_text(json.dumps({"fingerprint": "another"}))
    p = subprocess.run(tifs(str(f), "--serial", "-o", str(tmp_path / "out")), cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 2 and "fingerprint" in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr


def test_the_shipped_campaign_checks():
    p = subprocess.run(tifs("campaigns/rice_section_4_4_4.yaml", "--check"), cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0 and "40 tasks" in p.stdout, p.stdout + p.stderr  # 1,000 seeds, 25 a task


# ---------------------------------------------------------------------------------------------------------
# Distributed equals serial
# ---------------------------------------------------------------------------------------------------------
def test_a_local_cluster_of_two_workers_equals_the_serial_run(oracle, tmp_path):
    grid = write_grid(tmp_path, GRID)
    p = subprocess.run(
        tifs(str(grid), "--workers", "2", "-o", str(tmp_path / "out")),
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=HANG,
    )
    assert p.returncode == 0, p.stderr
    assert "LocalCluster of 2 workers" in p.stderr
    assert by_key(rows(tmp_path / "out")) == oracle


def _spawn(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _dask(*args: str) -> list[str]:
    return [str(Path(sys.executable).parent / "dask"), *args]


def test_a_worker_killed_mid_campaign_has_its_task_flown_again_and_written_once(oracle, tmp_path):
    """A scheduler and two workers as separate processes (as on a cluster); a worker SIGKILLed while it flies a
    task; the scheduler gives the task to the other worker (its story: processing twice), the row is written
    once, and every row equals the serial run's."""
    from dask.distributed import Client

    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    http = ["--dashboard-address", f"127.0.0.1:{free_port()}"]  # Dask's default: every interface
    procs = [_spawn(_dask("scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard", *http))]
    camp = None
    try:
        for _ in range(2):
            ports = ["--worker-port", str(free_port()), "--nanny-port", str(free_port())]
            ports += ["--dashboard-address", f"127.0.0.1:{free_port()}"]
            procs.append(
                _spawn(_dask("worker", address, "--host", "127.0.0.1", *ports, "--nthreads", "1", "--no-dashboard"))
            )
        with Client(address, timeout="60s") as watcher:
            watcher.wait_for_workers(2, timeout=HANG)
            grid = write_grid(tmp_path, GRID)
            out = tmp_path / "out"
            camp = subprocess.Popen(
                tifs(str(grid), "--scheduler", address, "-o", str(out)),
                cwd=ROOT,
                text=True,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
            )

            # mid-campaign: a row in the store, and a worker flying a task of the rows still missing
            def busy():
                done = {r["key"] for r in rows(out)}
                if not done:
                    return None
                for addr, keys in watcher.processing().items():
                    live = [k for k in keys if str(k).removeprefix("tifs-campaign-") not in done]
                    if live:
                        return addr, live[0]
                return None

            found = wait_for(busy, HANG, period=0.05)
            assert found, "no task seen on a worker after the first row"
            victim, key = found
            pid = watcher.run(os.getpid, workers=[victim])[victim]
            os.kill(pid, signal.SIGKILL)
            rc, _, err = finish(camp)
            assert rc == 0, err
            story = watcher.run_on_scheduler(lambda dask_scheduler: [list(t) for t in dask_scheduler.story(key)])
        got = by_key(rows(out))
        assert got == oracle
        processing = [t for t in story if t[0] == key and t[2] == "processing"]
        assert len(processing) >= 2, f"the killed worker's task was not flown again: {story}"
    finally:
        if camp is not None and camp.poll() is None:
            camp.kill()
            camp.communicate()
        for p in reversed(procs):
            p.send_signal(signal.SIGTERM)
        for p in reversed(procs):
            try:
                p.wait(timeout=60)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


# ---------------------------------------------------------------------------------------------------------
# Interrupt and resume
# ---------------------------------------------------------------------------------------------------------
def test_an_interrupted_campaign_resumes_without_redoing_or_duplicating(tmp_path):
    """SIGINT after the first rows (exit 130, the rows kept), a partial last line as a kill mid-write leaves it,
    then the same command: it flies only the missing tasks, cuts the partial line, and ends with the serial rows.
    The grid has 24 tasks, so that the signal lands mid-campaign however fast the machine (an idle one flew
    GRID's 6 in 7.5 s, its rows arriving together, before a signal sent at the second row was taken)."""
    many = json.loads(json.dumps(GRID))
    many["grid"]["seeds"]["count"] = 12
    grid = write_grid(tmp_path, many)
    serial = subprocess.run(tifs(str(grid), "--serial", "-o", str(tmp_path / "serial")), cwd=ROOT, text=True,
                            capture_output=True, timeout=HANG)  # fmt: skip
    assert serial.returncode == 0, serial.stderr
    oracle = by_key(rows(tmp_path / "serial"))
    total = len(oracle)
    assert total == 24
    out = tmp_path / "out"
    p = subprocess.Popen(
        tifs(str(grid), "--workers", "1", "-o", str(out)),
        cwd=ROOT,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        # as a terminal's foreground job: SIGINT at its default (an ignored SIGINT is inherited, and Python then
        # installs no KeyboardInterrupt: in the whole suite the campaign flew all 24 tasks through the signal)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert wait_for(lambda: len(rows(out)) >= 2 or p.poll() is not None, HANG)
    p.send_signal(signal.SIGINT)
    rc, stdout, err = finish(p)
    kept = by_key(rows(out))
    assert rc == 130, (rc, stdout, err)
    assert "run again to resume" in stdout
    assert 2 <= len(kept) < total
    assert all(oracle[k] == r for k, r in kept.items())
    with (out / STORE).open("a") as f:
        f.write('{"key": "' + next(iter(oracle)) + '", "trunc')
    p = subprocess.run(tifs(str(grid), "--serial", "-o", str(out)), cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert f"{len(kept)} in" in p.stderr and f"flying {total - len(kept)}" in p.stderr, p.stderr
    assert by_key(rows(out)) == oracle


def test_an_ensemble_task_of_member_seeds_flies_the_single_runs_of_its_seeds(tmp_path):
    """``members: 3``: one vectorized task of seeds 11, 12, 13 (each member its own streams, core/blocks/streams.py)
    gives each seed's single-run numbers to rounding, and the same exceedance counts."""
    from tifs_vss.core.sim import campaign

    grid = json.loads(json.dumps(GRID))
    grid["grid"].pop("servo_failures")
    single = campaign.load(write_grid(tmp_path, grid, "single.yaml"))
    grid["flight"]["members"] = 3
    vector = campaign.load(write_grid(tmp_path, grid, "vector.yaml"))
    assert [t.seeds for t in vector.tasks] == [(11, 12, 13)]
    ens = campaign.run_task(vector.tasks[0])
    rows = [campaign.run_task(t) for t in single.tasks]
    for q in ("q", "n_z", "p", "r"):
        assert ens[f"{q}_rms"] == pytest.approx([r[f"{q}_rms"] for r in rows], rel=1e-9, abs=1e-12)
    counts = [r["exceedances"]["servo.elevator.rate"]["counts"] for r in rows]
    assert ens["exceedances"]["servo.elevator.rate"]["counts"] == [sum(c) for c in zip(*counts, strict=True)]
    assert ens["exceedances"]["exposure"] == pytest.approx(sum(r["exceedances"]["exposure"] for r in rows))


def test_sim_ensemble_on_dask_flies_the_single_runs_of_its_seeds(oracle):
    """``tifs sim --ensemble 3 --workers 2``: the runs of seeds 11, 12, 13 through the campaign runner, their
    following errors those of the serial campaign's rows of the same flights."""
    cmd = [sys.executable, "-m", "tifs_vss.cli", "sim", "--scenario", "elevator_step", "--duration", "1.5"]
    cmd += ["--gains", "phase_i", "--turbulence", "on", "--seed", "11", "--ensemble", "3", "--workers", "2", "--json"]
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=HANG)
    assert p.returncode == 0, p.stderr
    rep = json.loads(p.stdout)["runs"][0]
    same = sorted((r for r in oracle.values() if r["failure"] == "none"), key=lambda r: r["seed"])
    assert rep["members"] == 3 and rep["tripped"] == 0
    for q in ("q", "alpha", "n_z"):
        rms = [r[f"{q}_rms"] for r in same]
        assert rep["following_errors"][q]["rms_mean"] == pytest.approx(sum(rms) / 3, rel=1e-12)
        assert rep["following_errors"][q]["rms_max"] == max(rms)
