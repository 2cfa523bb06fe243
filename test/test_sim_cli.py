"""`tifs sim` (tifs_vss/cli/sim.py): text and JSON summaries, several scenarios per command, bags read back by an
independent reader (rosbags), the progress bar, ensembles, and the exit statuses (0 flown, 1 tripped, 2 bad input).
Runs are short (--duration just past the 1 s engage) to keep the suite fast; test_batch.py flies them in full."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tifs_vss.cli import sim as sim_cli
from tifs_vss.core.contract.config import config_dir
from tifs_vss.core.sim import batch
from tifs_vss.io import bag

SHORT = ["--duration", "1.5"]


def _run(capsys, *argv):
    try:
        rc = sim_cli.main(list(argv))
    except SystemExit as exc:  # a ConfigError: one line, status 2
        rc = exc.code
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.slow
def test_json_report_of_one_scenario(capsys):
    rc, out, err = _run(capsys, "--scenario", "elevator_step", *SHORT, "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["status"] == 0 and len(d["runs"]) == 1
    run = d["runs"][0]
    assert run["scenario"] == "elevator_step" and run["model"] == "bomber_table_3_1"
    assert run["frames"] == 150 and run["frame_rate_hz"] == 100 and run["seed"] == 51
    assert run["engage_frame_requested"] == 100 and run["engaged_frame"] == 100 and run["trips"] == []
    fe = run["following_errors"]
    assert set(fe) == {"q", "theta", "alpha", "n_z", "p", "phi", "beta", "r", "_frames"}
    assert fe["_frames"]["following"] == 49 and fe["q"]["unit"] == "deg/s" and fe["n_z"]["unit"] == "g"
    assert all(np.isfinite(fe[q][k]) for q in ("q", "p") for k in ("rms", "peak", "model_peak"))
    assert run["frames_per_second"] > 0 and run["real_time_factor"] == pytest.approx(run["frames_per_second"] / 100)


@pytest.mark.slow
def test_several_scenarios_from_one_command_print_a_summary_each(capsys):
    rc, out, err = _run(capsys, "--scenario", "aileron_step", "throttle_step", *SHORT, "--seed", "3")
    assert rc == 0, err
    for name in ("aileron_step", "throttle_step"):
        assert f"{name}: Figure" in out
    assert out.count("no safety trip") == 2 and out.count("speed:") == 2
    assert out.count("seed 3") == 2 and "rms       peak  model peak" in out
    for q in ("q", "theta", "alpha", "n_z", "p", "phi", "beta", "r"):
        assert f"\n    {q} " in out


@pytest.mark.slow
def test_bag_is_the_recorders_format_and_rosbags_reads_it(capsys, tmp_path):
    rc, out, err = _run(capsys, "--scenario", "elevator_step", "--duration", "1.2", "--bag", str(tmp_path), "--json")
    assert rc == 0, err
    path = Path(json.loads(out)["runs"][0]["bag"])
    assert path == tmp_path / "elevator_step" and (path / "metadata.yaml").exists()
    reader = bag.BagReader(path, progress=False)
    topics = reader.topics()
    assert topics["/vss/following_errors"].message_count == 120 and "/model/gust_input" not in topics
    assert "/gust/canned" not in topics  # the scenario patches no canned gust
    assert reader.describe("scenario") == "elevator_step" and "135 KIAS" in reader.describe("flight_condition")
    from rosbags.highlevel import AnyReader

    frames, last = [], None
    with AnyReader([path]) as rd:
        conns = [c for c in rd.connections if c.topic == "/vss/servo_states"]
        for c, ts, raw in rd.messages(connections=conns):
            msg = rd.deserialize(raw, c.msgtype)
            frames.append(msg.frame)
            assert ts == round(msg.frame * 0.01 * 1e9)  # log time = the sample's stamp, simulated time
            last = msg
    assert frames == list(range(120))
    ref = batch.run_scenario("elevator_step", batch.Settings(duration=1.2))
    assert last.elevator.position == ref.signals["servo.elevator.position"][-1]  # float64 passes unchanged
    assert last.vss_engaged


@pytest.mark.slow
def test_a_trip_exits_1_and_is_reported(capsys, tmp_path):
    src = config_dir() / "scenarios" / "elevator_step.yaml"
    text = src.read_text().replace("name: elevator_step", "name: runaway_step")
    text = text.replace("start: {value: 3.0, unit: s}", "start: {value: 1.2, unit: s}")
    text = text.replace("amplitude: {value: -1.0, unit: deg", "amplitude: {value: -25.0, unit: deg")
    f = tmp_path / "runaway_step.yaml"
    f.write_text(text)
    rc, out, err = _run(capsys, "--scenario", str(f), "--duration", "2.0")
    assert rc == 1, out + err
    assert "TRIP at frame" in out and "runaway_step" in out


@pytest.mark.slow
def test_ensemble_and_progress_bar(capsys):
    rc, out, err = _run(
        capsys, "--scenario", "aileron_step", "--duration", "1.2", "--ensemble", "3", "--progress", "on"
    )
    assert rc == 0, err
    assert "ensemble of 3 members" in out and "tripped: 0 of 3" in out and "member-frames/s" in out
    assert "aileron_step" in err and "100%" in err and "120/120" in err


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--scenario", "no_such_scenario"], "no_such_scenario"),
        (["--scenario", "elevator_step", "--rate", "0.5"], "frame_rate"),
        (["--scenario", "elevator_step", "--gains", "no_such_gains"], "gains"),
        (["--scenario", "elevator_step", "--model", "no_such_model"], "model"),
        (["--scenario", "elevator_step", "--ensemble", "0"], "--ensemble"),
        (["--scenario", "elevator_step", "--ensemble", "2", "-o", "x"], "--out"),
        ([], "--scenario"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    rc, out, err = _run(capsys, *argv)
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("config error:") and needle in err


@pytest.mark.slow
def test_the_tifs_command_runs_it():
    cmd = [sys.executable, "-m", "tifs_vss.cli", "sim", "--scenario", "throttle_step", "--duration", "1.2"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "throttle_step: Figure 5.3" in p.stdout and "no safety trip" in p.stdout
    assert p.stderr == ""  # no progress bar when stderr is not a terminal
