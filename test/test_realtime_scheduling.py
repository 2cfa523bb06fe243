"""The real-time rig's scheduling (config/rig.yaml ``realtime``), applied to real child processes: the frame chain
SCHED_FIFO at its priority, the recorder and the rig's monitor at normal scheduling and their nice value (why:
config/rig.yaml and docs/performance.md, the kernel's fair server)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from tifs_vss.nodes import realtime
from tifs_vss.rig import description as rig_description
from tifs_vss.rig.processes import Scheduling

PROBE = (
    "import os; print(os.sched_getscheduler(0), os.sched_getparam(0).sched_priority, "
    "os.getpriority(os.PRIO_PROCESS, 0))"
)


def _probe(preexec) -> tuple[int, int, int]:
    out = subprocess.run([sys.executable, "-c", PROBE], preexec_fn=preexec, capture_output=True, text=True, check=True)
    policy, prio, nice = (int(x) for x in out.stdout.split())
    return policy, prio, nice


def test_the_recorder_and_monitor_are_not_fifo_and_say_their_nice():
    spec = rig_description.load().realtime
    assert spec.priorities["recorder"] == 0 and spec.priorities["monitor"] == 0
    sched = Scheduling.plan(spec, "realtime")
    if not sched.active:
        pytest.skip(sched.note)
    assert sched.priority(["recorder"]) is None and sched.priority(["monitor"]) is None
    assert sched.nice == {"recorder": -10, "monitor": -5}
    assert "normal scheduling (recorder nice -10, monitor nice -5)" in sched.note
    assert Scheduling.plan(spec, "lockstep").active is False  # never in lockstep


def test_a_child_runs_fifo_at_its_priority_or_normal_at_its_nice():
    ok, why = realtime.fifo_permitted(50)
    if not ok or os.geteuid() != 0:
        pytest.skip(f"needs SCHED_FIFO and a negative nice: {why or 'not root'}")
    sched = Scheduling.plan(rig_description.load().realtime, "realtime")
    policy, prio, _ = _probe(sched.preexec(sched.priority(["nodes"])))
    assert (policy, prio) == (os.SCHED_FIFO, 50)
    policy, prio, nice = _probe(sched.preexec(sched.priority(["recorder"]), sched.nice.get("recorder")))
    assert (policy, prio, nice) == (os.SCHED_OTHER, 0, -10)
