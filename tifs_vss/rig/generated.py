"""The files generated from the rig description, so that they cannot drift from it: ``launch/rig.launch.py``
(:func:`launch_source`) and the node graph's drawing ``docs/graph.md`` (:func:`graph_markdown`)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

from ..core.contract import patch_panel as pp
from ..core.contract.config import repo_root
from .description import CLOCKS, RigDescription, node_class

LAUNCH_FILE = Path("launch") / "rig.launch.py"
GRAPH_FILE = Path("docs") / "graph.md"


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
    lines += ["", "## Topics", "", markdown_topics(panel)]
    if missing:
        lines += ["", f"Not yet drawn (node not written): {', '.join(missing)}."]
    return "\n".join(lines) + "\n"


def markdown_topics(panel: pp.PatchPanel) -> str:
    rows = ["| prefix | topic | type | source | QoS | what |", "|---|---|---|---|---|---|"]
    for t in panel.topics.values():
        rows.append(f"| `{t.prefix}` | `{t.topic}` | `tifs_msgs/{t.type}` | {t.source} | {t.qos} | {t.description} |")
    return "\n".join(rows)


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
    return _LAUNCH_TEMPLATE.format(
        rig_file=Path(desc.file).name,
        master=desc.frame_master.name,
        package=desc.package,
        parameters_file=desc.parameters_file.name,
        nodes=_pretty(nodes),
        patches=_pretty(patches),
        scenario=desc.default_scenario,
        clock=desc.clock,
        clocks=list(CLOCKS),
        gust_default=panel.patches["model_gust_source"]["default"],
        gust_choices=sorted(patches["model_gust_source"]),
    )


# the launch file's text; str.format fields in single braces, the file's own braces doubled
_LAUNCH_TEMPLATE = '''\
"""The VSS rig for ROS 2 installations: `ros2 launch tifs_vss rig.launch.py scenario:=elevator_step`.

GENERATED from config/{rig_file} by `tifs rig --write-generated`; do not edit (test/test_rig.py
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

PACKAGE = {package!r}
PARAMETERS_FILE = {parameters_file!r}
NODES = {nodes}
PATCHES = {patches}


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
            DeclareLaunchArgument("scenario", default_value={scenario!r}),
            DeclareLaunchArgument("clock_mode", default_value={clock!r}, choices={clocks!r}),
            DeclareLaunchArgument("frame_rate", default_value="100.0"),
            DeclareLaunchArgument(
                "model_gust_source",
                default_value={gust_default!r},
                choices={gust_choices!r},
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
