"""Real-time scheduling of the rig's processes, as real rigs run: SCHED_FIFO priorities along the frame chain,
memory locked, CPU affinity -- when the user may set them, and one line saying what is missing when not.

The rig (``tifs rig --clock realtime``) applies ``config/rig.yaml``'s ``realtime`` section to every process it
starts, in real time only. How each is set, and why: docs/nodes_and_rig.md, Design notes: the nodes.
"""

from __future__ import annotations

import ctypes
import json
import os
import sys
import threading
from collections.abc import Sequence
from typing import Any

ENV = "TIFS_REALTIME"  # JSON: {"lock_memory": bool, "frame_master_priority": int}
MCL_CURRENT, MCL_FUTURE, MCL_ONFAULT = 1, 2, 4
HOW_TO_GRANT = (
    "run as root, give the interpreter CAP_SYS_NICE and CAP_IPC_LOCK (setcap cap_sys_nice,cap_ipc_lock+ep), or "
    "set an rtprio and memlock limit for the user (/etc/security/limits.d/: '@realtime - rtprio 90', "
    "'@realtime - memlock unlimited')"
)


def fifo_permitted(priority: int) -> tuple[bool, str]:
    """Whether this user may run threads SCHED_FIFO at ``priority``; if not, why (tried on a thread of its own)."""
    result: list[tuple[bool, str]] = []

    def probe() -> None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            result.append((True, ""))
        except (PermissionError, OSError) as exc:
            result.append((False, f"SCHED_FIFO priority {priority}: {exc.strerror}"))

    t = threading.Thread(target=probe, name="fifo-probe")
    t.start()
    t.join()
    return result[0]


def child_setup(priority: int | None, cpus: Sequence[int] | None, nice: int | None = None) -> None:
    """In the child between fork and exec (``preexec_fn``): affinity, then SCHED_FIFO ``priority``, or normal
    scheduling at ``nice``. Never raises (an exception here would fail the whole start): the rig checked the
    permission beforehand. Threads created later inherit both."""
    try:
        if cpus:
            os.sched_setaffinity(0, set(cpus))
        if priority:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        elif nice is not None:
            os.setpriority(os.PRIO_PROCESS, 0, nice)
    except OSError:
        pass


def settings() -> dict[str, Any]:
    """The process's real-time settings from ``TIFS_REALTIME`` (empty: none asked)."""
    text = os.environ.get(ENV, "")
    if not text:
        return {}
    try:
        value = json.loads(text)
    except ValueError:
        return {}
    return value if isinstance(value, dict) else {}


def lock_memory() -> str:
    """``mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT)``; '' or why it failed."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
    except OSError as exc:
        return f"mlockall: no libc ({exc})"
    if libc.mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) != 0:
        return f"mlockall: {os.strerror(ctypes.get_errno())}"
    return ""


def setup_process(name: str) -> None:
    """At the start of a node or recorder process: lock memory if ``TIFS_REALTIME`` asks (one line if denied)."""
    if settings().get("lock_memory"):
        why = lock_memory()
        if why:
            print(f"{name}: memory not locked ({why}); to permit it: {HOW_TO_GRANT}", file=sys.stderr)


def boost_thread(priority: int | None = None) -> int | None:
    """Raise the calling thread to SCHED_FIFO ``priority`` (default: ``TIFS_REALTIME``'s frame_master_priority)
    when its process runs SCHED_FIFO; the priority set, or None (nothing asked, or not permitted)."""
    prio = priority if priority is not None else settings().get("frame_master_priority")
    if not prio or os.sched_getscheduler(0) != os.SCHED_FIFO:
        return None
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(prio)))
    except OSError:
        return None
    return int(prio)


def describe(pid: int = 0) -> str:
    """``SCHED_FIFO 50, CPUs 0-1`` of a process (for the rig's report)."""
    policy = os.sched_getscheduler(pid)
    name = {os.SCHED_FIFO: "SCHED_FIFO", os.SCHED_RR: "SCHED_RR", os.SCHED_OTHER: "SCHED_OTHER"}.get(policy, "?")
    prio = os.sched_getparam(pid).sched_priority
    cpus = sorted(os.sched_getaffinity(pid))
    return f"{name} {prio}, CPUs {','.join(map(str, cpus))}"
