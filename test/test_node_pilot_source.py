"""The pilot_source node over DDS plays the scenario exactly as the InputPlayer does (the batch simulator's
player), the canned-turbulence tape as the TurbulenceSource does, and takes a person at a real terminal."""

from __future__ import annotations

import os
import pty
import subprocess

import pytest
from node_harness import NodeUnderTest, ros2_run, same, trimmed_frame, wait_matched

from tifs_vss.core.blocks import turbulence
from tifs_vss.core.contract import units
from tifs_vss.core.sim import factory, scenario

pytestmark = pytest.mark.ros


def safety_pilot_positions(sc):
    """The safety pilot's controls: the TIFS trimmed at the scenario's condition."""
    return factory.safety_pilot_positions(factory.trim_tifs(sc, factory.Settings()))


def test_pilot_source_plays_the_scenario_like_the_player(ros_env):
    sc = scenario.load("elevator_doublet")  # Figure 5.2: +-15 lb column doublet at 3 s, 1 s each half
    player = scenario.InputPlayer(sc, base={"safety_pilot": safety_pilot_positions(sc)})
    node = NodeUnderTest(
        "pilot_source",
        ["tifs"],
        ["pilot", "safety_pilot", "auto"],
        ros_env,
        {"scenario": "elevator_doublet", "clock_mode": "realtime"},
    )
    frames = list(range(0, 520, 4))  # real time computes on each trigger, so every 4th frame is enough here
    try:
        node.bring_up()
        for i, k in enumerate(frames):
            node.send("tifs", trimmed_frame(k)["tifs"])
            node.wait("pilot", i + 1)
        node.wait("auto", len(frames))
        for prefix in ("pilot", "safety_pilot", "auto"):
            for got, k in zip(node.received[prefix], frames, strict=True):
                assert got.frame == k and same(got, player.frame(k, k * 0.01)[prefix]) == [], (prefix, k)
        forces = {g.frame: g.column_force for g in node.received["pilot"]}
        assert forces[296] == 0.0 and forces[300] == pytest.approx(15 * units.LBF) and forces[400] < 0
        assert node.received["safety_pilot"][0].elevator == pytest.approx(safety_pilot_positions(sc).elevator)
    finally:
        rc, out = node.stop()
    assert rc == 0, out


def test_pilot_source_plays_the_canned_tape(ros_env, tmp_path):
    text = (scenario.scenario_dir() / "elevator_step.yaml").read_text()
    text = text.replace("name: elevator_step", "name: canned_step").replace(
        "model_source: none", "model_source: canned"
    )
    path = tmp_path / "canned_step.yaml"
    path.write_text(text)
    sc = scenario.load(path)
    tape = turbulence.TurbulenceSource.from_config(
        "canned", overrides=sc.turbulence_overrides("canned"), seed=[sc.seed, turbulence.BLOCK_ID_CANNED_TURBULENCE]
    )
    node = NodeUnderTest("pilot_source", ["tifs"], ["canned_gust"], ros_env, {"scenario": str(path)})
    try:
        node.bring_up()
        for k in range(80):
            tifs = trimmed_frame(k)["tifs"]
            node.send("tifs", tifs)
            expected = tape.step(0.01, tifs.airspeed, tifs.altitude, frame=k, stamp=k * 0.01)
            got = node.wait("canned_gust", k + 1)[k]
            assert same(got, expected) == [], k
        assert got.source == got.SOURCE_CANNED and got.w_g != 0.0
    finally:
        rc, out = node.stop()
    assert rc == 0, out


def test_keyboard_pilot_on_a_real_terminal(ros_env):
    """A pseudo-terminal stands in for the keyboard: 's' pulls, 'd' rolls right, space releases."""
    from tifs_vss.io import convert
    from tifs_vss.nodes.framework import message_type, topic_qos
    from tifs_vss.rig.graph_client import GraphClient, wait_for

    master, slave = pty.openpty()
    cmd = [ros2_run("pilot_source"), "--ros-args", "-p", "pilot_input:=keyboard", "-p", "diagnostics_period:=0.2"]
    proc = subprocess.Popen(cmd, stdin=slave, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=ros_env, text=True)
    os.close(slave)
    client = GraphClient("test_keyboard")
    got = []
    sub = client.subscribe(
        "/cockpit/pilot_forces", message_type("pilot"), lambda m: got.append(convert.from_msg(m)), topic_qos("pilot")
    )
    pub = client.publisher("/tifs/state", message_type("tifs"), topic_qos("tifs"))
    try:
        assert wait_for(lambda: client.get_state("pilot_source", 0.5) == "unconfigured", 30)
        assert client.change_state("pilot_source", "configure") and client.change_state("pilot_source", "activate")
        wait_matched({"tifs": pub}, {"pilot": sub}, 20, "pilot_source")
        os.write(master, b"ssd")
        assert wait_for(lambda: (d := client.diagnostic("pilot_source")) and d.get("keyboard_presses") == "3", 10)
        pub.publish(convert.to_msg(trimmed_frame(1)["tifs"]))
        assert wait_for(lambda: got, 10)
        step = 5 * units.LBF
        assert got[-1].column_force == pytest.approx(2 * step) and got[-1].wheel_force == pytest.approx(step)
        assert got[-1].source == "keyboard"
        os.write(master, b" ")
        assert wait_for(lambda: (d := client.diagnostic("pilot_source")) and d.get("keyboard_presses") == "4", 10)
        pub.publish(convert.to_msg(trimmed_frame(2)["tifs"]))
        assert wait_for(lambda: len(got) >= 2, 10)
        assert got[-1].column_force == 0.0 and got[-1].wheel_force == 0.0
    finally:
        proc.send_signal(2)
        rc = proc.wait(timeout=15)
        out = proc.stdout.read()
        client.close()
        os.close(master)
    assert rc == 0, out
