"""The rig description (``config/rig.yaml``): nodes, executables, parameters, remappings, process layouts
and bring-up order, and the command line that starts each node's process (report Section VIII).

The node classes (:mod:`tifs_vss.nodes.container`, 0.25 s with the node framework) and ament_index_python are
imported where a node's class or executable is looked up: every command that reads the description starts without
them, and without a ROS runtime.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..core.contract import patch_panel as pp
from ..core.contract.config import ConfigError, Section
from ..core.sim import scenario as scenario_mod

RIG_FILE = "rig.yaml"
CLOCKS = ("lockstep", "realtime")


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
