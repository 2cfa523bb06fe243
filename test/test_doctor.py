"""``tifs doctor``, the pre-flight check (the checks in tifs_vss/rig/doctor.py, the command in
tifs_vss/cli/doctor.py), and its call from ``tifs rig`` before engage.

Static checks on the shipped configuration and on broken copies of it (no graph), then the graph checks against
a real graph (every node its own process over DDS, the reliability tests' shared graph): a healthy graph passes;
a node missing or not active, a QoS mismatch on a patch-panel link, and a wrong parameter (use_sim_time on one
node only) each fail, with the fix shown; ``Rig.preflight`` (what ``tifs rig`` runs before it engages) stops
the run on each.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
import yaml
from conftest import ROOT

from tifs_vss.core.sim import scenario as scenario_mod
from tifs_vss.rig import bringup as rig_mod
from tifs_vss.rig import description as rig_description
from tifs_vss.rig import doctor


@pytest.fixture(scope="module")
def desc():
    return rig_description.load()


@pytest.fixture(scope="module")
def sc(desc):
    return scenario_mod.load(desc.default_scenario)


@pytest.fixture(autouse=True, scope="module")
def _graph_released_at_module_end():
    """The shared graph must not outlive this module: later modules start nodes of the same names."""
    from reliability_graph import release_shared_graph

    yield
    release_shared_graph()


def _failed(findings, check=None):
    return [f for f in findings if f.failed and (check is None or f.check == check)]


def test_the_shipped_configuration_passes_the_static_checks(desc, sc):
    findings = doctor.static_checks(desc, sc)
    assert not _failed(findings), doctor.report(findings)
    checks = {f.check for f in findings}
    assert {"config", "parameters", "safety coverage"} <= checks
    coverage = next(f for f in findings if f.check == "safety coverage" and f.status == doctor.PASS)
    assert "8 servo channels, 9 structural and envelope limits" in coverage.detail


def test_a_misspelt_parameter_fails_with_the_right_spelling(desc, sc):
    findings = doctor.static_checks(desc, sc, {"feel_system": {"stall_timout": 2.0}})
    (f,) = _failed(findings, "parameters")
    assert "'stall_timout'" in f.detail and "ROS would ignore it" in f.detail
    assert "stall_timeout" in f.fix


def test_a_frame_watchdog_not_longer_than_the_stall_fails(desc, sc):
    findings = doctor.static_checks(desc, sc, {"safety_trip": {"frame_watchdog": 0.5}})
    (f,) = _failed(findings, "parameters")
    assert "frame_watchdog 0.5 s is not longer than stall_timeout 1.0 s" in f.detail and f.fix


def test_a_safety_configuration_without_the_tail_ellipse_fails_coverage(desc, sc, tmp_path):
    cfg = yaml.safe_load((ROOT / "config" / "safety.yaml").read_text())
    cfg["builtin"]["vertical_tail"]["enabled"] = False
    path = tmp_path / "safety_no_tail.yaml"
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    findings = doctor.static_checks(desc, sc, {"safety_trip": {"safety_config": str(path)}})
    (f,) = _failed(findings, "safety coverage")
    assert "vertical-tail load ellipse, eq. (4.19)" in f.detail
    assert f.fix == f"set builtin.vertical_tail.enabled: true in {path}"


def test_a_bad_configuration_value_fails_with_its_one_line(desc, sc, tmp_path):
    text = (ROOT / "config" / "servos.yaml").read_text()
    cfg = yaml.safe_load(text)
    cfg["heartbeat_timeout_frames"]["value"] = 0  # at least 1 frame
    path = tmp_path / "servos_bad.yaml"
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    findings = doctor.static_checks(desc, sc, {"servo_emulator": {"servo_config": str(path)}})
    (f,) = _failed(findings, "config")
    assert (
        "heartbeat_timeout_frames" in f.detail
        and str(path) in f.detail
        and "got 0, expected an integer in [1," in f.detail
    )


def test_tifs_doctor_static_cli(tmp_path):
    env = {**os.environ}
    cmd = [sys.executable, "-m", "tifs_vss.cli", "doctor", "--static"]
    ok = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert "doctor: 0 failed" in ok.stdout
    bad = subprocess.run([*cmd, "--param", "feel_system:stall_timout=2"], env=env, capture_output=True, text=True)
    assert bad.returncode == 2, bad.stdout + bad.stderr
    assert "[FAIL] parameters: feel_system: 'stall_timout'" in bad.stdout and "fix: spell it as one of" in bad.stdout


# --------------------------------------------------------------------------------------------------------
# Against a real graph
# --------------------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_the_graph_checks_pass_on_a_healthy_graph_and_fail_on_each_fault_with_its_fix(ros_env, tmp_path_factory):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from reliability_graph import shared_graph

    from tifs_vss.nodes.framework import message_type
    from tifs_vss.rig.graph_client import wait_for

    g = shared_graph(ros_env, tmp_path_factory.mktemp("graph"))
    g.new_flight()
    r, client = g.rig, g.client
    nodes = r.nodes()

    # healthy: every check passes, here, through the CLI and as the rig's pre-flight check
    healthy = doctor.graph_checks(client, g.desc, nodes)
    assert not _failed(healthy), doctor.report(healthy)
    assert {"nodes active", "QoS", "type hashes", "publishers", "parameters", "clock"} <= {f.check for f in healthy}
    links = next(f for f in healthy if f.check == "QoS")
    assert int(links.detail.split()[0]) >= 30, links.detail  # every publisher-subscription pair was checked
    cli = subprocess.run(
        [sys.executable, "-m", "tifs_vss.cli", "doctor"], env=ros_env, capture_output=True, text=True, timeout=120
    )
    assert cli.returncode == 0 and "doctor: 0 failed" in cli.stdout, cli.stdout + cli.stderr
    assert r.preflight(), "tifs rig's pre-flight check passes"

    # a QoS mismatch: a best-effort publisher on a reliable patch-panel link (and a second publisher)
    pub = client.publisher(
        "/tifs/air_data", message_type("air"), QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    )
    try:
        assert wait_for(lambda: client.count_publishers("/tifs/air_data") >= 2, 10.0)
        found = doctor.graph_checks(client, g.desc, nodes)
        qos = _failed(found, "QoS")
        assert qos and all("/tifs/air_data" in f.detail for f in qos), doctor.report(found)
        assert any("offers best_effort/volatile" in f.detail and "topic_qos('air')" in f.fix for f in qos)
        pairs = [f for f in qos if "tifs_rig -> safety_trip incompatible" in f.detail]
        assert pairs and "Best effort publisher and reliable subscription" in pairs[0].detail, doctor.report(qos)
        assert pairs[0].fix == "publish from tifs_rig with the patch panel's frame profile (reliable/volatile)"
        (extra,) = _failed(found, "publishers")
        assert "expected only airframe" in extra.detail and "stop the extra publisher" in extra.fix
        with pytest.raises(rig_mod.RigError) as exc:
            r.preflight()
        assert exc.value.status == 1 and "fix:" in str(exc.value)
    finally:
        client.node.destroy_publisher(pub)

    # a wrong parameter: use_sim_time on one node only (the clock mode is no longer one for all)
    assert client.set_parameter("gust_estimator", "use_sim_time", True) == (True, "")
    try:
        found = doctor.graph_checks(client, g.desc, nodes)
        (clock,) = _failed(found, "clock")
        assert "use_sim_time differs across nodes" in clock.detail and "'gust_estimator': True" in clock.detail
        assert "set use_sim_time alike on every node" in clock.fix
    finally:
        assert client.set_parameter("gust_estimator", "use_sim_time", False) == (True, "")

    # a node not active, and a node missing (killed: DDS still lists it for its lease, its services are gone)
    assert client.change_state("model_computer", "deactivate", 20.0)
    os.kill(g.pid("feel_system"), signal.SIGKILL)
    try:
        g.rig.children["feel_system"].popen.wait(timeout=10)
        found = doctor.check_active(client, [n.name for n in nodes])
        by_node = {f.detail.split()[0]: f for f in _failed(found)}
        assert set(by_node) == {"model_computer", "feel_system"}, doctor.report(found)
        assert by_node["model_computer"].detail == "model_computer is inactive"
        assert by_node["model_computer"].fix.endswith("`ros2 lifecycle set /model_computer activate`")
        assert "not answering its lifecycle services" in by_node["feel_system"].detail
        assert by_node["feel_system"].fix.startswith("start feel_system: `ros2 run tifs_vss feel_system`")
    finally:
        g.new_flight()  # the killed node restarted, every node active again
    assert not _failed(doctor.graph_checks(client, g.desc, nodes))
