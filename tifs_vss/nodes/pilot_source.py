"""The `pilot_source` node: the scripted evaluation pilot and safety pilot, and the canned-turbulence tape.

Step 1 of the frame (docs/architecture.md): on ``tifs[k]`` it plays the scenario at t_k (the batch simulator's
:class:`tifs_vss.core.sim.scenario.InputPlayer`) and publishes ``pilot[k]``, ``safety_pilot[k]``, ``auto[k]``
and ``canned_gust[k]`` (the report's "taped gust signal to the model", Section 2.5). ``pilot_input`` selects who
flies the evaluation cockpit: ``scenario``, ``keyboard``, ``joystick`` or the browser ``cockpit``. The sources,
their keys and axes, and a lost cockpit: docs/nodes_and_rig.md, Design notes: the nodes.

pygame, an optional package, is imported only for a joystick.
"""

from __future__ import annotations

import math
import os
import select
import sys
import termios
import threading
import time
import tty
from typing import Any

from ..core.contract import units
from ..core.contract.config import ConfigError
from ..core.sim import batch, factory
from .framework import Frame, Input, ParamSpec, VssNode, message_type, run_node

PILOT_INPUT_TOPIC = "/cockpit/pilot_input"  # the cockpit page's forces (tifs_msgs/PilotForces)

AXES = ("column_force", "wheel_force", "pedal_force")


class KeyboardPilot:
    """Keyboard to pilot forces [N]. Pure logic (:meth:`feed`) plus an optional reader thread on a tty."""

    KEYS = {
        "w": ("column_force", -1.0),  # push: nose down
        "s": ("column_force", +1.0),  # pull: nose up
        "a": ("wheel_force", -1.0),
        "d": ("wheel_force", +1.0),
        "q": ("pedal_force", -1.0),
        "e": ("pedal_force", +1.0),
    }

    def __init__(self, steps: dict[str, float], limits: dict[str, float]):
        self.steps, self.limits = steps, limits
        self.forces = dict.fromkeys(AXES, 0.0)
        self.presses = 0
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._fd: int | None = None
        self._saved: Any = None
        self._stop = threading.Event()

    def feed(self, chars: str) -> None:
        with self._lock:
            for c in chars.lower():
                if c == " ":
                    self.forces = dict.fromkeys(AXES, 0.0)
                    self.presses += 1
                elif c in self.KEYS:
                    axis, sign = self.KEYS[c]
                    lim = self.limits[axis]
                    self.forces[axis] = min(lim, max(-lim, self.forces[axis] + sign * self.steps[axis]))
                    self.presses += 1

    def current(self) -> dict[str, float]:
        with self._lock:
            return dict(self.forces)

    def start(self, fd: int) -> None:
        """Read keys from ``fd`` (the terminal) in a thread; cbreak mode so each key arrives alone."""
        self._fd = fd
        if os.isatty(fd):
            self._saved = termios.tcgetattr(fd)
            tty.setcbreak(fd)
        self._thread = threading.Thread(target=self._read, name="keyboard", daemon=True)
        self._thread.start()

    def _read(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self._fd], [], [], 0.1)
            if ready:
                data = os.read(self._fd, 64)
                if not data:
                    return
                self.feed(data.decode(errors="ignore"))

    def stop(self) -> None:
        self._stop.set()
        if self._saved is not None and self._fd is not None:
            termios.tcsetattr(self._fd, termios.TCSADRAIN, self._saved)
            self._saved = None


class JoystickPilot:
    """A joystick through pygame (optional): axes scaled to the maximum forces."""

    AXIS_MAP = {"wheel_force": 0, "column_force": 1, "pedal_force": 3}

    def __init__(self, limits: dict[str, float], index: int = 0):
        try:
            import pygame
        except ImportError:
            raise ConfigError(None, "pilot_input", "joystick", "pygame installed (pip install pygame)") from None
        pygame.init()
        pygame.joystick.init()
        if pygame.joystick.get_count() <= index:
            raise ConfigError(None, "joystick_index", index, f"a connected joystick ({pygame.joystick.get_count()})")
        self.pygame = pygame
        self.stick = pygame.joystick.Joystick(index)
        self.limits = limits

    def current(self) -> dict[str, float]:
        self.pygame.event.pump()
        out = {}
        for axis, i in self.AXIS_MAP.items():
            v = self.stick.get_axis(i) if i < self.stick.get_numaxes() else 0.0
            sign = -1.0 if axis == "column_force" else 1.0  # stick forward (negative axis) is a push
            out[axis] = sign * v * self.limits[axis]
        return out

    def stop(self) -> None:
        self.pygame.quit()


class CockpitPilot:
    """The browser cockpit's latest forces [N] and the link's freshness (receive time, steady clock)."""

    def __init__(self, limits: dict[str, float], timeout: float):
        self.limits, self.timeout = limits, float(timeout)
        self.forces = dict.fromkeys(AXES, 0.0)
        self.received = 0
        self.refused = 0
        self.lost_frames = 0
        self._last: float | None = None  # time.monotonic() of the newest sample
        self._lock = threading.Lock()

    def on_message(self, msg: Any) -> None:
        forces = {a: float(getattr(msg, a)) for a in AXES}
        if not all(math.isfinite(v) for v in forces.values()):
            self.refused += 1  # an unusable sample is no sign of life either
            return
        with self._lock:
            self.forces = {a: min(self.limits[a], max(-self.limits[a], v)) for a, v in forces.items()}
            self.received += 1
            self._last = time.monotonic()

    def link(self) -> str:
        """``waiting`` (never heard from), ``up`` or ``lost``."""
        with self._lock:
            last = self._last
        if last is None:
            return "waiting"
        return "up" if time.monotonic() - last <= self.timeout else "lost"

    def current(self) -> dict[str, float]:
        """The forces to fly: released while the pilot input is lost."""
        if self.link() == "lost":
            self.lost_frames += 1
            return dict.fromkeys(AXES, 0.0)
        with self._lock:
            return dict(self.forces)

    def age_frames(self, dt: float) -> int:
        """The lost page's age in frames of ``dt`` [s]; 0 while the link is up (or not yet heard from)."""
        with self._lock:
            last = self._last
        if last is None or self.link() != "lost":
            return 0
        return int((time.monotonic() - last) / dt)

    def stop(self) -> None:
        pass


class PilotSourceNode(VssNode):
    NAME = "pilot_source"
    DESCRIPTION = "scripted evaluation pilot, safety pilot and canned turbulence (plays config/scenarios)"
    INPUTS = (Input("tifs", trigger=True),)
    OUTPUTS = ("pilot", "safety_pilot", "auto", "canned_gust")
    PARAMETERS = (
        ParamSpec(
            "pilot_input",
            "scenario",
            description="who flies the evaluation cockpit",
            choices=("scenario", "keyboard", "joystick", "cockpit"),
        ),
        ParamSpec(
            "cockpit_timeout",
            1.0,
            "s",
            "cockpit: a page silent this long has lost the pilot input (the feel system's stall_timeout)",
            0.05,
            600.0,
        ),
        ParamSpec("keyboard_column_step", 5.0 * units.LBF, "N", "column force per key press", 0.1, 500.0),
        ParamSpec("keyboard_wheel_step", 5.0 * units.LBF, "N", "wheel force per key press", 0.1, 500.0),
        ParamSpec("keyboard_pedal_step", 10.0 * units.LBF, "N", "pedal force per key press", 0.1, 1000.0),
        ParamSpec("column_force_max", 100.0 * units.LBF, "N", "maximum column force (Table 7.1)", 1.0, 2000.0),
        ParamSpec("wheel_force_max", 100.0 * units.LBF, "N", "maximum wheel force (Table 7.1)", 1.0, 2000.0),
        ParamSpec("pedal_force_max", 200.0 * units.LBF, "N", "maximum pedal force (Table 7.1)", 1.0, 4000.0),
        ParamSpec("joystick_index", 0, "1", "pygame joystick number", 0, 15),
        ParamSpec("tifs_config", "tifs.yaml", description="the TIFS aircraft data (for the safety pilot's trim)"),
        ParamSpec("turbulence_config", "turbulence.yaml", description="turbulence settings (canned section)"),
    )

    def configure_block(self) -> None:
        settings = factory.Settings.from_parameters(self.params)
        self.scenario = factory.node_scenario(self.params["scenario"], settings, self.frame_rate)
        self.player = factory.build_input_player(self.scenario, factory.trim_tifs(self.scenario, settings))
        self.canned = factory.build_canned_turbulence(self.scenario, settings)
        limits = {a: self.params[f"{a}_max"] for a in AXES}
        self.interactive: Any = None
        mode = self.params["pilot_input"]
        if mode == "keyboard":
            steps = {
                "column_force": self.params["keyboard_column_step"],
                "wheel_force": self.params["keyboard_wheel_step"],
                "pedal_force": self.params["keyboard_pedal_step"],
            }
            self.interactive = KeyboardPilot(steps, limits)
            self.interactive.start(sys.stdin.fileno())
            self.get_logger().info("keyboard: w/s column, a/d wheel, q/e pedals, space releases")
        elif mode == "joystick":
            self.interactive = JoystickPilot(limits, self.params["joystick_index"])
        elif mode == "cockpit":
            self.interactive = CockpitPilot(limits, self.params["cockpit_timeout"])
            self._cockpit_sub = self.create_subscription(
                message_type("pilot"), PILOT_INPUT_TOPIC, self.interactive.on_message, 1
            )
            self.get_logger().info(f"cockpit: pilot forces from {PILOT_INPUT_TOPIC}")

    def cleanup_extra(self) -> None:
        sub = getattr(self, "_cockpit_sub", None)
        if sub is not None:
            self.destroy_subscription(sub)
            self._cockpit_sub = None
        if getattr(self, "interactive", None) is not None:
            self.interactive.stop()
            self.interactive = None

    def step(self, frame: Frame) -> dict[str, Any]:
        out = batch.pilot_source_output(self.player, self.canned, frame.k, self.dt, frame.inputs["tifs"])
        if self.interactive is not None:
            forces = self.interactive.current()
            pilot = out["pilot"]
            for axis, force in forces.items():
                setattr(pilot, axis, force)
            pilot.source = self.params["pilot_input"]
        return out

    def outputs_input_age(self, frame: Frame) -> int:
        """A lost cockpit page ages the frame by its own age (docs/nodes_and_rig.md)."""
        if isinstance(self.interactive, CockpitPilot):
            return max(frame.input_age, self.interactive.age_frames(self.dt))
        return frame.input_age

    def extra_diagnostics(self) -> dict[str, Any]:
        out: dict[str, Any] = {"pilot_input": self.params["pilot_input"]}
        kb = getattr(self, "interactive", None)
        if isinstance(kb, KeyboardPilot):
            out["keyboard_presses"] = kb.presses
            out.update({f"keyboard.{a}": round(v, 3) for a, v in kb.current().items()})
        if isinstance(kb, CockpitPilot):
            out.update({"cockpit_link": kb.link(), "cockpit_received": kb.received, "cockpit_refused": kb.refused})
            out["cockpit_lost_frames"] = kb.lost_frames
        return out


def main(argv=None) -> int:
    return run_node(PilotSourceNode, argv)


if __name__ == "__main__":
    sys.exit(main())
