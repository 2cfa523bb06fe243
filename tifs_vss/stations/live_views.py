"""The rig's live views, started by ``tifs rig --cockpit`` and ``tifs rig --foxglove``, each its own process: the
evaluation cockpit (:mod:`tifs_vss.stations.cockpit.server`, Section VIII) on ``http://127.0.0.1:<port>/``, which
the rig waits for before it engages, and the Foxglove bridge (:mod:`tifs_vss.stations.foxglove_bridge`) on
``ws://127.0.0.1:<port>``. A view that dies is reported and the flight goes on (a dead cockpit loses the pilot
input, and the safety trip acts on that as on any lost input). The views: docs/cockpit.md.

Each view's modules (the cockpit's server and settings, the Foxglove bridge) are imported where that view starts:
one view runs without the other's (0.9 s for the cockpit's).
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from ..core.contract.config import ConfigError, Section
from ..rig.processes import Child


def feel_stall_timeout(parameters_file: Path, extra: dict[str, dict[str, Any]]) -> float:
    """The feel system's ``stall_timeout`` [s]: ``--param feel_system:stall_timeout=``, else the parameter
    file's ``feel_system`` or ``/**`` entry, else the node's default (1 s)."""
    if "stall_timeout" in extra.get("feel_system", {}):
        return float(extra["feel_system"]["stall_timeout"])
    sec = Section.open(parameters_file)
    for name in ("feel_system", "/**"):
        params = (sec.raw(name, required=False) or {}).get("ros__parameters", {}) or {}
        if "stall_timeout" in params:
            return float(params["stall_timeout"])
    return 1.0


class LiveViews:
    """The view processes of one rig run (``start``, ``before_engage``, ``stop``)."""

    def __init__(self, cockpit_port: int | None, foxglove_port: int | None, scenario: Any):
        self.cockpit_port, self.foxglove_port, self.scenario = cockpit_port, foxglove_port, scenario
        self.log_dir = Path(".")
        self.children: dict[str, Any] = {}
        self.urls: dict[str, str] = {}
        self.lost_after = 1.0

    @property
    def cockpit(self) -> bool:
        return self.cockpit_port is not None

    def pilot_parameters(self, parameters_file: Path, extra: dict[str, dict[str, Any]]) -> dict[str, Any]:
        """pilot_source's parameters for the cockpit: its forces, lost after the feel system's bound."""
        if not self.cockpit:
            return {}
        self.lost_after = feel_stall_timeout(parameters_file, extra)
        return {"pilot_input": "cockpit", "cockpit_timeout": self.lost_after}

    def start(self, say, log_dir: Path, env: Any = None) -> None:
        py = [sys.executable, "-m", "tifs_vss.cli"]
        plans = []
        if self.cockpit:
            from .cockpit import server, settings

            port = settings.load().port if self.cockpit_port < 0 else self.cockpit_port
            cmd = [*py, "cockpit", "--port", str(port), "--scenario", str(self.scenario.file)]
            plans.append(("cockpit", cmd + ["--lost-after", repr(self.lost_after)], server.READY_LINE))
        if self.foxglove_port is not None:
            from . import foxglove_bridge

            cmd = [sys.executable, "-m", "tifs_vss.stations.foxglove_bridge", "--port", str(self.foxglove_port)]
            plans.append(("foxglove", cmd, foxglove_bridge.READY_LINE))
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        for name, cmd, _ in plans:
            self.children[name] = Child(name, [], cmd, self.log_dir / f"{name}.log", env)
        for name, _, ready in plans:
            self.urls[name] = self._wait_ready(name, ready)
            say(f"{name}: {self.urls[name]} (log {self.log_dir / f'{name}.log'})")

    def _wait_ready(self, name: str, ready: str, timeout: float = 60.0) -> str:
        child = self.children[name]
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for line in child.log_path.read_text(errors="replace").splitlines():
                if line.startswith(ready):
                    return line[len(ready) :].strip()
            if child.poll() is not None:
                raise ConfigError(None, f"--{name}", "", f"a view that starts (it exited):\n{child.tail()}")
            time.sleep(0.05)
        raise ConfigError(None, f"--{name}", "", f"a view ready within {timeout:g} s")

    def before_engage(self, rig: Any) -> None:
        """With the cockpit: wait for the page (pilot_source hears it) before engaging."""
        if not self.cockpit:
            return
        from .cockpit import settings

        timeout = settings.load().page_timeout
        rig.say(f"open {self.urls['cockpit']} in a browser to fly; waiting for the page ({timeout:g} s)")
        rig._wait(
            "the cockpit page",
            lambda: (rig.client.diagnostic("pilot_source") or {}).get("cockpit_link") == "up",
            timeout,
        )
        rig.say("cockpit page connected: the evaluation pilot has the controls")

    def check(self, say) -> None:
        for name, c in list(self.children.items()):
            if c.poll() is not None and not getattr(c, "reported", False):
                c.reported = True
                say(f"the {name} view stopped ({c.poll()}); last lines of {c.log_path}:\n{c.tail()}")

    def stop(self) -> dict[str, int | None]:
        codes = {}
        for name, c in self.children.items():
            if c.poll() is None:
                c.popen.send_signal(signal.SIGINT)
            try:
                c.popen.wait(timeout=10)
            except subprocess.TimeoutExpired:
                c.popen.kill()
                c.popen.wait(timeout=5)
            codes[name] = c.popen.returncode
            c.close()
        self.children.clear()
        return codes
