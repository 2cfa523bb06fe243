"""``tifs rig``: the hardware-in-the-loop rig against emulated servos, from one rig description.

``tifs rig --scenario <name> [--clock lockstep|realtime] [--servos emulated|zenoh[:endpoint]]``

1. reads ``config/rig.yaml`` (nodes, executables, parameters, remappings, bring-up order) and the scenario;
2. starts every node as its own OS process, running the executable ``ros2 run tifs_vss <exe>`` runs
   (``<prefix>/lib/tifs_vss/<exe>`` through the ament index), each in a session of its own so that a
   Ctrl-C reaches the rig alone and the rig stops the nodes in order; stdout and stderr go to a log per node;
3. configures every node, then activates every node, through the standard lifecycle services, in the order
   of the description (the frame master, the airframe, last; it holds at frame 0 until released). With a
   recorder (:mod:`tifs_vss.rig.recorder`, started and ready before the nodes are brought up) no frame is published
   before the recorder hears it: the frame master is activated (and publishes frame 0) only once the
   recorder has matched every publisher of the recorded topics of the other nodes and sees every node, and
   the graph is released only once it has matched the frame master's publishers too;
4. waits until the graph is healthy: every node active, OK on ``/diagnostics`` and done with frame 0;
5. engages (``/vss/engage``, ``at_frame`` from the scenario) -- refused unless every node is active --
   and releases the frame master to fly the scenario, holding at its last frame;
6. prints a following-error summary and the stick-force-to-servo latency, and says where its outputs went;
7. stops cleanly: lets every node finish the last frame, disengages, SIGINT to every node, each exits with
   status 0, none is left behind; then stops the recorder and reads its counts.

If a node dies the rig trips the VSS (a dump from station "rig"), says which node died and how (exit status
or signal) and exits with status 1; a trip of the safety trip during the run also ends it with status 1.
Shutdown or any error always ends disengaged: every node leaves the VSS disengaged on its way out.
A flight whose bag lost data (any frame from 0 to the last missing on a frame topic, or a recorder that
failed) says so on its last line and ends with status 3 (:data:`DATA_LOST`) where it would have ended with 0,
unless ``--allow-drops``.

The same description generates ``launch/rig.launch.py`` (:func:`launch_source`) and the graph picture
``docs/graph.md`` (:func:`graph_markdown`), so the three cannot drift.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..core import patch_panel as pp
from ..core import scenario as scenario_mod
from ..core import signals
from ..core.config import ConfigError, Section, repo_root
from .processes import Child, Scheduling, describe_exit

HELP = "run the hardware-in-the-loop rig: every VSS node as a process, lifecycle bring-up, engage, fly, record"
RIG_FILE = "rig.yaml"
CLOCKS = ("lockstep", "realtime")
LAUNCH_FILE = Path("launch") / "rig.launch.py"
GRAPH_FILE = Path("docs") / "graph.md"
DATA_LOST = 3  # exit status: flown, but the bag lost data


# ----------------------------------------------------------------------------------------------------------
# The rig description
# ----------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class NodeSpec:
    name: str
    executable: str
    parameters: dict[str, Any] = field(default_factory=dict)
    remappings: dict[str, str] = field(default_factory=dict)
    patches: dict[str, str] = field(default_factory=dict)  # patch name -> the topic it re-patches
    frame_master: bool = False
    role: str = ""  # "servos": replaced by the remote servo link with --servos zenoh


SEPARATE = "separate"  # the layout that is always there: every node a process of its own
ALONE = ("safety_trip", "servos")  # a node of these names or roles never shares its process (the fail-safe chain)
PRIORITY_KEYS = ("frame_master", "servos", "safety_trip", "nodes", "recorder", "monitor")
NICE_KEYS = ("recorder", "monitor")  # processes that may run at normal scheduling (priority 0), at this nice


@dataclass(frozen=True)
class RealtimeSpec:
    """config/rig.yaml ``realtime``: SCHED_FIFO priorities and memory locking of the real-time rig."""

    scheduling: str = "none"  # fifo | none
    lock_memory: bool = False
    priorities: dict[str, int] = field(default_factory=dict)
    nice: dict[str, int] = field(default_factory=dict)  # of the processes of priority 0 (normal scheduling)


@dataclass(frozen=True)
class RigDescription:
    package: str
    default_scenario: str
    clock: str
    parameters_file: Path
    nodes: tuple[NodeSpec, ...]
    record_enabled: bool
    record_topics: tuple[str, ...] | None  # None: every patch-panel topic
    record_directory: Path
    timeouts: dict[str, float]
    file: str
    layouts: dict[str, dict[str, tuple[str, ...]]] = field(default_factory=dict)  # layout -> process -> nodes
    layout: str = SEPARATE
    realtime: RealtimeSpec = field(default_factory=RealtimeSpec)

    def node(self, name: str) -> NodeSpec:
        for n in self.nodes:
            if n.name == name:
                return n
        raise KeyError(name)

    @property
    def frame_master(self) -> NodeSpec:
        return next(n for n in self.nodes if n.frame_master)

    def processes(self, layout: str | None = None) -> dict[str, tuple[str, ...]]:
        """Process name -> the names of the nodes it hosts, in bring-up order; ``separate``: one per node."""
        layout = layout or self.layout
        if layout == SEPARATE:
            return {n.name: (n.name,) for n in self.nodes}
        if layout not in self.layouts:
            raise ConfigError(self.file, "layout", layout, f"one of {sorted({SEPARATE, *self.layouts})}")
        return dict(self.layouts[layout])


def load(path: str | os.PathLike = RIG_FILE) -> RigDescription:
    """Load and check the rig description; a bad value is a one-line ConfigError."""
    sec = Section.open(path)
    panel = pp.default()
    nodes = []
    raw_nodes = sec.raw("nodes")
    if not isinstance(raw_nodes, list) or not raw_nodes:
        raise sec.error("nodes", raw_nodes, "a non-empty list of nodes")
    for i, item in enumerate(raw_nodes):
        n = Section(item, sec.file, sec.key(f"nodes[{i}]"))
        params = n.raw("parameters", required=False, default={}) or {}
        remaps = n.raw("remappings", required=False, default={}) or {}
        patches = n.raw("patches", required=False, default={}) or {}
        for label, value in (("parameters", params), ("remappings", remaps), ("patches", patches)):
            if not isinstance(value, dict):
                raise n.error(label, value, "a mapping")
        for patch in patches:
            if patch not in panel.patches:
                raise n.error("patches", patch, f"a patch of config/patch_panel.yaml ({sorted(panel.patches)})")
        nodes.append(
            NodeSpec(
                name=n.text("name"),
                executable=n.text("executable"),
                parameters=dict(params),
                remappings={str(k): str(v) for k, v in remaps.items()},
                patches={str(k): str(v) for k, v in patches.items()},
                frame_master=n.flag("frame_master", default=False),
                role=n.text("role", default=""),
            )
        )
        n.finish()
    names = [n.name for n in nodes]
    if len(set(names)) != len(names):
        raise sec.error("nodes", names, "unique node names")
    if sum(n.frame_master for n in nodes) != 1 or not nodes[-1].frame_master:
        raise sec.error("nodes", names, "exactly one frame master, brought up last")
    rec = sec.section("record")
    topics = rec.raw("topics", default="all")
    if topics != "all" and not (isinstance(topics, list) and all(isinstance(t, str) for t in topics)):
        raise rec.error("topics", topics, "'all' or a list of patch-panel prefixes or topics")
    t = sec.section("timeouts")
    timeouts = {k: t.si(k, "time") for k in ("start", "transition", "healthy", "frame_progress", "stop")}
    layouts = _load_layouts(sec, nodes)
    layout = sec.text("layout", default=SEPARATE)
    if layout != SEPARATE and layout not in layouts:
        raise sec.error("layout", layout, f"one of {sorted({SEPARATE, *layouts})}")
    rt = sec.section("realtime", required=False)
    prio = rt.section("priorities", required=False)
    nice = rt.section("nice", required=False)
    realtime = RealtimeSpec(
        scheduling=rt.choice("scheduling", ("fifo", "none"), default="none"),
        lock_memory=rt.flag("lock_memory", default=False),
        priorities={k: prio.integer(k, default=0, bounds=(0, 99)) for k in PRIORITY_KEYS if prio.has(k)},
        nice={k: nice.integer(k, default=0, bounds=(-20, 19)) for k in NICE_KEYS if nice.has(k)},
    )
    desc = RigDescription(
        package=sec.text("package"),
        default_scenario=sec.text("default_scenario"),
        clock=sec.choice("clock", CLOCKS),
        parameters_file=Path(sec.file).parent / sec.text("parameters_file"),
        nodes=tuple(nodes),
        record_enabled=rec.flag("enabled", default=True),
        record_topics=None if topics == "all" else tuple(topics),
        record_directory=Path(rec.text("directory", default="out/rig")),
        timeouts=timeouts,
        file=str(sec.file),
        layouts=layouts,
        layout=layout,
        realtime=realtime,
    )
    sec.finish()
    return desc


def _load_layouts(sec: Section, nodes: list[NodeSpec]) -> dict[str, dict[str, tuple[str, ...]]]:
    """``layouts``: every node in exactly one process of each layout; the safety trip and the servos alone."""
    raw = sec.raw("layouts", required=False, default={}) or {}
    if not isinstance(raw, dict):
        raise sec.error("layouts", raw, "a mapping of layout names to {process: [node, ...]}")
    names = [n.name for n in nodes]
    out: dict[str, dict[str, tuple[str, ...]]] = {}
    for layout, processes in raw.items():
        key = f"layouts.{layout}"
        if layout == SEPARATE:
            raise sec.error(key, layout, "another name (separate is every node a process of its own, always there)")
        if not isinstance(processes, dict) or not processes:
            raise sec.error(key, processes, "a mapping {process: [node, ...]}")
        hosted: list[str] = []
        for proc, members in processes.items():
            if not isinstance(members, list) or not members or not all(m in names for m in members):
                raise sec.error(f"{key}.{proc}", members, f"a list of the rig's nodes ({names})")
            alone = [m for m in members if m in ALONE or nodes[names.index(m)].role in ALONE]
            if alone and len(members) > 1:
                raise sec.error(f"{key}.{proc}", members, f"{alone[0]} in a process of its own (the fail-safe chain)")
            hosted += members
        if sorted(hosted) != sorted(names):
            raise sec.error(key, sorted(hosted), f"every node of the rig in exactly one process ({sorted(names)})")
        out[str(layout)] = {str(proc): tuple(sorted(m, key=names.index)) for proc, m in processes.items()}
    return out


def patch_remappings(node: NodeSpec, selection: Mapping[str, str], panel: pp.PatchPanel | None = None) -> dict:
    """Remappings of a node's patched inputs: ``{patched topic: selected source topic}`` (none: no remap)."""
    panel = panel or pp.default()
    out = {}
    for patch, topic in node.patches.items():
        options = panel.patches[patch]["options"]
        choice = selection.get(patch, panel.patches[patch]["default"])
        if choice not in options:
            raise ConfigError(None, f"patches.{patch}", choice, f"one of {sorted(options)}")
        if options[choice]:
            out[topic] = options[choice]
    return out


def executable_path(package: str, executable: str) -> Path:
    """What ``ros2 run <package> <executable>`` runs: ``<prefix>/lib/<package>/<executable>``."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = Path(get_package_prefix(package))
    except PackageNotFoundError:
        raise ConfigError(None, "package", package, "a package on AMENT_PREFIX_PATH (source scripts/env.sh)") from None
    exe = prefix / "lib" / package / executable
    if not os.access(exe, os.X_OK):
        raise ConfigError(None, "executable", str(exe), f"an executable of {package} (ros2 run layout)")
    return exe


def node_command(
    desc: RigDescription,
    node: NodeSpec,
    *,
    scenario: scenario_mod.Scenario,
    clock: str,
    extra: Mapping[str, Any] | None = None,
) -> list[str]:
    """The command line of one node: the ros2-run executable with --ros-args parameters and remappings."""
    cmd = [str(executable_path(desc.package, node.executable)), "--ros-args", "-r", f"__node:={node.name}"]
    cmd += ["--params-file", str(desc.parameters_file)]
    for k, v in node_parameters(node, scenario=scenario, clock=clock, extra=extra).items():
        cmd += ["-p", f"{k}:={_ros_value(v)}"]
    remaps = dict(node.remappings)
    remaps.update(patch_remappings(node, {"model_gust_source": scenario.gust.model_source}))
    for a, b in remaps.items():
        cmd += ["-r", f"{a}:={b}"]
    return cmd


def node_parameters(
    node: NodeSpec, *, scenario: scenario_mod.Scenario, clock: str, extra: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """Every parameter the rig sets on a node: clock, scenario, frame rate, the description's, the run's."""
    params = {"clock_mode": clock, "scenario": scenario.name, "frame_rate": float(scenario.frame_rate)}
    params.update(node.parameters)
    params.update(extra or {})
    return params


def process_command(
    desc: RigDescription,
    nodes: list[NodeSpec],
    *,
    scenario: scenario_mod.Scenario,
    clock: str,
    extra: Mapping[str, Mapping[str, Any]] | None = None,
    params_path: Path | None = None,
) -> list[str]:
    """The command line of one process: :func:`node_command` for a node alone; for several, the container
    (``ros2 run tifs_vss vss_container``) with the nodes' parameters in a generated params file (a section per
    node, written to ``params_path``) and their remappings prefixed with the node's name, as rcl reads them."""
    extra = extra or {}
    if len(nodes) == 1:
        return node_command(desc, nodes[0], scenario=scenario, clock=clock, extra=extra.get(nodes[0].name))
    import yaml

    if params_path is None:
        raise ValueError("a composed process needs a params file path")
    sections = {
        n.name: {"ros__parameters": node_parameters(n, scenario=scenario, clock=clock, extra=extra.get(n.name))}
        for n in nodes
    }
    params_path.write_text(yaml.safe_dump(sections, sort_keys=False))
    cmd = [str(executable_path(desc.package, "vss_container"))]
    cmd += [n.executable if n.name == n.executable else f"{n.executable}:{n.name}" for n in nodes]
    cmd += ["--ros-args", "--params-file", str(desc.parameters_file), "--params-file", str(params_path)]
    for n in nodes:
        remaps = dict(n.remappings)
        remaps.update(patch_remappings(n, {"model_gust_source": scenario.gust.model_source}))
        for a, b in remaps.items():
            cmd += ["-r", f"{n.name}:{a}:={b}"]
    return cmd


def _ros_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


# ----------------------------------------------------------------------------------------------------------
# The node classes, for the drawing (their INPUTS/OUTPUTS are the truth about the wiring)
# ----------------------------------------------------------------------------------------------------------
def node_class(executable: str) -> type | None:
    """The VssNode subclass behind an executable, or None while the node is not written."""
    from ..nodes.container import node_class as of_executable

    return of_executable(executable)


def graph_edges(desc: RigDescription, model_gust_source: str | None = None) -> list[tuple[str, str, str, str]]:
    """(source node, destination node, label, kind) for every connection; kind: frame, feedback or patch."""
    panel = pp.default()
    by_prefix = {}
    for n in desc.nodes:
        cls = node_class(n.executable)
        for prefix in getattr(cls, "OUTPUTS", ()):
            by_prefix[prefix] = n.name
    patch_options = panel.patches["model_gust_source"]["options"]
    edges = []
    for n in desc.nodes:
        cls = node_class(n.executable)
        for i in getattr(cls, "INPUTS", ()):
            topic = panel.topics[i.prefix].topic
            if topic in n.patches.values():
                for option, source_topic in patch_options.items():
                    if not source_topic:
                        continue
                    src_prefix = next(p for p, t in panel.topics.items() if t.topic == source_topic)
                    if src_prefix in by_prefix and model_gust_source in (None, option):
                        edges.append((by_prefix[src_prefix], n.name, f"{source_topic} ({option})", "patch"))
                continue
            if i.prefix in by_prefix:
                edges.append((by_prefix[i.prefix], n.name, topic, "feedback" if i.previous else "frame"))
    return edges


def graph_markdown(desc: RigDescription) -> str:
    """docs/graph.md: the node graph as a Mermaid flowchart (GitHub renders it), drawn from the description."""
    panel = pp.default()
    lines = [
        "# The VSS node graph",
        "",
        f"Generated from `config/{Path(desc.file).name}` and the nodes' declared inputs and outputs by",
        "`tifs rig --write-generated`; `test/test_rig.py` fails if it is out of date. Solid arrows carry frame k,",
        "dashed arrows the k-1 feedbacks of docs/architecture.md, dotted arrows the patch-panel choices for the",
        "model's gust input (measured, canned or none, set by the scenario). Every arrow is a DDS topic.",
        "",
        "```mermaid",
        "flowchart LR",
    ]
    missing = []
    for n in desc.nodes:
        label = n.name + ("<br/>(frame master, /clock)" if n.frame_master else "")
        lines.append(f'  {n.name}(["{label}"])')
        if node_class(n.executable) is None:
            missing.append(n.name)
    for src, dst, label, kind in graph_edges(desc):
        arrow = {"frame": "-->", "feedback": "-.->", "patch": "-.->"}[kind]
        lines.append(f'  {src} {arrow}|"{label}"| {dst}')
    lines.append('  rig[/tifs rig/] -. "/vss/engage, /vss/disengage, /vss/reset_trip" .-> safety_trip')
    lines.append("```")
    lines += ["", "## Topics", "", _topic_table(panel)]
    if missing:
        lines += ["", f"Not yet drawn (node not written): {', '.join(missing)}."]
    return "\n".join(lines) + "\n"


def _topic_table(panel: pp.PatchPanel) -> str:
    from ..cli.patch_panel import markdown_topics

    return markdown_topics(panel)


# ----------------------------------------------------------------------------------------------------------
# The launch file, generated
# ----------------------------------------------------------------------------------------------------------
def launch_source(desc: RigDescription) -> str:
    """launch/rig.launch.py: the same nodes, parameters, remappings and bring-up order, for ROS 2 users."""
    panel = pp.default()
    nodes = [
        {
            "name": n.name,
            "executable": n.executable,
            "parameters": dict(n.parameters),
            "remappings": dict(n.remappings),
            "patches": dict(n.patches),
        }
        for n in desc.nodes
    ]
    patches = {name: dict(p["options"]) for name, p in panel.patches.items() if name == "model_gust_source"}
    master = desc.frame_master.name
    return f'''"""The VSS rig for ROS 2 installations: `ros2 launch tifs_vss rig.launch.py scenario:=elevator_step`.

GENERATED from config/{Path(desc.file).name} by `tifs rig --write-generated`; do not edit (test/test_rig.py
checks it is in sync). It starts the same executables with the same parameters and remappings as `tifs rig`,
configures every node and then activates every node in the same order, the frame master last. The frame
master holds at frame 0; engage and release it as `tifs rig` does:

    ros2 service call /vss/engage tifs_msgs/srv/Engage "{{station: test_engineer, at_frame: 100}}"
    ros2 param set /{master} hold_frame -1

Not run in this repository's CI (launch_ros is not installable from PyPI); `tifs rig` is the tested path.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.events import matches_action
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode
from launch_ros.event_handlers import OnStateTransition
from launch_ros.events.lifecycle import ChangeState
from lifecycle_msgs.msg import Transition

PACKAGE = {desc.package!r}
PARAMETERS_FILE = {desc.parameters_file.name!r}
NODES = {_pretty(nodes)}
PATCHES = {_pretty(patches)}


def _bring_up(context):
    share = get_package_share_directory(PACKAGE)
    params_file = os.path.join(share, "config", PARAMETERS_FILE)
    common = {{
        "clock_mode": LaunchConfiguration("clock_mode").perform(context),
        "scenario": LaunchConfiguration("scenario").perform(context),
        "frame_rate": float(LaunchConfiguration("frame_rate").perform(context)),
    }}
    selection = {{name: LaunchConfiguration(name).perform(context) for name in PATCHES}}
    actions, lifecycle = [], {{}}
    for spec in NODES:
        remappings = list(spec["remappings"].items())
        for patch, topic in spec["patches"].items():
            source = PATCHES[patch][selection[patch]]
            if source:
                remappings.append((topic, source))
        node = LifecycleNode(
            package=PACKAGE,
            executable=spec["executable"],
            name=spec["name"],
            namespace="",
            parameters=[params_file, common, spec["parameters"]],
            remappings=remappings,
            output="screen",
        )
        lifecycle[spec["name"]] = node
        actions.append(node)

    def change(name, transition):
        return EmitEvent(
            event=ChangeState(lifecycle_node_matcher=matches_action(lifecycle[name]), transition_id=transition)
        )

    names = [spec["name"] for spec in NODES]
    for i, name in enumerate(names):
        last = i + 1 == len(names)
        after_configure = change(names[0], Transition.TRANSITION_ACTIVATE) if last else change(
            names[i + 1], Transition.TRANSITION_CONFIGURE
        )
        actions.append(
            RegisterEventHandler(
                OnStateTransition(
                    target_lifecycle_node=lifecycle[name],
                    start_state="configuring",
                    goal_state="inactive",
                    entities=[after_configure],
                )
            )
        )
        if not last:
            actions.append(
                RegisterEventHandler(
                    OnStateTransition(
                        target_lifecycle_node=lifecycle[name],
                        start_state="activating",
                        goal_state="active",
                        entities=[change(names[i + 1], Transition.TRANSITION_ACTIVATE)],
                    )
                )
            )
    actions.append(change(names[0], Transition.TRANSITION_CONFIGURE))
    return actions


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument("scenario", default_value={desc.default_scenario!r}),
            DeclareLaunchArgument("clock_mode", default_value={desc.clock!r}, choices={list(CLOCKS)!r}),
            DeclareLaunchArgument("frame_rate", default_value="100.0"),
            DeclareLaunchArgument(
                "model_gust_source",
                default_value={panel.patches["model_gust_source"]["default"]!r},
                choices={sorted(patches["model_gust_source"])!r},
            ),
            OpaqueFunction(function=_bring_up),
        ]
    )
'''


def _pretty(value: Any) -> str:
    """A Python literal, one node per line (stable, so the generated file diffs well)."""
    if isinstance(value, list):
        return "[\n" + "".join(f"    {item!r},\n" for item in value) + "]"
    if isinstance(value, dict):
        return "{\n" + "".join(f"    {k!r}: {v!r},\n" for k, v in value.items()) + "}"
    return repr(value)


def _ruff(text: str, rel: Path) -> str:
    """The generated Python as the project's formatter and import sorter write it (the lint test covers it)."""
    import shutil

    ruff = shutil.which("ruff") or str(Path(sys.executable).parent / "ruff")
    for args in (["check", "--fix", "--select", "I", "--quiet"], ["format", "--quiet"]):
        proc = subprocess.run(
            [ruff, *args, "--stdin-filename", str(rel), "-"],
            input=text,
            capture_output=True,
            text=True,
            cwd=repo_root(),
            check=False,
        )
        if proc.returncode not in (0, 1) or not proc.stdout:
            raise RuntimeError(f"ruff {args[0]} failed on the generated {rel}: {proc.stderr.strip()}")
        text = proc.stdout
    return text


def generated_files(desc: RigDescription) -> dict[Path, str]:
    """The generated files and their text: launch/rig.launch.py (formatted) and docs/graph.md."""
    return {LAUNCH_FILE: _ruff(launch_source(desc), LAUNCH_FILE), GRAPH_FILE: graph_markdown(desc)}


def write_generated(desc: RigDescription, root: Path | None = None) -> list[Path]:
    """Write launch/rig.launch.py and docs/graph.md; returns the paths written."""
    root = root or repo_root()
    out = []
    for rel, text in generated_files(desc).items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
        out.append(p)
    return out


# ----------------------------------------------------------------------------------------------------------
# The run
# ----------------------------------------------------------------------------------------------------------
class RigError(Exception):
    """The rig could not go on; ``status`` is the exit status to end with."""

    def __init__(self, message: str, status: int = 1):
        super().__init__(message)
        self.status = status


class Rig:
    """One run of the rig. :meth:`run` returns the exit status."""

    def __init__(
        self,
        desc: RigDescription,
        scenario: scenario_mod.Scenario,
        *,
        clock: str,
        servos: str = "emulated",
        out_dir: Path | None = None,
        record: bool = True,
        extra_params: Mapping[str, Mapping[str, Any]] | None = None,
        env: Mapping[str, str] | None = None,
        log: Any = None,
        layout: str | None = None,
        views: Any = None,
        allow_drops: bool = False,
    ):
        self.desc, self.scenario, self.clock, self.servos = desc, scenario, clock, servos
        self.allow_drops = allow_drops
        self.layout = layout or desc.layout
        desc.processes(self.layout)  # a layout the description does not have: ConfigError now
        stamp = time.strftime("%Y%m%d-%H%M%S")
        self.out_dir = Path(out_dir or (repo_root() / desc.record_directory / f"{scenario.name}_{clock}_{stamp}"))
        self.record = record and desc.record_enabled
        self.extra_params = {k: dict(v) for k, v in (extra_params or {}).items()}
        self.env = dict(env) if env is not None else None
        self.log = log or sys.stdout
        self.children: dict[str, Child] = {}  # process name -> its process (one node, or several composed)
        self.host: dict[str, str] = {}  # node name -> the name of the process hosting it
        self.scheduling = Scheduling({}, False, "")
        self.servo_box: Child | None = None  # --servos zenoh: the rig's own servo box process
        self._servo_plan: Any = None
        self.client: Any = None
        self.monitor: Any = None  # rig_monitor.Monitor, from bring-up
        self.recorder: Any = None
        self.stop_requested = threading.Event()
        self.trip: Any = None
        self.exit_codes: dict[str, int | None] = {}
        self.engage_grace_frames = int(round(1.0 * scenario.frame_rate))  # an engage must happen within 1 s
        self.trip_wait = 5.0  # [s] for the trip to show after a dump (nodes.yaml stall_timeout is 1 s)
        self.views = views  # live_views.LiveViews: --cockpit, --foxglove
        if views is not None:
            pilot = views.pilot_parameters(desc.parameters_file, self.extra_params)
            self.extra_params.setdefault("pilot_source", {}).update(pilot)

    def say(self, text: str) -> None:
        print(f"tifs rig: {text}", file=self.log, flush=True)

    # -- bring-up ----------------------------------------------------------------------------------------
    def nodes(self) -> list[NodeSpec]:
        out = []
        for n in self.desc.nodes:
            if n.role == "servos" and self.servos != "emulated":
                out.append(self._remote_servos(n))
            else:
                out.append(n)
        return out

    def _remote_servos(self, n: NodeSpec) -> NodeSpec:
        """--servos zenoh[:endpoint]: the VSS side of the Zenoh servo link replaces the emulator node.

        ``zenoh``: the rig starts a servo box on this machine (loopback, a free port); ``zenoh:<endpoint>``:
        the box (``tifs servo-box``) runs on the servo host (docs/zenoh.md) and the rig only starts the bridge.
        """
        from ..nodes.zenoh_servo_bridge import servo_link_plan

        if self._servo_plan is None:
            self._servo_plan = servo_link_plan(self.servos, certs=os.environ.get("TIFS_ZENOH_CERTS", ""))
        params = {**dict(n.parameters), **self._servo_plan.bridge_parameters}
        return NodeSpec(
            "zenoh_servo_bridge", "zenoh_servo_bridge", params, n.remappings, n.patches, n.frame_master, n.role
        )

    def node_names(self) -> list[str]:
        """Every node of the run, in bring-up order (the frame master last)."""
        return [n.name for n in self.nodes()]

    def processes(self) -> dict[str, list[NodeSpec]]:
        """Process name -> the nodes it hosts (the layout's; the servo link in place of the emulator)."""
        by_name = {n.name: n for n in self.desc.nodes}
        out: dict[str, list[NodeSpec]] = {}
        for proc, members in self.desc.processes(self.layout).items():
            specs = [self._remote_servos(by_name[m]) if self._is_remote(by_name[m]) else by_name[m] for m in members]
            if len(specs) == 1:
                proc = specs[0].name  # a node alone: its process is named after it
            out[proc] = specs
        return out

    def _is_remote(self, n: NodeSpec) -> bool:
        return n.role == "servos" and self.servos != "emulated"

    def child_of(self, node: str) -> Child | None:
        """The process hosting a node (None before start)."""
        return self.children.get(self.host.get(node, node))

    @staticmethod
    def _kind(n: NodeSpec) -> str:
        """The node's class of config/rig.yaml realtime.priorities."""
        return "servos" if n.role == "servos" else "safety_trip" if n.name == "safety_trip" else "nodes"

    def start(self) -> None:
        logs = self.out_dir / "logs"
        logs.mkdir(parents=True, exist_ok=True)
        self.scheduling = Scheduling.plan(self.desc.realtime, self.clock)
        if self.scheduling.note:
            self.say(self.scheduling.note)
        sched = self.scheduling
        env = sched.env(self.env)
        if self._servo_plan is None and any(self._is_remote(n) for n in self.desc.nodes):
            self.nodes()  # plans the servo link
        if self._servo_plan is not None and self._servo_plan.box_command:
            box = sched.preexec(sched.priority(["servos"]))
            self.servo_box = Child(
                "servo_box", ["servo_box"], self._servo_plan.box_command, logs / "servo_box.log", env, preexec=box
            )
            self.say(f"started a servo box on {self._servo_plan.endpoint} (log {logs / 'servo_box.log'})")
        for proc, specs in self.processes().items():
            cmd = process_command(
                self.desc,
                specs,
                scenario=self.scenario,
                clock=self.clock,
                extra=self.extra_params,
                params_path=logs / f"{proc}.params.yaml",
            )
            terminal = any(self.extra_params.get(n.name, {}).get("pilot_input") == "keyboard" for n in specs)
            pre = sched.preexec(sched.priority([self._kind(n) for n in specs]))
            self.children[proc] = Child(proc, [n.name for n in specs], cmd, logs / f"{proc}.log", env, terminal, pre)
            for n in specs:
                self.host[n.name] = proc
        if sched.active:  # the rig itself (its monitor, client and their DDS threads, created later) below the chain
            from ..nodes import realtime

            realtime.child_setup(sched.priority(["monitor"]), None, sched.nice.get("monitor"))
        n_nodes = sum(len(c.nodes) for c in self.children.values())
        self.say(
            f"started {len(self.children)} processes for {n_nodes} nodes ({self.clock}, layout {self.layout}); "
            f"logs in {logs}"
        )

    def check_children(self) -> None:
        """Raise RigError naming the first node that died, and how (status 2: it refused its configuration)."""
        if self.servo_box is not None and self.servo_box.poll() is not None:
            c = self.servo_box
            raise RigError(f"the servo box died ({describe_exit(c.poll())}); last lines of {c.log_path}:\n{c.tail()}")
        for c in self.children.values():
            rc = c.poll()
            if rc is not None:
                status = 2 if rc == 2 and not c.started else 1
                what = "stopped at start-up" if status == 2 else "died"
                raise RigError(
                    f"{c.what} {what} ({describe_exit(rc)}); last lines of {c.log_path}:\n{c.tail()}", status
                )

    def _wait(self, what: str, predicate, timeout: float, period: float = 0.05) -> Any:
        end = time.monotonic() + timeout
        while True:
            self.check_children()
            if self.stop_requested.is_set():
                raise KeyboardInterrupt
            value = predicate()
            if value:
                return value
            if time.monotonic() > end:
                raise RigError(f"timed out after {timeout:g} s waiting for {what}")
            time.sleep(period)

    def bring_up(self) -> None:
        from .graph_client import GraphClient
        from .monitor import Monitor

        self.client = GraphClient("tifs_rig")
        self.monitor = Monitor(self.client)
        t = self.desc.timeouts
        for name in self.node_names():
            self._wait(
                f"{name} to answer its lifecycle services", lambda n=name: self.client.get_state(n, 0.5), t["start"]
            )
            self.child_of(name).started = True
        master = self.desc.frame_master.name
        for transition in ("configure", "activate"):
            for name in self.node_names():
                if transition == "activate" and name == master:
                    self.wait_for_recorder([n for n in self.node_names() if n != master])
                ok = self.client.change_state(name, transition, t["transition"])
                self.check_children()
                if not ok:
                    diag = self.client.diagnostic(name) or {}
                    why = diag.get("message") or "(no diagnostics)"
                    raise RigError(f"{transition} of {name} failed: {why}\n{self.child_of(name).tail()}", 2)
            self.say(f"every node {'configured' if transition == 'configure' else 'active'}")
        self.wait_for_recorder(self.node_names())

    def recorded_publishers(self, nodes: list[str]) -> dict[str, int]:
        """How many publishers of these nodes each recorded topic has (their classes' OUTPUTS)."""
        from . import recorder as record

        recorded = {t for t, _, _ in record.select_topics(self.desc.record_topics)}
        panel = pp.default()
        out: dict[str, int] = {}
        specs = {n.name: n for n in self.nodes()}
        for name in nodes:
            for prefix in getattr(node_class(specs[name].executable), "OUTPUTS", ()):
                topic = panel.topics[prefix].topic
                if topic in recorded:
                    out[topic] = out.get(topic, 0) + 1
        return out

    def wait_for_recorder(self, nodes: list[str]) -> None:
        """Until the recorder has matched every publisher of every recorded topic of these (active) nodes and
        sees every node of the graph; a recorder that exits, or does not hear them all in the healthy
        timeout, stops the run before any frame goes unrecorded."""
        rec = self.recorder
        if rec is None:
            return
        publishers = self.recorded_publishers(nodes)
        names = self.node_names()

        def heard() -> bool:
            if rec.poll() is not None:
                raise RigError(f"the recorder exited ({describe_exit(rec.poll())}) before the flight")
            return not rec.unmatched(publishers, names)

        timeout = self.desc.timeouts["healthy"]
        try:
            self._wait("the recorder to hear every publisher", heard, timeout)
        except RigError as exc:
            raise RigError(f"{exc}; it does not hear {', '.join(rec.unmatched(publishers, names))}") from None
        n = sum(publishers.values())
        self.say(f"the recorder hears {n} publishers on {len(publishers)} topics and sees {len(names)} nodes")

    def healthy(self) -> bool:
        for name in self.node_names():
            d = self.client.diagnostic(name)
            if not d or d.get("lifecycle_state") != "active" or int(d.get("level", 2)) != 0:
                return False
            if int(d.get("frame", "-1")) < 0:
                return False
        return True

    def unhealthy_report(self) -> str:
        rows = []
        for name in self.node_names():
            d = self.client.diagnostic(name) or {}
            rows.append(
                f"    {name}: {d.get('lifecycle_state', '?')}, level {d.get('level', '?')}, frame {d.get('frame', '?')}"
                f", {d.get('message', 'no diagnostics')}, waiting for {d.get('waiting_for', '-')}"
            )
        return "\n".join(rows)

    def preflight(self) -> list[Any]:
        """``tifs doctor`` before engage: the configuration checks and those of the running graph.

        Warnings are shown and the run goes on; a failure stops it before engage (status 2 for a
        configuration or parameter error, else 1), each with its fix."""
        from . import doctor

        t0 = time.monotonic()
        findings = doctor.static_checks(self.desc, self.scenario, self.extra_params, self.clock)
        findings += doctor.graph_checks(self.client, self.desc, self.nodes())
        bad = [f for f in findings if f.status != doctor.PASS]
        if bad:
            doctor.report(bad, self.log, summary=False)
        failed = [f for f in bad if f.failed]
        n_warn = len(bad) - len(failed)
        self.say(
            f"pre-flight check (tifs doctor): {len(findings) - len(bad)} passed, {n_warn} warnings, "
            f"{len(failed)} failed ({time.monotonic() - t0:.1f} s)"
        )
        if failed:
            status = 2 if any(f.check in ("config", "parameters") for f in failed) else 1
            raise RigError(f"pre-flight check failed: {failed[0].detail} (fix: {failed[0].fix})", status)
        return findings

    def engage(self) -> None:
        from tifs_msgs.srv import Engage

        states = {name: self.client.get_state(name, 2.0) for name in self.node_names()}
        inactive = {n: s for n, s in states.items() if s != "active"}
        if inactive:
            raise RigError(f"engage refused by the rig: nodes not active: {inactive}")
        req = Engage.Request(station="rig", at_frame=self.scenario.engage_frame)
        resp = self.client.call(Engage, "/vss/engage", req, self.desc.timeouts["transition"])
        if resp is None:
            raise RigError("no answer from /vss/engage")
        if not resp.accepted:
            raise RigError(f"engage refused by the safety trip: {resp.reason}")
        self.say(f"engage accepted for frame {self.scenario.engage_frame} ({resp.reason})")

    def release(self, hold_frame: int) -> None:
        ok, why = self.client.set_parameter(self.desc.frame_master.name, "hold_frame", hold_frame)
        if not ok:
            raise RigError(f"could not release the frame master: {why}")

    # -- flight ------------------------------------------------------------------------------------------
    def fly(self) -> None:
        last = self.scenario.n_frames - 1
        mon = self.monitor
        t_prog = self.desc.timeouts["frame_progress"]
        reported = None
        while True:
            self.check_children()
            if self.views is not None:
                self.views.check(self.say)
            if self.stop_requested.is_set():
                raise KeyboardInterrupt
            with mon.lock:
                frame, since = mon.last_frame, time.monotonic() - mon.last_frame_wall
                status = mon.status
            if status is not None and status.state == signals.VssStatus.STATE_TRIPPED and reported is None:
                reported = status
                self.trip = status
                self.say(f"TRIP at frame {status.trip_frame}: {status.message or status.signal} (cause {status.cause})")
            if frame >= last:
                return
            late = self.scenario.engage_frame + self.engage_grace_frames
            if frame > late and not mon.engaged_frames and self.trip is None:
                why = status.message if status is not None else "no VSS status"
                raise RigError(
                    f"not engaged by frame {late} (engage requested for {self.scenario.engage_frame}): {why}"
                )
            if since > t_prog:
                raise RigError(f"no new frame for {t_prog:g} s at frame {frame}:\n{self.unhealthy_report()}")
            time.sleep(0.05)

    def finish_last_frame(self) -> None:
        """Let every node compute the last frame before the nodes are stopped (on /diagnostics; a node that
        does not within the frame-progress timeout leaves its last frame out of the bag, and the recorder
        counts it)."""
        last = self.scenario.n_frames - 1

        def done() -> bool:
            return all(int((self.client.diagnostic(n) or {}).get("frame", -1)) >= last for n in self.node_names())

        end = time.monotonic() + self.desc.timeouts["frame_progress"]
        while not done() and time.monotonic() < end and not self.stop_requested.is_set():
            self.check_children()
            time.sleep(0.05)

    def wait_for_trip(self) -> None:
        """After a dump, let the graph show the trip on /vss/status before the nodes are stopped (the safety
        trip acts on its next frame; in lockstep that frame may wait up to stall_timeout for a lost input)."""
        mon = self.monitor
        if mon is None or self.client is None:
            return
        end = time.monotonic() + self.trip_wait
        while time.monotonic() < end:
            with mon.lock:
                st = mon.status
            if st is not None and st.state == signals.VssStatus.STATE_TRIPPED:
                self.say(f"VSS tripped at frame {st.trip_frame}: {st.message}")
                return
            if st is not None and st.state == signals.VssStatus.STATE_DISENGAGED and not mon.engaged_frames:
                return  # never engaged: nothing to trip
            time.sleep(0.05)
        self.say(f"no trip on /vss/status within {self.trip_wait:g} s")

    def dump(self, why: str) -> None:
        """Disengage now (the rig's dump button); the safety trip latches the trip."""
        from tifs_msgs.srv import Disengage

        st = self.child_of("safety_trip")
        if self.client is None or st is None or st.poll() is not None or not st.started:
            return
        self.client.call(Disengage, "/vss/disengage", Disengage.Request(station="rig"), 3.0)
        self.say(f"dump: {why}")

    # -- stop --------------------------------------------------------------------------------------------
    def _wait_started(self, timeout: float) -> None:
        """Let nodes that are still starting up reach their spin loop, so that SIGINT finds their handler."""
        if self.client is None:
            from .graph_client import GraphClient

            self.client = GraphClient("tifs_rig")
        end = time.monotonic() + timeout
        for c in self.children.values():
            while not c.started and c.poll() is None and time.monotonic() < end:
                c.started = all(self.client.get_state(n, 0.5) is not None for n in c.nodes)

    def stop(self) -> None:
        """SIGINT every process (the frame master's first), wait, escalate; record the exit code of every node (a
        process's, for each node it hosted); close the client."""
        self._wait_started(self.desc.timeouts["start"])
        master = self.host.get(self.desc.frame_master.name)
        order = sorted(reversed(list(self.children)), key=lambda name: name != master)
        for name in order:
            c = self.children[name]
            if c.poll() is None:
                c.popen.send_signal(signal.SIGINT)
        end = time.monotonic() + self.desc.timeouts["stop"]
        for name in order:
            c = self.children[name]
            try:
                c.popen.wait(timeout=max(0.1, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                c.popen.kill()
                c.popen.wait(timeout=5)
                self.say(f"{c.what} did not exit after SIGINT: killed")
            for node in c.nodes:
                self.exit_codes[node] = c.popen.returncode
            c.close()
        if self.servo_box is not None:
            box = self.servo_box
            if box.poll() is None:
                box.popen.send_signal(signal.SIGTERM)
                try:
                    box.popen.wait(timeout=self.desc.timeouts["stop"])
                except subprocess.TimeoutExpired:
                    box.popen.kill()
                    box.popen.wait(timeout=5)
            self.exit_codes["servo_box"] = box.popen.returncode
            box.close()
            self.servo_box = None
        if self.views is not None:
            self.exit_codes.update({f"view {n}": rc for n, rc in self.views.stop().items()})
        if self.monitor is not None:
            self.monitor.close()
        if self.client is not None:
            self.client.close()
            self.client = None

    def start_recording(self) -> None:
        if not self.record:
            return
        try:
            from . import recorder as record
        except ImportError as exc:
            self.say(f"no recording ({exc})")
            return
        topics = list(self.desc.record_topics) if self.desc.record_topics else None
        sc = self.scenario
        cond = sc.flight_condition()
        custom = {
            "scenario": sc.name,
            "flight_condition": cond.description or cond.name,  # the report's header (tifs reduce)
            "label": f"{sc.name} (tifs rig, {self.clock}, seed {sc.seed})",
            "source": "tifs rig (node graph)",
            "seed": str(sc.seed),
            "frame_rate": f"{sc.frame_rate:g}",
            "clock": self.clock,
            "servos": self.servos,
            "rig": self.desc.file,
        }
        sim_time = ["--use-sim-time"] if self.clock == "lockstep" else []  # as ros2 bag record --use-sim-time
        sched = self.scheduling
        pre = sched.preexec(sched.priority(["recorder"]), sched.nice.get("recorder")) if sched.active else None
        self.recorder = record.start_recorder(
            self.out_dir / "bag",
            topics=topics,
            custom=custom,
            env=sched.env(self.env),
            extra_args=sim_time,
            preexec_fn=pre,
        )

    def stop_recording(self) -> Any:
        if self.recorder is None:
            return None
        result = self.recorder.stop()
        self.recorder = None
        return result

    # -- the whole run -----------------------------------------------------------------------------------
    def run(self) -> int:
        status = 0
        summary: dict[str, Any] = {
            "scenario": self.scenario.name,
            "clock": self.clock,
            "servos": self.servos,
            "layout": self.layout,
        }
        old = signal.signal(signal.SIGINT, lambda *_: self.stop_requested.set())
        old_term = signal.signal(signal.SIGTERM, lambda *_: self.stop_requested.set())
        try:
            self.start()
            self.start_recording()
            if self.views is not None:
                self.views.start(self.say, self.out_dir / "logs", self.env)
            self.bring_up()
            try:
                self._wait(
                    "a healthy graph (every node active, OK, done with frame 0)",
                    self.healthy,
                    self.desc.timeouts["healthy"],
                )
            except RigError as exc:
                raise RigError(f"{exc}:\n{self.unhealthy_report()}", exc.status) from None
            self.say("graph healthy at frame 0")
            self.preflight()
            if self.views is not None:
                self.views.before_engage(self)
            self.engage()
            self.release(self.scenario.n_frames - 1)
            self.say(f"flying {self.scenario.name}: {self.scenario.n_frames} frames at {self.scenario.frame_rate:g} Hz")
            t0 = time.monotonic()
            self.fly()
            summary["wall_time_s"] = time.monotonic() - t0
            self.finish_last_frame()
            summary["flight_monotonic_s"] = [t0, time.monotonic()]  # CLOCK_MONOTONIC, one clock for the host
            if self.trip is not None:
                status = 1
        except KeyboardInterrupt:
            self.say("interrupted: stopping")
            status = 130
        except RigError as exc:
            self.say(f"TRIP: {exc}")
            self.dump(str(exc).splitlines()[0])
            self.wait_for_trip()
            self.trip = self.trip or str(exc)
            summary["error"] = str(exc)
            status = exc.status
        except ConfigError as exc:
            self.say(f"config error: {exc}")
            summary["error"] = str(exc)
            status = 2
        finally:
            try:
                if self.client is not None and status not in (2,):
                    if status == 0:
                        self._disengage_quietly()
                    elif self.trip is None:
                        self.dump("end of run")
                    time.sleep(0.2)
                if self.client is not None:
                    summary["diagnostics"] = {n: self.client.diagnostic(n) for n in self.node_names()}
                if self.monitor is not None:
                    summary["following_errors"] = self.monitor.following_summary()
                    summary["latency"] = self.monitor.latency_summary()
                    summary["status_history"] = [
                        {"frame": s.frame, "state": s.state, "cause": s.cause, "message": s.message}
                        for s in self.monitor.status_history
                    ]
                self.stop()
                rec = self.stop_recording()
                if rec is not None:
                    summary["bag"] = str(rec.bag)
                    summary["recorder"] = {"status": rec.returncode, "dropped": rec.dropped, "losses": rec.losses()}
            finally:
                signal.signal(signal.SIGINT, old)
                signal.signal(signal.SIGTERM, old_term)
        summary["exit_codes"] = self.exit_codes
        summary["processes"] = {name: list(c.nodes) for name, c in self.children.items()}
        summary["scheduling"] = self.scheduling.note or "normal (lockstep, or realtime.scheduling none)"
        bad = {n: describe_exit(rc) for n, rc in self.exit_codes.items() if rc != 0}
        if bad and status in (0, 130):
            self.say(f"nodes did not exit cleanly: {bad}")
            status = 1
        losses = (summary.get("recorder") or {}).get("losses") or []
        if losses:
            self.say("the bag lost data:\n" + "\n".join(f"    {x}" for x in losses))
            if status == 0 and not self.allow_drops:
                status = DATA_LOST
        summary["status"] = status
        self.report(summary)
        return status

    def _disengage_quietly(self) -> None:
        from tifs_msgs.srv import Disengage

        st = self.child_of("safety_trip")
        if st is not None and st.started and st.poll() is None:
            self.client.call(Disengage, "/vss/disengage", Disengage.Request(station="rig"), 3.0)

    def report(self, summary: dict[str, Any]) -> None:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        path = self.out_dir / "summary.json"
        path.write_text(json.dumps(summary, indent=1, default=str))
        fe = summary.get("following_errors") or {}
        n_eng = fe.get("_frames", {}).get("following", 0)
        if n_eng:
            self.say(f"following errors over {n_eng} engaged frames (model minus TIFS):")
            print(f"    {'error':16s} {'rms':>10s} {'max |e|':>10s}  unit", file=self.log)
            for name, v in fe.items():
                if not name.startswith("_"):
                    print(f"    {name:16s} {v['rms']:10.4f} {v['max_abs']:10.4f}  {v['unit']}", file=self.log)
        for name, v in (summary.get("latency") or {}).items():
            self.say(
                f"latency {name} ({self.clock}): p50 {v['p50_ms']:.2f} ms, p99 {v['p99_ms']:.2f} ms, "
                f"max {v['max_ms']:.2f} ms over {v['n']} frames"
            )
        codes = ", ".join(f"{n} {describe_exit(rc)}" for n, rc in summary.get("exit_codes", {}).items())
        self.say(f"nodes: {codes}")
        self.say(
            f"outputs: summary {path}; logs {self.out_dir / 'logs'}"
            + (f"; bag {summary['bag']}" if "bag" in summary else "")
        )
        rec = summary.get("recorder") or {}
        if rec.get("losses"):
            what = f"{rec['dropped']} messages on {len(rec['losses'])} topics" if rec["dropped"] else rec["losses"][0]
            note = ", tolerated (--allow-drops)" if self.allow_drops else ""
            self.say(f"exit status {summary['status']}: the bag lost data ({what}){note}")
        else:
            self.say(f"exit status {summary['status']}")


# ----------------------------------------------------------------------------------------------------------
# The subcommand
# ----------------------------------------------------------------------------------------------------------
def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", help="scenario name in config/scenarios (default: the rig's default_scenario)")
    p.add_argument("--clock", choices=CLOCKS, help="lockstep (sim time, deterministic) or realtime (wall clock)")
    p.add_argument("--servos", default="emulated", help="emulated, or zenoh[:endpoint] for a remote servo box")
    p.add_argument("--rig", default=RIG_FILE, help="rig description (default config/rig.yaml)")
    p.add_argument("--layout", help="processes: a layout of the rig description, or separate (a process per node)")
    p.add_argument("-o", "--out", help="output directory (default out/rig/<scenario>_<clock>_<time>)")
    p.add_argument("--no-record", action="store_true", help="do not record a bag")
    p.add_argument(
        "--allow-drops",
        action="store_true",
        help=f"a bag that lost data is reported but does not change the exit status (else {DATA_LOST})",
    )
    p.add_argument("--duration", type=float, help="fly this long [s] instead of the scenario's duration")
    p.add_argument("--pilot", choices=("scenario", "keyboard", "joystick"), default="scenario", help="who flies")
    p.add_argument(
        "--param", action="append", default=[], metavar="NODE:NAME=VALUE", help="an extra node parameter (repeatable)"
    )
    p.add_argument(
        "--cockpit", nargs="?", type=int, const=-1, metavar="PORT",
        help="fly from the evaluation cockpit in a browser, http://127.0.0.1:PORT/ (config/cockpit.yaml; "
        "--duration may then exceed the scenario's: the pilot flies on)",
    )  # fmt: skip
    p.add_argument("--foxglove", action="store_true", help="live Foxglove view: a Foxglove WebSocket server")
    p.add_argument("--foxglove-port", type=int, default=8765, metavar="N", help="its port on 127.0.0.1 (8765)")
    p.add_argument(
        "--write-generated", action="store_true", help="regenerate launch/rig.launch.py and docs/graph.md, and exit"
    )
    for old in ("--write-launch", "--write-graph"):  # the option's two earlier names
        p.add_argument(old, dest="write_generated", action="store_true", help=argparse.SUPPRESS)


def parse_param(text: str) -> tuple[str, str, Any]:
    node, _, rest = text.partition(":")
    name, _, value = rest.partition("=")
    if not node or not name or not _:
        raise ConfigError(None, "--param", text, "NODE:NAME=VALUE")
    import yaml

    return node, name, yaml.safe_load(value)


def run(args: argparse.Namespace) -> int:
    desc = load(args.rig)
    if args.write_generated:
        for p in write_generated(desc):
            print(f"wrote {p}")
        return 0
    if not (args.servos == "emulated" or args.servos == "zenoh" or args.servos.startswith("zenoh:")):
        raise ConfigError(None, "--servos", args.servos, "emulated or zenoh[:endpoint]")
    sc = scenario_mod.load(args.scenario or desc.default_scenario)
    if args.duration is not None:
        longest = math.inf if args.cockpit is not None else sc.duration  # a pilot flies on after the script
        if not sc.engage_time < args.duration <= longest:
            raise ConfigError(sc.file, "--duration", args.duration, f"a time in ({sc.engage_time:g}, {longest:g}] s")
        sc = dataclasses.replace(sc, duration=float(args.duration))
    extra: dict[str, dict[str, Any]] = {}
    for text in args.param:
        node, name, value = parse_param(text)
        extra.setdefault(node, {})[name] = value
    if args.pilot != "scenario":
        extra.setdefault("pilot_source", {})["pilot_input"] = args.pilot
    views = None
    if args.cockpit is not None or args.foxglove:
        from ..stations.live_views import LiveViews

        views = LiveViews(args.cockpit, args.foxglove_port if args.foxglove else None, sc)
    rig = Rig(
        desc,
        sc,
        clock=args.clock or desc.clock,
        servos=args.servos,
        out_dir=Path(args.out) if args.out else None,
        record=not args.no_record,
        extra_params=extra,
        layout=args.layout,
        views=views,
        allow_drops=args.allow_drops,
    )
    return rig.run()


__all__ = [
    "NodeSpec",
    "Rig",
    "RigDescription",
    "RigError",
    "describe_exit",
    "graph_markdown",
    "launch_source",
    "load",
    "node_command",
    "write_generated",
]
