"""The rig's processes: one child process per process of the layout, each hosting one node or several, with
its log file, its exit, and the real-time scheduling the rig gives it (:mod:`tifs_vss.nodes.realtime`).
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import subprocess
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..nodes import realtime


def _die_with_parent() -> None:
    """In the child: SIGTERM when the rig dies (PR_SET_PDEATHSIG), so a killed rig leaves nothing behind."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)
    except OSError:
        pass


def describe_exit(returncode: int | None) -> str:
    """``exit status 2`` or ``killed by signal SIGKILL``."""
    if returncode is None:
        return "running"
    if returncode < 0:
        try:
            return f"killed by signal {signal.Signals(-returncode).name}"
        except ValueError:
            return f"killed by signal {-returncode}"
    return f"exit status {returncode}"


@dataclass(frozen=True)
class Scheduling:
    """How the rig runs its processes in real time: SCHED_FIFO priorities (empty: normal scheduling) and the
    environment that asks each process to lock its memory and the frame master to raise its loop."""

    priorities: Mapping[str, int]  # config/rig.yaml realtime.priorities (frame_master, servos, ...)
    lock_memory: bool = False
    note: str = ""  # one line: what was applied, or what is missing and how to grant it
    nice: Mapping[str, int] = field(default_factory=dict)  # of the processes of priority 0 (recorder, monitor)

    @classmethod
    def plan(cls, spec: Any, clock: str) -> Scheduling:
        """From config/rig.yaml's ``realtime`` section: applied in real time, if this user may."""
        if clock != "realtime" or spec.scheduling != "fifo":
            return cls({}, False, "")
        top = max(spec.priorities.values(), default=0)
        ok, why = realtime.fifo_permitted(top) if top else (False, "no priorities configured")
        if not ok:
            return cls(
                {},
                False,
                f"real-time scheduling not permitted ({why}); to permit it: {realtime.HOW_TO_GRANT}; "
                "flying at normal priority",
            )
        p = spec.priorities
        nice = {k: v for k, v in spec.nice.items() if not p.get(k)}
        text = ", ".join(f"{k} {v}" for k, v in p.items() if v)
        normal = ", ".join(f"{k} nice {nice.get(k, 0)}" for k, v in p.items() if not v)
        locked = "memory locked" if spec.lock_memory else "memory not locked"
        normal = f", normal scheduling ({normal})" if normal else ""
        note = f"real-time scheduling: SCHED_FIFO ({text}){normal}, {locked}"
        return cls(dict(p), spec.lock_memory, note, nice)

    @property
    def active(self) -> bool:
        return bool(self.priorities)

    def priority(self, kinds: Sequence[str]) -> int | None:
        """The priority of a process hosting nodes of these kinds (the highest of theirs)."""
        if not self.active:
            return None
        return max(self.priorities.get(k, self.priorities.get("nodes", 0)) for k in kinds) or None

    def env(self, base: Mapping[str, str] | None) -> dict[str, str] | None:
        """The environment of a child: ``TIFS_REALTIME`` when there is anything to ask."""
        if not self.active:
            return dict(base) if base is not None else None

        env = dict(base if base is not None else os.environ)
        ask = {"lock_memory": self.lock_memory, "frame_master_priority": self.priorities.get("frame_master")}
        env[realtime.ENV] = json.dumps(ask)
        return env

    def preexec(self, priority: int | None, nice: int | None = None) -> Callable[[], None]:
        """The child's set-up between fork and exec: die with the rig, then its priority or nice (all threads
        inherit)."""

        def setup() -> None:
            _die_with_parent()
            if priority or nice is not None:
                realtime.child_setup(priority, None, nice)

        return setup


class Child:
    """One process of the rig, hosting the nodes ``nodes`` (one, or several in a container), with its log file."""

    def __init__(
        self,
        name: str,
        nodes: Sequence[str],
        cmd: list[str],
        log_path: Path,
        env: Mapping[str, str] | None,
        terminal: bool = False,
        preexec: Callable[[], None] | None = None,
    ):
        self.name, self.nodes, self.cmd, self.log_path = name, tuple(nodes), cmd, log_path
        self.started = False  # answered its lifecycle services: its signal handlers are in place
        self._log = open(log_path, "w")  # closed in close()
        self._log.write("$ " + " ".join(cmd) + "\n")
        self._log.flush()
        self.popen = subprocess.Popen(
            cmd,
            stdin=None if terminal else subprocess.DEVNULL,  # the keyboard pilot reads the rig's terminal
            stdout=self._log,
            stderr=subprocess.STDOUT,
            env=dict(env) if env is not None else None,
            start_new_session=True,
            preexec_fn=preexec or _die_with_parent,
        )

    @property
    def what(self) -> str:
        """``node gust_estimator`` or ``process vss (airframe, pilot_source, ...)``, for messages."""
        if self.nodes == (self.name,):
            return f"node {self.name}"
        return f"process {self.name} ({', '.join(self.nodes)})"

    def poll(self) -> int | None:
        return self.popen.poll()

    def tail(self, n: int = 8) -> str:
        try:
            lines = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join("    " + x for x in lines[-n:])

    def close(self) -> None:
        self._log.close()
