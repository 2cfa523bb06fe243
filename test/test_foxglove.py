"""The live Foxglove view (tifs_vss/stations/foxglove_bridge.py) and the simulated-time bags of a lockstep rig.

A WebSocket client speaking the Foxglove protocol connects to `tifs rig --foxglove` while it flies: it gets the
server info, every patch-panel channel with its ros2msg schema, /tf, and frames of /tifs/state whose counters
advance; the /tf it receives decodes (mcap_ros2's public decoder) to the poses of the states it received. The /tf
bytes are those of rosbags' own tf2_msgs/msg/TFMessage serializer. The same run's bag must span the flight's
simulated time and be read by rosbags.
"""

from __future__ import annotations

import asyncio
import json
import socket
import struct
import threading
from pathlib import Path

import pytest
from conftest import ROOT
from test_rig import RigRun, _no_rig_outlives_its_test, needs_every_node  # noqa: F401

from tifs_vss.core.contract import patch_panel as pp
from tifs_vss.io import cdr, definitions
from tifs_vss.stations import foxglove_bridge


def test_the_layout_file_is_the_generated_one_and_names_real_signals():
    text = (ROOT / foxglove_bridge.LAYOUT_FILE).read_text()
    assert text == foxglove_bridge.layout(), "run `python -m tifs_vss.stations.foxglove_bridge --write-layout`"
    panel = pp.default()
    topics = {t.topic: t for t in panel.topics.values()}
    values = [v for v in _values(json.loads(text)) if isinstance(v, str) and v.startswith("/")]
    assert values, "the layout plots nothing"
    for v in values:
        topic = next(t for t in topics if v.startswith(t + "."))
        field = v[len(topic) + 1 :]
        signal = f"{topics[topic].prefix}.{field}"
        assert signal in panel.signals, f"{v}: no such patch-panel signal"


def _values(node):
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "value":
                yield v
            yield from _values(v)
    elif isinstance(node, list):
        for v in node:
            yield from _values(v)


def test_tf_poses_are_rep_105_enu_flu():
    from argparse import Namespace

    import numpy as np
    from scipy.spatial.transform import Rotation

    # heading 90 deg (east), level: the FLU x axis points east (ENU x), its y axis north (ENU y, left wing)
    s = Namespace(north=100.0, east=20.0, down=-3000.0, psi=np.pi / 2, theta=0.0, phi=0.0)
    (x, y, z), q = foxglove_bridge.enu_flu_pose(s)
    assert (x, y, z) == (20.0, 100.0, 3000.0)
    r = Rotation.from_quat(q).as_matrix()
    assert np.allclose(r @ [1, 0, 0], [1, 0, 0]) and np.allclose(r @ [0, 1, 0], [0, 1, 0])
    # nose up 10 deg heading north: FLU x points north and up
    s = Namespace(north=0.0, east=0.0, down=0.0, psi=0.0, theta=np.radians(10), phi=0.0)
    r = Rotation.from_quat(foxglove_bridge.enu_flu_pose(s)[1]).as_matrix()
    assert np.allclose(r @ [1, 0, 0], [0, np.cos(np.radians(10)), np.sin(np.radians(10))])


def _decode_tf():
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory

    text = foxglove_bridge.tf_definition()
    schema = Schema(id=1, name=foxglove_bridge.TF_TYPE, encoding="ros2msg", data=text.encode())
    return DecoderFactory().decoder_for("cdr", schema)


def test_tf_message_is_the_cdr_of_ros_tf2_msgs_tfmessage():
    from rosbags.typesys import Stores, get_typestore

    types = get_typestore(Stores.ROS2_KILTED).types
    serialize = get_typestore(Stores.ROS2_KILTED).serialize_cdr
    decode = _decode_tf()
    stamp, translation, rotation = (1766585000, 123456789), (1.5, -2.25, 3000.0), (0.1, -0.2, 0.3, 0.927)
    # child frame ids of every length modulo 8: each puts the float64s after it at another alignment phase
    for child in ["tifs/base_link", "model/base_link", *("abcdefghi"[:n] for n in range(1, 10))]:
        data = foxglove_bridge.tf_message(stamp, child, translation, rotation)
        header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](*stamp), frame_id="map")
        transform = types["geometry_msgs/msg/Transform"](
            translation=types["geometry_msgs/msg/Vector3"](*translation),
            rotation=types["geometry_msgs/msg/Quaternion"](*rotation),
        )
        one = types["geometry_msgs/msg/TransformStamped"](header=header, child_frame_id=child, transform=transform)
        ref = serialize(types["tf2_msgs/msg/TFMessage"](transforms=[one]), "tf2_msgs/msg/TFMessage")
        assert data == bytes(ref), child
        (t,) = decode(data).transforms
        head = t.header
        assert (head.stamp.sec, head.stamp.nanosec, head.frame_id, t.child_frame_id) == (*stamp, "map", child)
        assert _xyz(t.transform.translation) == translation and _xyzw(t.transform.rotation) == rotation


def _xyz(v) -> tuple[float, float, float]:
    return (v.x, v.y, v.z)


def _xyzw(q) -> tuple[float, float, float, float]:
    return (q.x, q.y, q.z, q.w)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class FoxgloveClient:
    """A Foxglove WebSocket protocol client (foxglove.sdk.v1) in a thread: server info, channels, messages."""

    def __init__(self, url: str, subscribe: tuple[str, ...]):
        self.url, self.wanted = url, subscribe
        self.server_info: dict | None = None
        self.channels: dict[str, dict] = {}
        self.messages: dict[str, list[bytes]] = {t: [] for t in subscribe}
        self.statuses: list[dict] = []  # the server's status messages (level 2: an error, e.g. a refused subscription)
        self.error: str | None = None
        self.stop = threading.Event()
        self.thread = threading.Thread(target=lambda: asyncio.run(self._run()), daemon=True)
        self.thread.start()

    async def _run(self) -> None:
        import aiohttp

        deadline = asyncio.get_running_loop().time() + 120
        async with aiohttp.ClientSession() as session:
            while not self.stop.is_set():
                try:
                    ws = await session.ws_connect(self.url, protocols=["foxglove.sdk.v1"])
                    break
                except aiohttp.ClientError:
                    if asyncio.get_running_loop().time() > deadline:
                        self.error = "no Foxglove server"
                        return
                    await asyncio.sleep(0.2)
            by_sub: dict[int, str] = {}
            while not self.stop.is_set():
                try:
                    m = await ws.receive(timeout=0.2)
                except TimeoutError:
                    continue
                if m.type == aiohttp.WSMsgType.TEXT:
                    d = json.loads(m.data)
                    if d["op"] == "serverInfo":
                        self.server_info = d
                    elif d["op"] == "status":
                        self.statuses.append(d)
                    elif d["op"] == "advertise":
                        subs = []
                        for c in d["channels"]:
                            self.channels[c["topic"]] = c
                            if c["topic"] in self.wanted:
                                by_sub[len(by_sub) + 1] = c["topic"]
                                subs.append({"id": len(by_sub), "channelId": c["id"]})
                        if subs:
                            await ws.send_str(json.dumps({"op": "subscribe", "subscriptions": subs}))
                elif m.type == aiohttp.WSMsgType.BINARY and m.data[0] == 1:  # messageData
                    sub = struct.unpack_from("<I", m.data, 1)[0]
                    self.messages[by_sub[sub]].append(bytes(m.data[13:]))
                elif m.type in (aiohttp.WSMsgType.CLOSED, aiohttp.WSMsgType.ERROR):
                    return
            await ws.close()

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=10)


@pytest.mark.slow
@needs_every_node
def test_a_foxglove_client_sees_every_channel_tf_and_advancing_frames_and_the_bag_spans_sim_time(tmp_path, ros_env):
    from rosbags.highlevel import AnyReader

    from tifs_vss.rig.graph_client import wait_for

    port = _free_port()
    run = RigRun(["--duration", "4", "--foxglove", "--foxglove-port", str(port)], ros_env, tmp_path / "run")
    client = FoxgloveClient(f"ws://127.0.0.1:{port}", ("/tifs/state", "/model/state", "/tf"))
    decode_tf = _decode_tf()

    def transforms_of_each_airplane() -> int:
        children = [t.child_frame_id for m in list(client.messages["/tf"]) for t in decode_tf(m).transforms]
        return min(children.count(c) for c in foxglove_bridge.AIRPLANES.values())

    try:
        assert wait_for(lambda: len(client.messages["/tifs/state"]) >= 50 or client.error, 240), run.output
        assert wait_for(lambda: transforms_of_each_airplane() >= 5, 60), run.output
    finally:
        client.close()
    rc, summary = run.finish()
    assert rc == 0, run.output
    assert client.server_info is not None and client.server_info["name"] == "tifs_vss"
    assert not [st for st in client.statuses if st["level"] >= 2], client.statuses
    panel = pp.default()
    for t in panel.topics.values():
        c = client.channels[t.topic]
        assert c["encoding"] == "cdr" and c["schemaEncoding"] == "ros2msg", c
        assert c["schemaName"] == definitions.normalize_type(t.type)
        assert c["schema"] == definitions.message_definition(t.type), f"{t.topic}: not the full ros2msg definition"
    assert client.channels["/tf"]["schemaName"] == "tf2_msgs/msg/TFMessage"
    codec = cdr.codec("tifs_msgs/msg/AircraftState")
    frames = [codec.decode(m)["frame"] for m in client.messages["/tifs/state"]]
    assert frames[-1] > frames[0] and frames == sorted(frames), frames[:20]
    transforms = [t for m in client.messages["/tf"] for t in decode_tf(m).transforms]
    assert {t.child_frame_id for t in transforms} == {"tifs/base_link", "model/base_link"}
    assert {t.header.frame_id for t in transforms} == {"map"}
    _transforms_are_the_poses_of_the_states(transforms, client.messages, codec)

    # the lockstep bag logs simulated time: a 4-s flight spans 4 s less one frame, whatever the wall time was
    bag_dir = Path(summary["bag"])
    with AnyReader([bag_dir]) as reader:
        conns = [c for c in reader.connections if c.topic == "/tifs/state"]
        times = [t for _, t, _ in reader.messages(connections=conns)]
    span = (max(times) - min(times)) * 1e-9
    assert abs(span - 3.99) < 1e-6, f"bag spans {span} s of log time, the flight 3.99 s of simulated time"
    assert summary["wall_time_s"] > 0


def _transforms_are_the_poses_of_the_states(transforms, messages: dict[str, list[bytes]], codec) -> None:
    """Each transform the client received, against the state of the same stamp it received: ENU position
    (east, north, -down) and the FLU body's attitude (FRD turned 180 deg about x) in ENU. A state the server
    dropped for a slow client leaves its transform unmatched; at least half must match."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    enu_ned, frd_flu = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]]), np.diag([1.0, -1, -1])
    panel = pp.default()
    for prefix, child in foxglove_bridge.AIRPLANES.items():
        states = {}
        for m in messages[panel.topics[prefix].topic]:
            s = codec.decode(m)
            states[(s["header.stamp.sec"], s["header.stamp.nanosec"])] = s
        mine = [t for t in transforms if t.child_frame_id == child]
        matched = [(t, states[k]) for t in mine if (k := (t.header.stamp.sec, t.header.stamp.nanosec)) in states]
        received = {topic: len(m) for topic, m in messages.items()}
        assert matched and len(matched) >= len(mine) // 2, f"{child}: {len(matched)} of {len(mine)} ({received})"
        for t, s in matched:
            assert _xyz(t.transform.translation) == (s["east"], s["north"], -s["down"])
            r_ned_frd = Rotation.from_euler("ZYX", [s["psi"], s["theta"], s["phi"]]).as_matrix()
            r = Rotation.from_quat(_xyzw(t.transform.rotation)).as_matrix()
            assert np.allclose(r, enu_ned @ r_ned_frd @ frd_flu, atol=1e-12), (child, s["frame"])
