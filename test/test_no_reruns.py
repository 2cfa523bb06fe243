"""No test is run twice to pass (test/conftest.py): a session in which any test was rerun fails, and lists it.

pytest-rerunfailures is installed (colcon-core depends on it) and disabled by pyproject.toml's addopts; a user
who turns it back on (``-p rerunfailures --reruns 1``) still cannot make a session pass on a rerun.
"""

from __future__ import annotations

import os
import subprocess
import sys

from conftest import ROOT

FLIP = """
import pathlib

def test_fails_once(tmp_path_factory):
    mark = pathlib.Path(__file__).with_suffix(".ran")
    if not mark.exists():
        mark.write_text("")
        raise AssertionError("the first run fails")
"""


def _pytest(tmp_path, *args):
    (tmp_path / "test_flip.py").write_text(FLIP)
    env = {**os.environ, "PYTHONPATH": f"{ROOT / 'test'}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    cmd = [sys.executable, "-m", "pytest", "-c", str(ROOT / "pyproject.toml"), "--rootdir", str(tmp_path)]
    cmd += ["-p", "conftest", *args, str(tmp_path / "test_flip.py")]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300, cwd=tmp_path)


def test_a_test_that_passes_only_on_a_rerun_fails_the_session(tmp_path):
    proc = _pytest(tmp_path, "-p", "rerunfailures", "--reruns", "1")
    out = proc.stdout + proc.stderr
    assert "1 passed, 1 rerun" in out, out  # the plugin, turned back on, reran it and it passed
    assert proc.returncode == 1, out
    assert "RERUN test_flip.py::test_fails_once (call)" in out, out


def test_the_rerun_plugin_is_off_by_default(tmp_path):
    proc = _pytest(tmp_path)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 1 and "= 1 failed in" in out, out
    assert "RERUN" not in out and "rerunfailures" not in out, out  # not loaded: nothing ran twice
