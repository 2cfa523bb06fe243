"""The live Foxglove view of the rig (``tifs rig --foxglove``, report Section VIII): a Foxglove WebSocket server on
127.0.0.1 with every patch-panel topic (its ros2msg schema, the CDR bytes as they arrive), ``/tf`` (REP-105:
``map`` in ENU to each airplane's FLU ``base_link``) and both airplanes as a 3D scene; :func:`layout` is
``layouts/foxglove_tifs_rig.json``. Frames, encoding, channels and tests: docs/cockpit.md, The live Foxglove view.

scipy's rotations are imported where a /tf pose is made: the ground station's Foxglove view (:func:`serve_records`)
starts without them (0.4 s).
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import signal
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import foxglove
import foxglove.layouts as fl
from foxglove.channels import SceneUpdateChannel
from foxglove.messages import Color, CubePrimitive, Pose, Quaternion, SceneEntity, SceneUpdate, Vector3

from ..core.contract import patch_panel as pp
from ..core.contract.config import repo_root
from ..io import cdr, definitions
from ..nodes.framework import topic_qos
from ..rig.graph_client import GraphClient

READY_LINE = "tifs foxglove: serving"
LAYOUT_FILE = Path("layouts") / "foxglove_tifs_rig.json"
TF_TYPE = "tf2_msgs/msg/TFMessage"
TF_PERIOD = 0.04  # [s] /tf at 25 Hz per airplane: enough for the 3D view, cheap on two cores
AIRPLANES = {"tifs": "tifs/base_link", "model": "model/base_link"}  # patch-panel prefix -> child frame
MAP = "map"


def tf_definition() -> str:
    """The ros2msg text of tf2_msgs/msg/TFMessage (not installed from PyPI), with its dependencies."""
    dep = definitions.message_definition("geometry_msgs/TransformStamped")
    head = "geometry_msgs/TransformStamped[] transforms\n"
    return head + definitions.DELIMITER + "MSG: geometry_msgs/TransformStamped\n" + dep


# CDR (XCDR1) lays a sequence out as its uint32 length, then its elements aligned from the body's start, with
# no padding of their own: a TFMessage of one TransformStamped is, byte for byte, this struct (spelled out
# field by field, as geometry_msgs/Quaternion's default values are beyond the codec's parser).
_ONE_TRANSFORM = """\
uint32 transforms_length
int32 stamp_sec
uint32 stamp_nanosec
string frame_id
string child_frame_id
float64 x
float64 y
float64 z
float64 qx
float64 qy
float64 qz
float64 qw
"""


@functools.cache
def _tf_codec() -> cdr.CdrCodec:
    return cdr.CdrCodec(TF_TYPE, _ONE_TRANSFORM)


def tf_message(
    stamp: tuple[int, int],
    child_frame_id: str,
    translation: tuple[float, float, float],
    rotation: tuple[float, float, float, float],
) -> bytes:
    """CDR of a ``tf2_msgs/msg/TFMessage`` with one transform ``map`` -> ``child_frame_id``: stamp
    ``(sec, nanosec)``, translation [m] in ``map`` (ENU), rotation quaternion ``(x, y, z, w)``."""
    one = SimpleNamespace(
        transforms_length=1, stamp_sec=stamp[0], stamp_nanosec=stamp[1], frame_id=MAP, child_frame_id=child_frame_id
    )
    one.x, one.y, one.z = translation
    one.qx, one.qy, one.qz, one.qw = rotation
    return _tf_codec().encode(one)


def enu_flu_pose(state: Any) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """Position in ``map`` (ENU) and orientation (x, y, z, w) of the FLU body, from an NED/FRD AircraftState."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    r_ned_frd = Rotation.from_euler("ZYX", [state.psi, state.theta, state.phi]).as_matrix()
    enu_ned = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    frd_flu = np.diag([1.0, -1.0, -1.0])
    q = Rotation.from_matrix(enu_ned @ r_ned_frd @ frd_flu).as_quat()
    return (float(state.east), float(state.north), float(-state.down)), tuple(float(x) for x in q)


class Bridge:
    """Raw subscriptions to the patch panel, one Foxglove channel each, plus /tf and the airplane scene."""

    def __init__(self, port: int, host: str = "127.0.0.1", topics: dict[str, str] | None = None, client: Any = None):
        panel = pp.default()
        chosen = topics or {t.topic: t.type for t in panel.topics.values()}
        prefixes = {t.topic: p for p, t in panel.topics.items()}
        self._tf_sent = dict.fromkeys(AIRPLANES, 0.0)
        self.forwarded = 0
        # every channel before the server: foxglove-sdk 0.30 refuses a client's subscription to a channel
        # created while that client connects ("Unknown channel ID"), though it advertised it
        self.channels = ros2msg_channels(chosen)
        tf_schema = foxglove.Schema(name=TF_TYPE, encoding="ros2msg", data=tf_definition().encode())
        self.tf = foxglove.Channel("/tf", schema=tf_schema, message_encoding="cdr")
        self._scene = SceneUpdateChannel("/scene/airplanes")
        self.server = foxglove.start_server(name="tifs_vss", host=host, port=port)
        self.client = client or GraphClient("tifs_foxglove")
        for topic, type_name in chosen.items():
            qos = topic_qos(prefixes[topic]) if topic in prefixes else 10
            cls = definitions.message_class(definitions.normalize_type(type_name))
            self.client.node.create_subscription(cls, topic, self._forward(topic), qos, raw=True)

    @property
    def port(self) -> int:
        return int(self.server.port)

    def _forward(self, topic: str):
        channel = self.channels[topic]
        tf_prefix = next((p for p in AIRPLANES if pp.default().topics[p].topic == topic), None)

        def on_message(data: bytes) -> None:
            channel.log(bytes(data), log_time=time.time_ns())
            self.forwarded += 1
            if tf_prefix is not None:
                self._transform(tf_prefix, data)

        return on_message

    def _transform(self, prefix: str, data: bytes) -> None:
        now = time.monotonic()
        if now - self._tf_sent[prefix] < TF_PERIOD:
            return
        self._tf_sent[prefix] = now
        rec = cdr.codec("tifs_msgs/msg/AircraftState").decode(data)
        state = argparse.Namespace(**rec)
        if not all(math.isfinite(getattr(state, k)) for k in ("north", "east", "down", "phi", "theta", "psi")):
            return
        translation, rotation = enu_flu_pose(state)
        stamp = (rec["header.stamp.sec"], rec["header.stamp.nanosec"])
        self.tf.log(tf_message(stamp, AIRPLANES[prefix], translation, rotation), log_time=time.time_ns())

    def publish_scene(self) -> None:
        """Each airplane as a fuselage and a wing (C-131H-like proportions) on its base_link."""
        unit = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
        colors = {"tifs": Color(r=0.9, g=0.9, b=0.95, a=0.9), "model": Color(r=0.2, g=0.8, b=0.3, a=0.5)}
        entities = []
        for prefix, frame in AIRPLANES.items():
            c = colors[prefix]
            cubes = [
                CubePrimitive(pose=Pose(position=Vector3(x=0.0, y=0.0, z=0.0), orientation=unit),
                              size=Vector3(x=24.0, y=2.8, z=2.8), color=c),
                CubePrimitive(pose=Pose(position=Vector3(x=1.0, y=0.0, z=0.8), orientation=unit),
                              size=Vector3(x=3.5, y=32.0, z=0.4), color=c),
                CubePrimitive(pose=Pose(position=Vector3(x=-11.0, y=0.0, z=2.5), orientation=unit),
                              size=Vector3(x=2.5, y=0.4, z=4.0), color=c),
            ]  # fmt: skip
            entities.append(SceneEntity(frame_id=frame, id=prefix, cubes=cubes, frame_locked=True))
        self._scene.log(SceneUpdate(entities=entities))

    def close(self) -> None:
        self.server.stop()
        self.client.close()


def ros2msg_channels(topics: dict[str, str]) -> dict[str, Any]:
    """One Foxglove channel per ``{topic: type}``, with the type's complete ros2msg schema and CDR messages."""
    channels = {}
    for topic, type_name in topics.items():
        full = definitions.normalize_type(type_name)
        schema = foxglove.Schema(name=full, encoding="ros2msg", data=definitions.message_definition(full).encode())
        channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding="cdr")
    return channels


def serve_records(port: int, topics: dict[str, str], host: str = "127.0.0.1") -> tuple[Any, dict[str, Any]]:
    """A Foxglove server with one ros2msg/CDR channel per ``{topic: type}`` (the ground station's downlink):
    ``(server, {topic: channel})``; log CDR bytes with ``channel.log(data)``."""
    channels = ros2msg_channels(topics)  # before the server, as in :class:`Bridge`
    return foxglove.start_server(name="tifs_vss", host=host, port=port), channels


def layout() -> str:
    """The Foxglove layout: the 3D view of both airplanes and the Figure 5.x plots (model vs TIFS)."""

    def plot(title: str, series: list[tuple[str, str]]) -> Any:
        paths = [fl.PlotSeries(value=v, label=label, timestamp_method="headerStamp") for v, label in series]
        return fl.PlotPanel(title=title, config=fl.PlotConfig(paths=paths, show_legend=True))

    def pair(field: str, what: str) -> list[tuple[str, str]]:
        return [(f"/model/state_tcg.{field}", f"model {what}"), (f"/tifs/state.{field}", f"TIFS {what}")]

    longitudinal = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(proportion=1, content=plot("Fig. 5.1 pitch rate q [rad/s]", pair("q", "q"))),
            fl.SplitItem(proportion=1, content=plot("Fig. 5.1 load factor n_z [g]", pair("n_z", "n_z"))),
            fl.SplitItem(proportion=1, content=plot("Fig. 5.1 angle of attack [rad]", pair("alpha", "alpha"))),
            fl.SplitItem(proportion=1, content=plot("airspeed [m/s]", pair("airspeed", "V"))),
        ],
    )
    lateral = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(proportion=1, content=plot("Fig. 5.5 roll rate p [rad/s]", pair("p", "p"))),
            fl.SplitItem(proportion=1, content=plot("Fig. 5.5 bank phi [rad]", pair("phi", "phi"))),
            fl.SplitItem(proportion=1, content=plot("Fig. 5.6 sideslip beta [rad]", pair("beta", "beta"))),
            fl.SplitItem(proportion=1, content=plot("Fig. 5.6 yaw rate r [rad/s]", pair("r", "r"))),
        ],
    )
    servos = plot(
        "servo positions [rad]",
        [
            ("/vss/servo_states.elevator.position", "elevator"),
            ("/vss/servo_states.direct_lift_flap.position", "direct lift flap"),
            ("/vss/servo_states.aileron.position", "aileron"),
            ("/vss/servo_states.rudder.position", "rudder"),
            ("/vss/servo_states.side_force_surface.position", "side force surface"),
        ],
    )
    three_d = fl.ThreeDeePanel(
        title="both airplanes (REP-105: map, tifs/base_link, model/base_link)",
        config=fl.ThreeDeeConfig(follow_tf="tifs/base_link", follow_mode="follow-position"),
    )
    tabs = fl.TabContainer(
        tabs=[
            fl.TabItem(title="longitudinal (Figs. 5.1-5.4)", content=longitudinal),
            fl.TabItem(title="lateral-directional (Figs. 5.5-5.7)", content=lateral),
            fl.TabItem(title="servos", content=servos),
        ]
    )
    root = fl.Layout(
        content=fl.SplitContainer(
            direction="row",
            items=[fl.SplitItem(proportion=1, content=three_d), fl.SplitItem(proportion=1.4, content=tabs)],
        )
    )
    return json.dumps(json.loads(root.to_json()), indent=1) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tifs_vss.stations.foxglove_bridge", description=__doc__.splitlines()[0])
    p.add_argument("--port", type=int, default=8765, help="port on 127.0.0.1 (0: any free port)")
    p.add_argument("--write-layout", action="store_true", help=f"write {LAYOUT_FILE} and exit")
    args = p.parse_args(argv)
    if args.write_layout:
        path = repo_root() / LAYOUT_FILE
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(layout())
        print(f"wrote {path}")
        return 0
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        bridge = Bridge(args.port)
    except RuntimeError as exc:
        print(f"tifs foxglove: cannot serve on 127.0.0.1:{args.port}: {exc}", file=sys.stderr)
        return 2
    print(f"{READY_LINE} ws://127.0.0.1:{bridge.port}", flush=True)
    try:
        while not stop.wait(1.0):
            bridge.publish_scene()
    finally:
        bridge.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
