"""``main()`` of a node process: --help, init, construct, spin; a clean exit on SIGINT/SIGTERM.

rclpy is imported inside the functions that use it, so that the framework package (and its pure parts,
frame_sync and params) imports without it, as node.py allows."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import yaml

from ...core.contract import patch_panel as pp
from ...core.contract.config import ConfigError
from ...io import dds_transport
from .. import realtime
from .node import VssNode
from .params import ParameterError


# ----------------------------------------------------------------------------------------------------------
# main(): init, construct, spin; --help; clean exit on SIGINT/SIGTERM
# ----------------------------------------------------------------------------------------------------------
def usage(cls: type[VssNode]) -> str:
    """The --help text of a node: what it does, its topics and its parameters with unit and range."""
    panel = pp.default()
    lines = [
        f"usage: ros2 run tifs_vss {cls.NAME} [--help] [--ros-args -p name:=value --params-file FILE -r from:=to]",
        "",
        f"{cls.NAME}: {cls.DESCRIPTION}",
        "A lifecycle (managed) node: configure and activate it through its lifecycle services",
        f"(/{cls.NAME}/change_state), as `tifs rig` does.",
        "",
        "inputs:",
    ]
    for i in cls.INPUTS:
        t = panel.topics[i.prefix]
        tags = ", ".join(
            x for x, on in (("frame k-1", i.previous), ("trigger", i.trigger), ("optional", i.optional)) if on
        )
        lines.append(f"  {t.topic:28s} tifs_msgs/{t.type:16s} {i.prefix}{f' ({tags})' if tags else ''}")
    lines.append("outputs:")
    for prefix in cls.OUTPUTS:
        t = panel.topics[prefix]
        lines.append(f"  {t.topic:28s} tifs_msgs/{t.type:16s} {prefix} (QoS {t.qos})")
    lines.append(f"  {'/diagnostics':28s} diagnostic_msgs/DiagnosticArray")
    lines.append("parameters:")
    for spec in cls.all_parameters():
        unit = f" [{spec.unit}]" if spec.unit else ""
        lines.append(f"  {spec.name} = {spec.default!r}{unit}: {spec.description}; {spec.expected()}")
    return "\n".join(lines)


def _params_files(argv: Sequence[str]) -> list[str]:
    """The ``--params-file`` arguments of a ROS command line (named in a parameter error)."""
    return [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--params-file"]


def _bad_arguments(argv: Sequence[str], exc: Exception) -> str:
    """Why ROS could not parse the command line: the params file's YAML error with its line, else rcl's text."""
    for path in _params_files(argv):
        try:
            with open(path) as f:
                text = f.read()
            yaml.safe_load(text)
        except OSError as err:
            return f"{path}: {err.strerror}, expected a readable ROS parameter file"
        except yaml.YAMLError as err:
            mark = getattr(err, "context_mark", None) or getattr(err, "problem_mark", None)  # where it began
            if mark is None:
                return f"{path}: {err}, expected well-formed YAML"
            line = text.splitlines()[mark.line].strip() if mark.line < len(text.splitlines()) else ""
            problem = getattr(err, "problem", None) or "not YAML"
            return (
                f"{path}: line {mark.line + 1}: {line!r}: {problem}, expected well-formed YAML (a ROS parameter file)"
            )
    return f"{' '.join(str(exc).split())[:300]}, expected well-formed ROS arguments and parameter files"


def _cannot_start(name: str, exc: Exception) -> str:
    """One line for a node that ROS refused to create, with the DDS-security settings when they are the cause."""
    text = " ".join(str(exc).split())
    if os.environ.get("ROS_SECURITY_ENABLE", "").lower() == "true":
        strategy = os.environ.get("ROS_SECURITY_STRATEGY", "Permissive")
        keystore = os.environ.get("ROS_SECURITY_KEYSTORE", "")
        text += (
            f" [DDS security requested: ROS_SECURITY_ENABLE=true, ROS_SECURITY_STRATEGY={strategy}, "
            f"ROS_SECURITY_KEYSTORE={keystore!r}; see docs/reliability.md, DDS security]"
        )
    return f"{name}: cannot start: {text}"


def run_node(cls: type[VssNode], argv: Sequence[str] | None = None, executor_factory=None) -> int:
    """The ``main()`` of every node: --help, init, construct, spin; exits 0 on SIGINT/SIGTERM."""
    return run_nodes([(cls, None)], argv, executor_factory, prog=cls.NAME, help_text=lambda: usage(cls))


def run_nodes(
    nodes: Sequence[tuple[type[VssNode], str | None]],
    argv: Sequence[str] | None = None,
    executor_factory=None,
    *,
    prog: str,
    help_text: Callable[[], str],
    compose: Callable[[list[VssNode]], Any] | None = None,
) -> int:
    """The ``main()`` of a node process: --help, init, construct every node (class, name or None for its
    own), add them all to one executor, spin; on SIGINT/SIGTERM every node shuts down through its lifecycle
    and the process exits 0. One node is ``ros2 run tifs_vss <node>``; several are a composed process
    (:mod:`tifs_vss.nodes.container`), whose ``compose`` hook connects them before any is configured."""
    import rclpy
    from rclpy._rclpy_pybind11 import RCLError
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    argv = list(sys.argv if argv is None else argv)
    early = _help_or_bad_arguments(argv, prog, help_text)
    if early is not None:
        return early
    realtime.setup_process(prog)  # memory locked, when the rig asks for it (before any thread starts)
    dds_transport.use_project_transport()  # user data over UDP: no writer waits on a dead reader's shared memory
    # Our own handlers: a signal stops the spin loop, then the node shuts down through its lifecycle
    # (leaving the VSS disengaged and saying so on the wire) before the context goes away.
    stop = threading.Event()

    def on_signal(signum, _frame):
        stop.set()

    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as exc:  # e.g. ROS_SECURITY_STRATEGY=Enforce without the node's enclave in the keystore
        print(_cannot_start(prog, exc), file=sys.stderr)
        return ConfigError.exit_status
    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    made: list[VssNode] = []
    try:
        refused = _construct(nodes, argv, made)
        if refused is not None:
            return refused
        if compose is not None:
            compose(made)
        executor = _executor(made, executor_factory)
        try:
            while not stop.is_set() and rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        _shut_down(made, executor)
        return 0
    finally:
        for node in made:
            node.destroy_node()
        rclpy.try_shutdown()
        for s, h in old.items():
            signal.signal(s, h)


def _help_or_bad_arguments(argv: list[str], prog: str, help_text: Callable[[], str]) -> int | None:
    """The exit status when the command line asks for --help (0, help printed) or does not parse (one line,
    exit 2); None to go on."""
    from rclpy.utilities import remove_ros_args

    parser = argparse.ArgumentParser(prog=prog, add_help=False)
    parser.add_argument("--help", "-h", action="store_true")
    try:
        known, _ = parser.parse_known_args(remove_ros_args(argv)[1:])
    except Exception as exc:  # RCLInvalidROSArgsError: a params file or remapping that does not parse
        print(f"{prog}: config error: {_bad_arguments(argv, exc)}", file=sys.stderr)
        return ConfigError.exit_status
    if known.help:
        print(help_text())
        return 0
    return None


def _construct(nodes: Sequence[tuple[type[VssNode], str | None]], argv: list[str], made: list[VssNode]) -> int | None:
    """Construct every node into ``made``, in order; None when all were made, else the exit status of the first
    refused (its one line printed; the ones made before it stay in ``made`` to be destroyed)."""
    from rclpy._rclpy_pybind11 import RCLError

    for cls, name in nodes:
        try:
            made.append(cls(name) if name else cls())
        except ParameterError as exc:
            files = _params_files(argv)
            print(str(exc) + (f" (from {', '.join(files)})" if files else ""), file=sys.stderr)
            return ParameterError.exit_status
        except ConfigError as exc:
            print(f"{name or cls.NAME}: config error: {exc}", file=sys.stderr)
            return ConfigError.exit_status
        except RCLError as exc:  # the middleware refused the participant (security requested but unavailable)
            print(_cannot_start(name or cls.NAME, exc), file=sys.stderr)
            return ConfigError.exit_status
    return None


def _executor(made: list[VssNode], executor_factory=None) -> Any:
    """One executor holding every node: the factory given, else the events executor when every node's
    ``executor`` parameter asks for it, else rclpy's SingleThreadedExecutor."""
    from rclpy.executors import SingleThreadedExecutor

    if executor_factory is None and all(n.params.get("executor") == "events" for n in made):
        from rclpy.experimental import EventsExecutor

        executor_factory = EventsExecutor
    executor = (executor_factory or SingleThreadedExecutor)()
    for node in made:
        executor.add_node(node)
    return executor


def _shut_down(made: list[VssNode], executor: Any) -> None:
    """Every node through its lifecycle shutdown, the frame master (brought up last) first so that no frame
    starts as the others leave; then the last messages (the disengaged status) leave before the executor goes."""
    for node in reversed(made):
        if node.state_label in ("finalized",):
            continue
        try:
            node.trigger_shutdown()
        except Exception as exc:  # never leave without saying why
            print(f"{node.get_name()}: shutdown: {exc}", file=sys.stderr)
    end = time.monotonic() + 0.2
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
    executor.shutdown(timeout_sec=1.0)
