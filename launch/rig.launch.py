"""The VSS rig for ROS 2 installations: `ros2 launch tifs_vss rig.launch.py scenario:=elevator_step`.

GENERATED from config/rig.yaml by `tifs rig --write-generated`; do not edit (test/test_rig.py
checks it is in sync). It starts the same executables with the same parameters and remappings as `tifs rig`,
configures every node and then activates every node in the same order, the frame master last. The frame
master holds at frame 0; engage and release it as `tifs rig` does:

    ros2 service call /vss/engage tifs_msgs/srv/Engage "{station: test_engineer, at_frame: 100}"
    ros2 param set /airframe hold_frame -1

Not run in this repository's CI (launch_ros is not installable from PyPI); `tifs rig` is the tested path.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.events import matches_action
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode
from launch_ros.event_handlers import OnStateTransition
from launch_ros.events.lifecycle import ChangeState
from lifecycle_msgs.msg import Transition

from launch import LaunchDescription

PACKAGE = "tifs_vss"
PARAMETERS_FILE = "nodes.yaml"
NODES = [
    {"name": "safety_trip", "executable": "safety_trip", "parameters": {}, "remappings": {}, "patches": {}},
    {"name": "servo_emulator", "executable": "servo_emulator", "parameters": {}, "remappings": {}, "patches": {}},
    {"name": "model_following", "executable": "model_following", "parameters": {}, "remappings": {}, "patches": {}},
    {
        "name": "model_computer",
        "executable": "model_computer",
        "parameters": {},
        "remappings": {},
        "patches": {"model_gust_source": "/model/gust_input"},
    },
    {"name": "gust_estimator", "executable": "gust_estimator", "parameters": {}, "remappings": {}, "patches": {}},
    {"name": "feel_system", "executable": "feel_system", "parameters": {}, "remappings": {}, "patches": {}},
    {"name": "pilot_source", "executable": "pilot_source", "parameters": {}, "remappings": {}, "patches": {}},
    {"name": "airframe", "executable": "airframe", "parameters": {}, "remappings": {}, "patches": {}},
]
PATCHES = {
    "model_gust_source": {"measured": "/gust/estimate", "canned": "/gust/canned", "none": None},
}


def _bring_up(context):
    share = get_package_share_directory(PACKAGE)
    params_file = os.path.join(share, "config", PARAMETERS_FILE)
    common = {
        "clock_mode": LaunchConfiguration("clock_mode").perform(context),
        "scenario": LaunchConfiguration("scenario").perform(context),
        "frame_rate": float(LaunchConfiguration("frame_rate").perform(context)),
    }
    selection = {name: LaunchConfiguration(name).perform(context) for name in PATCHES}
    actions, lifecycle = [], {}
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
        after_configure = (
            change(names[0], Transition.TRANSITION_ACTIVATE)
            if last
            else change(names[i + 1], Transition.TRANSITION_CONFIGURE)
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
            DeclareLaunchArgument("scenario", default_value="elevator_step"),
            DeclareLaunchArgument("clock_mode", default_value="lockstep", choices=["lockstep", "realtime"]),
            DeclareLaunchArgument("frame_rate", default_value="100.0"),
            DeclareLaunchArgument(
                "model_gust_source",
                default_value="none",
                choices=["canned", "measured", "none"],
            ),
            OpaqueFunction(function=_bring_up),
        ]
    )
