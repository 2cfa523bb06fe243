"""Test set-up shared by every test module.

DDS stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), user data over UDP as in every process of the
project (tifs_vss/io/dds_transport.py), and each pytest session takes a ROS_DOMAIN_ID of its own, held by a lock
file, so that parallel runs on one machine never see each other.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

from tifs_vss.io import dds_transport
from tifs_vss.rig.ros_domain import take_domain

ROOT = Path(__file__).resolve().parents[1]
if "TIFS_TEST_DOMAIN" not in os.environ:
    os.environ["TIFS_TEST_DOMAIN"] = str(take_domain())
os.environ["ROS_DOMAIN_ID"] = os.environ["TIFS_TEST_DOMAIN"]
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
dds_transport.use_project_transport()  # the test process and every process it starts
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
os.environ["PYTHONUNBUFFERED"] = "1"
sys.path.insert(0, str(ROOT / "test"))

LONG = os.environ.get("TIFS_LONG_TESTS") == "1"


def pytest_collection_modifyitems(config, items):
    if LONG:
        return
    skip = pytest.mark.skip(reason="long trial: run with TIFS_LONG_TESTS=1 (make test-long)")
    for item in items:
        if "long" in item.keywords:
            item.add_marker(skip)


# No test is ever run twice to pass: a flaky test is a race to fix. pyproject.toml disables pytest-rerunfailures
# (installed as a colcon-core dependency); should any plugin still report a rerun, it is listed and fails the session.
_RERUNS: list[str] = []


def pytest_runtest_logreport(report):
    if report.outcome == "rerun":
        _RERUNS.append(f"{report.nodeid} ({report.when})")


def pytest_terminal_summary(terminalreporter):
    if _RERUNS:
        terminalreporter.section("reruns: not allowed, each one fails the session", red=True)
        for line in _RERUNS:
            terminalreporter.line(f"RERUN {line}")


def pytest_sessionfinish(session, exitstatus):
    if _RERUNS and exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT


@pytest.fixture()
def ros_env() -> dict[str, str]:
    """Environment for child processes: this session's domain, loopback only."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = os.environ["TIFS_TEST_DOMAIN"]
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env
