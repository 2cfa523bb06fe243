"""The patch panel: every topic typed, every signal with a unit from its message definition."""

from __future__ import annotations

import subprocess

from tifs_vss.core.contract import patch_panel


def test_every_signal_has_a_unit():
    panel = patch_panel.default()
    missing = [s.name for s in panel.signals.values() if not s.unit]
    assert not missing, missing


def test_names_follow_prefix_and_field():
    panel = patch_panel.default()
    s = panel.signal("servo.elevator.hinge_moment")
    assert s.topic == "/vss/servo_states" and s.unit == "N m" and s.source == "servo_emulator"
    assert panel.signal("tifs.q").unit == "rad/s"
    assert panel.signal("model_tcg.n_z").unit == "1"


def test_topics_are_unique():
    panel = patch_panel.default()
    topics = [t.topic for t in panel.topics.values()]
    assert len(topics) == len(set(topics))


def test_cli_prints_the_table():
    proc = subprocess.run(["tifs", "patch-panel", "--filter", "tifs."], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "| `tifs.q` | `/tifs/state` | `q` | rad/s | airframe |" in proc.stdout
