"""The rig (tifs_vss/rig/bringup.py): the description, the generated launch file and graph, and whole-rig runs with
every node as its own process over real DDS on loopback.

The flight tests run `tifs rig` as a user does and read what it printed and wrote (summary.json, the bag).
"""

from __future__ import annotations

import ast
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ROOT

from tifs_vss.core.contract.config import ConfigError
from tifs_vss.core.sim import batch, scenario
from tifs_vss.rig import description as rig_description
from tifs_vss.rig import generated as rig_generated
from tifs_vss.rig import processes as rig_processes

DESC = rig_description.load()
ALL_NODES_WRITTEN = all(rig_description.node_class(n.executable) is not None for n in DESC.nodes)
needs_every_node = pytest.mark.skipif(not ALL_NODES_WRITTEN, reason="a node of the rig is not written yet")


# ---------------------------------------------------------------------------------------------------------
# One description: the launch file and the drawing are generated from it and must be in sync
# ---------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("rel", [rig_generated.LAUNCH_FILE, rig_generated.GRAPH_FILE])
def test_generated_files_are_in_sync_with_the_rig_description(rel):
    expected = rig_generated.generated_files(DESC)[rel]
    assert (ROOT / rel).read_text() == expected, f"run `tifs rig --write-generated` ({rel} is out of date)"


def _launch_literals():
    tree = ast.parse((ROOT / rig_generated.LAUNCH_FILE).read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name):
            try:
                out[node.targets[0].id] = ast.literal_eval(node.value)
            except ValueError:
                pass
    return tree, out


def test_launch_file_names_the_same_nodes_parameters_and_remappings():
    """Without launch_ros: the file parses, and its tables are the rig description's."""
    tree, lit = _launch_literals()
    assert lit["PACKAGE"] == DESC.package and lit["PARAMETERS_FILE"] == DESC.parameters_file.name
    assert [n["name"] for n in lit["NODES"]] == [n.name for n in DESC.nodes]  # bring-up order
    for got, spec in zip(lit["NODES"], DESC.nodes, strict=True):
        assert got["executable"] == spec.executable
        assert got["parameters"] == spec.parameters and got["remappings"] == spec.remappings
        assert got["patches"] == spec.patches
    funcs = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in funcs
    imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names}
    assert {"LifecycleNode", "ChangeState", "OnStateTransition"} <= imported  # managed bring-up, in order


@needs_every_node
def test_graph_draws_every_node_and_topic():
    text = (ROOT / rig_generated.GRAPH_FILE).read_text()
    assert "```mermaid" in text and "flowchart LR" in text
    for n in DESC.nodes:
        assert f"{n.name}([" in text
    assert "Not yet drawn" not in text, "every node is written"
    for src, dst, label, _ in rig_generated.graph_edges(DESC):
        assert f"{src} " in text and f'|"{label}"| {dst}' in text


# ---------------------------------------------------------------------------------------------------------
# The description and the command lines
# ---------------------------------------------------------------------------------------------------------
def test_node_commands_run_what_ros2_run_runs():
    sc = scenario.load("elevator_step")
    for n in DESC.nodes:
        cmd = rig_description.node_command(DESC, n, scenario=sc, clock="realtime")
        assert cmd[0].endswith(f"/lib/tifs_vss/{n.executable}") and os.access(cmd[0], os.X_OK)
        assert f"__node:={n.name}" in cmd and "clock_mode:=realtime" in cmd and "scenario:=elevator_step" in cmd
        assert "frame_rate:=100.0" in cmd and str(DESC.parameters_file) in cmd


def test_the_gust_patch_is_a_remapping():
    mc = DESC.node("model_computer")
    assert rig_description.patch_remappings(mc, {"model_gust_source": "canned"}) == {
        "/model/gust_input": "/gust/canned"
    }
    assert rig_description.patch_remappings(mc, {"model_gust_source": "measured"}) == {
        "/model/gust_input": "/gust/estimate"
    }
    assert rig_description.patch_remappings(mc, {"model_gust_source": "none"}) == {}
    with pytest.raises(ConfigError, match="one of"):
        rig_description.patch_remappings(mc, {"model_gust_source": "taped"})


@pytest.mark.parametrize(
    "edit, expected",
    [
        (
            lambda t: t.replace("{name: safety_trip, executable: safety_trip}", "{name: feel_system, executable: x}"),
            "unique node names",
        ),
        (
            lambda t: t.replace(
                "{name: airframe, executable: airframe, frame_master: true}", "{name: airframe, executable: airframe}"
            ),
            "exactly one frame master",
        ),
        (lambda t: t.replace("clock: lockstep", "clock: fast"), "one of ['lockstep', 'realtime']"),
        (lambda t: t.replace("patches: {model_gust_source:", "patches: {gust_source:"), "a patch of"),
        (lambda t: t.replace("recorder: {value: -10,", "recorder: {value: -30,"), "recorder"),
    ],
)
def test_a_bad_rig_description_is_a_one_line_config_error(tmp_path, edit, expected):
    p = tmp_path / "rig.yaml"
    p.write_text(edit((ROOT / "config" / "rig.yaml").read_text()))
    (tmp_path / "nodes.yaml").write_text((ROOT / "config" / "nodes.yaml").read_text())
    with pytest.raises(ConfigError) as err:
        rig_description.load(p)
    assert expected in str(err.value) and "\n" not in str(err.value)


def test_describe_exit():
    assert (
        rig_processes.describe_exit(0) == "exit status 0"
        and rig_processes.describe_exit(-9) == "killed by signal SIGKILL"
    )


# ---------------------------------------------------------------------------------------------------------
# Whole-rig runs: real processes over DDS
# ---------------------------------------------------------------------------------------------------------
def _tifs_rig(args, env, timeout=300):
    return subprocess.run(
        [sys.executable, "-m", "tifs_vss.cli", "rig", *args], env=env, capture_output=True, text=True, timeout=timeout
    )


@pytest.mark.slow
@needs_every_node
def test_a_node_refusing_its_parameter_stops_the_rig_with_status_2(tmp_path, ros_env):
    out = tmp_path / "run"
    proc = _tifs_rig(["--no-record", "--out", str(out), "--param", "feel_system:stall_timeout=0.0"], ros_env)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    # the default layout hosts feel_system in the composed process: that process stops, and says why
    hosts = DESC.processes()
    host = next(p for p, nodes in hosts.items() if "feel_system" in nodes)
    what = "node feel_system" if hosts[host] == ("feel_system",) else f"process {host} ({', '.join(hosts[host])})"
    assert f"{what} stopped at start-up (exit status 2)" in proc.stdout, proc.stdout
    assert "feel_system: parameter 'stall_timeout': got 0.0, expected a value in [0.05, 600] s" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == 2
    assert all(rc == 0 for n, rc in summary["exit_codes"].items() if n not in hosts[host])


class RigRun:
    """`tifs rig` as a child process, its output read line by line, with this test as a second observer."""

    started: list[RigRun] = []  # closed after each test (_no_rig_outlives_its_test)

    def __init__(self, args, env, out_dir):
        import threading

        RigRun.started.append(self)

        self.out_dir = out_dir
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "tifs_vss.cli", "rig", "--out", str(out_dir), *args],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append(line)

    def wait_line(self, text, timeout=120):
        from tifs_vss.rig.graph_client import wait_for

        assert wait_for(lambda: any(text in x for x in self.lines) or self.proc.poll() is not None, timeout)
        assert any(text in x for x in self.lines), self.output

    @property
    def output(self):
        return "".join(self.lines)

    def children(self):
        """``(pid, argv)`` of the rig's child processes, read from /proc (ps truncates long command lines)."""
        for stat in Path("/proc").glob("[0-9]*/stat"):
            try:
                if int(stat.read_text().rsplit(")", 1)[1].split()[1]) != self.proc.pid:
                    continue
                args = [a.decode() for a in stat.with_name("cmdline").read_bytes().split(b"\0") if a]
            except (OSError, ValueError, IndexError):
                continue  # the process ended while we looked
            yield int(stat.parent.name), args

    def node_pids(self):
        """The process of each node of the rig by node name (a composed process: every node it hosts)."""
        out = {}
        for pid, args in self.children():
            for i, a in enumerate(args):
                if a.endswith("/lib/tifs_vss/vss_container"):  # the nodes it hosts follow, up to --ros-args
                    hosted = args[i + 1 : args.index("--ros-args")] if "--ros-args" in args else args[i + 1 :]
                    out.update((h.partition(":")[2] or h, pid) for h in hosted)
            for n in DESC.nodes:
                if any(a.endswith(f"/lib/tifs_vss/{n.executable}") for a in args):
                    out[n.name] = pid
        return out

    def recorder_pid(self):
        """The rig's recorder process (``tifs record``), or None."""
        return next((pid for pid, args in self.children() if "tifs_vss.cli" in args and "record" in args), None)

    def close(self):
        """Leave nothing running on the test domain, whatever the test did: Ctrl-C, then SIGKILL."""
        if self.proc.poll() is not None:
            return
        pids = self.node_pids()
        self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        for pid in pids.values():
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def finish(self, timeout=180):
        try:
            rc = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.send_signal(signal.SIGINT)
            rc = self.proc.wait(timeout=60)
        self._reader.join(timeout=5)
        return rc, json.loads((self.out_dir / "summary.json").read_text())


@pytest.fixture(autouse=True)
def _no_rig_outlives_its_test():
    """A failed test must not leave its rig flying on the session's domain for the next test to see."""
    yield
    while RigRun.started:
        RigRun.started.pop().close()


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat")
    return stat.exists() and stat.read_text().split()[2] != "Z"


# Bounds on the following errors of the elevator step (Figure 5.1 input, -1 deg automatic elevator at 3 s,
# engaged at 1 s): what this rig achieves with the synthesized gains, measured max |e| at about a fifth of
# each bound, and far inside the safety trip's following-error limits (config/safety.yaml).
FOLLOWING_BOUNDS = {  # error: (max |e| bound, display unit)
    "e_theta": (0.1, "deg"),
    "e_alpha": (0.5, "deg"),
    "e_q": (0.5, "deg/s"),
    "e_n_z": (0.05, "g"),
    "e_airspeed": (1.0, "kt"),
    "e_beta": (0.1, "deg"),
    "e_phi": (0.1, "deg"),
    "e_p": (0.1, "deg/s"),
    "e_r": (0.1, "deg/s"),
}


@pytest.mark.slow
@needs_every_node
def test_the_rig_flies_the_elevator_step_in_lockstep_within_bounds(tmp_path, ros_env):
    run = RigRun(["--scenario", "elevator_step", "--duration", "6"], ros_env, tmp_path / "run")
    rc, summary = run.finish()
    assert rc == 0, run.output
    sc = scenario.load("elevator_step")
    fe = summary["following_errors"]
    assert fe["_frames"]["engaged"] == 600 - sc.engage_frame, "engaged at the scenario's frame, never tripped"
    assert fe["_frames"]["following"] == 600 - sc.engage_frame - 1  # the law flies from the next frame on
    for name, (bound, unit) in FOLLOWING_BOUNDS.items():
        assert fe[name]["unit"] == unit and fe[name]["max_abs"] < bound, (name, fe[name])
    assert all(rc == 0 for rc in summary["exit_codes"].values()), summary["exit_codes"]
    assert "following errors over 499 engaged frames" in run.output and "outputs: summary" in run.output
    # the same flight in the batch simulator: its frames are the rig's, and so are its statistics
    sim = batch.run_scenario("elevator_step", batch.Settings(duration=6.0), keep_records=False).following_summary()
    assert sim["_frames"]["following"] == fe["_frames"]["following"]
    for q in ("q", "theta", "alpha", "n_z", "p", "phi", "beta", "r"):
        assert fe[f"e_{q}"]["rms"] == pytest.approx(sim[q]["rms"], rel=1e-9, abs=1e-15), q
        assert fe[f"e_{q}"]["max_abs"] == pytest.approx(sim[q]["peak"], rel=1e-9, abs=1e-15), q
    assert summary["latency"]["pilot_to_servo"]["n"] == 600
    if "bag" in summary:  # the recorder (tifs_vss.rig.recorder) wrote the run
        assert Path(summary["bag"]).exists() and summary["recorder"]["status"] == 0


@pytest.mark.slow
@needs_every_node
def test_no_frame_flies_before_a_late_recorder_hears_every_topic(tmp_path, ros_env):
    """A recorder late to match the graph's publishers: it is frozen (SIGSTOP) as soon as it has its subscriptions
    and the rig has gone on to bring the nodes up, before any node publishes, and thawed 10 s later, or as soon as
    the graph has flown 200 frames without it. The rig must not fly a frame the recorder cannot hear: nothing flies
    while it is frozen, and the bag holds every frame from 0 to the last of every topic that was published. (A rig
    that released the graph without waiting lost the head of every topic and still said "no drops".)"""
    from tifs_vss.io import bag
    from tifs_vss.nodes.framework import message_type, topic_qos
    from tifs_vss.rig.graph_client import GraphClient, wait_for

    n = 300
    client = GraphClient("test_late_recorder")
    frames: list[int] = []
    client.subscribe("/tifs/state", message_type("tifs"), lambda m: frames.append(m.frame), topic_qos("tifs"))
    run = RigRun(["--scenario", "elevator_step", "--duration", f"{n / 100:g}"], ros_env, tmp_path / "run")
    pid = None

    def recorder_ready_and_rig_on():  # the rig's own node comes up once the recorder's ready line is read
        subs = client.node.get_subscriptions_info_by_topic("/vss/engage_enable")
        return any(i.node_name == "tifs_recorder" for i in subs) and "tifs_rig" in client.node_names()

    try:
        assert wait_for(recorder_ready_and_rig_on, 120), run.output
        pid = run.recorder_pid()
        os.kill(pid, signal.SIGSTOP)
        assert client.count_publishers("/tifs/state") == 0, "frozen before the graph publishes"
        thaw = time.monotonic() + 10.0  # late by 10 s (Fast DDS keeps a silent participant for 20 s)
        wait_for(lambda: max(frames, default=-1) >= 200 or time.monotonic() > thaw, 30)
        flown_while_frozen = max(frames, default=-1)
        os.kill(pid, signal.SIGCONT)
        rc, summary = run.finish()
    finally:
        if pid is not None:
            try:
                os.kill(pid, signal.SIGCONT)
            except ProcessLookupError:
                pass
        client.close()
    assert flown_while_frozen == -1, f"the graph flew to frame {flown_while_frozen} while the recorder was frozen"
    assert rc == 0, run.output
    assert "the recorder hears 16 publishers on 16 topics and sees 8 nodes" in run.output, run.output
    assert summary["recorder"] == {"status": 0, "dropped": 0, "losses": []}, summary["recorder"]
    reader = bag.BagReader(summary["bag"])
    published = {t for t, info in reader.topics().items() if info.message_count}
    assert set(reader.topics()) - published == {"/gust/canned", "/model/gust_input"}  # not fed in this scenario
    for topic in sorted(published):
        got = {m.header()[2] for m in reader.messages([topic])}
        assert set(range(n)) <= got, f"{topic}: frames {sorted(set(range(n)) - got)[:10]} not in the bag"


@pytest.mark.slow
@needs_every_node
def test_a_dump_trips_and_disengages(tmp_path, ros_env):
    from tifs_msgs.srv import Disengage
    from tifs_vss.io import convert
    from tifs_vss.nodes.framework import message_type, topic_qos
    from tifs_vss.rig.graph_client import GraphClient, wait_for

    run = RigRun(["--scenario", "elevator_step", "--duration", "6", "--no-record"], ros_env, tmp_path / "run")
    client = GraphClient("test_dump")
    status, servo = {}, {}
    client.subscribe("/vss/status", message_type("vss"), lambda m: status.setdefault(m.frame, convert.from_msg(m)),
                     topic_qos("vss"))  # fmt: skip
    client.subscribe("/vss/servo_states", message_type("servo"), lambda m: servo.setdefault(m.frame, m.vss_engaged),
                     topic_qos("servo"))  # fmt: skip
    try:
        run.wait_line("flying")
        assert wait_for(lambda: any(s.state == s.STATE_ENGAGED and k > 200 for k, s in list(status.items())), 120)
        resp = client.call(Disengage, "/vss/disengage", Disengage.Request(station="test_engineer"))
        assert resp.accepted, resp.reason
        rc, summary = run.finish()
    finally:
        client.close()
    assert rc == 1, run.output  # the run did not finish engaged
    tripped = sorted(k for k, s in list(status.items()) if s.state == s.STATE_TRIPPED)
    first = status[tripped[0]]
    assert first.cause == first.CAUSE_DUMP and first.trip_latched and not first.engage_light
    assert first.disengage_warning
    assert servo[first.frame] is False, "the servos revert to the safety pilot in the frame of the dump"
    assert all(not v for k, v in list(servo.items()) if k >= first.frame)
    assert "TRIP at frame" in run.output and all(rc == 0 for rc in summary["exit_codes"].values())


@pytest.mark.slow
@needs_every_node
def test_killing_a_node_trips_within_a_bounded_number_of_frames(tmp_path, ros_env):
    from tifs_vss.io import convert
    from tifs_vss.nodes.framework import message_type, topic_qos
    from tifs_vss.rig.graph_client import GraphClient, wait_for

    args = ["--scenario", "elevator_step", "--duration", "6", "--no-record", "--layout", rig_description.SEPARATE]
    run = RigRun(args, ros_env, tmp_path / "run")
    client = GraphClient("test_kill")
    status, gust = {}, []
    client.subscribe("/vss/status", message_type("vss"), lambda m: status.setdefault(m.frame, convert.from_msg(m)),
                     topic_qos("vss"))  # fmt: skip
    client.subscribe("/gust/estimate", message_type("gust"), lambda m: gust.append(m.frame), topic_qos("gust"))
    try:
        run.wait_line("flying")
        assert wait_for(lambda: any(s.state == s.STATE_ENGAGED and k > 200 for k, s in list(status.items())), 120)
        pids = run.node_pids()
        os.kill(pids["gust_estimator"], signal.SIGKILL)
        rc, summary = run.finish()
    finally:
        client.close()
    assert rc == 1
    assert "node gust_estimator died (killed by signal SIGKILL)" in run.output
    last_gust = max(gust)
    tripped = sorted(k for k, s in list(status.items()) if s.state == s.STATE_TRIPPED)
    assert tripped, "the VSS tripped"
    # config/safety.yaml stale_after_frames (3), plus the frame the trip acts in, plus FrameSync.resync_frames (10):
    # the frames the graph may run ahead of a node waiting out a lost input before that node jumps. The last gust
    # frame is the one this observer received, and frames the safety trip jumped over to rejoin the graph
    # (nodes/framework/ FrameSync._resync) are not computed by it. Measured here: 2 to 12 computed frames.
    bound = 3 + 1 + 10
    jumped = int(summary["diagnostics"]["safety_trip"].get("frames_jumped", 0))
    assert tripped[0] - last_gust - jumped <= bound, (last_gust, tripped[0], jumped, status[tripped[0]].message)
    assert status[tripped[0]].cause in (
        status[tripped[0]].CAUSE_DUMP, status[tripped[0]].CAUSE_NODE_LOST, status[tripped[0]].CAUSE_STALE,
    )  # fmt: skip
    others = {n: rc for n, rc in summary["exit_codes"].items() if n != "gust_estimator"}
    assert all(rc == 0 for rc in others.values()), f"{others}\n{run.output[-3000:]}"


@pytest.mark.slow
@needs_every_node
def test_killing_the_composed_process_trips_on_the_frame_watchdog(tmp_path, ros_env):
    """A killed process is every node it hosted: the frame master with the data nodes. No frame comes at all, so
    the safety trip's frame watchdog trips (its own process, as the servo emulation's) and the servos revert."""
    from tifs_vss.io import convert
    from tifs_vss.nodes.framework import message_type, topic_qos
    from tifs_vss.rig.graph_client import GraphClient, wait_for

    run = RigRun(["--scenario", "elevator_step", "--duration", "6", "--no-record"], ros_env, tmp_path / "run")
    client = GraphClient("test_kill_composed")
    status, servo = {}, {}
    client.subscribe("/vss/status", message_type("vss"), lambda m: status.setdefault(m.frame, convert.from_msg(m)),
                     topic_qos("vss"))  # fmt: skip
    client.subscribe("/vss/servo_states", message_type("servo"), lambda m: servo.__setitem__(m.frame, m.vss_engaged),
                     topic_qos("servo"))  # fmt: skip
    host = next(p for p, nodes in DESC.processes().items() if "airframe" in nodes)
    hosted = DESC.processes()[host]
    try:
        run.wait_line("flying")
        assert wait_for(lambda: any(s.state == s.STATE_ENGAGED and k > 200 for k, s in list(status.items())), 120)
        pids = run.node_pids()
        assert len({pids[n] for n in hosted}) == 1, pids  # one process hosts them all
        os.kill(pids["airframe"], signal.SIGKILL)
        rc, summary = run.finish()
    finally:
        client.close()
    assert rc == 1
    assert f"process {host} ({', '.join(hosted)}) died (killed by signal SIGKILL)" in run.output, run.output
    assert all(summary["exit_codes"][n] == -signal.SIGKILL for n in hosted), summary["exit_codes"]
    tripped = sorted(k for k, s in list(status.items()) if s.state == s.STATE_TRIPPED)
    assert tripped, "the VSS tripped"
    first = status[tripped[0]]
    assert "frame watchdog" in first.message or first.cause == first.CAUSE_DUMP, first.message
    assert not any(v for k, v in list(servo.items()) if k >= tripped[0]), "no servo state engaged after the trip"
    others = {n: rc for n, rc in summary["exit_codes"].items() if n not in hosted}
    assert all(rc == 0 for rc in others.values()), f"{others}\n{run.output[-3000:]}"


@pytest.mark.slow
@needs_every_node
def test_ctrl_c_stops_every_node_with_status_0_and_leaves_no_process(tmp_path, ros_env):
    run = RigRun(["--scenario", "elevator_step", "--no-record"], ros_env, tmp_path / "run")
    run.wait_line("flying")
    time.sleep(1.0)
    pids = run.node_pids()
    assert len(pids) == len(DESC.nodes), pids
    run.proc.send_signal(signal.SIGINT)  # what the terminal sends the rig on Ctrl-C
    rc, summary = run.finish(timeout=60)
    assert rc == 130, run.output
    assert summary["exit_codes"] == dict.fromkeys(summary["exit_codes"], 0) and len(summary["exit_codes"]) == 8
    time.sleep(0.5)
    assert [n for n, pid in pids.items() if _alive(pid)] == []
    # the rig's last recorded status may predate the safety trip's farewell (engage = false): the servos revert by
    # the heartbeat either way (test_reliability_faults); the summary's last state is not checked here
