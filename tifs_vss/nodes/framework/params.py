"""Node parameters with unit and range (:class:`ParamSpec`) and the clock modes: a bad value stops start-up with
one line.

The rcl_interfaces descriptors are imported where they are built: the parameter specs import without a ROS
runtime.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

LOCKSTEP = "lockstep"
REALTIME = "realtime"
CLOCK_MODES = (LOCKSTEP, REALTIME)


# ----------------------------------------------------------------------------------------------------------
# Parameters
# ----------------------------------------------------------------------------------------------------------
class ParameterError(Exception):
    """A parameter value rejected at start-up: one line with the node, parameter, value and allowed range."""

    exit_status = 2


@dataclass(frozen=True)
class ParamSpec:
    """One ROS parameter of a node: default, unit, range or choices, and what it means.

    The type is the default's type (float, int, bool or str). ``low``/``high`` bound numbers (inclusive),
    ``choices`` bound strings. ``dynamic`` parameters may change while the node runs; all others are
    read-only after start-up, because a frame rate or a config file that changes mid-run has no meaning.
    """

    name: str
    default: float | int | bool | str
    unit: str = ""
    description: str = ""
    low: float | int | None = None
    high: float | int | None = None
    choices: tuple[str, ...] = ()
    dynamic: bool = False

    @property
    def kind(self) -> type:
        return type(self.default)

    def expected(self) -> str:
        """The allowed values, for messages: ``a value in [1, 1000] Hz``."""
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        if self.choices:
            return f"one of {list(self.choices)}"
        if self.low is not None or self.high is not None:
            lo = "-inf" if self.low is None else f"{self.low:g}"
            hi = "inf" if self.high is None else f"{self.high:g}"
            what = "an integer" if self.kind is int else "a value"
            return f"{what} in [{lo}, {hi}]{unit}"
        return {float: "a number", int: "an integer", bool: "true or false", str: "a string"}[self.kind] + unit

    def check(self, value: Any) -> str | None:
        """None if ``value`` is acceptable, else the reason."""
        kind = self.kind
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is bool:
            ok = isinstance(value, bool)
        elif kind is int:
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif kind is float:
            ok = isinstance(value, float) and math.isfinite(value)
        else:
            ok = isinstance(value, str)
        if not ok:
            return self.expected()
        if self.choices and value not in self.choices:
            return self.expected()
        if kind in (int, float):
            if (self.low is not None and value < self.low) or (self.high is not None and value > self.high):
                return self.expected()
        return None

    def descriptor(self):
        from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

        unit = f" [{self.unit}]" if self.unit else ""
        constraints = f"{self.expected()}"
        d = ParameterDescriptor(
            name=self.name,
            description=f"{self.description}{unit}",
            additional_constraints=constraints,
            read_only=not self.dynamic,
        )
        if self.kind is float and (self.low is not None or self.high is not None):
            d.floating_point_range = [
                FloatingPointRange(
                    from_value=float(-1e308 if self.low is None else self.low),
                    to_value=float(1e308 if self.high is None else self.high),
                    step=0.0,
                )
            ]
        if self.kind is int and (self.low is not None or self.high is not None):
            d.integer_range = [
                IntegerRange(
                    from_value=int(-(2**62) if self.low is None else self.low),
                    to_value=int(2**62 if self.high is None else self.high),
                    step=0,
                )
            ]
        return d


COMMON_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "clock_mode",
        LOCKSTEP,
        description="lockstep: compute frame k when all its inputs are in (sim time); realtime: wall clock",
        choices=CLOCK_MODES,
    ),
    ParamSpec("frame_rate", 100.0, "Hz", "VSS frame rate 1/dt (Section VIII: the data system's 100/s)", 1.0, 1000.0),
    ParamSpec("scenario", "elevator_step", description="scenario name in config/scenarios/ (model, condition, seed)"),
    ParamSpec(
        "stall_timeout",
        1.0,
        "s",
        "lockstep: wall time a started frame waits for a missing input before that input is declared lost",
        0.05,
        600.0,
    ),
    ParamSpec("diagnostics_period", 1.0, "s", "period of the /diagnostics report", 0.05, 60.0),
    ParamSpec(
        "executor",
        "events",
        description="rclpy executor: events (rclpy.experimental.EventsExecutor, about 3x less latency per hop "
        "here) or single (SingleThreadedExecutor)",
        choices=("single", "events"),
    ),
    ParamSpec("stale_warn_frames", 3, "frames", "input age that turns this node's diagnostics to WARN", 1, 100000),
    ParamSpec(
        "realtime_queue_depth",
        1,
        "samples",
        "real time: reader queue of each input (keep-last); a node that falls behind works off at most this "
        "many frames, then takes the newest, never a backlog of old frames (lockstep keeps the patch panel's "
        "depth: every frame counts; so do the links, see VssNode.EVERY_FRAME)",
        1,
        100,
    ),
    ParamSpec(
        "trigger_timeout_frames",
        10,
        "frames",
        "real time: a trigger this far behind the frame master's tifs is waited for no longer (a dead source; "
        "a merely late one is the safety trip's business, by data age)",
        1,
        100000,
    ),
)


def edit_distance(a: str, b: str) -> int:
    """Levenshtein distance, for 'did you mean'."""
    prev = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        cur = [i]
        for j, cb in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (ca != cb)))
        prev = cur
    return prev[-1]
